#pragma once
// Case tables → drillstring/ parameter structs (the only place that knows both).
#include "drillsim/app/case.hpp"
#include "drillsim/drillstring/system.hpp"
#include "drillsim/drillstring/time_domain.hpp"

#include <memory>

namespace drillsim::app {
void register_string_tables(SchemaRegistry& r);
void register_string_scenes();
ds::StringParams string_params(const Case& c);
ds::ModelOptions model_options(const Case& c);
/// [bit_rock] law: detournay / rate_dependent (drillstring) or map (coupling: force map + bit).
std::shared_ptr<ds::BitRockLaw> bit_law(const Case& c);
/// The analytical Detournay–Defourny parameters of [bit_rock] (rate-dependent unless law =
/// "detournay"); the reference law next to a map-based one.
ds::CuttingFrictionParams detournay_params(const Case& c);
/// Builds the model; physics-level std::invalid_argument becomes an InputError.
ds::DrillStringSystem make_system(const Case& c);
ds::IntegratorOptions integrator_options(const Case& c, const ds::DrillStringSystem& sys);
}  // namespace drillsim::app
