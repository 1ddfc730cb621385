// Force evaluation: per-contact kernels (parallel, results into per-contact arrays), one explicit
// bond-break path, walls, pressure boundary, and the fixed-order per-particle reduction.
#include "impl.hpp"
#include "parallel.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <utility>

namespace drillsim::dem {

using detail::parallel_chunks;

namespace {
// Feature mask of the particle-contact kernel, fixed once per step.
enum : unsigned {
  kFeatElastoplastic = 1,
  kFeatRollTergeist = 2,
  kFeatRollLinear = 4,
  kFeatViscous = 8,
  kFeatEnergy = 16,
  kFeatRollSub = 32,  // Tergeist moments advanced in sub-steps (rolling_advance), not here
  kFeatScatter = 64,  // serial: add into the particle sums directly (see compute_forces)
  kFeatCount = 128,
};

}  // namespace

// Particle–particle contact: linear or elastoplastic normal, tangential spring with Coulomb
// limit, optional rolling resistance and dashpots. Conventions in laws.hpp.
// Contacts are sorted by (i, j), so in the serial (scatter) path particle i's own block is
// contiguous: its sum is kept in registers over the block, which adds the same terms in the same
// order as the per-particle gather (the pairs where i is the second particle all come earlier).
template <unsigned F>
void Simulation::Impl::contact_kernel(std::size_t c0, std::size_t c1) {
  constexpr bool kScatter = (F & kFeatScatter) != 0, kEnergy = (F & kFeatEnergy) != 0;
  constexpr bool kRoll = (F & (kFeatRollTergeist | kFeatRollLinear)) != 0;
  constexpr bool kRollSub = (F & kFeatRollSub) != 0;  // Tergeist, moments owned by the sub-steps
  const ContactModel& cm = prm.contact;
  const bool no_tension = cm.damping.no_tension;
  const double E = cm.linear.modulus_Pa, kappa = cm.linear.stiffness_ratio, mu = cm.linear.friction;
  const double inv_kappa = 1.0 / kappa, inv_sqrt_kappa = std::sqrt(inv_kappa);
  const double hr = cm.elastoplastic.hardening_ratio, dp = yield_overlap;
  const double zn = cm.damping.normal_ratio, zs = cm.damping.shear_ratio;
  const double mlim = cm.rolling.plastic_moment_N_m, mur = cm.rolling.rolling_friction;
  const double h = hinc;
  const double* X = p.x.data();
  const double* Y = p.y.data();
  const double* R = p.radius.data();
  const double* VX = p.vx.data();
  const double* VY = p.vy.data();
  const double* W = wkin;
  const std::uint32_t* CI = c.i.data();
  const std::uint32_t* CJ = c.j.data();
  const std::uint32_t* CB = c.bond.data();  // empty without bonds (never read then)
  const double* KN = c.kn.data();
  const double* SQ = c.sq.data();
  const bool bonded = !c.bond.empty();
  double* FS = c.fs.data();
  double* DMAX = c.dmax.data();
  double* MR = c.mr.data();
  double* FNP = c.fnp.data();
  double* DEL = c.delta.data();
  double* CFX = c.fx.data();
  double* CFY = c.fy.data();
  double* CFN = c.fn.data();
  double* CFT = c.ft.data();
  double* PFX = p.fx.data();
  double* PFY = p.fy.data();
  double* PTQ = p.torque.data();
  // Running sum of the current block's particle (scatter path).
  std::uint32_t cur = c0 < c1 ? CI[c0] : 0;
  double sx = 0.0, sy = 0.0, st = 0.0;
  if constexpr (kScatter) {
    if (c0 < c1) {
      sx = PFX[cur];
      sy = PFY[cur];
      st = PTQ[cur];
    }
  }
  auto flush_to = [&](std::uint32_t i) {
    if (i == cur) return;
    PFX[cur] = sx;
    PFY[cur] = sy;
    PTQ[cur] = st;
    cur = i;
    sx = PFX[i];
    sy = PFY[i];
    st = PTQ[i];
  };
  for (std::size_t k = c0; k < c1; ++k) {
    const std::uint32_t i = CI[k], j = CJ[k];
    if constexpr (kScatter) flush_to(i);
    const double dx = X[j] - X[i], dy = Y[j] - Y[i];
    const double rs = R[i] + R[j];
    const double d2 = dx * dx + dy * dy;
    double d = 0.0, delta = 0.0;
    bool apart = d2 >= rs * rs;
    if (!apart) {
      d = std::sqrt(d2);
      delta = rs - d;
      apart = !(delta > 0.0);
    }
    if (apart) {
      // A pair that was apart at the last evaluation has all-zero state already: every touching
      // evaluation leaves δ > 0, and a restored history (add_specimen) sets Fₛ, δ_max or M.
      if (kEnergy || DEL[k] != 0.0 || FS[k] != 0.0 || MR[k] != 0.0 || DMAX[k] != 0.0) {
        if constexpr (kEnergy) {
          // Springs still loaded when the pair separates release their energy (counted as lost).
          double lost = 0.0;
          if (FS[k] != 0.0) lost += 0.5 * FS[k] * FS[k] * kappa / contact_normal_stiffness(E, R[i], R[j]);
          double lostr = 0.0;
          if constexpr ((F & kFeatRollTergeist) != 0 || kRollSub)
            if (MR[k] != 0.0) lostr = 0.5 * MR[k] * MR[k] / c.kr[k];
          if constexpr ((F & kFeatRollLinear) != 0)
            if (MR[k] != 0.0) {
              const double rr = R[i] * R[j] / rs;
              lostr = 0.5 * MR[k] * MR[k] * kappa / (contact_normal_stiffness(E, R[i], R[j]) * rr * rr);
            }
          c.e_fric[k] = lost;
          c.e_visc[k] = 0.0;
          c.e_plast[k] = lostr;
        }
        FS[k] = DMAX[k] = MR[k] = FNP[k] = DEL[k] = 0.0;
        CFX[k] = CFY[k] = CFN[k] = CFT[k] = 0.0;
        c.ti[k] = c.tj[k] = 0.0;
      }
      if constexpr (kScatter) {
        sx -= 0.0;
        sy -= 0.0;
        st += 0.0;
        PFX[j] += 0.0;
        PFY[j] += 0.0;
        PTQ[j] += 0.0;
      }
      // A bond holds the pair together across a gap (tension).
      if (bonded && CB[k] != kNoBond) {
        const double dd = std::sqrt(d2), inv = 1.0 / dd;
        const double bnx = dx * inv, bny = dy * inv, bdel = rs - dd;
        const double baA = R[i] - 0.5 * bdel, baB = R[j] - 0.5 * bdel;
        const double dvx = VX[j] - VX[i], dvy = VY[j] - VY[i];
        const PairKin q{bnx, bny, baA, baB, dvx * bnx + dvy * bny, dvx * -bny + dvy * bnx - (W[j] * baB + W[i] * baA),
                        W[j] - W[i]};
        double bfx, bfy, bti, btj;
        if (bond_pair(CB[k], q, bfx, bfy, bti, btj)) {
          if constexpr (kScatter) {
            sx -= bfx;
            sy -= bfy;
            st += bti;
            PFX[j] += bfx;
            PFY[j] += bfy;
            PTQ[j] += btj;
          }
        }
      }
      continue;
    }
    const double inv_d = 1.0 / d;
    const double nx = dx * inv_d, ny = dy * inv_d, tx = -ny, ty = nx;
    const double aA = R[i] - 0.5 * delta, aB = R[j] - 0.5 * delta;  // lever arms to the contact point
    const double dvx = VX[j] - VX[i], dvy = VY[j] - VY[i];
    const double vn = dvx * nx + dvy * ny;  // > 0 separating
    const double vt = dvx * tx + dvy * ty - (W[j] * aB + W[i] * aA);
    const double kn = KN[k];  // per pair, from the radii (refresh_pair_constants)
    const double ks = kn * inv_kappa;
    double fnp;
    if constexpr ((F & kFeatElastoplastic) != 0) {
      const NormalResult r = elastoplastic_normal(kn, hr * kn, dp, delta, DMAX[k]);
      fnp = r.force;
      DMAX[k] = r.delta_max;
    } else {
      fnp = kn * delta;
    }
    double fnd = 0.0, cs = 0.0;
    if constexpr ((F & kFeatViscous) != 0) {
      // c = 2ζ√(m_eff k) for k = kₙ and kₛ = kₙ/κ from one square root (per pair).
      const double sq = SQ[k];
      fnd = -2.0 * zn * sq * vn;
      cs = 2.0 * zs * sq * inv_sqrt_kappa;
    }
    double fn = fnp + fnd;
    if (no_tension) fn = std::max(fn, 0.0);
    const TangentialResult tr = coulomb_tangential(ks, mu, fnp, FS[k], vt * h, cs, vt);
    FS[k] = tr.spring;
    const double ft = tr.spring + tr.damping;
    double mom = 0.0;
    RollingResult rr{0.0, 0.0, false};
    if constexpr (kRoll) {
      const double dth = (W[j] - W[i]) * h;
      if constexpr ((F & kFeatRollTergeist) != 0) {
        rr = elastoplastic_rolling(c.kr[k], mlim, MR[k], dth);
      } else {
        const double rr_rad = R[i] * R[j] / rs;  // PFC rolling radius
        rr = elastoplastic_rolling(ks * rr_rad * rr_rad, mur * fnp * rr_rad, MR[k], dth);
      }
      MR[k] = mom = rr.moment;
    }
    if constexpr (kEnergy) {
      c.e_fric[k] = tr.slip_work;
      c.e_visc[k] = (fnd * -vn + tr.damping * -vt) * h;
      double plast = rr.plastic_work;
      if constexpr ((F & kFeatElastoplastic) != 0) {
        // Work of the normal spring minus the change of its recoverable energy F²/(2k_e).
        const double w = 0.5 * (fnp + FNP[k]) * (delta - DEL[k]);
        plast += w - (fnp * fnp - FNP[k] * FNP[k]) / (2.0 * kn);
      }
      c.e_plast[k] = plast;
    }
    FNP[k] = fnp;  // the state's elastic energy (Simulation::energy) reads it, with or without the account
    DEL[k] = delta;
    CFN[k] = fn;
    CFT[k] = ft;
    if constexpr (kRollSub && kScatter) {  // pack the touching pair for the rolling sub-steps
      rk[npack] = static_cast<std::uint32_t>(k);
      ri[npack] = i;
      rj[npack] = j;
      rkr[npack] = c.kr[k];
      rmr[npack] = MR[k];
      ++npack;
    }
    const double fx = fn * nx + ft * tx, fy = fn * ny + ft * ty;
    const double ti = -aA * ft - mom, tj = -aB * ft + mom;
    CFX[k] = fx;
    CFY[k] = fy;
    if constexpr (kScatter) {
      sx -= fx;
      sy -= fy;
      st += ti;
      PFX[j] += fx;
      PFY[j] += fy;
      PTQ[j] += tj;
    }
    // Kept in both paths: the parallel gather sums them, and a particle removal subtracts the
    // dropped pairs' torques from the survivors' sums (dem/src/removal.cpp).
    c.ti[k] = ti;
    c.tj[k] = tj;
    // The pair's bond, from the same geometry; added after the contact's terms (the gather in
    // reduce_forces adds them in the same order).
    if (bonded && CB[k] != kNoBond) {
      double bfx, bfy, bti, btj;
      if (bond_pair(CB[k], PairKin{nx, ny, aA, aB, vn, vt, W[j] - W[i]}, bfx, bfy, bti, btj)) {
        if constexpr (kScatter) {
          sx -= bfx;
          sy -= bfy;
          st += bti;
          PFX[j] += bfx;
          PFY[j] += bfy;
          PTQ[j] += btj;
        }
      }
    }
  }
  if constexpr (kScatter) {
    if (c0 < c1) {
      PFX[cur] = sx;
      PFY[cur] = sy;
      PTQ[cur] = st;
    }
  }
}

namespace {
using Kernel = void (Simulation::Impl::*)(std::size_t, std::size_t);
template <std::size_t... I>
constexpr std::array<Kernel, sizeof...(I)> make_table(std::index_sequence<I...>) {
  return {&Simulation::Impl::contact_kernel<static_cast<unsigned>(I)>...};
}
}  // namespace

// Pair constants of the contact law: kₙ = E t 2 min(R)/(R_A+R_B) and √(m_eff kₙ) of the dashpots,
// m_eff = 1/(1/m_A + 1/m_B) (the smaller mass for two kinematic disks); kₙ and m_eff from one
// division. They change only with the radii and masses, so they are kept per pair.
void Simulation::Impl::refresh_pair_constants() {
  const double E = prm.contact.linear.modulus_Pa;
  const std::size_t m = c.size();
  c.kn.resize(m);
  c.sq.resize(m);
  const double* R = p.radius.data();
  const double* IM = invm.data();
  const double* MS = p.mass.data();
  parallel_chunks(threads, m, [&](std::size_t k0, std::size_t k1) {
    for (std::size_t k = k0; k < k1; ++k) {
      const std::uint32_t i = c.i[k], j = c.j[k];
      const double rs = R[i] + R[j], sm = IM[i] + IM[j];
      double kn, me;
      if (sm > 0.0) {
        const double q = 1.0 / (rs * sm);
        const double kn_num = E * kDepth_m * 2.0 * std::min(R[i], R[j]);
        kn = kn_num * sm * q;
        me = rs * q;
      } else {
        kn = contact_normal_stiffness(E, R[i], R[j]);
        me = std::min(MS[i], MS[j]);
      }
      c.kn[k] = kn;
      c.sq[k] = std::sqrt(me * kn);
    }
  });
  pair_constants_dirty = false;
}

void Simulation::Impl::contacts_forces(bool scatter) {
  static constexpr auto table = make_table(std::make_index_sequence<kFeatCount>{});
  const ContactModel& cm = prm.contact;
  unsigned f = 0;
  if (cm.elastoplastic.enabled) f |= kFeatElastoplastic;
  if (cm.rolling.model == RollingParams::Model::Tergeist) f |= sub > 1 ? kFeatRollSub : kFeatRollTergeist;
  if (cm.rolling.model == RollingParams::Model::Linear) f |= kFeatRollLinear;
  if (cm.damping.normal_ratio > 0.0 || cm.damping.shear_ratio > 0.0) f |= kFeatViscous;
  if (prm.track_energy) f |= kFeatEnergy;
  if (scatter) f |= kFeatScatter;
  const Kernel kern = table[f];
  packed = false;
  if ((f & kFeatRollSub) && scatter) {  // the serial kernel packs the touching pairs as it goes
    for (auto* v : {&rk, &ri, &rj}) v->resize(c.size());
    rkr.resize(c.size());
    rmr.resize(c.size());
    npack = 0;
    packed = true;
  }
  parallel_chunks(threads, c.size(), [&](std::size_t a, std::size_t e) { (this->*kern)(a, e); });
}

// Parallel bond (laws.hpp: bond_update, bond_stress, bond_failure, P&C 2004) with the dashpots
// −2ζ√(m_eff k̄ₙĀ) precomputed per bond (build_bond_map).
bool Simulation::Impl::bond_pair(std::uint32_t k, const PairKin& q, double& fx, double& fy, double& ti, double& tj) {
  b.broke[k] = 0;
  fx = fy = ti = tj = 0.0;
  if (b.intact[k]) {
    const double h = hinc;
    const BondGeometry& g = b.geo[k];
    const BondState s = bond_update(g, b.st[k], -q.vn * h, q.vt * h, q.dw * h);
    b.st[k] = s;
    const BondStress sg = bond_stress(g, s);
    if (auto mode = bond_failure(sg, tensile_scale * b.sigma_c[k], b.tau_c[k])) {
      b.broke[k] = *mode == BreakMode::Tension ? 1 : 2;  // recorded by the serial break path
    } else {
      const double fnd = b.cn[k] * q.vn, fsd = b.cs[k] * q.vt;
      b.e_visc[k] = (fnd * -q.vn + fsd * -q.vt) * h;
      const double fn = s.fn_N + fnd, fs = s.fs_N + fsd;
      fx = fn * q.nx - fs * q.ny;
      fy = fn * q.ny + fs * q.nx;
      ti = -q.aA * fs - s.m_Nm;
      tj = -q.aB * fs + s.m_Nm;
      b.fx[k] = fx;
      b.fy[k] = fy;
      b.ti[k] = ti;
      b.tj[k] = tj;
      return true;
    }
  }
  b.fx[k] = b.fy[k] = b.ti[k] = b.tj[k] = b.e_visc[k] = 0.0;
  return false;
}

// Bonds not evaluated with their contact (orphans: pairs outside the neighbour list), then the
// break path.
void Simulation::Impl::bonds_forces(bool scatter) {
  if (b.i.empty()) return;
  const double* W = wkin;
  parallel_chunks(threads, b.orphan.size(), [&](std::size_t o0, std::size_t o1) {
    for (std::size_t o = o0; o < o1; ++o) {
      const std::uint32_t k = b.orphan[o], i = b.i[k], j = b.j[k];
      const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
      const double d = std::sqrt(dx * dx + dy * dy);
      const double inv_d = 1.0 / d;
      const double nx = dx * inv_d, ny = dy * inv_d;
      const double delta = p.radius[i] + p.radius[j] - d;
      const double aA = p.radius[i] - 0.5 * delta, aB = p.radius[j] - 0.5 * delta;
      const double dvx = p.vx[j] - p.vx[i], dvy = p.vy[j] - p.vy[i];
      const PairKin q{nx, ny, aA, aB, dvx * nx + dvy * ny, dvx * -ny + dvy * nx - (W[j] * aB + W[i] * aA), W[j] - W[i]};
      double fx, fy, ti, tj;
      const bool on = bond_pair(k, q, fx, fy, ti, tj);
      if (scatter && on) scatter_pair(i, j, fx, fy, ti, tj);
    }
  });
  // The one break path: in bond order, so the record does not depend on the thread count.
  for (std::size_t k = 0; k < b.size(); ++k) {
    if (!b.broke[k]) continue;
    const std::uint32_t i = b.i[k], j = b.j[k];
    const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
    const double d = std::sqrt(dx * dx + dy * dy);
    const double delta = p.radius[i] + p.radius[j] - d;
    const double aA = p.radius[i] - 0.5 * delta;
    const BondStress sg = bond_stress(b.geo[k], b.st[k]);
    BondBreak e{};
    e.time_s = time;
    e.x_m = p.x[i] + aA * dx / d;
    e.y_m = p.y[i] + aA * dy / d;
    e.mode = b.broke[k] == 1 ? BreakMode::Tension : BreakMode::Shear;
    e.bond = k;
    e.sigma_Pa = b.sigma[k] = sg.sigma_Pa;
    e.tau_Pa = b.tau[k] = sg.tau_Pa;
    e.energy_J = bond_energy(b.geo[k], b.st[k]);
    acc.dissipated_bonds += e.energy_J;
    breaks.push_back(e);
    b.intact[k] = 0;
    b.broke[k] = 0;  // recorded: a bond no contact evaluates any more must not be seen again
    b.st[k] = BondState{};
  }
}

bool Simulation::Impl::wall_geometry(std::size_t k, double& nx, double& ny, double& delta, double& qx, double& qy,
                                     double& vwx, double& vwy) const {
  const WallData& W = walls[wc.w[k]];
  if (!W.enabled) return false;
  const std::size_t pi = wc.p[k];
  const double x = p.x[pi], y = p.y[pi], r = p.radius[pi];
  if (W.line) {
    const double dist = (x - W.px) * W.nx + (y - W.py) * W.ny;
    delta = r - dist;
    if (delta <= 0.0) return false;
    nx = W.nx;
    ny = W.ny;
    qx = x - dist * nx;
    qy = y - dist * ny;
    vwx = W.vx;
    vwy = W.vy;
    return true;
  }
  const std::size_t f = wc.f[k], v = f / 2, nv = W.vertices();
  if (f % 2 == 1) {  // segment v → v+1: interior only (ends belong to the vertices)
    const std::size_t u = (v + 1) % nv;
    const double ex = W.wx[u] - W.wx[v], ey = W.wy[u] - W.wy[v];
    const double s = ((x - W.wx[v]) * ex + (y - W.wy[v]) * ey) / (ex * ex + ey * ey);
    if (s <= 0.0 || s >= 1.0) return false;
    qx = W.wx[v] + s * ex;
    qy = W.wy[v] + s * ey;
  } else {  // vertex: only in its own region (beyond both adjacent segments' ends)
    const double dx = x - W.wx[v], dy = y - W.wy[v];
    const bool has_next = v < W.segments();
    const bool has_prev = W.closed || v > 0;
    if (has_next) {
      const std::size_t u = (v + 1) % nv;
      if (dx * (W.wx[u] - W.wx[v]) + dy * (W.wy[u] - W.wy[v]) > 0.0) return false;
    }
    if (has_prev) {
      const std::size_t u = (v + nv - 1) % nv;
      if (dx * (W.wx[v] - W.wx[u]) + dy * (W.wy[v] - W.wy[u]) < 0.0) return false;
    }
    qx = W.wx[v];
    qy = W.wy[v];
  }
  const double dx = x - qx, dy = y - qy;
  const double dist = std::sqrt(dx * dx + dy * dy);
  delta = r - dist;
  if (delta <= 0.0 || dist <= 0.0) return false;
  nx = dx / dist;
  ny = dy / dist;
  vwx = W.vx - W.omega * (qy - W.pivot_y);
  vwy = W.vy + W.omega * (qx - W.pivot_x);
  return true;
}

void Simulation::Impl::walls_forces() {
  if (wc.p.empty()) {
    for (auto& w : walls) w.load = WallLoad{0.0, 0.0, 0.0, w.load.work_J, 0};
    return;
  }
  const double h = hinc;
  const bool energy = prm.track_energy;
  const bool no_tension = prm.contact.damping.no_tension;
  parallel_chunks(threads, wc.size(), [&](std::size_t k0, std::size_t k1) {
    for (std::size_t k = k0; k < k1; ++k) {
      double nx, ny, delta, qx, qy, vwx, vwy;
      const std::size_t pi = wc.p[k];
      if (!wall_geometry(k, nx, ny, delta, qx, qy, vwx, vwy)) {
        const WallData& W = walls[wc.w[k]];
        wc.e_fric[k] = (energy && wc.fs[k] != 0.0) ? 0.5 * wc.fs[k] * wc.fs[k] / W.ks : 0.0;
        wc.e_visc[k] = wc.e_plast[k] = 0.0;
        wc.fs[k] = wc.dmax[k] = wc.fnp[k] = wc.delta[k] = 0.0;
        wc.fx[k] = wc.fy[k] = wc.tq[k] = wc.power[k] = 0.0;
        wc.active[k] = 0;
        continue;
      }
      const WallData& W = walls[wc.w[k]];
      const WallLaw& L = W.law;
      const double tx = -ny, ty = nx;
      const double a = p.radius[pi] - 0.5 * delta;
      const double rvx = p.vx[pi] - vwx, rvy = p.vy[pi] - vwy;
      const double vn = rvx * nx + rvy * ny;
      const double vt = rvx * tx + rvy * ty - a * wkin[pi];
      double fnp;
      if (L.elastoplastic) {
        const NormalResult r = elastoplastic_normal(W.kn, L.hardening_ratio * W.kn, L.yield_overlap_m, delta, wc.dmax[k]);
        fnp = r.force;
        wc.dmax[k] = r.delta_max;
      } else {
        fnp = W.kn * delta;
      }
      const double me = invm[pi] > 0.0 ? p.mass[pi] : p.mass[pi];
      const double fnd = -dashpot_coefficient(L.damping_normal_ratio, me, W.kn) * vn;
      const double cs = dashpot_coefficient(L.damping_shear_ratio, me, W.ks);
      double fn = fnp + fnd;
      if (no_tension) fn = std::max(fn, 0.0);
      const TangentialResult tr = coulomb_tangential(W.ks, L.friction, fnp, wc.fs[k], vt * h, cs, vt);
      wc.fs[k] = tr.spring;
      const double ft = tr.spring + tr.damping;
      if (energy) {
        wc.e_fric[k] = tr.slip_work;
        wc.e_visc[k] = (fnd * -vn + tr.damping * -vt) * h;
        double plast = 0.0;
        if (L.elastoplastic)
          plast = 0.5 * (fnp + wc.fnp[k]) * (delta - wc.delta[k]) - (fnp * fnp - wc.fnp[k] * wc.fnp[k]) / (2.0 * W.kn);
        wc.e_plast[k] = plast;
      }
      wc.fnp[k] = fnp;
      wc.delta[k] = delta;
      wc.fx[k] = fn * nx + ft * tx;
      wc.fy[k] = fn * ny + ft * ty;
      wc.tq[k] = -a * ft;
      wc.cx[k] = p.x[pi] - a * nx;
      wc.cy[k] = p.y[pi] - a * ny;
      wc.power[k] = wc.fx[k] * vwx + wc.fy[k] * vwy;
      wc.active[k] = 1;
    }
  });
  // Wall loads in contact order (deterministic).
  for (auto& w : walls) w.load = WallLoad{0.0, 0.0, 0.0, w.load.work_J, 0};
  for (std::size_t k = 0; k < wc.size(); ++k) {
    if (!wc.active[k]) continue;
    WallData& W = walls[wc.w[k]];
    const double rx = W.line ? W.px : W.pivot_x, ry = W.line ? W.py : W.pivot_y;
    W.load.fx_N -= wc.fx[k];
    W.load.fy_N -= wc.fy[k];
    W.load.moment_N_m -= (wc.cx[k] - rx) * wc.fy[k] - (wc.cy[k] - ry) * wc.fx[k];
    W.load.work_J += wc.power[k] * h;
    ++W.load.contacts;
  }
}

// Pressure on the exposed surface of the chain: the closed curve made of the outer tangent
// segments between consecutive chain disks and the arcs of each disk between them. Every piece
// of that curve carries p·t per unit length along its inward normal; tangent-segment forces act
// half at each tangency point and arc forces pass through the disk centre, so all forces are
// radial (no torque) and a closed chain has zero net force and moment. On a straight side of
// n disks this loads the full side length (centre span + 2R), so σ = −p inside.
void Simulation::Impl::pressure_forces() {
  const std::size_t n = p.size();
  pfx.assign(n, 0.0);
  pfy.assign(n, 0.0);
  if (!pressure_on) return;
  for (auto* v : {&psxx, &psxy, &psyx, &psyy}) v->assign(n, 0.0);
  if (!chains_valid || steps_since_detect >= pb.redetect_every) detect_chains();
  ++steps_since_detect;
  // Dry contact: particles touching one of the listed walls carry no pressure.
  dry.assign(n, 0);
  for (std::size_t k = 0; k < wc.size(); ++k)
    if (wc.active[k] && wall_dry[wc.w[k]]) dry[wc.p[k]] = 1;
  const double pr = pb.pressure_Pa * kDepth_m;
  auto add = [&](std::uint32_t i, double fx, double fy, double lx, double ly) {
    pfx[i] += fx;
    pfy[i] += fy;
    psxx[i] += fx * lx;
    psxy[i] += fx * ly;
    psyx[i] += fy * lx;
    psyy[i] += fy * ly;
  };
  // Half arc of disk i between the outward unit normals a and b (turning by da, signed): force
  // p t R rot90(b − a), and its Love–Weber moment −p t R² ∫ n⊗n dθ, written with the normals'
  // components (sin θ = n_y, cos θ = n_x, sin 2θ = 2 n_x n_y, cos 2θ = n_x² − n_y²).
  auto arc = [&](std::uint32_t i, double ax, double ay, double bx, double by, double da) {
    const double R = p.radius[i];
    const double fx = -pr * R * (by - ay), fy = pr * R * (bx - ax);
    pfx[i] += fx;
    pfy[i] += fy;
    const double s2 = 2.0 * (bx * by - ax * ay), c2 = (bx * bx - by * by) - (ax * ax - ay * ay);
    const double k = -pr * R * R;
    psxx[i] += k * (0.5 * da + 0.25 * s2);
    psyy[i] += k * (0.5 * da - 0.25 * s2);
    psxy[i] += k * (-0.25 * c2);
    psyx[i] += k * (-0.25 * c2);
  };
  std::vector<double> snx, sny;
  std::vector<std::uint8_t> on;
  for (const SurfaceChain& ch : chains) {
    const std::size_t m = ch.particles.size();
    if (m < 2) continue;
    snx.assign(m, 0.0);
    sny.assign(m, 0.0);
    on.assign(m, 0);
    // Segment k: P[k] → P[k+1], outer tangent with outward normal n (n·d = R_a − R_b).
    for (std::size_t k = 0; k < m; ++k) {
      const std::uint32_t a = ch.particles[k], bb = ch.particles[(k + 1) % m];
      const double dx = p.x[bb] - p.x[a], dy = p.y[bb] - p.y[a];
      const double l = std::sqrt(dx * dx + dy * dy);
      if (!(l > 0.0)) continue;
      const double sphi = std::clamp((p.radius[a] - p.radius[bb]) / l, -1.0, 1.0), cphi = std::sqrt(1 - sphi * sphi);
      const double rx = dy / l, ry = -dx / l;  // right (outward) normal of the centre segment
      const double nx = cphi * rx + sphi * dx / l, ny = cphi * ry + sphi * dy / l;
      snx[k] = nx;
      sny[k] = ny;
      unsigned side;
      if (std::abs(nx) >= std::abs(ny)) side = nx < 0.0 ? kSideLeft : kSideRight;
      else side = ny < 0.0 ? kSideBottom : kSideTop;
      if (dry[a] || dry[bb] || !(pb.sides & side)) continue;
      const double tax = p.x[a] + p.radius[a] * nx, tay = p.y[a] + p.radius[a] * ny;
      const double tbx = p.x[bb] + p.radius[bb] * nx, tby = p.y[bb] + p.radius[bb] * ny;
      bool excluded = false;
      for (const Box& bx : pb.excluded_regions) excluded = excluded || bx.contains(0.5 * (tax + tbx), 0.5 * (tay + tby));
      if (excluded) continue;
      on[k] = 1;
      const double L = l * cphi;  // tangent length
      const double fx = -0.5 * pr * L * nx, fy = -0.5 * pr * L * ny;
      add(a, fx, fy, p.radius[a] * nx, p.radius[a] * ny);
      add(bb, fx, fy, p.radius[bb] * nx, p.radius[bb] * ny);
    }
    // Arcs at each chain disk between its incoming and outgoing tangent normals, split at the
    // bisector: each half belongs to (and is masked with) its segment.
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t kin = (k + m - 1) % m;
      if (!on[kin] && !on[k]) continue;
      const double n1x = snx[kin], n1y = sny[kin], n3x = snx[k], n3y = sny[k];
      const double cross = n1x * n3y - n1y * n3x, dot = n1x * n3x + n1y * n3y;
      double turn = std::atan2(cross, dot);
      if (turn <= -std::numbers::pi + 1e-12) turn = std::numbers::pi;  // reversal at a neck tip
      // The bisector: n1 turned by half the turn (|turn/2| ≤ π/2, so its cosine is ≥ 0).
      const double chf = std::sqrt(std::max(0.0, 0.5 * (1.0 + dot)));
      const double sh = std::copysign(std::sqrt(std::max(0.0, 0.5 * (1.0 - dot))), turn);
      const double nbx = chf * n1x - sh * n1y, nby = sh * n1x + chf * n1y;
      const std::uint32_t i = ch.particles[k];
      if (on[kin]) arc(i, n1x, n1y, nbx, nby, 0.5 * turn);
      if (on[k]) arc(i, nbx, nby, n3x, n3y, 0.5 * turn);
    }
  }
}

