// Engine core: set-up, critical time step, neighbour search, integration (seed Eq. 1).
#include "impl.hpp"
#include "parallel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

namespace drillsim::dem {

using detail::parallel_chunks;

const params::Descriptor<SimulationParams>& SimulationParams::descriptor() {
  using P = SimulationParams;
  static const params::Descriptor<P> d{
      "",
      {params::real<&P::time_step_factor>("time_step_factor", "-", 0.2, 0, 1,
                                          "dt = factor x critical step min sqrt(m/k) (if not given: dem.fidelity); above 1 is unstable",
                                          true),
       params::real<&P::time_step_s>("time_step_s", "s", 0.0, 0, 1.0,
                                     "explicit dt (0: use time_step_factor); refused above the critical step"),
       params::integer<&P::threads>("threads", 1, 1, 256,
                                    "worker threads of one simulation (results are bitwise identical for any count); not given: "
                                    "dem_cut, dem_ucs and dem_biaxial use the run's --threads, ensembles one simulation per thread"),
       params::integer<&P::rolling_substeps>(
           "rolling_substeps", 0, 0, 64,
           "sub-steps of the rolling springs per step (multiple time stepping): 0 = automatic (dt from the "
           "contact and bond springs, 2-3 sub-steps for Table 1), 1 = single rate (dt from the rolling springs "
           "too, 2.5x smaller); docs/PERFORMANCE.md"),
       params::real<&P::skin_ratio>("skin_ratio", "-", 0.25, 1e-3, 2.0, "Verlet skin / largest radius")}};
  return d;
}

void SimulationParams::validate() const {
  contact.validate();
  require_finite("gravity_x_m_s2", gravity_x_m_s2);
  require_finite("gravity_y_m_s2", gravity_y_m_s2);
  check_fields(*this, descriptor(), "");
}

Simulation::Impl::Impl(const SimulationParams& s) : prm(s) {
  prm.validate();
  threads_requested = threads = prm.threads;
  yield_overlap = prm.contact.elastoplastic.yield_overlap_m;
}

Simulation::Simulation(const SimulationParams& params) : impl_(std::make_unique<Impl>(params)) {}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

const SimulationParams& Simulation::params() const { return impl_->prm; }
const Particles& Simulation::particles() const { return impl_->p; }
std::size_t Simulation::size() const { return impl_->p.size(); }

void Simulation::Impl::update_mass(std::size_t i) {
  const double r = p.radius[i];
  p.mass[i] = p.density[i] * std::numbers::pi * r * r * kDepth_m;
  p.inertia[i] = 0.5 * p.mass[i] * r * r;
  const bool fixed = p.flags[i] & kFixed;
  invm[i] = fixed ? 0.0 : 1.0 / p.mass[i];
  invI[i] = (fixed || (p.flags[i] & kFixRotation)) ? 0.0 : 1.0 / p.inertia[i];
  crit_dirty = true;
  bond_map_dirty = true;  // the bond dashpots depend on the masses
  pair_constants_dirty = true;
}

std::size_t Simulation::add_particle(double x, double y, double radius, double density, std::uint8_t flags,
                                     int group) {
  require_finite("particle.x_m", x);
  require_finite("particle.y_m", y);
  require_positive("particle.radius_m", radius);
  require_positive("particle.density_kg_m3", density);
  auto& m = *impl_;
  auto& p = m.p;
  if (p.size() >= std::numeric_limits<std::uint32_t>::max() / 2)
    throw ParameterError("particle count", static_cast<double>(p.size()), "< 2^31");
  for (auto* v : {&p.vx, &p.vy, &p.theta, &p.omega, &p.mass, &p.inertia, &p.fx, &p.fy, &p.torque, &p.ext_fx,
                  &p.ext_fy, &p.ext_torque, &m.invm, &m.invI})
    v->push_back(0.0);
  m.uid.push_back(m.next_uid++);
  p.x.push_back(x);
  p.y.push_back(y);
  p.radius.push_back(radius);
  p.density.push_back(density);
  p.flags.push_back(flags);
  p.group.push_back(group);
  m.update_mass(p.size() - 1);
  m.need_rebuild = true;
  m.forces_valid = false;
  m.bonds_csr_dirty = true;
  m.bond_map_dirty = true;
  return p.size() - 1;
}

void Simulation::set_position(std::size_t i, double x, double y) {
  require_finite("particle.x_m", x);
  require_finite("particle.y_m", y);
  impl_->p.x.at(i) = x;
  impl_->p.y.at(i) = y;
  impl_->need_rebuild = true;
  impl_->forces_valid = false;
}

void Simulation::set_velocity(std::size_t i, double vx, double vy, double omega) {
  impl_->p.vx.at(i) = vx;
  impl_->p.vy.at(i) = vy;
  impl_->p.omega.at(i) = omega;
  impl_->forces_valid = false;  // dashpots and local damping depend on v
}

void Simulation::set_radius(std::size_t i, double r) {
  require_positive("particle.radius_m", r);
  auto& m = *impl_;
  m.p.radius.at(i) = r;
  m.update_mass(i);
  m.forces_valid = false;
  // No rebuild needed: the skin check counts the largest radius increase as displacement, and
  // shrinking never hides a contact.
  if (i < m.rref.size()) m.growth = std::max(m.growth, r - m.rref[i]);
}

void Simulation::set_flags(std::size_t i, std::uint8_t flags) {
  impl_->p.flags.at(i) = flags;
  impl_->update_mass(i);
  impl_->forces_valid = false;
}
void Simulation::set_group(std::size_t i, int g) { impl_->p.group.at(i) = g; }
void Simulation::set_external_load(std::size_t i, double fx, double fy, double t) {
  impl_->p.ext_fx.at(i) = fx;
  impl_->p.ext_fy.at(i) = fy;
  impl_->p.ext_torque.at(i) = t;
  impl_->forces_valid = false;
}

double Simulation::Impl::max_radius() const {
  double r = 0.0;
  for (double v : p.radius) r = std::max(r, v);
  return r;
}

// ───────────────────────────────── time step ────────────────────────────────────────

void Simulation::Impl::recompute_critical() {
  // Stiffest contact a particle of radius R can have (see laws.hpp): kₙ ≤ E_c t,
  // bond k̄ₙĀ ≤ Ē λ t, k̄ₙĪ ≤ Ē λ³ R² t/3, shear kₛR², rolling k_r.
  const ContactModel& cm = prm.contact;
  double kt = cm.linear.modulus_Pa * kDepth_m;
  double ks = kt / cm.linear.stiffness_ratio;
  double kb_bend_coef = 0.0;  // × R²
  if (cm.bond.enabled && !b.i.empty()) {
    const double lam = cm.bond.radius_multiplier;
    const double kbn = cm.bond.modulus_Pa * lam * kDepth_m;
    kt += kbn;
    ks += kbn / cm.bond.stiffness_ratio;
    kb_bend_coef = cm.bond.modulus_Pa * lam * lam * lam * kDepth_m / 3.0;
  }
  double kw = 0.0, kws = 0.0;
  for (const auto& w : walls) {
    kw = std::max(kw, w.kn);
    kws = std::max(kws, w.ks);
  }
  double kroll = 0.0;
  if (cm.rolling.model == RollingParams::Model::Tergeist)
    kroll = cm.rolling.plastic_moment_N_m / cm.rolling.free_rolling_angle_rad.min_value();
  // best: every spring (the single-rate limit); slow: all but the rolling springs.
  double best = std::numeric_limits<double>::infinity(), slow = best;
  bool any_free = false;
  for (std::size_t i = 0; i < p.size(); ++i) any_free = any_free || !(p.flags[i] & kFixed);
  for (std::size_t i = 0; i < p.size(); ++i) {
    // Kinematic particles set no limit, unless all are kinematic (a fully prescribed test).
    if (any_free && (p.flags[i] & kFixed)) continue;
    const double R = p.radius[i];
    const double k = std::max(kt, kw);
    const double tr = std::sqrt(p.mass[i] / k);
    best = std::min(best, tr);
    slow = std::min(slow, tr);
    if (!(p.flags[i] & kFixRotation)) {
      double kr = kb_bend_coef * R * R + std::max(ks, kws) * R * R;
      if (cm.rolling.model == RollingParams::Model::Linear) kr += ks * R * R;
      slow = std::min(slow, std::sqrt(p.inertia[i] / kr));
      best = std::min(best, std::sqrt(p.inertia[i] / (kr + kroll)));
    }
  }
  crit_roll = best;
  const bool multirate = kroll > 0.0 && prm.rolling_substeps != 1 && std::isfinite(slow) && slow > best;
  crit = multirate ? slow : best;
  crit_dirty = false;
  if (prm.time_step_s > 0.0) {
    if (prm.time_step_s > crit)
      throw ParameterError("time_step_s", prm.time_step_s, "<= the critical time step " + std::to_string(crit) + " s",
                           "min √(m/k) over particles, contacts and bonds; use time_step_s = 0 for f·critical");
    dt = prm.time_step_s;
  } else {
    dt = std::isfinite(crit) ? prm.time_step_factor * crit : 0.0;
  }
  sub = 1;
  if (multirate && dt > 0.0) {
    // Each sub-step as stable as the single-rate step: Δt/n ≤ f × the critical step with the
    // rolling springs (a hair of tolerance so that f·slow/(f·best) = 2 exactly stays 2).
    const double auto_n = std::ceil(dt / (prm.time_step_factor * best) * (1.0 - 1e-12));
    sub = prm.rolling_substeps >= 2 ? prm.rolling_substeps : static_cast<int>(std::max(1.0, auto_n));
    if (dt / sub > best)
      throw ParameterError("rolling_substeps", prm.rolling_substeps,
                           ">= " + std::to_string(static_cast<int>(std::ceil(dt / best))) + " for this time step",
                           "the sub-step Δt/n = " + std::to_string(dt / sub) +
                               " s exceeds the critical step of the rolling springs " + std::to_string(best) + " s");
  }
}

double Simulation::critical_time_step() const {
  auto& m = *impl_;
  if (m.crit_dirty) {
    // Evaluate without touching dt validation state.
    const double keep = m.prm.time_step_s;
    m.prm.time_step_s = 0.0;
    try {
      m.recompute_critical();
    } catch (...) {
      m.prm.time_step_s = keep;
      m.crit_dirty = true;
      throw;
    }
    m.prm.time_step_s = keep;
    m.crit_dirty = true;  // dt is settled at the next step
  }
  return m.crit;
}

void Simulation::set_time_step(double dt) {
  require_non_negative("time_step_s", dt);
  const double crit = critical_time_step();
  if (dt > crit) {
    throw ParameterError("time_step_s", dt, "<= the critical time step " + std::to_string(crit) + " s",
                         "min √(m/k) over particles, contacts and bonds");
  }
  impl_->prm.time_step_s = dt;
  impl_->crit_dirty = true;
}

double Simulation::rolling_critical_time_step() const {
  critical_time_step();
  return impl_->crit_roll;
}

int Simulation::rolling_substeps() const {
  if (impl_->crit_dirty) impl_->recompute_critical();
  return impl_->sub;
}

double Simulation::time_step() const {
  if (impl_->crit_dirty) impl_->recompute_critical();
  return impl_->dt;
}
double Simulation::time() const { return impl_->time; }
void Simulation::set_threads(int t) {
  if (t < 1 || t > 256) throw ParameterError("threads", t, "[1, 256]");
  impl_->threads_requested = t;
}
int Simulation::threads() const { return impl_->threads_requested; }

void Simulation::set_bond_tensile_scale(double s) {
  require_positive("rate.tensile_strength_scale", s);
  impl_->tensile_scale = s;
}
void Simulation::set_yield_overlap(double d) {
  require_positive("elastoplastic.yield_overlap_m", d);
  impl_->yield_overlap = d;
}
void Simulation::apply_rate(const RateFactors& f) {
  set_bond_tensile_scale(f.tensile_strength_scale);
  set_yield_overlap(f.yield_overlap_m);
}
double Simulation::bond_tensile_scale() const { return impl_->tensile_scale; }
double Simulation::yield_overlap() const { return impl_->yield_overlap; }

// ─────────────────────────────── neighbour search ───────────────────────────────────

void Simulation::Impl::rebuild() {
  const std::size_t n = p.size();
  const double rmax = max_radius();
  skin = prm.skin_ratio * rmax;
  ++counters.rebuilds;
  xref = p.x;
  yref = p.y;
  rref = p.radius;
  growth = 0.0;
  for (auto& w : walls) w.moved = 0.0;

  // Cell list over the bounding box; the cell edge is at least the largest cutoff.
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (std::size_t k = 0; k < n; ++k) {
    x0 = std::min(x0, p.x[k]);
    x1 = std::max(x1, p.x[k]);
    y0 = std::min(y0, p.y[k]);
    y1 = std::max(y1, p.y[k]);
  }
  std::vector<std::uint32_t> ni, nj;
  if (n > 1) {
    double cell = 2.0 * rmax + skin;
    // Cap the grid at ~2 cells per particle (a far-flying fragment must not explode memory).
    auto cells_for = [&](double h) {
      return std::ceil((x1 - x0) / h + 1.0) * std::ceil((y1 - y0) / h + 1.0);
    };
    while (cells_for(cell) > 2.0 * static_cast<double>(n) + 16.0) cell *= 1.5;
    const std::size_t gx = static_cast<std::size_t>((x1 - x0) / cell) + 1;
    const std::size_t gy = static_cast<std::size_t>((y1 - y0) / cell) + 1;
    std::vector<std::uint32_t> cell_of(n), start(gx * gy + 1, 0), items(n);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t cx = std::min(gx - 1, static_cast<std::size_t>((p.x[k] - x0) / cell));
      const std::size_t cy = std::min(gy - 1, static_cast<std::size_t>((p.y[k] - y0) / cell));
      cell_of[k] = static_cast<std::uint32_t>(cy * gx + cx);
      ++start[cell_of[k] + 1];
    }
    for (std::size_t k = 0; k < gx * gy; ++k) start[k + 1] += start[k];
    {
      std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
      for (std::size_t k = 0; k < n; ++k) items[fill[cell_of[k]]++] = static_cast<std::uint32_t>(k);
    }
    // Each thread scans a contiguous range of i and emits (i, j>i) sorted by j; concatenating
    // the ranges in order gives the globally sorted list.
    const int nt = threads;
    std::vector<std::vector<std::uint32_t>> pi(static_cast<std::size_t>(nt)), pj(static_cast<std::size_t>(nt));
    detail::parallel_chunks_indexed(nt, n, [&](std::size_t chunk, std::size_t i0, std::size_t i1) {
      auto& oi = pi[chunk];
      auto& oj = pj[chunk];
      std::vector<std::uint32_t> buf;
      for (std::size_t i = i0; i < i1; ++i) {
        buf.clear();
        const std::size_t cx = cell_of[i] % gx, cy = cell_of[i] / gx;
        for (std::size_t yy = (cy ? cy - 1 : 0); yy <= std::min(gy - 1, cy + 1); ++yy)
          for (std::size_t xx = (cx ? cx - 1 : 0); xx <= std::min(gx - 1, cx + 1); ++xx) {
            const std::size_t cc = yy * gx + xx;
            for (std::uint32_t s = start[cc]; s < start[cc + 1]; ++s) {
              const std::uint32_t j = items[s];
              if (j <= i) continue;
              const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
              const double cut = p.radius[i] + p.radius[j] + skin;
              if (dx * dx + dy * dy < cut * cut) buf.push_back(j);
            }
          }
        std::sort(buf.begin(), buf.end());
        for (auto j : buf) {
          oi.push_back(static_cast<std::uint32_t>(i));
          oj.push_back(j);
        }
      }
    });
    for (std::size_t t = 0; t < pi.size(); ++t) {
      ni.insert(ni.end(), pi[t].begin(), pi[t].end());
      nj.insert(nj.end(), pj[t].begin(), pj[t].end());
    }
  }

