// Walls, bonds and pressure set-up, and the output accessors (contacts, bonds, energy,
// Love–Weber stress, specimen export/import).
#include "impl.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace drillsim::dem {

// ─────────────────────────────────── walls ──────────────────────────────────────────

namespace {
void init_wall_law(WallData& w, const WallLaw& law, const std::string& pre) {
  law.validate(pre);
  w.law = law;
  w.kn = law.modulus_Pa * kDepth_m;
  w.ks = w.kn / law.stiffness_ratio;
}
}  // namespace

std::size_t Simulation::add_wall(const LineWall& l) {
  WallData w;
  w.line = true;
  require_finite("line_wall.px_m", l.px_m);
  require_finite("line_wall.py_m", l.py_m);
  const double nn = std::hypot(l.nx, l.ny);
  require_positive("line_wall.|normal|", nn);
  w.px = l.px_m;
  w.py = l.py_m;
  w.nx = l.nx / nn;
  w.ny = l.ny / nn;
  w.vx = l.vx_m_s;
  w.vy = l.vy_m_s;
  init_wall_law(w, l.law, "line_wall.law.");
  impl_->walls.push_back(std::move(w));
  impl_->wall_dry.push_back(0);
  impl_->need_rebuild = true;
  impl_->forces_valid = false;
  impl_->crit_dirty = true;
  return impl_->walls.size() - 1;
}

std::size_t Simulation::add_wall(const MeshWall& m) {
  if (m.x_m.size() != m.y_m.size() || m.x_m.size() < 2)
    throw ParameterError("mesh.vertices", static_cast<double>(m.x_m.size()), ">= 2, with as many x as y");
  if (m.closed && m.x_m.size() < 3)
    throw ParameterError("mesh.vertices", static_cast<double>(m.x_m.size()), ">= 3 for a closed mesh");
  WallData w;
  w.line = false;
  w.closed = m.closed;
  w.pivot_x = m.pivot_x_m;
  w.pivot_y = m.pivot_y_m;
  for (std::size_t k = 0; k < m.x_m.size(); ++k) {
    require_finite("mesh.x_m", m.x_m[k]);
    require_finite("mesh.y_m", m.y_m[k]);
    w.lx.push_back(m.x_m[k] - m.pivot_x_m);
    w.ly.push_back(m.y_m[k] - m.pivot_y_m);
    w.extent = std::max(w.extent, std::hypot(w.lx.back(), w.ly.back()));
  }
  for (std::size_t k = 0; k < w.segments(); ++k) {
    const std::size_t u = (k + 1) % w.vertices();
    if (std::hypot(w.lx[u] - w.lx[k], w.ly[u] - w.ly[k]) <= 0.0)
      throw ParameterError("mesh.segment length", 0.0, "> 0", "segment " + std::to_string(k) + " has coincident ends");
  }
  w.wx = m.x_m;
  w.wy = m.y_m;
  w.vx = m.vx_m_s;
  w.vy = m.vy_m_s;
  w.omega = m.omega_rad_s;
  init_wall_law(w, m.law, "mesh.law.");
  impl_->walls.push_back(std::move(w));
  impl_->wall_dry.push_back(0);
  impl_->need_rebuild = true;
  impl_->forces_valid = false;
  impl_->crit_dirty = true;
  return impl_->walls.size() - 1;
}

std::size_t Simulation::wall_count() const { return impl_->walls.size(); }

void Simulation::set_wall_motion(std::size_t id, double vx, double vy, double omega) {
  auto& w = impl_->walls.at(id);
  require_finite("wall.vx_m_s", vx);
  require_finite("wall.vy_m_s", vy);
  require_finite("wall.omega_rad_s", omega);
  w.vx = vx;
  w.vy = vy;
  w.omega = w.line ? 0.0 : omega;
}

void Simulation::set_wall_enabled(std::size_t id, bool enabled) {
  impl_->walls.at(id).enabled = enabled;
  impl_->need_rebuild = true;
  impl_->forces_valid = false;
}

void Simulation::move_line_wall(std::size_t id, double px, double py) {
  auto& w = impl_->walls.at(id);
  if (!w.line) throw ParameterError("move_line_wall id", static_cast<double>(id), "a line wall");
  require_finite("wall.px_m", px);
  require_finite("wall.py_m", py);
  w.px = px;
  w.py = py;
  impl_->need_rebuild = true;  // contacts with the old position are dropped by the candidate search
  impl_->forces_valid = false;
}

