#include "drillsim/coupling/stability_grid.hpp"

#include "drillsim/coupling/worker_pool.hpp"

#include <algorithm>
#include <atomic>
#include <stdexcept>

namespace drillsim::coupling {

namespace {
Eigen::Index task_count(Eigen::Index n_rpm, Eigen::Index n_wob, const StabilityGridOptions& opt) {
  return opt.tasks == StabilityGridOptions::Tasks::Rows ? n_wob : n_rpm * n_wob;
}
}  // namespace

int stability_grid_workers(Eigen::Index n_rpm, Eigen::Index n_wob, const StabilityGridOptions& opt) {
  return static_cast<int>(std::max<Eigen::Index>(1, std::min<Eigen::Index>(opt.threads, task_count(n_rpm, n_wob, opt))));
}

std::size_t stability_grid(const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob, const StabilityGridOptions& opt,
                           const std::function<StabilityGridWorker(int worker)>& make_worker) {
  const bool rows = opt.tasks == StabilityGridOptions::Tasks::Rows;
  if (opt.continuation && !rows)
    throw std::invalid_argument("stability_grid: continuation walks rows; it needs Tasks::Rows");
  PoolOptions po;
  po.threads = stability_grid_workers(rpm.size(), wob.size(), opt);
  po.monitor = opt.monitor;
  const Eigen::Index n_rpm = rpm.size();
  std::atomic<std::size_t> done{0};
  run_tasks(static_cast<std::size_t>(task_count(n_rpm, wob.size(), opt)), po, [&](int w) -> PoolTask {
    StabilityGridWorker g = make_worker(w);
    if (!g.analyzer || !g.point) throw std::invalid_argument("stability_grid: a worker needs an analyzer and a point function");
    return [&, g = std::move(g)](std::size_t task) {
      if (opt.proceed && !opt.proceed()) return false;
      ds::StabilityAnalyzer& an = *g.analyzer;
      if (!rows) {
        const auto k = static_cast<Eigen::Index>(task);
        const Eigen::Index i = k / n_rpm, j = k % n_rpm;
        g.point(i, j, an.at(rpm[j], wob[i]));
        ++done;
        return true;
      }
      const auto i = static_cast<Eigen::Index>(task);
      for (Eigen::Index j = 0; j < n_rpm; ++j)
        g.point(i, j, opt.continuation && j > 0 ? an.next(rpm[j], wob[i]) : an.at(rpm[j], wob[i]));
      if (g.row_done) g.row_done(i);
      ++done;
      return true;
    };
  });
  return done.load();
}

}  // namespace drillsim::coupling
