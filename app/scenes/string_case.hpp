#pragma once
// Case tables → drillstring/ parameter structs (the only place that knows both).
#include "drillsim/app/case.hpp"
#include "drillsim/app/output.hpp"
#include "drillsim/drillstring/system.hpp"
#include "drillsim/drillstring/time_domain.hpp"

#include <memory>

namespace drillsim::app {
void register_string_tables(SchemaRegistry& r);
void register_string_scenes();
ds::StringParams string_params(const Case& c);
/// rpm_min: the slowest speed the model will run at (< 0: top_drive.rpm); the regenerative
/// delay's cell count is chosen (depth_of_cut.cells = 0) or checked for it.
ds::ModelOptions model_options(const Case& c, double rpm_min = -1);
/// The delay's resolution at rpm_min: the cells in use and what the rule asks for.
ds::DelayResolution delay_resolution(const Case& c, double rpm_min = -1);
/// Warnings of a scene about its numbers (resolution, tolerances, fitted vs predicted growth,
/// stiffness, torsional yield): each printed on stderr when found; write() marks the run with
/// them: /<scene>/warnings (strings), the attribute "warnings" (count) on /<scene> and
/// summary.json <scene>.warnings (joined by "; ", "none" without).
class SceneWarnings {
 public:
  explicit SceneWarnings(std::string scene) : scene_(std::move(scene)) {}
  void add(const std::string& text);
  void write(Output& out) const;
  const std::vector<std::string>& items() const { return items_; }

 private:
  std::string scene_;
  std::vector<std::string> items_;
};

/// Regenerative model: writes /<scene>/delay_resolution and summary entries; an under-resolved
/// delay is a warning and marks the run (<scene>.delay_resolution.under_resolved = true).
void report_delay_resolution(const Case& c, Output& out, SceneWarnings& warn, const std::string& scene,
                             double rpm_min = -1);
/// Torsional yield (docs/STRING_NUMERICS.md): ds::steady_yield_ratio, its section named in
/// *where as the case's "string.section[i] (name)".
double section_yield_ratio(const ds::DrillStringSystem& sys, double tob_N_m, std::string* where = nullptr);
/// [bit_rock] law: detournay / rate_dependent (drillstring) or map (coupling: force map + bit).
std::shared_ptr<ds::BitRockLaw> bit_law(const Case& c);
/// The analytical Detournay–Defourny parameters of [bit_rock] (rate-dependent unless law =
/// "detournay"); the reference law next to a map-based one.
ds::CuttingFrictionParams detournay_params(const Case& c);
/// Builds the model; physics-level std::invalid_argument becomes an InputError.
ds::DrillStringSystem make_system(const Case& c, double rpm_min = -1);
/// The same with a given bit law (e.g. the slope-shifted law of the p_unstable analysis).
ds::DrillStringSystem make_system(const Case& c, double rpm_min, std::shared_ptr<const ds::BitRockLaw> law);
ds::IntegratorOptions integrator_options(const Case& c, const ds::DrillStringSystem& sys);
/// [time] duration and sampling, [solver] options and the integrator switch (solver.switch_to).
ds::TimeRunOptions time_run_options(const Case& c, const ds::DrillStringSystem& sys);
/// Refuses (InputError) a scene that builds the string model ("string_modes",
/// "string_stability", "string_time", "bit_compare", "map_resolution") when its estimated peak
/// memory or output exceeds the limits (run.hpp resource_limits(); docs/FILE_SAFETY.md). Call it
/// before anything builds the dense matrices.
void check_string_resources(const Case& c, const std::string& scene);
/// [time] against the run: at least 16 samples, metrics and growth windows inside the run.
void validate_time(const Case& c);
}  // namespace drillsim::app
