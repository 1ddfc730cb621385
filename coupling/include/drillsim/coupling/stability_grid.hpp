#pragma once
// The RPM × WOB stability grid of the stability map, bit comparisons and map-resolution
// studies: every point (wob[i], rpm[j]) solved by a StabilityAnalyzer on the worker pool
// (worker_pool.hpp). Each worker has its own analyzer and writes only the cells of the tasks it
// takes, so the grid does not depend on the thread count.
#include "drillsim/drillstring/stability.hpp"

#include <Eigen/Dense>

#include <cstddef>
#include <functional>

namespace drillsim::coupling {

struct StabilityGridOptions {
  int threads = 1;  ///< workers (at most one per task, at least one)
  /// Rows: a task is one WOB row, walked in RPM. Points: a task is one point (balances small
  /// grids; needs continuation off, at() solving each point afresh).
  enum class Tasks { Rows, Points } tasks = Tasks::Rows;
  /// Rows only: each row's first point by at(), the others by next() from the point on their
  /// left (continuation of the rank-one roots, docs/STRING_NUMERICS.md).
  bool continuation = false;
  /// As PoolOptions::monitor: called on the calling thread while the workers run (progress,
  /// Ctrl-C); false stops handing out tasks. With a monitor the calling thread runs no tasks.
  std::function<bool()> monitor;
  /// Checked before each task on the worker's thread; false stops the grid (null: go on).
  std::function<bool()> proceed;
};

/// What one worker uses and does. point and row_done run on the worker's thread.
struct StabilityGridWorker {
  ds::StabilityAnalyzer* analyzer = nullptr;  ///< this worker's alone
  /// The solved point at (wob[i], rpm[j]).
  std::function<void(Eigen::Index i, Eigen::Index j, const ds::StabilityPoint& q)> point;
  /// Tasks::Rows: after the last point of row i (null: nothing).
  std::function<void(Eigen::Index i)> row_done;
};

/// The workers stability_grid starts: min(threads, tasks), at least 1.
int stability_grid_workers(Eigen::Index n_rpm, Eigen::Index n_wob, const StabilityGridOptions& opt);

/// Solve every grid point. make_worker(w) is called once on each worker's thread (w in
/// [0, stability_grid_workers)). Returns the tasks that ran to their end (fewer after a stop).
/// std::invalid_argument for continuation with Tasks::Points or a worker without an analyzer
/// or point function; a worker's exception is rethrown after all have joined.
std::size_t stability_grid(const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob, const StabilityGridOptions& opt,
                           const std::function<StabilityGridWorker(int worker)>& make_worker);

}  // namespace drillsim::coupling
