#pragma once
// The one worker pool of drillsim's parallel loops above the DEM kernel: force-map sweeps,
// stability maps and their P(unstable) verdicts, bit comparisons, map-resolution studies and
// DEM cut series (docs/DESIGN.md §1). Independent tasks are handed out in index order to
// `threads` workers; each task writes only its own result slot, so results never depend on the
// thread count. (The DEM kernel itself threads over pairs with OpenMP and a fixed-order
// reduction.) Threads here, not a task library: every task is long (a cut, a row of
// eigenvalue solves), so scheduling costs nothing measurable.
#include <cstddef>
#include <functional>

namespace drillsim::coupling {

struct PoolOptions {
  int threads = 1;  ///< workers (>= 1); the calling thread is one of them when no monitor is set
  /// Called on the calling thread every monitor_interval_ms while the workers run (progress,
  /// Ctrl-C); returning false stops the pool. With a monitor the caller does not run tasks.
  std::function<bool()> monitor;
  int monitor_interval_ms = 50;
};

/// A worker: runs task i and returns false to stop the pool (no new task starts; running ones
/// finish).
using PoolTask = std::function<bool(std::size_t i)>;

/// Run every task i in [0, n) at most once. make_worker(w) is called once in each worker's
/// thread (w in [0, threads)) to build its per-worker state and return its task function.
/// Stops handing out tasks after a task or the monitor said stop, or a task threw; the first
/// exception is rethrown after every worker has joined. Returns the number of tasks that ran
/// to their end.
std::size_t run_tasks(std::size_t n, const PoolOptions& opt, const std::function<PoolTask(int worker)>& make_worker);

}  // namespace drillsim::coupling
