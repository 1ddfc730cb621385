#include "drillsim/drillstring/bit_rock.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace drillsim::ds {

// ½(x + √(x² + w²)): C^∞, → 0 for x ≪ −w, → x for x ≫ w; w = 0 gives max(x, 0).
double smooth_ramp(double x, double width, double* dfdx) {
  if (width <= 0) {
    if (dfdx) *dfdx = x > 0 ? 1.0 : 0.0;
    return x > 0 ? x : 0.0;
  }
  const double r = std::sqrt(x * x + width * width);
  if (dfdx) *dfdx = 0.5 * (1.0 + x / r);
  return 0.5 * (x + r);
}

double smooth_sign(double x, double width, double* dfdx) {
  if (width <= 0) {
    if (dfdx) *dfdx = 0.0;
    return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0);
  }
  const double t = std::tanh(x / width);
  if (dfdx) *dfdx = (1.0 - t * t) / width;
  return t;
}

const params::Descriptor<CuttingFrictionParams>& CuttingFrictionParams::descriptor() {
  using P = CuttingFrictionParams;
  static const params::Descriptor<P> d{
      "bit_rock.",
      {params::real<&P::specific_energy_Pa>("specific_energy_Pa", "Pa", 100e6, 0, 1e10, "intrinsic specific energy epsilon",
                                            true),
       params::real<&P::ds_ratio>("ds_ratio", "-", 0.8, 0, 10.0,
                                  "zeta = drilling strength / specific energy at reference speed", true),
       params::real<&P::contact_strength_Pa>("contact_strength_Pa", "Pa", 60e6, 0, 1e10, "wear-flat contact strength sigma"),
       params::real<&P::wear_flat_m>("wear_flat_m", "m", 0.0, 0, 0.05, "wear-flat length l (0 = sharp)"),
       params::real<&P::friction>("friction", "-", 0.6, 0, 2.0, "wear-flat friction coefficient mu"),
       params::real<&P::gamma>("gamma", "-", 1.0, 0, 5.0, "bit geometry factor gamma"),
       params::real<&P::rate_sensitivity>("rate_sensitivity", "-", 0.3, 0, 1.0,
                                          "beta in zeta(W) = zeta_ref [1 + beta (|W|/W_ref - 1)] (rate_dependent)", false,
                                          true),
       params::real<&P::reference_rpm>("reference_rpm", "rev/min", 60.0, 0, 1000.0, "reference speed W_ref", true),
       params::real<&P::regularisation_rad_s>("regularisation_rad_s", "rad/s", 0.01, 0, 10.0,
                                              "torque sign ~ tanh(W/W_eps); 0 = exact"),
       params::real<&P::mobilisation_doc_m>("mobilisation_doc_m", "m", 1e-4, 0, 0.01, "depth per rev over which loads ramp in")}};
  return d;
}

CuttingFrictionLaw::CuttingFrictionLaw(const CuttingFrictionParams& p, std::string name)
    : p_(p), name_(std::move(name)) {
  if (!(p.radius_m > 0) || !(p.specific_energy_Pa > 0) || !(p.ds_ratio > 0))
    throw std::invalid_argument("bit law: radius, specific energy and ζ must be > 0");
  if (!(p.rate_sensitivity >= 0 && p.rate_sensitivity < 1))
    throw std::invalid_argument("bit law: rate sensitivity β must be in [0, 1)");
  if (!(p.reference_rpm > 0)) throw std::invalid_argument("bit law: reference_rpm must be > 0");
  if (p.wear_flat_m < 0 || p.contact_strength_Pa < 0 || p.friction < 0 || p.gamma < 0)
    throw std::invalid_argument("bit law: wear flat, σ, μ, γ must be >= 0");
  check_fields(p, CuttingFrictionParams::descriptor(), CuttingFrictionParams::descriptor().prefix);
}

double CuttingFrictionLaw::zeta(double omega, double* dzeta) const {
  const double w_ref = p_.reference_rpm * 2.0 * M_PI / 60.0;
  // Smooth |Ω| ≈ √(Ω² + Ω_ε²) keeps dζ/dΩ continuous through Ω = 0; relative error Ω_ε²/2Ω²
  // at speed (an offset form √(Ω²+Ω_ε²) − Ω_ε would bias ζ by −βΩ_ε/Ω_ref everywhere).
  const double eps = p_.regularisation_rad_s > 0 ? p_.regularisation_rad_s : 1e-12;
  const double abs_w = std::sqrt(omega * omega + eps * eps);
  const double beta = p_.rate_sensitivity;
  if (dzeta) *dzeta = p_.ds_ratio * beta / w_ref * omega / abs_w;
  return p_.ds_ratio * (1.0 + beta * (abs_w / w_ref - 1.0));
}