std::vector<double> Simulation::wall_geometry(std::size_t id) const {
  const auto& w = impl_->walls.at(id);
  if (w.line) return {w.px, w.py, w.nx, w.ny};
  std::vector<double> v;
  for (std::size_t k = 0; k < w.vertices(); ++k) {
    v.push_back(w.wx[k]);
    v.push_back(w.wy[k]);
  }
  return v;
}

WallLoad Simulation::wall_load(std::size_t id) const { return impl_->walls.at(id).load; }

// ─────────────────────────────────── bonds ──────────────────────────────────────────

std::size_t Simulation::add_bond(std::size_t i, std::size_t j, double sigma_c, double tau_c) {
  auto& m = *impl_;
  if (!m.prm.contact.bond.enabled) throw ParameterError("bond.enabled", 0.0, "true", "add_bond needs bonds enabled");
  const std::size_t n = m.p.size();
  if (i >= n || j >= n || i == j)
    throw ParameterError("bond particle index", static_cast<double>(i == j ? i : std::max(i, j)),
                         "two different indices < " + std::to_string(n));
  require_positive("bond.tensile_strength_Pa", sigma_c);
  require_positive("bond.shear_strength_Pa", tau_c);
  if (i > j) std::swap(i, j);
  auto& b = m.b;
  b.i.push_back(static_cast<std::uint32_t>(i));
  b.j.push_back(static_cast<std::uint32_t>(j));
  b.geo.push_back(bond_geometry(m.prm.contact.bond, m.p.radius[i], m.p.radius[j]));
  b.st.push_back(BondState{});
  b.sigma_c.push_back(sigma_c);
  b.tau_c.push_back(tau_c);
  b.sigma.push_back(0.0);
  b.tau.push_back(0.0);
  b.intact.push_back(1);
  b.broke.push_back(0);
  for (auto* v : {&b.fx, &b.fy, &b.ti, &b.tj, &b.e_visc}) v->push_back(0.0);
  m.bonds_csr_dirty = true;
  m.bond_map_dirty = true;
  m.forces_valid = false;
  m.crit_dirty = true;
  return b.size() - 1;
}

namespace {
std::uint64_t pair_key(std::uint32_t i, std::uint32_t j) { return (std::uint64_t(i) << 32) | j; }

// The bonded pairs (intact or broken), sorted by key.
std::vector<std::uint64_t> bonded_pairs(const Simulation::Impl& m) {
  std::vector<std::uint64_t> have;
  have.reserve(m.b.size());
  for (std::size_t k = 0; k < m.b.size(); ++k) have.push_back(pair_key(m.b.i[k], m.b.j[k]));
  std::sort(have.begin(), have.end());
  return have;
}

// Gap between the surfaces of pair (i, j) [m].
double surface_gap(const Simulation::Impl& m, std::uint32_t i, std::uint32_t j) {
  return std::hypot(m.p.x[j] - m.p.x[i], m.p.y[j] - m.p.y[i]) - m.p.radius[i] - m.p.radius[j];
}
double min_radius(const Simulation::Impl& m, std::uint32_t i, std::uint32_t j) {
  return std::min(m.p.radius[i], m.p.radius[j]);
}

// Bonds between the neighbour pairs accepted by `take` whose gap is below gap_ratio·min(R_A, R_B)
// and that are not yet bonded; strengths drawn in pair order from a stream seeded by (seed,
// number of bonds ever made).
template <class Take>
std::size_t install_bonds_if(Simulation& sim, Simulation::Impl& m, double gap_ratio, Take take) {
  const BondParams& bp = m.prm.contact.bond;
  if (!bp.enabled) throw ParameterError("bond.enabled", 0.0, "true", "install_bonds needs bonds enabled");
  if (m.need_rebuild || m.c.size() == 0) m.rebuild();
  const std::vector<std::uint64_t> have = bonded_pairs(m);
  Rng rng(hash_pair(m.prm.seed, 0xB0D5ULL, m.b.size() + m.bonds_dropped));
  std::size_t added = 0;
  for (std::size_t k = 0; k < m.c.size(); ++k) {
    const std::uint32_t i = m.c.i[k], j = m.c.j[k];
    if (!take(i, j)) continue;
    if (surface_gap(m, i, j) >= gap_ratio * min_radius(m, i, j)) continue;
    if (std::binary_search(have.begin(), have.end(), pair_key(i, j))) continue;
    const double sc = bp.tensile_strength_Pa.sample(rng);
    const double tc = bp.shear_strength_Pa.sample(rng);
    sim.add_bond(i, j, sc, tc);
    ++added;
  }
  return added;
}
}  // namespace