  // Merge: pairs present before keep their history (both lists sorted by (i, j)).
  ContactArrays o = std::move(c);
  c = ContactArrays{};
  const std::size_t m = ni.size();
  c.i = std::move(ni);
  c.j = std::move(nj);
  for (auto* v : {&c.fs, &c.dmax, &c.mr, &c.fnp, &c.delta, &c.kr, &c.fx, &c.fy, &c.ti, &c.tj, &c.fn, &c.ft})
    v->assign(m, 0.0);
  // The per-step energy increments exist only with the energy account (memory per pair).
  for (auto* v : {&c.e_fric, &c.e_visc, &c.e_plast}) v->assign(prm.track_energy ? m : 0, 0.0);
  std::size_t q = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const std::uint64_t key = (std::uint64_t(c.i[k]) << 32) | c.j[k];
    while (q < o.size() && ((std::uint64_t(o.i[q]) << 32) | o.j[q]) < key) ++q;
    if (q < o.size() && ((std::uint64_t(o.i[q]) << 32) | o.j[q]) == key) {
      c.fs[k] = o.fs[q];
      c.dmax[k] = o.dmax[q];
      c.mr[k] = o.mr[q];
      c.fnp[k] = o.fnp[q];
      c.delta[k] = o.delta[q];
      c.fx[k] = o.fx[q];
      c.fy[k] = o.fy[q];
      c.ti[k] = o.ti[q];
      c.tj[k] = o.tj[q];
      c.fn[k] = o.fn[q];
      c.ft[k] = o.ft[q];
    }
  }
  const RollingParams& rp = prm.contact.rolling;
  if (rp.model == RollingParams::Model::Tergeist) {
    // α_f per pair from (seed, id_i, id_j): the same pair always gets the same angle, also
    // after particles were removed (ids equal indices until then).
    for (std::size_t k = 0; k < m; ++k) {
      Rng r(hash_pair(prm.seed ^ 0xA5A5A5A5ULL, uid[c.i[k]], uid[c.j[k]]));
      c.kr[k] = rp.plastic_moment_N_m / rp.free_rolling_angle_rad.sample(r);
    }
  }
  build_wall_candidates();
  build_csr();
  bond_map_dirty = true;
  pair_constants_dirty = true;
  need_rebuild = false;
}