// Start of each particle's sum: external load, gravity and pressure (the first terms of the
// gather, in its order).
void Simulation::Impl::init_forces() {
  for (std::size_t i = 0; i < p.size(); ++i) start_sum(i, p.fx[i], p.fy[i], p.torque[i]);
}

void Simulation::Impl::scatter_walls() {
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::size_t i = wc.p[k];
    p.fx[i] += wc.fx[k];
    p.fy[i] += wc.fy[k];
    p.torque[i] += wc.tq[k];
  }
}

// Per-particle sums (gather over the CSR lists when the pair kernels ran in parallel; the serial
// path has scattered them already), then local damping and the energy terms.
void Simulation::Impl::reduce_forces(bool gather) {
  const std::size_t n = p.size();
  const double alpha = prm.contact.damping.local_alpha;
  const bool press = pressure_on;
  const bool energy = prm.track_energy;
  const bool bonded = !c.bond.empty();
  std::vector<double> e_local(energy && alpha > 0.0 ? n : 0, 0.0);
  const double h = hinc;
  if (gather || alpha > 0.0) {  // else the scatter path left nothing to do per particle
    parallel_chunks(threads, n, [&](std::size_t i0, std::size_t i1) {
      for (std::size_t i = i0; i < i1; ++i) {
        double fx, fy, tq;
        if (gather) {
          start_sum(i, fx, fy, tq);
          for (std::uint32_t e = c_off[i]; e < c_off[i + 1]; ++e) {
            const std::uint32_t k = c_ent[e] >> 1;
            const std::uint32_t bk = bonded ? c.bond[k] : kNoBond;
            const bool with_bond = bk != kNoBond && b.intact[bk];
            if (c_ent[e] & 1u) {
              fx += c.fx[k];
              fy += c.fy[k];
              tq += c.tj[k];
              if (with_bond) {
                fx += b.fx[bk];
                fy += b.fy[bk];
                tq += b.tj[bk];
              }
            } else {
              fx -= c.fx[k];
              fy -= c.fy[k];
              tq += c.ti[k];
              if (with_bond) {
                fx -= b.fx[bk];
                fy -= b.fy[bk];
                tq += b.ti[bk];
              }
            }
          }
          for (std::uint32_t e = o_off.empty() ? 0 : o_off[i]; e < (o_off.empty() ? 0 : o_off[i + 1]); ++e) {
            const std::uint32_t k = b.orphan[o_ent[e] >> 1];
            if (!b.intact[k]) continue;
            if (o_ent[e] & 1u) {
              fx += b.fx[k];
              fy += b.fy[k];
              tq += b.tj[k];
            } else {
              fx -= b.fx[k];
              fy -= b.fy[k];
              tq += b.ti[k];
            }
          }
          for (std::uint32_t k = w_off[i]; k < w_off[i + 1]; ++k) {
            fx += wc.fx[k];
            fy += wc.fy[k];
            tq += wc.tq[k];
          }
        } else {
          fx = p.fx[i];
          fy = p.fy[i];
          tq = p.torque[i];
        }
        if (alpha > 0.0) {
          // Local non-viscous damping per component: F_d = −α|F| sign(v).
          const double dfx = local_damping_force(alpha, fx, p.vx[i]);
          const double dfy = local_damping_force(alpha, fy, p.vy[i]);
          // With rolling sub-steps the rotation is damped at every sub-step (step_multirate).
          const double dtq = sub > 1 ? 0.0 : local_damping_force(alpha, tq, p.omega[i]);
          if (!e_local.empty())
            e_local[i] = -((invm[i] > 0.0 ? dfx * p.vx[i] + dfy * p.vy[i] : 0.0) + (invI[i] > 0.0 ? dtq * p.omega[i] : 0.0)) * h;
          fx += dfx;
          fy += dfy;
          tq += dtq;
        }
        p.fx[i] = fx;
        p.fy[i] = fy;
        p.torque[i] = tq;
      }
    });
  }
  if (energy) {
    std::vector<double> wrk(n, 0.0);
    // Work of external loads and pressure over this step (velocities at mid-step).
    parallel_chunks(threads, n, [&](std::size_t i0, std::size_t i1) {
      for (std::size_t i = i0; i < i1; ++i) {
        if (invm[i] == 0.0) continue;
        wrk[i] = (p.ext_fx[i] * p.vx[i] + p.ext_fy[i] * p.vy[i]) * h;
      }
    });
    acc.work_external += detail::ordered_sum(wrk, threads);
    if (press) {
      parallel_chunks(threads, n, [&](std::size_t i0, std::size_t i1) {
        for (std::size_t i = i0; i < i1; ++i) wrk[i] = invm[i] == 0.0 ? 0.0 : (pfx[i] * p.vx[i] + pfy[i] * p.vy[i]) * h;
      });
      acc.work_pressure += detail::ordered_sum(wrk, threads);
    }
    if (!e_local.empty()) acc.dissipated_local += detail::ordered_sum(e_local, threads);
    acc.dissipated_friction += detail::ordered_sum(c.e_fric, threads) + detail::ordered_sum(wc.e_fric, threads);
    acc.dissipated_viscous += detail::ordered_sum(c.e_visc, threads) + detail::ordered_sum(wc.e_visc, threads) +
                              detail::ordered_sum(b.e_visc, threads);
    acc.dissipated_plastic += detail::ordered_sum(c.e_plast, threads) + detail::ordered_sum(wc.e_plast, threads);
    acc.work_walls += detail::ordered_sum(wc.power, threads) * h;
  }
}

