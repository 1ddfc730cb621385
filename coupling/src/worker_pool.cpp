#include "drillsim/coupling/worker_pool.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace drillsim::coupling {

std::size_t run_tasks(std::size_t n, const PoolOptions& opt, const std::function<PoolTask(int worker)>& make_worker) {
  const int threads = std::max(1, opt.threads);
  std::atomic<std::size_t> next{0}, completed{0};
  std::atomic<int> running{0};
  std::atomic<bool> stop{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&](int w) {
    try {
      const PoolTask task = make_worker(w);
      for (std::size_t i = next++; i < n && !stop; i = next++) {
        if (!task(i)) stop = true;
        ++completed;
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      stop = true;
    }
    --running;
  };
  running = threads;
  if (!opt.monitor && threads == 1) {
    worker(0);
  } else {
    std::vector<std::thread> pool;
    const int spawned = opt.monitor ? threads : threads - 1;  // without a monitor the caller works too
    for (int w = 0; w < spawned; ++w) pool.emplace_back(worker, opt.monitor ? w : w + 1);
    if (opt.monitor) {
      while (running > 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(opt.monitor_interval_ms));
        if (!stop && !opt.monitor()) stop = true;
      }
    } else {
      worker(0);
    }
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
  return completed;
}

}  // namespace drillsim::coupling