void Simulation::Impl::build_wall_candidates() {
  WallContactArrays o = std::move(wc);
  wc = WallContactArrays{};
  const std::size_t n = p.size();
  for (std::size_t k = 0; k < n; ++k) {
    const double x = p.x[k], y = p.y[k], cut = p.radius[k] + skin;
    for (std::size_t w = 0; w < walls.size(); ++w) {
      const WallData& W = walls[w];
      if (!W.enabled) continue;
      auto add = [&](std::size_t f) {
        wc.p.push_back(static_cast<std::uint32_t>(k));
        wc.w.push_back(static_cast<std::uint32_t>(w));
        wc.f.push_back(static_cast<std::uint32_t>(f));
      };
      if (W.line) {
        if ((x - W.px) * W.nx + (y - W.py) * W.ny < cut) add(0);
        continue;
      }
      const std::size_t nv = W.vertices();
      for (std::size_t v = 0; v < nv; ++v) {
        const double dx = x - W.wx[v], dy = y - W.wy[v];
        if (dx * dx + dy * dy < cut * cut) add(2 * v);
        if (v < W.segments()) {
          const std::size_t u = (v + 1) % nv;
          const double ex = W.wx[u] - W.wx[v], ey = W.wy[u] - W.wy[v];
          const double s = std::clamp((dx * ex + dy * ey) / (ex * ex + ey * ey), 0.0, 1.0);
          const double qx = W.wx[v] + s * ex - x, qy = W.wy[v] + s * ey - y;
          if (qx * qx + qy * qy < cut * cut) add(2 * v + 1);
        }
      }
    }
  }
  const std::size_t m = wc.p.size();
  for (auto* v : {&wc.fs, &wc.dmax, &wc.fnp, &wc.delta, &wc.fx, &wc.fy, &wc.tq, &wc.cx, &wc.cy, &wc.power,
                  &wc.e_fric, &wc.e_visc, &wc.e_plast})
    v->assign(m, 0.0);
  wc.active.assign(m, 0);
  auto key = [](const WallContactArrays& a, std::size_t k) {
    return std::array<std::uint32_t, 3>{a.p[k], a.w[k], a.f[k]};
  };
  std::size_t q = 0;
  for (std::size_t k = 0; k < m; ++k) {
    while (q < o.size() && key(o, q) < key(wc, k)) ++q;
    if (q < o.size() && key(o, q) == key(wc, k)) {
      wc.fs[k] = o.fs[q];
      wc.dmax[k] = o.dmax[q];
      wc.fnp[k] = o.fnp[q];
      wc.delta[k] = o.delta[q];
    }
  }
  w_off.assign(n + 1, 0);
  for (std::size_t k = 0; k < m; ++k) ++w_off[wc.p[k] + 1];
  for (std::size_t k = 0; k < n; ++k) w_off[k + 1] += w_off[k];
}

