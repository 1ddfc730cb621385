#include "drillsim/coupling/synthetic.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

namespace drillsim::coupling {

SyntheticRateLaw::SyntheticRateLaw(const SyntheticRateParams& p) : p_(p) {
  if (!(p.specific_energy_Pa > 0) || !(p.ds_ratio > 0) || !(p.reference_speed_m_s > 0) ||
      !(p.saturation_speed_m_s > 0) || !(p.reference_doc_m > 0))
    throw std::invalid_argument("synthetic rate law: specific energy, ds_ratio, reference speed, saturation speed "
                                "and reference depth must be > 0");
  if (!(p.doc_exponent > 0 && p.doc_exponent <= 2))
    throw std::invalid_argument("synthetic rate law: doc_exponent must be in (0, 2]");
  if (!(p.normal_doc_exponent < 0 || (p.normal_doc_exponent > 0 && p.normal_doc_exponent <= 2)))
    throw std::invalid_argument("synthetic rate law: normal_doc_exponent must be in (0, 2] (or < 0: as doc_exponent)");
  if (p_.normal_doc_exponent < 0) p_.normal_doc_exponent = p_.doc_exponent;
  if (!(p.contact_strength_Pa >= 0) || !(p.friction >= 0) || !(p.noise_rel >= 0) || !(p.point_cost_s >= 0) ||
      !(p.rate_sensitivity >= 0))
    throw std::invalid_argument("synthetic rate law: contact strength, friction, rate sensitivity, noise and cost must be >= 0");
  // ζ is increasing in v for β ≥ 0, so ζ(0) > 0 is the condition.
  if (!(zeta(0.0) > 0))
    throw std::invalid_argument("synthetic rate law: zeta(v = 0) = " + std::to_string(zeta(0.0)) +
                                " <= 0; lower rate_sensitivity (linear form: beta < 1)");
}

double SyntheticRateLaw::zeta(double v, double* dz) const {
  const double z0 = p_.ds_ratio, b = p_.rate_sensitivity, vr = p_.reference_speed_m_s;
  if (p_.form == RateForm::Linear) {
    if (dz) *dz = z0 * b / vr;
    return z0 * (1 + b * (v / vr - 1));
  }
  const double vc = p_.saturation_speed_m_s, e = std::exp(-(v - vr) / vc);
  if (dz) *dz = z0 * b / vr * e;
  return z0 * (1 + b * (vc / vr) * (1 - e));
}

CutterForces SyntheticRateLaw::at(double v, double d, double w, bool) const {
  if (!(v >= 0) || !std::isfinite(v))
    throw MapRangeError("synthetic rate law: cutting speed " + std::to_string(v) + " m/s must be >= 0", "speed_m_s", v, 0,
                        INFINITY);
  if (!(w >= 0)) throw MapRangeError("synthetic rate law: wear flat must be >= 0", "wear_m", w, 0, INFINITY);
  CutterForces F;
  // φ(d; n) = d_ref (d/d_ref)^n and its derivative (d ≤ 0: no cut).
  auto phi = [&](double n, double* dphi) {
    if (!(d > 0)) {
      *dphi = 0;
      return 0.0;
    }
    if (n == 1.0) {
      *dphi = 1.0;
      return d;
    }
    const double dr = p_.reference_doc_m, q = std::pow(d / dr, n - 1);
    *dphi = n * q;
    return d * q;
  };
  double dpt = 0, dpn = 0;
  const double pt = phi(p_.doc_exponent, &dpt), pn = phi(p_.normal_doc_exponent, &dpn);
  double dz = 0;
  const double z = zeta(v, &dz), eps = p_.specific_energy_Pa;
  const double wf = p_.contact_strength_Pa * w;
  F.ft_N_m = eps * pt + p_.friction * wf;
  F.fn_N_m = z * eps * pn + wf;
  F.dft_dv = 0;
  F.dft_dd = eps * dpt;
  F.dfn_dv = dz * eps * pn;
  F.dfn_dd = z * eps * dpn;
  return F;
}

std::string SyntheticRateLaw::describe() const {
  char b[512];
  std::snprintf(b, sizeof b,
                "synthetic rate law (%s): eps = %.6g Pa, zeta0 = %.6g, beta = %.6g, v_ref = %.6g m/s, v_c = %.6g m/s, "
                "n = %.6g, n_n = %.6g, d_ref = %.6g m, sigma = %.6g Pa, mu = %.6g, noise = %.6g",
                p_.form == RateForm::Linear ? "linear" : "saturating", p_.specific_energy_Pa, p_.ds_ratio,
                p_.rate_sensitivity, p_.reference_speed_m_s, p_.saturation_speed_m_s, p_.doc_exponent,
                p_.normal_doc_exponent, p_.reference_doc_m, p_.contact_strength_Pa, p_.friction, p_.noise_rel);
  return b;
}

namespace {
// Two standard normal numbers from a 64-bit seed (splitmix64 stream + Box–Muller).
void normals(std::uint64_t s, double& z1, double& z2) {
  auto next = [&s]() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) * (1.0 / 9007199254740992.0);  // (0, 1)
  };
  const double u1 = next(), u2 = next();
  const double r = std::sqrt(-2 * std::log(u1));
  z1 = r * std::cos(2 * M_PI * u2);
  z2 = r * std::sin(2 * M_PI * u2);
}
}  // namespace

PointResult SyntheticRateLaw::run(const SweepPoint& p) const {
  const auto t0 = std::chrono::steady_clock::now();
  const CutterForces F = at(p.speed_m_s, p.doc_m, p.wear_m);
  PointResult r;
  r.ft_N_m = F.ft_N_m;
  r.fn_N_m = F.fn_N_m;
  if (p_.noise_rel > 0) {
    double z1, z2;
    normals(p.seed, z1, z2);
    r.ft_se_N_m = p_.noise_rel * std::abs(F.ft_N_m);
    r.fn_se_N_m = p_.noise_rel * std::abs(F.fn_N_m);
    r.ft_N_m += r.ft_se_N_m * z1;
    r.fn_N_m += r.fn_se_N_m * z2;
  }
  if (p_.point_cost_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(p_.point_cost_s));
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (r.wall_s <= 0) r.wall_s = 1e-9;
  return r;
}

PointRunner SyntheticRateLaw::runner() const {
  const SyntheticRateLaw self = *this;
  return [self](const SweepPoint& p) { return self.run(p); };
}

}  // namespace drillsim::coupling