// Rolling sub-steps. The touching pairs (δ > 0 at the last force evaluation) do not change
// within a step: their springs are packed once, advanced n times (Mᵖ by (ω_B − ω_A)h with the
// plastic cap, the Tergeist law of laws.hpp) and written back. The torques −Mᵖ on A and +Mᵖ on
// B are summed per particle in contact order: serially in one pass over the packed pairs, in
// parallel per particle over its contacts (the same non-zero terms in the same order, so the
// result does not depend on the thread count).
void Simulation::Impl::rolling_pack() {
  if (packed) {  // done by the serial contact kernel
    for (auto* v : {&rk, &ri, &rj}) v->resize(npack);
    rkr.resize(npack);
    rmr.resize(npack);
    rwork.assign(npack, 0.0);
    packed = false;
    rolling_torques();
    return;
  }
  const std::size_t m = c.size();
  rk.resize(m);
  ri.resize(m);
  rj.resize(m);
  rkr.resize(m);
  rmr.resize(m);
  // Each thread compacts its contiguous range of contacts; the ranges are then joined in order
  // (a prefix over the per-range counts), so the packed order is the contact order.
  const std::size_t nt = static_cast<std::size_t>(std::max(1, threads));
  std::vector<std::size_t> count(nt + 1, 0);
  auto compact = [&](std::size_t k0, std::size_t k1, std::size_t t) {
    for (std::size_t k = k0; k < k1; ++k) {
      if (!(c.delta[k] > 0.0)) continue;  // (no scratch writes: the next range starts at t)
      rk[t] = static_cast<std::uint32_t>(k);
      ri[t] = c.i[k];
      rj[t] = c.j[k];
      rkr[t] = c.kr[k];
      rmr[t] = c.mr[k];
      ++t;
    }
  };
  detail::parallel_chunks_indexed(threads, m, [&](std::size_t chunk, std::size_t k0, std::size_t k1) {
    std::size_t n = 0;
    for (std::size_t k = k0; k < k1; ++k) n += c.delta[k] > 0.0 ? 1 : 0;
    count[chunk + 1] = n;
  });
  for (std::size_t q = 0; q < nt; ++q) count[q + 1] += count[q];
  detail::parallel_chunks_indexed(threads, m, [&](std::size_t chunk, std::size_t k0, std::size_t k1) {
    compact(k0, k1, count[chunk]);
  });
  const std::size_t t = count[nt];
  for (auto* v : {&rk, &ri, &rj}) v->resize(t);
  rkr.resize(t);
  rmr.resize(t);
  rwork.assign(t, 0.0);
  rolling_torques();
}