namespace {
void make_csr(std::size_t n, const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b,
              std::vector<std::uint32_t>& off, std::vector<std::uint32_t>& ent) {
  off.assign(n + 1, 0);
  for (std::size_t k = 0; k < a.size(); ++k) {
    ++off[a[k] + 1];
    ++off[b[k] + 1];
  }
  for (std::size_t k = 0; k < n; ++k) off[k + 1] += off[k];
  ent.assign(2 * a.size(), 0);
  std::vector<std::uint32_t> fill(off.begin(), off.end() - 1);
  for (std::size_t k = 0; k < a.size(); ++k) {  // ascending k: each particle's list is sorted
    ent[fill[a[k]]++] = static_cast<std::uint32_t>(k << 1);
    ent[fill[b[k]]++] = static_cast<std::uint32_t>((k << 1) | 1u);
  }
}
}  // namespace

void Simulation::Impl::build_csr() { make_csr(p.size(), c.i, c.j, c_off, c_ent); }

// Which contact evaluates each intact bond (both lists keyed by (i, j), i < j), the orphans
// left to bonds_forces, and the bonds' dashpot coefficients (they depend on the masses).
void Simulation::Impl::build_bond_map() {
  const std::size_t nb = b.size(), m = c.size();
  bond_map_dirty = false;
  c.bond.assign(nb > 0 ? m : 0, kNoBond);
  b.orphan.clear();
  const ContactModel& cm = prm.contact;
  const double zn = cm.damping.normal_ratio, zs = cm.damping.shear_ratio;
  const double isk = std::sqrt(1.0 / cm.bond.stiffness_ratio);
  b.cn.assign(nb, 0.0);
  b.cs.assign(nb, 0.0);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys;
  keys.reserve(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    const std::uint32_t i = b.i[k], j = b.j[k];
    if (zn > 0.0 || zs > 0.0) {
      const double sq = std::sqrt(eff_mass(invm[i], invm[j], p.mass[i], p.mass[j]) * b.geo[k].kn_area_N_m);
      b.cn[k] = -2.0 * zn * sq;
      b.cs[k] = -2.0 * zs * sq * isk;
    }
    if (!b.intact[k]) continue;
    if (i < j) keys.emplace_back((std::uint64_t(i) << 32) | j, static_cast<std::uint32_t>(k));
    else b.orphan.push_back(static_cast<std::uint32_t>(k));
  }
  std::sort(keys.begin(), keys.end());
  std::size_t q = 0;
  for (const auto& [key, k] : keys) {
    while (q < m && ((std::uint64_t(c.i[q]) << 32) | c.j[q]) < key) ++q;
    if (q < m && ((std::uint64_t(c.i[q]) << 32) | c.j[q]) == key && c.bond[q] == kNoBond) c.bond[q] = k;
    else b.orphan.push_back(k);  // outside the neighbour list, or a second bond on one pair
  }
  std::sort(b.orphan.begin(), b.orphan.end());
  std::vector<std::uint32_t> oi(b.orphan.size()), oj(b.orphan.size());
  for (std::size_t o = 0; o < b.orphan.size(); ++o) {
    oi[o] = b.i[b.orphan[o]];
    oj[o] = b.j[b.orphan[o]];
  }
  make_csr(p.size(), oi, oj, o_off, o_ent);
}
void Simulation::Impl::build_bond_csr() {
  make_csr(p.size(), b.i, b.j, b_off, b_ent);
  bonds_csr_dirty = false;
}

