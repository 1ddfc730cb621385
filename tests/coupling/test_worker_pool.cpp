// The worker pool every parallel loop above the DEM kernel uses: each task once, per-worker
// state, results independent of the thread count, stop and exceptions.
#include "drillsim/coupling/worker_pool.hpp"

#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace cp = drillsim::coupling;

TEST_CASE("worker pool: every task once, into its own slot, whatever the thread count", "[coupling][pool]") {
  const std::size_t n = 1000;
  std::vector<double> ref;
  for (int threads : {1, 2, 3, 8}) {
    std::vector<double> out(n, 0.0);
    std::vector<std::atomic<int>> runs(n);
    std::atomic<int> workers{0};
    cp::PoolOptions o;
    o.threads = threads;
    const std::size_t ran = cp::run_tasks(n, o, [&](int w) -> cp::PoolTask {
      ++workers;
      REQUIRE(w >= 0);
      REQUIRE(w < threads);
      return [&](std::size_t i) {
        out[i] = std::sin(static_cast<double>(i));  // a slot per task
        ++runs[i];
        return true;
      };
    });
    CHECK(ran == n);
    CHECK(workers == threads);
    for (std::size_t i = 0; i < n; ++i) REQUIRE(runs[i] == 1);
    if (ref.empty()) ref = out;
    CHECK(out == ref);  // bitwise
  }
}

TEST_CASE("worker pool: a task's stop, the monitor's stop and the first exception", "[coupling][pool]") {
  cp::PoolOptions o;
  o.threads = 1;
  // One worker: tasks run in index order, so stopping at task 10 runs exactly 0..10.
  std::vector<int> seen;
  CHECK(cp::run_tasks(100, o, [&](int) -> cp::PoolTask {
          return [&](std::size_t i) {
            seen.push_back(static_cast<int>(i));
            return i < 10;
          };
        }) == 11);
  CHECK(seen.size() == 11);
  // A throwing task: the exception comes out after the other workers have stopped.
  o.threads = 4;
  std::atomic<int> after{0};
  CHECK_THROWS_AS(cp::run_tasks(10000, o, [&](int) -> cp::PoolTask {
                    return [&](std::size_t i) {
                      if (i == 5) throw std::runtime_error("task 5");
                      ++after;
                      return true;
                    };
                  }),
                  std::runtime_error);
  CHECK(after < 10000 - 1);  // scheduling stopped well before the end
  // The monitor (on the calling thread) stops the pool; the running tasks finish.
  std::atomic<int> done{0};
  o.monitor = [&] { return done.load() < 20; };
  o.monitor_interval_ms = 1;
  const std::size_t ran = cp::run_tasks(1000000, o, [&](int) -> cp::PoolTask {
    return [&](std::size_t) {
      ++done;
      return true;
    };
  });
  CHECK(ran >= 20);
  CHECK(ran < 1000000);
  CHECK(ran == static_cast<std::size_t>(done.load()));
}
