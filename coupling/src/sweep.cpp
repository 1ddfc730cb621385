#include "drillsim/coupling/sweep.hpp"

#include "drillsim/coupling/worker_pool.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <mutex>

namespace drillsim::coupling {

std::uint64_t point_seed(std::uint64_t sweep_seed, std::size_t index) {
  // splitmix64 (Steele, Lea & Flood 2014) of a combination of the two.
  std::uint64_t z = sweep_seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(index) + 1;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return z ? z : 1;
}

std::vector<SweepPoint> sweep_points(const SweepAxes& a) {
  ForceMapData shape;
  shape.speed_m_s = a.speed_m_s;
  shape.doc_m = a.doc_m;
  shape.wear_m = a.wear_m;
  const std::size_t n = shape.size();
  // Reuse the map's axis checks with placeholder values.
  shape.ft_N_m.assign(n, 0.0);
  shape.fn_N_m = shape.ft_se_N_m = shape.fn_se_N_m = shape.ft_N_m;
  validate(shape);
  if (a.wear_m.empty()) throw std::invalid_argument("axis 'wear_m' needs at least one value");
  std::vector<SweepPoint> pts;
  pts.reserve(n);
  for (std::size_t i = 0; i < a.speed_m_s.size(); ++i)
    for (std::size_t j = 0; j < a.doc_m.size(); ++j)
      for (std::size_t k = 0; k < a.wear_m.size(); ++k) {
        SweepPoint p;
        p.index = shape.index(i, j, k);
        p.speed_m_s = a.speed_m_s[i];
        p.doc_m = a.doc_m[j];
        p.wear_m = a.wear_m[k];
        p.rate_model = a.rate_model;
        p.seed = point_seed(a.seed, p.index);
        pts.push_back(p);
      }
  return pts;
}

SweepRunStats run_points(const std::vector<SweepPoint>& todo, const PointRunner& runner,
                         const SweepRunOptions& opt, std::vector<std::optional<PointResult>>& results) {
  const auto t0 = std::chrono::steady_clock::now();
  results.assign(todo.size(), std::nullopt);
  SweepRunStats st;
  const std::size_t limit = opt.max_points > 0 ? std::min(opt.max_points, todo.size()) : todo.size();
  st.threads = static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(std::max(1, opt.threads)), limit)));
  std::mutex mu;  // guards done, the stop decision and the callbacks
  std::size_t done = 0;
  PoolOptions po;
  po.threads = st.threads;
  run_tasks(limit, po, [&](int) -> PoolTask {
    return [&](std::size_t k) {
      {
        std::lock_guard<std::mutex> lock(mu);
        if (opt.keep_going && !opt.keep_going(done)) return false;
      }
      const auto p0 = std::chrono::steady_clock::now();
      PointResult r = runner(todo[k]);
      if (r.wall_s <= 0) r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - p0).count();
      std::lock_guard<std::mutex> lock(mu);
      results[k] = r;
      ++done;
      if (opt.on_done) opt.on_done(todo[k], r);
      return true;
    };
  });
  st.ran = done;
  st.stopped = done < todo.size();
  st.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

ForceMapData assemble_map(const SweepAxes& a, const std::map<std::size_t, PointResult>& results, const Provenance& prov) {
  ForceMapData m;
  m.speed_m_s = a.speed_m_s;
  m.doc_m = a.doc_m;
  m.wear_m = a.wear_m;
  m.provenance = prov;
  if (a.wear_m.size() == 1) m.provenance.wear_flat_m = a.wear_m[0];
  m.provenance.rate_model = a.rate_model;
  const std::size_t n = m.size();
  m.ft_N_m.resize(n);
  m.fn_N_m.resize(n);
  m.ft_se_N_m.resize(n);
  m.fn_se_N_m.resize(n);
  m.ft_fn_corr.assign(n, 0.0);
  double cost = 0;
  for (const SweepPoint& p : sweep_points(a)) {
    const auto it = results.find(p.index);
    if (it == results.end()) {
      char b[160];
      std::snprintf(b, sizeof b, "point %zu (v = %.6g m/s, d = %.6g m, wear = %.6g m) has no result", p.index,
                    p.speed_m_s, p.doc_m, p.wear_m);
      throw std::invalid_argument(b);
    }
    const PointResult& r = it->second;
    m.ft_N_m[p.index] = r.ft_N_m;
    m.fn_N_m[p.index] = r.fn_N_m;
    m.ft_se_N_m[p.index] = r.ft_se_N_m;
    m.fn_se_N_m[p.index] = r.fn_se_N_m;
    m.ft_fn_corr[p.index] = r.ft_fn_corr;
    cost += r.wall_s;
  }
  m.provenance.cost_s = cost;
  validate(m);
  return m;
}

}  // namespace drillsim::coupling