// ──────────────────────────────── integration ───────────────────────────────────────

void Simulation::Impl::ensure_ready() {
  if (crit_dirty) recompute_critical();
  if (bonds_csr_dirty) build_bond_csr();
  if (need_rebuild) rebuild();
  if (!forces_valid) {
    // Forces of the current state without advancing any incremental spring (zero interval).
    hinc = 0.0;
    compute_forces();
    forces_valid = true;
    troll_dirty = true;
  }
  if (sub > 1 && (troll_dirty || troll.size() != p.size())) {
    rolling_pack();
    if (tdamp.size() != p.size()) tdamp.assign(p.size(), 0.0);
    troll_dirty = false;
  }
}

void Simulation::Impl::move_walls(double h) {
  for (auto& w : walls) {
    if (w.line) {
      w.px += w.vx * h;
      w.py += w.vy * h;
      w.moved += std::hypot(w.vx, w.vy) * h;
      continue;
    }
    w.pivot_x += w.vx * h;
    w.pivot_y += w.vy * h;
    w.angle += w.omega * h;
    const double cs = std::cos(w.angle), sn = std::sin(w.angle);
    for (std::size_t v = 0; v < w.vertices(); ++v) {
      w.wx[v] = w.pivot_x + cs * w.lx[v] - sn * w.ly[v];
      w.wy[v] = w.pivot_y + sn * w.lx[v] + cs * w.ly[v];
    }
    w.moved += (std::hypot(w.vx, w.vy) + std::abs(w.omega) * w.extent) * h;
  }
}

