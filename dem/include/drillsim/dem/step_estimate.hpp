#pragma once
// The critical time step a specimen's runs will have, known before the specimen exists.
#include "drillsim/dem/generator.hpp"
#include "drillsim/dem/simulation.hpp"

namespace drillsim::dem {

/// Simulation::critical_time_step of the smallest grain the radius distribution allows (2 %
/// below it: the generator's stress installation scales radii by < 1 %), bonded (when bonds
/// are on) to a neighbour of its size and against a wall as stiff as the grains: a run on the
/// specimen can only have a larger critical step. n.time_step_s is ignored.
double smallest_grain_critical_step(const SimulationParams& n, const SpecimenParams& g);

}  // namespace drillsim::dem