std::size_t Simulation::add_bond(std::size_t i, std::size_t j, double sigma_c, double tau_c, const BondState& st) {
  const std::size_t k = add_bond(i, j, sigma_c, tau_c);
  impl_->b.st[k] = st;
  return k;
}

std::size_t Simulation::install_bonds() {
  return install_bonds_if(*this, *impl_, impl_->prm.contact.bond.install_gap_ratio,
                          [](std::uint32_t, std::uint32_t) { return true; });
}

std::size_t Simulation::install_bonds_across(std::size_t first) {
  return install_bonds_if(*this, *impl_, impl_->prm.contact.bond.install_gap_ratio,
                          [first](std::uint32_t i, std::uint32_t j) { return i < first && j >= first; });
}

std::size_t Simulation::install_bonds_across(std::size_t first, double max_gap_ratio, std::size_t max_count) {
  require_positive("join max_gap_ratio", max_gap_ratio);
  auto& m = *impl_;
  if (m.need_rebuild || m.c.size() == 0) m.rebuild();
  const std::vector<std::uint64_t> have = bonded_pairs(m);
  // Candidates: not yet bonded pairs across the join within the gap limit; the max_count with
  // the smallest gaps (ties in pair order) are bonded, in pair order.
  std::vector<std::pair<double, std::uint64_t>> cand;
  for (std::size_t k = 0; k < m.c.size(); ++k) {
    const std::uint32_t i = m.c.i[k], j = m.c.j[k];
    if (!(i < first && j >= first)) continue;
    const std::uint64_t key = pair_key(i, j);
    if (std::binary_search(have.begin(), have.end(), key)) continue;
    const double r = min_radius(m, i, j), g = surface_gap(m, i, j);
    if (g < max_gap_ratio * r) cand.emplace_back(g / r, key);
  }
  std::stable_sort(cand.begin(), cand.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  if (cand.size() > max_count) cand.resize(max_count);
  std::vector<std::uint64_t> take;
  for (const auto& c : cand) take.push_back(c.second);
  std::sort(take.begin(), take.end());
  return install_bonds_if(*this, m, max_gap_ratio, [&](std::uint32_t i, std::uint32_t j) {
    return std::binary_search(take.begin(), take.end(), pair_key(i, j));
  });
}

std::size_t Simulation::bond_count() const { return impl_->b.size(); }
std::size_t Simulation::intact_bond_count() const {
  std::size_t n = 0;
  for (auto v : impl_->b.intact) n += v;
  return n;
}

std::vector<BondRecord> Simulation::bonds() const {
  const auto& b = impl_->b;
  std::vector<BondRecord> out(b.size());
  for (std::size_t k = 0; k < b.size(); ++k) {
    const double sc = impl_->tensile_scale * b.sigma_c[k];
    // Intact: the stresses of the current state; broken: those it failed at.
    const BondStress sg = b.intact[k] ? bond_stress(b.geo[k], b.st[k]) : BondStress{b.sigma[k], b.tau[k]};
    out[k] = {b.i[k], b.j[k], b.intact[k] != 0, b.st[k], sg.sigma_Pa, sg.tau_Pa, b.sigma_c[k], b.tau_c[k],
              b.intact[k] ? std::max(sg.sigma_Pa / sc, sg.tau_Pa / b.tau_c[k]) : 1.0};
  }
  return out;
}

const std::vector<BondBreak>& Simulation::breaks() const { return impl_->breaks; }

// ───────────────────────────────── pressure ─────────────────────────────────────────

void Simulation::set_pressure_boundary(const PressureBoundaryParams& pb) {
  pb.validate();
  auto& m = *impl_;
  for (std::size_t w : pb.dry_walls)
    if (w >= m.walls.size())
      throw ParameterError("pressure.dry_walls", static_cast<double>(w), "< " + std::to_string(m.walls.size()),
                           "wall id");
  m.pb = pb;
  m.pressure_on = true;
  m.chains_valid = false;
  std::fill(m.wall_dry.begin(), m.wall_dry.end(), 0);
  for (std::size_t w : pb.dry_walls) m.wall_dry[w] = 1;
  m.forces_valid = false;
}

void Simulation::clear_pressure_boundary() {
  impl_->pressure_on = false;
  impl_->chains.clear();
  impl_->chains_valid = false;
  impl_->forces_valid = false;
}

void Simulation::set_pressure(double pr) {
  require_non_negative("pressure.pressure_Pa", pr);
  impl_->pb.pressure_Pa = pr;
  impl_->forces_valid = false;
}

const std::vector<SurfaceChain>& Simulation::surface_chains() const {
  if (impl_->pressure_on && !impl_->chains_valid) impl_->detect_chains();
  return impl_->chains;
}
const std::vector<double>& Simulation::pressure_fx() const { return impl_->pfx; }
const std::vector<double>& Simulation::pressure_fy() const { return impl_->pfy; }

void Simulation::Impl::detect_chains() {
  SurfaceChainParams sp;
  double rmean = 0.0;
  for (double r : p.radius) rmean += r;
  rmean = p.size() ? rmean / static_cast<double>(p.size()) : 0.0;
  sp.probe_radius_m = pb.probe_radius_m > 0.0 ? pb.probe_radius_m : rmean;
  sp.min_particles = pb.min_chain_particles;
  std::vector<std::uint8_t> inc;
  if (pb.group >= 0) {
    inc.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) inc[i] = p.group[i] == pb.group;
  }
  if (p.size() == 0 || !(sp.probe_radius_m > 0.0)) {
    chains.clear();
  } else {
    chains = detect_surface_chains(p.x, p.y, p.radius, sp, inc);
  }
  chains_valid = true;
  steps_since_detect = 0;
  ++counters.chain_detections;
}

