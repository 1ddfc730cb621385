// Outer surface chain detection by a rolling probe (see pressure.hpp).
#include "drillsim/dem/error.hpp"
#include "drillsim/dem/pressure.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace drillsim::dem {

std::vector<SurfaceChain> detect_surface_chains(std::span<const double> x, std::span<const double> y,
                                                std::span<const double> r, const SurfaceChainParams& prm,
                                                std::span<const std::uint8_t> include) {
  require_positive("surface_chain.probe_radius_m", prm.probe_radius_m);
  const std::size_t n = x.size();
  if (y.size() != n || r.size() != n || (!include.empty() && include.size() != n))
    throw ParameterError("surface_chain input size", static_cast<double>(y.size()), "= " + std::to_string(n));
  const double rp = prm.probe_radius_m;
  std::vector<std::uint32_t> ids;
  for (std::size_t i = 0; i < n; ++i)
    if (include.empty() || include[i]) ids.push_back(static_cast<std::uint32_t>(i));
  std::vector<SurfaceChain> out;
  if (ids.empty()) return out;

  // Probe-connectivity graph: centre distance < R_A + R_B + 2r_p (cell list, sorted lists).
  double rmax = 0.0, x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (auto i : ids) {
    rmax = std::max(rmax, r[i]);
    x0 = std::min(x0, x[i]);
    x1 = std::max(x1, x[i]);
    y0 = std::min(y0, y[i]);
    y1 = std::max(y1, y[i]);
  }
  double cell = 2.0 * rmax + 2.0 * rp;
  const double m = static_cast<double>(ids.size());
  while (std::ceil((x1 - x0) / cell + 1) * std::ceil((y1 - y0) / cell + 1) > 2 * m + 16) cell *= 1.5;
  const std::size_t gx = static_cast<std::size_t>((x1 - x0) / cell) + 1, gy = static_cast<std::size_t>((y1 - y0) / cell) + 1;
  std::vector<std::vector<std::uint32_t>> grid(gx * gy);
  auto cell_xy = [&](std::uint32_t i) {
    return std::pair{std::min(gx - 1, static_cast<std::size_t>((x[i] - x0) / cell)),
                     std::min(gy - 1, static_cast<std::size_t>((y[i] - y0) / cell))};
  };
  for (auto i : ids) {
    auto [cx, cy] = cell_xy(i);
    grid[cy * gx + cx].push_back(i);
  }
  std::vector<std::vector<std::uint32_t>> adj(n);
  for (auto i : ids) {
    auto [cx, cy] = cell_xy(i);
    for (std::size_t yy = cy ? cy - 1 : 0; yy <= std::min(gy - 1, cy + 1); ++yy)
      for (std::size_t xx = cx ? cx - 1 : 0; xx <= std::min(gx - 1, cx + 1); ++xx)
        for (auto j : grid[yy * gx + xx]) {
          if (j == i) continue;
          const double cut = r[i] + r[j] + 2.0 * rp;
          const double dx = x[j] - x[i], dy = y[j] - y[i];
          if (dx * dx + dy * dy < cut * cut) adj[i].push_back(j);
        }
    std::sort(adj[i].begin(), adj[i].end());
  }

  // Components in index order (BFS).
  std::vector<int> comp(n, -1);
  std::vector<std::vector<std::uint32_t>> comps;
  for (auto s : ids) {
    if (comp[s] >= 0) continue;
    const int id = static_cast<int>(comps.size());
    comps.emplace_back();
    std::vector<std::uint32_t> queue{s};
    comp[s] = id;
    for (std::size_t q = 0; q < queue.size(); ++q) {
      comps.back().push_back(queue[q]);
      for (auto j : adj[queue[q]])
        if (comp[j] < 0) {
          comp[j] = id;
          queue.push_back(j);
        }
    }
  }

  const double two_pi = 2.0 * std::numbers::pi;
  for (const auto& cp : comps) {
    if (cp.size() < prm.min_particles) continue;  // loose grains: no chain, no pressure
    // Start at the lowest point of the component (min y − R): a probe right below it touches
    // nothing else.
    std::uint32_t start = cp[0];
    for (auto i : cp)
      if (y[i] - r[i] < y[start] - r[start] || (y[i] - r[i] == y[start] - r[start] && x[i] < x[start])) start = i;
    SurfaceChain ch;
    ch.particles.push_back(start);
    if (cp.size() == 1) {
      out.push_back(std::move(ch));
      continue;
    }
    std::uint32_t cur = start, prev = start, first_next = start;
    double phi = -0.5 * std::numbers::pi;  // probe angle around the pivot
    const std::size_t max_iter = 4 * cp.size() + 16;
    bool closed = false;
    for (std::size_t it = 0; it < max_iter; ++it) {
      // Roll the probe counter-clockwise about cur; the first neighbour it touches is next.
      const double a = r[cur] + rp;
      std::uint32_t best = cur;
      double best_d = std::numeric_limits<double>::infinity(), best_hit = 0.0;
      for (auto q : adj[cur]) {
        const double dx = x[q] - x[cur], dy = y[q] - y[cur];
        const double d = std::hypot(dx, dy);
        const double bq = r[q] + rp;
        if (d >= a + bq || d + a <= bq || d + bq <= a) continue;  // no intersection of the probe circles
        const double cb = std::clamp((a * a + d * d - bq * bq) / (2.0 * a * d), -1.0, 1.0);
        const double enter = std::atan2(dy, dx) - std::acos(cb);
        double delta = std::fmod(enter - phi, two_pi);
        if (delta < -1e-10) delta += two_pi;
        if (delta < 0.0) delta = 0.0;
        if (q == prev && delta < 1e-9) delta += two_pi;
        if (delta < best_d) {
          best_d = delta;
          best = q;
          best_hit = phi + delta;
        }
      }
      if (best == cur) break;  // isolated pivot (cannot happen in a connected component)
      if (cur == start && best == first_next && ch.particles.size() > 1) {
        closed = true;
        break;
      }
      if (ch.particles.size() == 1) first_next = best;
      // Probe centre at the hit, expressed as an angle about the new pivot.
      const double pcx = x[cur] + a * std::cos(best_hit), pcy = y[cur] + a * std::sin(best_hit);
      phi = std::atan2(pcy - y[best], pcx - x[best]);
      prev = cur;
      cur = best;
      ch.particles.push_back(cur);
    }
    if (closed && ch.particles.size() > 1 && ch.particles.back() == start) ch.particles.pop_back();
    out.push_back(std::move(ch));
  }
  return out;
}

}  // namespace drillsim::dem