void Simulation::Impl::rolling_torques() {
  const std::size_t n = p.size(), mt = rk.size();
  troll.assign(n, 0.0);
  double* TR = troll.data();
  if (threads <= 1) {
    for (std::size_t t = 0; t < mt; ++t) {
      TR[ri[t]] -= rmr[t];
      TR[rj[t]] += rmr[t];
    }
    return;
  }
  rolling_unpack();
  const double* MR = c.mr.data();
  const double* DEL = c.delta.data();
  parallel_chunks(threads, n, [&](std::size_t i0, std::size_t i1) {
    for (std::size_t i = i0; i < i1; ++i) {
      double tq = 0.0;
      for (std::uint32_t e = c_off[i]; e < c_off[i + 1]; ++e) {
        const std::uint32_t k = c_ent[e] >> 1;
        if (!(DEL[k] > 0.0)) continue;
        if (c_ent[e] & 1u) tq += MR[k];
        else tq -= MR[k];
      }
      TR[i] = tq;
    }
  });
}

void Simulation::Impl::rolling_advance(double h, bool energy) {
  const double mlim = prm.contact.rolling.plastic_moment_N_m;
  const double* W = p.omega.data();
  const std::uint32_t* I = ri.data();
  const std::uint32_t* J = rj.data();
  const double* KR = rkr.data();
  double* MR = rmr.data();
  double* WK = rwork.data();
  auto advance = [&](std::size_t t) {
    const double trial = MR[t] - KR[t] * ((W[J[t]] - W[I[t]]) * h);
    const double m = std::clamp(trial, -mlim, mlim);
    if (energy) WK[t] += mlim * std::max(0.0, std::abs(trial) - mlim) / KR[t];
    MR[t] = m;
    return m;
  };
  if (threads <= 1) {  // advance and sum in one pass (the order of rolling_torques)
    std::fill(troll.begin(), troll.end(), 0.0);
    double* TR = troll.data();
    for (std::size_t t = 0; t < rk.size(); ++t) {
      const double m = advance(t);
      TR[I[t]] -= m;
      TR[J[t]] += m;
    }
    return;
  }
  parallel_chunks(threads, rk.size(), [&](std::size_t t0, std::size_t t1) {
    for (std::size_t t = t0; t < t1; ++t) advance(t);
  });
  rolling_torques();
}