// ────────────────────────────────── outputs ─────────────────────────────────────────

std::vector<ContactRecord> Simulation::contacts() const {
  const auto& m = *impl_;
  const auto& c = m.c;
  std::vector<ContactRecord> out;
  out.reserve(c.size());
  for (std::size_t k = 0; k < c.size(); ++k) {
    const std::uint32_t i = c.i[k], j = c.j[k];
    const double dx = m.p.x[j] - m.p.x[i], dy = m.p.y[j] - m.p.y[i];
    const double d = std::hypot(dx, dy);
    const double delta = m.p.radius[i] + m.p.radius[j] - d;
    const double a = m.p.radius[i] - 0.5 * delta;
    out.push_back({i, j, delta > 0.0, delta, c.fn[k], c.ft[k], c.fx[k], c.fy[k], m.p.x[i] + a * dx / d,
                   m.p.y[i] + a * dy / d, dx, dy, c.mr[k]});
  }
  return out;
}

std::size_t Simulation::touching_contacts() const {
  const auto& m = *impl_;
  std::size_t n = 0;
  for (std::size_t k = 0; k < m.c.size(); ++k) {
    const std::uint32_t i = m.c.i[k], j = m.c.j[k];
    const double rs = m.p.radius[i] + m.p.radius[j];
    const double dx = m.p.x[j] - m.p.x[i], dy = m.p.y[j] - m.p.y[i];
    n += dx * dx + dy * dy < rs * rs;
  }
  return n;
}

double Simulation::coordination_number() const {
  const auto& m = *impl_;
  if (m.p.size() == 0) return 0.0;
  std::vector<std::uint64_t> pairs;
  for (std::size_t k = 0; k < m.c.size(); ++k) {
    const std::uint32_t i = m.c.i[k], j = m.c.j[k];
    const double rs = m.p.radius[i] + m.p.radius[j];
    const double dx = m.p.x[j] - m.p.x[i], dy = m.p.y[j] - m.p.y[i];
    if (dx * dx + dy * dy < rs * rs) pairs.push_back((std::uint64_t(i) << 32) | j);
  }
  for (std::size_t k = 0; k < m.b.size(); ++k)
    if (m.b.intact[k]) pairs.push_back((std::uint64_t(m.b.i[k]) << 32) | m.b.j[k]);
  std::sort(pairs.begin(), pairs.end());
  const auto u = std::unique(pairs.begin(), pairs.end()) - pairs.begin();
  return 2.0 * static_cast<double>(u) / static_cast<double>(m.p.size());
}

