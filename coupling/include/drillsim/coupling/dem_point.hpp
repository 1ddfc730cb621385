#pragma once
// The DEM single-cutter force-map point (docs/COUPLING.md §5): one constant-DOC cut of
// dem::CuttingRun per (speed, DOC, wear, seed) point on a relaxed specimen shared read-only,
// its steady-window means and standard errors as the map's node values.
#include "drillsim/coupling/sweep.hpp"
#include "drillsim/dem/cutting.hpp"

#include <functional>

namespace drillsim::coupling {

/// The cut of one map point: `base` at constant depth pt.doc_m and speed pt.speed_m_s, shallow
/// cuts allowed (they carry the library's note); pt.wear_m > 0 cuts with the dull cutter of that
/// wear flat and base's diameter, length and back rake; pt.seed != 0 reseeds the simulation and
/// the conveyor's fresh tiles.
dem::CuttingParams dem_point_params(const dem::CuttingParams& base, const SweepPoint& pt);

/// The point's cut on `rock`: Ft and Fn window means with their standard errors and error
/// correlation, particle-steps as its work, the library's warnings as its note. NaN forces
/// with a note when the cut is not run (speed <= 0: a DEM cut needs motion), refused
/// (dem::ParameterError) or fails (dem::DomainError).
PointResult run_dem_point(const dem::Specimen& rock, const dem::CuttingParams& base, const SweepPoint& pt);

/// A thread-safe PointRunner of run_dem_point: `make_specimen` is called once, on the first
/// point, and its specimen shared read-only by every point.
PointRunner dem_point_runner(dem::CuttingParams base, std::function<dem::Specimen()> make_specimen);

}  // namespace drillsim::coupling
