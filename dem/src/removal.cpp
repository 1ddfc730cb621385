// Particle removal (simulation.hpp: remove_particles): compaction of every per-particle,
// per-contact, per-bond and per-wall-contact array with the survivors' order kept, so the
// sorted (i, j) order of the pair lists and the summation order of the forces stay as they were.
#include "impl.hpp"

#include "drillsim/dem/error.hpp"

namespace drillsim::dem {

namespace {
template <class T>
void compact(std::vector<T>& v, const std::vector<std::uint8_t>& keep) {
  std::size_t o = 0;
  for (std::size_t k = 0; k < v.size(); ++k)
    if (keep[k]) v[o++] = v[k];
  v.resize(o);
}
}  // namespace

std::uint64_t Simulation::particle_id(std::size_t i) const { return impl_->uid.at(i); }

std::vector<std::uint32_t> Simulation::remove_particles(const std::vector<std::uint8_t>& remove) {
  auto& m = *impl_;
  const std::size_t n = m.p.size();
  if (remove.size() != n)
    throw ParameterError("remove_particles mask size", static_cast<double>(remove.size()), "= " + std::to_string(n));
  std::vector<std::uint32_t> map(n, kRemoved);
  std::vector<std::uint8_t> keep(n);
  std::uint32_t next = 0;
  for (std::size_t i = 0; i < n; ++i) {
    keep[i] = remove[i] ? 0 : 1;
    if (keep[i]) map[i] = next++;
  }
  if (next == n) return map;

  auto& p = m.p;
  // The survivors' force sums without the removed neighbours: subtract the pair forces of the
  // dropped pairs (exactly zero for pairs that were not touching, so removing particles that
  // touch nothing changes nothing at all). With local damping the sums are not linear in the
  // pair forces: evaluate them again instead. The pressure forces are those of the old chain
  // until the next step's detection.
  const bool keep_forces = m.forces_valid && !(m.prm.contact.damping.local_alpha > 0.0);
  if (keep_forces) {
    auto drop = [&](std::uint32_t i, std::uint32_t j, double fx, double fy, double ti, double tj) {
      if (keep[i] == keep[j]) return;
      if (keep[i]) {
        p.fx[i] += fx;
        p.fy[i] += fy;
        p.torque[i] -= ti;
      } else {
        p.fx[j] -= fx;
        p.fy[j] -= fy;
        p.torque[j] -= tj;
      }
    };
    for (std::size_t k = 0; k < m.c.size(); ++k) drop(m.c.i[k], m.c.j[k], m.c.fx[k], m.c.fy[k], m.c.ti[k], m.c.tj[k]);
    for (std::size_t k = 0; k < m.b.size(); ++k)
      if (m.b.intact[k] || m.b.broke[k]) drop(m.b.i[k], m.b.j[k], m.b.fx[k], m.b.fy[k], m.b.ti[k], m.b.tj[k]);
  }
  for (auto* v : {&p.x, &p.y, &p.vx, &p.vy, &p.theta, &p.omega, &p.radius, &p.density, &p.mass, &p.inertia, &p.fx,
                  &p.fy, &p.torque, &p.ext_fx, &p.ext_fy, &p.ext_torque, &m.invm, &m.invI})
    compact(*v, keep);
  compact(p.flags, keep);
  compact(p.group, keep);
  compact(m.uid, keep);

  // Pair lists: keep the pairs of two survivors, renumbered (the map is monotonic, so the
  // lists stay sorted and rebuild() merges their history as usual).
  {
    auto& c = m.c;
    std::vector<std::uint8_t> kc(c.size());
    for (std::size_t k = 0; k < c.size(); ++k) kc[k] = keep[c.i[k]] && keep[c.j[k]];
    for (auto* v : {&c.fs, &c.dmax, &c.mr, &c.fnp, &c.delta, &c.kr, &c.fx, &c.fy, &c.ti, &c.tj, &c.fn, &c.ft,
                    &c.e_fric, &c.e_visc, &c.e_plast})
      compact(*v, kc);
    compact(c.i, kc);
    compact(c.j, kc);
    for (std::size_t k = 0; k < c.size(); ++k) {
      c.i[k] = map[c.i[k]];
      c.j[k] = map[c.j[k]];
    }
  }
  {
    auto& b = m.b;
    std::vector<std::uint8_t> kb(b.size());
    std::vector<std::size_t> bmap(b.size(), static_cast<std::size_t>(-1));
    std::size_t nb = 0;
    for (std::size_t k = 0; k < b.size(); ++k) {
      kb[k] = keep[b.i[k]] && keep[b.j[k]];
      if (kb[k]) bmap[k] = nb++;
    }
    m.bonds_dropped += b.size() - nb;
    compact(b.geo, kb);
    compact(b.st, kb);
    for (auto* v : {&b.sigma_c, &b.tau_c, &b.sigma, &b.tau, &b.fx, &b.fy, &b.ti, &b.tj, &b.e_visc}) compact(*v, kb);
    compact(b.intact, kb);
    compact(b.broke, kb);
    compact(b.i, kb);
    compact(b.j, kb);
    for (std::size_t k = 0; k < b.size(); ++k) {
      b.i[k] = map[b.i[k]];
      b.j[k] = map[b.j[k]];
    }
    // A break record keeps its time, place and stresses; its bond index follows the bond, or
    // is set to the largest size_t when the bond left with a removed particle.
    for (auto& br : m.breaks)
      if (br.bond < bmap.size()) br.bond = bmap[br.bond];
  }
  {
    auto& w = m.wc;
    std::vector<std::uint8_t> kw(w.size());
    for (std::size_t k = 0; k < w.size(); ++k) kw[k] = keep[w.p[k]];
    for (auto* v : {&w.fs, &w.dmax, &w.fnp, &w.delta, &w.fx, &w.fy, &w.tq, &w.cx, &w.cy, &w.power, &w.e_fric, &w.e_visc,
                    &w.e_plast})
      compact(*v, kw);
    compact(w.active, kw);
    compact(w.p, kw);
    compact(w.w, kw);
    compact(w.f, kw);
    for (std::size_t k = 0; k < w.size(); ++k) w.p[k] = map[w.p[k]];
  }
  // Pressure chains hold particle indices: detect them again at the next force evaluation.
  m.chains.clear();
  m.chains_valid = false;
  for (auto* v : {&m.pfx, &m.pfy, &m.psxx, &m.psxy, &m.psyx, &m.psyy})
    if (v->size() == n) compact(*v, keep);
  if (m.dry.size() == n) compact(m.dry, keep);
  if (m.tdamp.size() == n) compact(m.tdamp, keep);
  m.troll_dirty = true;  // rolling torques summed again over the surviving pairs
  m.packed = false;      // the packed pairs hold old indices
  m.pair_constants_dirty = true;
  m.need_rebuild = true;
  m.bonds_csr_dirty = true;
  m.bond_map_dirty = true;
  m.forces_valid = keep_forces;
  m.crit_dirty = true;
  return map;
}

}  // namespace drillsim::dem