Energy Simulation::energy() const {
  const auto& m = *impl_;
  const auto& p = m.p;
  Energy e = m.acc;
  for (std::size_t i = 0; i < p.size(); ++i) {
    e.kinetic_translation += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]);
    e.kinetic_rotation += 0.5 * p.inertia[i] * p.omega[i] * p.omega[i];
    if (m.invm[i] > 0.0) e.gravity_potential -= p.mass[i] * (m.prm.gravity_x_m_s2 * p.x[i] + m.prm.gravity_y_m_s2 * p.y[i]);
  }
  const ContactModel& cm = m.prm.contact;
  const auto& c = m.c;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.fnp[k] == 0.0 && c.fs[k] == 0.0 && c.mr[k] == 0.0) continue;
    const std::uint32_t i = c.i[k], j = c.j[k];
    const double kn = contact_normal_stiffness(cm.linear.modulus_Pa, p.radius[i], p.radius[j]);
    const double ks = kn / cm.linear.stiffness_ratio;
    e.contact_elastic += normal_spring_energy(kn, c.fnp[k]) + 0.5 * c.fs[k] * c.fs[k] / ks;
    if (c.mr[k] != 0.0) {
      double kr = 0.0;
      if (cm.rolling.model == RollingParams::Model::Tergeist) kr = c.kr[k];
      else {
        const double rr = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
        kr = ks * rr * rr;
      }
      e.contact_elastic += 0.5 * c.mr[k] * c.mr[k] / kr;
    }
  }
  for (std::size_t k = 0; k < m.b.size(); ++k)
    if (m.b.intact[k]) e.bond_elastic += bond_energy(m.b.geo[k], m.b.st[k]);
  for (std::size_t k = 0; k < m.wc.size(); ++k) {
    const WallData& W = m.walls[m.wc.w[k]];
    e.wall_elastic += normal_spring_energy(W.kn, m.wc.fnp[k]) + 0.5 * m.wc.fs[k] * m.wc.fs[k] / W.ks;
  }
  return e;
}

namespace {
void add_dyad(Stress2& s, double fx, double fy, double lx, double ly) {
  s.xx += fx * lx;
  s.xy += fx * ly;
  s.yx += fy * lx;
  s.yy += fy * ly;
}
}  // namespace

// Σ f⊗l per particle (not yet divided by a volume).
static std::vector<Stress2> moment_sums(const Simulation::Impl& m) {
  const auto& p = m.p;
  std::vector<Stress2> s(p.size());
  auto pair = [&](std::uint32_t i, std::uint32_t j, double fx, double fy) {
    const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
    const double d = std::hypot(dx, dy);
    const double delta = p.radius[i] + p.radius[j] - d;
    const double nx = dx / d, ny = dy / d;
    const double aA = p.radius[i] - 0.5 * delta, aB = p.radius[j] - 0.5 * delta;
    add_dyad(s[i], -fx, -fy, aA * nx, aA * ny);  // force on i at +aA n
    add_dyad(s[j], fx, fy, -aB * nx, -aB * ny);  // force on j at −aB n
  };
  for (std::size_t k = 0; k < m.c.size(); ++k)
    if (m.c.fx[k] != 0.0 || m.c.fy[k] != 0.0) pair(m.c.i[k], m.c.j[k], m.c.fx[k], m.c.fy[k]);
  for (std::size_t k = 0; k < m.b.size(); ++k)
    if (m.b.intact[k]) pair(m.b.i[k], m.b.j[k], m.b.fx[k], m.b.fy[k]);
  for (std::size_t k = 0; k < m.wc.size(); ++k) {
    if (!m.wc.active[k]) continue;
    const std::uint32_t i = m.wc.p[k];
    add_dyad(s[i], m.wc.fx[k], m.wc.fy[k], m.wc.cx[k] - p.x[i], m.wc.cy[k] - p.y[i]);
  }
  if (m.pressure_on && m.psxx.size() == p.size()) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      s[i].xx += m.psxx[i];
      s[i].xy += m.psxy[i];
      s[i].yx += m.psyx[i];
      s[i].yy += m.psyy[i];
    }
  }
  return s;
}

std::vector<Stress2> Simulation::particle_stress(double porosity) const {
  require_range("porosity", porosity, 0.0, 0.99);
  auto s = moment_sums(*impl_);
  const auto& p = impl_->p;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double v = std::numbers::pi * p.radius[i] * p.radius[i] * kDepth_m / (1.0 - porosity);
    s[i].xx /= v;
    s[i].xy /= v;
    s[i].yx /= v;
    s[i].yy /= v;
  }
  return s;
}