BitLoad CuttingFrictionLaw::evaluate(double omega, double doc) const {
  const double a = p_.radius_m, eps = p_.specific_energy_Pa;
  double dramp = 0.0;
  const double dp = smooth_ramp(doc, p_.mobilisation_doc_m, &dramp);
  // Wear-flat contact mobilises over the first mobilisation_doc of penetration.
  const double th = p_.mobilisation_doc_m > 0 ? std::tanh(dp / p_.mobilisation_doc_m) : 1.0;
  const double dmob = p_.mobilisation_doc_m > 0 ? (1 - th * th) / p_.mobilisation_doc_m : 0.0;
  const double wf_star = p_.contact_strength_Pa * a * p_.wear_flat_m;
  double dz = 0.0;
  const double z = zeta(omega, &dz);
  double dsgn = 0.0;
  const double sgn = smooth_sign(omega, p_.regularisation_rad_s, &dsgn);

  const double wc = z * eps * a * dp, tc = 0.5 * eps * a * a * dp;
  const double wf = wf_star * th, tf = 0.5 * p_.friction * p_.gamma * a * wf;
  BitLoad L;
  L.wob_N = wc + wf;
  L.tob_N_m = (tc + tf) * sgn;
  L.dW_domega = dz * eps * a * dp;
  L.dW_ddoc = (z * eps * a + wf_star * dmob) * dramp;
  L.dT_domega = (tc + tf) * dsgn;
  L.dT_ddoc = (0.5 * eps * a * a + 0.5 * p_.friction * p_.gamma * a * wf_star * dmob) * dramp * sgn;
  return L;
}

double CuttingFrictionLaw::static_torque_N_m(double doc) const {
  const BitLoad L = evaluate(1.0, doc);  // magnitude; torque does not depend on Ω beyond sign
  return std::abs(L.tob_N_m) / std::abs(smooth_sign(1.0, p_.regularisation_rad_s));
}

double BitRockLaw::doc_for_wob(double omega, double wob) const {
  if (!(wob > 0)) return 0.0;
  // Bracket: W(d) increases monotonically in d and tends to 0 as d → −∞.
  double hi = 1e-4;
  for (int i = 0; i < 200 && evaluate(omega, hi).wob_N < wob; ++i) hi *= 2;
  double lo = -1e-4;
  for (int i = 0; i < 200 && evaluate(omega, lo).wob_N > wob; ++i) lo *= 2;
  double d = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    const BitLoad L = evaluate(omega, d);
    const double f = L.wob_N - wob;
    if (std::abs(f) <= 1e-13 * wob) return d;
    (f > 0 ? hi : lo) = d;
    double dn = (L.dW_ddoc > 0) ? d - f / L.dW_ddoc : 0.5 * (lo + hi);
    if (!(dn > lo && dn < hi)) dn = 0.5 * (lo + hi);  // safeguard: bisect
    if (std::abs(dn - d) <= 1e-15 * std::max(1.0, std::abs(d))) return dn;
    d = dn;
  }
  return d;
}

BitRockLaw::AtWob BitRockLaw::at_wob(double omega, double wob) const {
  if (!(wob > 0)) return {0.0, 0.0, 0.0};  // bit off bottom
  const double d = doc_for_wob(omega, wob);
  const BitLoad L = evaluate(omega, d);
  // Implicit function: dd/dΩ = −(∂W/∂Ω)/(∂W/∂d) at constant W.
  const double dd = L.dW_ddoc > 0 ? -L.dW_domega / L.dW_ddoc : 0.0;
  return {d, L.tob_N_m, L.dT_domega + L.dT_ddoc * dd};
}

namespace {
// Reflect Ω onto the sliding side; at Ω = 0 exactly a tiny speed keeps the exact sign function on
// the sliding side. ds = dΩ'/dΩ.
double reflect(double omega, int direction, double* ds) {
  const double a = std::max(std::abs(omega), 1e-300);
  *ds = (omega * direction >= 0) ? 1.0 : -1.0;
  return direction > 0 ? a : -a;
}
}  // namespace

BitLoad BitRockLaw::evaluate_sliding(double omega, double doc, int direction) const {
  if (direction == 0) return evaluate(omega, doc);
  double ds = 1.0;
  BitLoad L = evaluate(reflect(omega, direction, &ds), doc);
  L.dT_domega *= ds;
  L.dW_domega *= ds;
  return L;
}

BitRockLaw::AtWob BitRockLaw::at_wob_sliding(double omega, double wob, int direction) const {
  if (direction == 0) return at_wob(omega, wob);
  double ds = 1.0;
  AtWob a = at_wob(reflect(omega, direction, &ds), wob);
  a.dT_domega *= ds;
  return a;
}

}  // namespace drillsim::ds