// Multiple time stepping (r-RESPA, Tuckerman, Berne & Martyna 1992) for the rolling springs:
//   ω += ½Δt T_s/Θ;  n × [ω += ½h (T_r + T_d)/Θ; θ += h ω; advance Mᵖ; ω += ½h (T_r + T_d)/Θ];
//   slow forces at t + Δt;  ω += ½Δt T_s/Θ,   h = Δt/n,
// with T_s every moment but the rolling ones (contacts, bonds, walls, loads), T_r the rolling
// moments and T_d local damping of the total moment (when α > 0). Translations take one
// velocity-Verlet step of Δt. The slow forces see the rotation over the step through the mean
// of ω over the sub-steps (θ(t+Δt) − θ(t) = Δt · ω̄), which is the mid-step ω when n = 1.
void Simulation::Impl::step_multirate() {
  const double H = dt;
  const int ns = sub;
  const double h = H / ns;
  const std::size_t n = p.size();
  const double alpha = prm.contact.damping.local_alpha;
  const bool energy = prm.track_energy;
  std::vector<double> elr(energy && alpha > 0.0 ? n : 0, 0.0);
  wbar.resize(n);
  double* VX = p.vx.data();
  double* VY = p.vy.data();
  double* W = p.omega.data();
  double* X = p.x.data();
  double* Y = p.y.data();
  double* TH = p.theta.data();
  double* WB = wbar.data();
  const double* FX = p.fx.data();
  const double* FY = p.fy.data();
  const double* TQ = p.torque.data();
  const double* TR = troll.data();
  double* TD = tdamp.data();
  const double* IM = invm.data();
  const double* II = invI.data();
  const double* XR = xref.data();
  const double* YR = yref.data();
  const double lim = 0.5 * skin - growth;
  const double lim2 = lim > 0.0 ? lim * lim : -1.0;
  std::vector<int> over(static_cast<std::size_t>(threads), 0);
  detail::parallel_chunks_indexed(threads, n, [&](std::size_t chunk, std::size_t i0, std::size_t i1) {
    int o = 0;
    for (std::size_t i = i0; i < i1; ++i) {
      VX[i] += 0.5 * H * FX[i] * IM[i];
      VY[i] += 0.5 * H * FY[i] * IM[i];
      X[i] += H * VX[i];
      Y[i] += H * VY[i];
      W[i] += 0.5 * H * TQ[i] * II[i];
      W[i] += 0.5 * h * (TR[i] + TD[i]) * II[i];
      TH[i] += h * W[i];
      WB[i] = W[i];
      const double dx = X[i] - XR[i], dy = Y[i] - YR[i];
      o |= dx * dx + dy * dy > lim2;
    }
    over[chunk] = o;
  });
  for (int s = 0; s < ns; ++s) {
    rolling_advance(h, energy);
    TR = troll.data();
    if (alpha > 0.0) {
      parallel_chunks(threads, n, [&](std::size_t i0, std::size_t i1) {
        for (std::size_t i = i0; i < i1; ++i) {
          TD[i] = local_damping_force(alpha, TQ[i] + TR[i], W[i]);
          if (!elr.empty() && II[i] > 0.0) elr[i] -= TD[i] * W[i] * h;
        }
      });
    }
    // The half kick closing this sub-step and the one opening the next, as one kick.
    if (s + 1 < ns) {
      parallel_chunks(threads, n, [&](std::size_t i0, std::size_t i1) {
#pragma GCC ivdep
        for (std::size_t i = i0; i < i1; ++i) {
          W[i] += h * (TR[i] + TD[i]) * II[i];
          TH[i] += h * W[i];
          WB[i] += W[i];
        }
      });
    } else {
      parallel_chunks(threads, n, [&](std::size_t i0, std::size_t i1) {
#pragma GCC ivdep
        for (std::size_t i = i0; i < i1; ++i) {
          W[i] += 0.5 * h * (TR[i] + TD[i]) * II[i];
          WB[i] *= 1.0 / ns;
        }
      });
    }
  }
  if (energy) {
    acc.dissipated_plastic += detail::ordered_sum(rwork, threads);
    if (!elr.empty()) acc.dissipated_local += detail::ordered_sum(elr, threads);
  }
  rolling_unpack();  // the force evaluation reads and resets the contacts' moments
  bool moved_far = false;
  for (int o : over) moved_far = moved_far || o != 0;
  move_walls(H);
  time += H;
  double wmax = 0.0;
  for (const auto& w : walls) wmax = std::max(wmax, w.moved);
  if (moved_far || wmax > 0.5 * skin || need_rebuild) rebuild();
  hinc = H;
  compute_forces();
  // Pairs that separated hold no moment any more; the next step starts from these torques.
  rolling_pack();
  TR = troll.data();
  parallel_chunks(threads, n, [&](std::size_t i0, std::size_t i1) {
    for (std::size_t i = i0; i < i1; ++i) {
      VX[i] += 0.5 * H * FX[i] * IM[i];
      VY[i] += 0.5 * H * FY[i] * IM[i];
      W[i] += 0.5 * H * TQ[i] * II[i];
    }
  });
}

