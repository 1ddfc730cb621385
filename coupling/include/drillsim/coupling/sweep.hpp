#pragma once
// Force-map sweep: the grid of (speed, depth of cut, wear) points of one rate model, run by a
// pluggable point runner on a pool of threads, and assembled into ForceMapData.
//
// Reproducibility: every point has its own seed, a hash of the sweep's seed and the point's
// index, so a point gives the same numbers whichever thread, rank or restart runs it. A point
// runner must be a pure function of its SweepPoint (and may be called concurrently).
// Distribution across MPI ranks and the per-point results file (restart) live in the app layer;
// this file has the in-process part: which points, who runs them, and the merge.
#include "drillsim/coupling/force_map.hpp"
#include "drillsim/util/text.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace drillsim::coupling {

struct SweepAxes {
  std::vector<double> speed_m_s, doc_m;
  std::vector<double> wear_m{0.0};  ///< one value: a map without wear axis made at that wear
  std::string rate_model = "none";
  std::uint64_t seed = 1;
};

struct SweepPoint {
  std::size_t index = 0;  ///< ForceMapData::index(i_v, i_d, i_w)
  double speed_m_s = 0, doc_m = 0, wear_m = 0;
  std::string rate_model;
  std::uint64_t seed = 0;
};

/// What a point runner returns: the steady-state forces per unit length with their standard
/// errors, and what the point cost.
struct PointResult {
  double ft_N_m = 0, fn_N_m = 0, ft_se_N_m = 0, fn_se_N_m = 0;
  double ft_fn_corr = 0;  ///< correlation of the errors of ft and fn (same cut)
  double wall_s = 0;   ///< wall time of the point
  double work = 0;     ///< runner's own cost measure (DEM: particle-steps; analytic: 0)
  std::string note;    ///< warnings (e.g. a depth of cut below two particle diameters)
};

/// (speed, DOC, wear, rate model, seed) → forces. Must be thread-safe and deterministic.
using PointRunner = std::function<PointResult(const SweepPoint&)>;

/// Seed of point `index`: splitmix64 of (seed, index), never 0.
std::uint64_t point_seed(std::uint64_t sweep_seed, std::size_t index);

/// All points of the sweep, in index order. Throws std::invalid_argument on bad axes.
std::vector<SweepPoint> sweep_points(const SweepAxes& axes);

struct SweepRunOptions {
  int threads = 1;
  /// Called (serialised under a mutex, from the worker that finished) after each point; the
  /// app appends it to the results file here.
  std::function<void(const SweepPoint&, const PointResult&)> on_done;
  /// Polled before each new point (serialised); false stops scheduling (running points finish).
  std::function<bool(std::size_t done)> keep_going;
  /// Run at most this many points in this call (0 = all): a batch-sized share of a long sweep.
  std::size_t max_points = 0;
};

struct SweepRunStats {
  std::size_t ran = 0;
  bool stopped = false;  ///< keep_going said no, or max_points was reached with points left
  double wall_s = 0;
  int threads = 1;
};

/// Run todo on a pool of threads; results[k] is set for the points that ran. A runner that
/// throws stops the sweep (points already running finish and are reported) and the first
/// exception is rethrown after the pool has joined.
SweepRunStats run_points(const std::vector<SweepPoint>& todo, const PointRunner& runner,
                         const SweepRunOptions& opt, std::vector<std::optional<PointResult>>& results);

/// The map from a complete set of results (keyed by point index). Throws std::invalid_argument
/// naming the first missing point.
ForceMapData assemble_map(const SweepAxes& axes, const std::map<std::size_t, PointResult>& results,
                          const Provenance& prov);

/// Stable 64-bit FNV-1a hash (provenance and result-file fingerprints; not cryptographic).
using util::fnv1a64;
using util::hex64;

}  // namespace drillsim::coupling