Stress2 Simulation::region_stress(const Box& box) const {
  if (!(box.xmax > box.xmin && box.ymax > box.ymin))
    throw ParameterError("region.xmax - xmin", box.xmax - box.xmin, "> 0 (and ymax > ymin)");
  const auto s = moment_sums(*impl_);
  const auto& p = impl_->p;
  Stress2 out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!box.contains(p.x[i], p.y[i])) continue;
    out.xx += s[i].xx;
    out.xy += s[i].xy;
    out.yx += s[i].yx;
    out.yy += s[i].yy;
  }
  const double v = (box.xmax - box.xmin) * (box.ymax - box.ymin) * kDepth_m;
  out.xx /= v;
  out.xy /= v;
  out.yx /= v;
  out.yy /= v;
  return out;
}

// ───────────────────────────────── specimen ─────────────────────────────────────────

Specimen Simulation::specimen() const {
  const auto& m = *impl_;
  const auto& p = m.p;
  Specimen s;
  s.x = p.x;
  s.y = p.y;
  s.radius = p.radius;
  s.theta = p.theta;
  s.density = p.density;
  s.vx = p.vx;
  s.vy = p.vy;
  s.omega = p.omega;
  s.flags = p.flags;
  s.group = p.group;
  for (std::size_t k = 0; k < m.b.size(); ++k)
    s.bonds.push_back({m.b.i[k], m.b.j[k], m.b.sigma_c[k], m.b.tau_c[k], m.b.st[k], m.b.intact[k] != 0});
  for (std::size_t k = 0; k < m.c.size(); ++k)
    if (m.c.fs[k] != 0.0 || m.c.dmax[k] != 0.0 || m.c.mr[k] != 0.0)
      s.contacts.push_back({m.c.i[k], m.c.j[k], m.c.fs[k], m.c.dmax[k], m.c.mr[k]});
  return s;
}

std::size_t Simulation::add_specimen(const Specimen& s) {
  auto& m = *impl_;
  const std::size_t n = s.size();
  auto check = [&](const auto& v, const char* name, bool optional) {
    if (v.size() != n && !(optional && v.empty()))
      throw ParameterError(std::string("specimen.") + name + " size", static_cast<double>(v.size()),
                           "= " + std::to_string(n) + (optional ? " or 0" : ""));
  };
  check(s.y, "y", false);
  check(s.radius, "radius", false);
  check(s.density, "density", false);
  check(s.theta, "theta", true);
  check(s.vx, "vx", true);
  check(s.vy, "vy", true);
  check(s.omega, "omega", true);
  check(s.flags, "flags", true);
  check(s.group, "group", true);
  const std::size_t first = m.p.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = add_particle(s.x[k], s.y[k], s.radius[k], s.density[k], s.flags.empty() ? 0 : s.flags[k],
                                       s.group.empty() ? 0 : s.group[k]);
    if (!s.theta.empty()) m.p.theta[i] = s.theta[k];
    if (!s.vx.empty()) m.p.vx[i] = s.vx[k];
    if (!s.vy.empty()) m.p.vy[i] = s.vy[k];
    if (!s.omega.empty()) m.p.omega[i] = s.omega[k];
  }
  for (const auto& b : s.bonds) {
    if (b.i >= n || b.j >= n) throw ParameterError("specimen.bond index", std::max(b.i, b.j), "< " + std::to_string(n));
    const std::size_t k = add_bond(first + b.i, first + b.j, b.sigma_c_Pa, b.tau_c_Pa);
    m.b.st[k] = b.state;
    m.b.intact[k] = b.intact ? 1 : 0;
  }
  if (!s.contacts.empty()) {
    m.rebuild();
    for (const auto& h : s.contacts) {
      const std::uint64_t key = (std::uint64_t(first + h.i) << 32) | (first + h.j);
      std::size_t lo = 0, hi = m.c.size();
      while (lo < hi) {
        const std::size_t mid = (lo + hi) / 2;
        if (((std::uint64_t(m.c.i[mid]) << 32) | m.c.j[mid]) < key) lo = mid + 1;
        else hi = mid;
      }
      if (lo < m.c.size() && ((std::uint64_t(m.c.i[lo]) << 32) | m.c.j[lo]) == key) {
        m.c.fs[lo] = h.fs_N;
        m.c.dmax[lo] = h.delta_max_m;
        m.c.mr[lo] = h.moment_N_m;
      }
    }
  }
  m.forces_valid = false;
  return first;
}

}  // namespace drillsim::dem