void Simulation::step(std::size_t nsteps) {
  auto& m = *impl_;
  auto& p = m.p;
  m.threads = m.threads_requested > 1 && p.size() >= m.prm.parallel_min_particles ? m.threads_requested : 1;
  for (std::size_t s = 0; s < nsteps; ++s) {
    m.ensure_ready();
    const double h = m.dt;
    if (!(h > 0.0)) throw ParameterError("time_step_s", h, "> 0", "no free particle to derive a time step from");
    const std::size_t n = p.size();
    if (m.sub > 1) {
      m.step_multirate();
      ++m.counters.steps;
      m.counters.particle_steps += n;
      m.counters.contact_updates += m.c.size() + m.b.size() + m.wc.size();
      continue;
    }
    // First half kick and drift: v(t+½h) = v(t) + ½h a(t), x(t+h) = x(t) + h v(t+½h).
    // Rebuild when some particle's displacement since the last rebuild plus the largest radius
    // growth exceeds half the skin: compared squared, so no square root per particle.
    const double lim = 0.5 * m.skin - m.growth;
    const double lim2 = lim > 0.0 ? lim * lim : -1.0;
    std::vector<int> over(static_cast<std::size_t>(m.threads), 0);
    detail::parallel_chunks_indexed(m.threads, n, [&](std::size_t chunk, std::size_t i0, std::size_t i1) {
      int o = 0;
      double* VX = p.vx.data();
      double* VY = p.vy.data();
      double* W = p.omega.data();
      double* X = p.x.data();
      double* Y = p.y.data();
      double* TH = p.theta.data();
      const double* FX = p.fx.data();
      const double* FY = p.fy.data();
      const double* TQ = p.torque.data();
      const double* IM = m.invm.data();
      const double* II = m.invI.data();
      const double* XR = m.xref.data();
      const double* YR = m.yref.data();
#pragma GCC ivdep
      for (std::size_t i = i0; i < i1; ++i) {
        VX[i] += 0.5 * h * FX[i] * IM[i];
        VY[i] += 0.5 * h * FY[i] * IM[i];
        W[i] += 0.5 * h * TQ[i] * II[i];
        X[i] += h * VX[i];
        Y[i] += h * VY[i];
        TH[i] += h * W[i];
        const double dx = X[i] - XR[i], dy = Y[i] - YR[i];
        o |= dx * dx + dy * dy > lim2;
      }
      over[chunk] = o;
    });
    bool moved_far = false;
    for (int o : over) moved_far = moved_far || o != 0;
    m.move_walls(h);
    m.time += h;
    double wmax = 0.0;
    for (const auto& w : m.walls) wmax = std::max(wmax, w.moved);
    if (moved_far || wmax > 0.5 * m.skin || m.need_rebuild) m.rebuild();
    m.hinc = h;
    m.compute_forces();
    // Second half kick: v(t+h) = v(t+½h) + ½h a(t+h).
    parallel_chunks(m.threads, n, [&](std::size_t i0, std::size_t i1) {
      double* VX = p.vx.data();
      double* VY = p.vy.data();
      double* W = p.omega.data();
      const double* FX = p.fx.data();
      const double* FY = p.fy.data();
      const double* TQ = p.torque.data();
      const double* IM = m.invm.data();
      const double* II = m.invI.data();
#pragma GCC ivdep
      for (std::size_t i = i0; i < i1; ++i) {
        VX[i] += 0.5 * h * FX[i] * IM[i];
        VY[i] += 0.5 * h * FY[i] * IM[i];
        W[i] += 0.5 * h * TQ[i] * II[i];
      }
    });
    ++m.counters.steps;
    m.counters.particle_steps += n;
    m.counters.contact_updates += m.c.size() + m.b.size() + m.wc.size();
  }
}

Counters Simulation::counters() const { return impl_->counters; }

double Simulation::max_speed() const {
  const auto& p = impl_->p;
  double v2 = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) v2 = std::max(v2, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]);
  return std::sqrt(v2);
}

}  // namespace drillsim::dem