void Simulation::Impl::rolling_unpack() {
  parallel_chunks(threads, rk.size(), [&](std::size_t t0, std::size_t t1) {
    for (std::size_t t = t0; t < t1; ++t) c.mr[rk[t]] = rmr[t];
  });
}

// Walls and pressure first (the pressure's dry mask needs the wall contacts; neither depends on
// the pair forces). With one thread the pair kernels add into the particle sums directly; with
// more, each writes its own slot and the sums are gathered per particle. Both add the same
// terms in the same order (load, gravity, pressure; contacts, bonds, walls by index), so the
// result is bitwise the same for any thread count.
void Simulation::Impl::compute_forces() {
  const bool scatter = threads <= 1;
  if (bond_map_dirty) build_bond_map();
  if (pair_constants_dirty || c.kn.size() != c.size()) refresh_pair_constants();
  // Increments over a sub-stepped step use the mean angular velocity of its sub-steps.
  wkin = (sub > 1 && hinc > 0.0 && wbar.size() == p.size()) ? wbar.data() : p.omega.data();
  walls_forces();
  pressure_forces();
  if (scatter) init_forces();
  contacts_forces(scatter);
  bonds_forces(scatter);
  if (scatter) scatter_walls();
  reduce_forces(!scatter);
}

}  // namespace drillsim::dem
