#pragma once
// Contact and bond laws of the 2D bonded-particle model, composed by aspect (seed Eq. 2):
//   F_n = F_n^p + F_n^b + F_n^d,  F_t = F_t^p + F_t^b + F_t^d,  M = M^p + M^b.
// Each aspect is a parameter struct (validated once, at set-up) plus a stateless function of
// explicit inputs (overlap, displacement increments, history in) returning force and history
// out. The force kernels in simulation.cpp only call these functions.
//
// Units: SI. The model is 2D with out-of-plane depth t = kDepth_m = 1 m, so forces are N (per
// metre of depth), moments N·m, stiffnesses N/m.
// Sign conventions (pair A–B, normal n from A to B, tangent t = (−n_y, n_x)):
//   overlap δ = R_A + R_B − |x_B − x_A| (> 0 in contact);
//   normal force F_n ≥ 0 is repulsive (compression positive) and acts on B along +n;
//   tangential force F_s acts on B along +t (−F_s t on A);
//   moments act on B (their negative on A).
#include "drillsim/dem/error.hpp"
#include "drillsim/dem/random.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>

namespace drillsim::dem {

// ───────────────────────────── particle portion: normal ─────────────────────────────

/// Linear particle stiffness (docs/DESIGN.md §2): kₙ = E_c·t·2R̄/(R_A+R_B), R̄ = min(R_A,R_B);
/// for equal radii kₙ = E_c·t. Never exceeds E_c·t (used for the critical time step).
inline double contact_normal_stiffness(double modulus_Pa, double ra_m, double rb_m) {
  return modulus_Pa * kDepth_m * 2.0 * std::min(ra_m, rb_m) / (ra_m + rb_m);
}

/// Linear particle portion: normal stiffness from a contact modulus, shear stiffness kₛ = kₙ/κ,
/// Coulomb friction |Fₛ| ≤ μ Fₙᵖ.
struct LinearContactParams {
  double modulus_Pa = 62e9;      ///< E_c (Table 1: E = 62 GPa); > 0
  double stiffness_ratio = 2.5;  ///< κ = kₙ/kₛ (Table 1: 2.5); > 0
  double friction = 0.7;         ///< μ between particles (Table 1: 0.7); ≥ 0
  void validate(const std::string& prefix = "contact.") const;
  /// The case-facing table of the fields (docs/DESIGN.md §7): validate() checks its ranges.
  static const params::Descriptor<LinearContactParams>& descriptor();
};

/// Elastoplastic normal particle portion (seed §3.4.2, Fig. 10–11, Eq. 3–4): a slider with
/// yield overlap δ_p and a hardening spring k_h in series with the elastic spring k_e = kₙ.
/// k_h is given relative to k_e because k_e differs per pair (radius dependence of kₙ).
struct ElastoplasticParams {
  bool enabled = false;
  double yield_overlap_m = 2e-6;  ///< δ_p (seed: 2e-6 m reference value); > 0
  double hardening_ratio = 0.5;   ///< k_h/k_e; 0 ≤ ratio ≤ 1 (δ₀ ≥ 0 needs k_h ≤ k_e)
  void validate(const std::string& prefix = "elastoplastic.") const;
  /// The case-facing table of the fields (docs/DESIGN.md §7): validate() checks its ranges.
  static const params::Descriptor<ElastoplasticParams>& descriptor();
};

struct NormalResult {
  double force;      ///< Fₙᵖ [N], ≥ 0
  double delta_max;  ///< history out: δ_max [m]
};

/// Seed Eq. (3)–(4), exactly as written, with δ_max updated to include the current overlap:
///   δ_max ≤ δ_p:                                   Fₙᵖ = k_e δ
///   δ_max > δ_p, k_e(δ−δ₀) ≥ k_eδ_p + k_h(δ−δ_p):   Fₙᵖ = k_eδ_p + k_h(δ−δ_p)   (hardening)
///   δ_max > δ_p, 0 ≤ k_e(δ−δ₀) < k_eδ_p + k_h(δ−δ_p): Fₙᵖ = k_e(δ−δ₀)           (un/reloading)
///   δ_max > δ_p, k_e(δ−δ₀) < 0:                     Fₙᵖ = 0
///   with δ₀ = (1 − k_h/k_e)(δ_max − δ_p)                                        (Eq. 4).
inline NormalResult elastoplastic_normal(double ke, double kh, double delta_p, double delta,
                                         double delta_max_in) {
  const double dmax = std::max(delta_max_in, delta);
  if (dmax <= delta_p) return {ke * delta, dmax};
  const double d0 = (1.0 - kh / ke) * (dmax - delta_p);
  const double f_unload = ke * (delta - d0);
  const double f_harden = ke * delta_p + kh * (delta - delta_p);
  if (f_unload >= f_harden) return {f_harden, dmax};
  if (f_unload >= 0.0) return {f_unload, dmax};
  return {0.0, dmax};
}

/// Elastic energy recoverable from the elastoplastic normal spring: the unloading branch has
/// slope k_e, so E = F²/(2k_e) (linear: ½kₙδ²).
inline double normal_spring_energy(double ke, double force) { return 0.5 * force * force / ke; }

// ─────────────────────────── particle portion: tangential ───────────────────────────

struct TangentialResult {
  double spring;     ///< history out: tangential spring force [N]
  double damping;    ///< dashpot part [N] (0 while sliding)
  double slip_work;  ///< energy dissipated by Coulomb slip in this increment [J]
  bool sliding;
};

/// Incremental tangential spring with Coulomb limit (Cundall & Strack 1979; PFC linear model):
/// trial Fₛ = Fₛ,prev − kₛ·Δuₛ; if |trial| > μFₙᵖ the spring is set to ±μFₙᵖ (sliding; the
/// dashpot is inactive) and the excess is dissipated: W = μFₙᵖ (|trial| − μFₙᵖ)/kₛ.
inline TangentialResult coulomb_tangential(double ks, double mu, double fn_particle, double fs_prev,
                                           double du_s, double c_s, double v_s) {
  const double trial = fs_prev - ks * du_s;
  const double limit = mu * std::max(fn_particle, 0.0);
  if (std::abs(trial) > limit) {
    const double fs = std::copysign(limit, trial);
    return {fs, 0.0, limit * (std::abs(trial) - limit) / ks, true};
  }
  return {trial, -c_s * v_s, 0.0, false};
}

// ───────────────────────────── particle portion: rolling ────────────────────────────

/// Rolling resistance Mᵖ (seed Eq. 2; the seed cites Tergeist et al. [27]).
///  - Tergeist (the seed's model, as docs/DESIGN.md §2 fixes it): elastic–perfectly-plastic in the
///    relative rotation θ_r = ∫(ω_B − ω_A)dt since the contact formed: Mᵖ = −k_r θ_r elastic
///    up to the initial free-rolling angle α_f, then |Mᵖ| = M̃ (plastic plateau); unloading
///    elastic with k_r = M̃/α_f. α_f is drawn per contact (Table 1: 0.25 ± 0.05°), M̃ is an
///    absolute moment per the 1 m depth (Table 1: 33 N·m; the unit N·m in Table 1 and the
///    unit depth make it a moment per 1 m of disk length, not a coefficient).
///  - Linear (PFC rrlinear, Itasca): k_r = kₛ R_r², |Mᵖ| ≤ μ_r Fₙᵖ R_r with the rolling radius
///    R_r = R_A R_B/(R_A + R_B) (PFC's effective radius).
struct RollingParams {
  enum class Model { None, Tergeist, Linear };
  Model model = Model::None;
  double plastic_moment_N_m = 33.0;  ///< M̃ (Tergeist; Table 1: 33 N·m); > 0
  /// α_f [rad] per contact (Tergeist; Table 1: 0.25 ± 0.05°, taken as normal, cut at ±3 sd).
  Distribution free_rolling_angle_rad =
      Distribution::normal(0.25 * std::numbers::pi / 180.0, 0.05 * std::numbers::pi / 180.0);
  double rolling_friction = 0.1;  ///< μ_r (Linear); ≥ 0
  void validate(const std::string& prefix = "rolling.") const;
  /// The case-facing table of the fields (docs/DESIGN.md §7): validate() checks its ranges.
  static const params::Descriptor<RollingParams>& descriptor();
};

struct RollingResult {
  double moment;        ///< history out: Mᵖ on B [N·m] (−Mᵖ on A)
  double plastic_work;  ///< energy dissipated by plastic rolling in this increment [J]
  bool plastic;
};

/// Elastic–perfectly-plastic rolling spring: trial M = M_prev − k_r Δθ_r, |M| ≤ limit.
inline RollingResult elastoplastic_rolling(double kr, double limit, double m_prev, double dtheta_r) {
  const double trial = m_prev - kr * dtheta_r;
  if (std::abs(trial) > limit) {
    const double m = std::copysign(limit, trial);
    return {m, limit * (std::abs(trial) - limit) / kr, true};
  }
  return {trial, 0.0, false};
}

// ─────────────────────────────────── damping ────────────────────────────────────────

/// Viscous dashpots by critical-damping ratio, c = 2ζ√(m_eff k) in the normal (k = kₙ) and
/// shear (k = kₛ) directions, and local non-viscous damping F_d = −α|F| sign(v) per component
/// (Cundall; PFC "local damping"), for quasi-static runs.
struct DampingParams {
  double normal_ratio = 0.0;  ///< ζₙ; 0 ≤ ζ < 1
  double shear_ratio = 0.0;   ///< ζₛ; 0 ≤ ζ < 1
  double local_alpha = 0.0;   ///< α; 0 ≤ α < 1
  /// Clip the total normal force (spring + dashpot) at 0. Off by default: the restitution
  /// e = exp(−ζπ/√(1−ζ²)) holds exactly only without the clip.
  bool no_tension = false;
  void validate(const std::string& prefix = "damping.") const;
  /// The case-facing table of the fields (docs/DESIGN.md §7): validate() checks its ranges.
  static const params::Descriptor<DampingParams>& descriptor();
};

inline double dashpot_coefficient(double zeta, double m_eff, double k) { return 2.0 * zeta * std::sqrt(m_eff * k); }

inline double local_damping_force(double alpha, double force, double velocity) {
  return velocity > 0.0 ? -alpha * std::abs(force) : (velocity < 0.0 ? alpha * std::abs(force) : 0.0);
}

/// Coefficient of restitution of a linear spring–dashpot impact: e = exp(−ζπ/√(1−ζ²)).
inline double restitution_from_damping_ratio(double zeta) {
  return std::exp(-zeta * std::numbers::pi / std::sqrt(1.0 - zeta * zeta));
}
/// Inverse: ζ = −ln e / √(π² + ln² e).
inline double damping_ratio_from_restitution(double e) {
  const double l = std::log(e);
  return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
}

// ───────────────────────────────── parallel bond ────────────────────────────────────

/// Potyondy & Cundall (2004) parallel bond, 2D (docs/DESIGN.md §2).
struct BondParams {
  bool enabled = false;
  double modulus_Pa = 62e9;        ///< Ē: k̄ₙ = Ē/(R_A+R_B) [Pa/m]; > 0
  double stiffness_ratio = 2.5;    ///< κ̄ = k̄ₙ/k̄ₛ; > 0
  double radius_multiplier = 1.0;  ///< λ: R̄_b = λ min(R_A,R_B); > 0
  /// σ_c [Pa] per bond (Table 1: 125 ± 25 MPa, taken as normal, cut at ±3 sd and > 0).
  Distribution tensile_strength_Pa = Distribution::normal(125e6, 25e6);
  Distribution shear_strength_Pa = Distribution::normal(125e6, 25e6);  ///< τ_c [Pa] per bond
  /// Bonds are installed between pairs whose gap is below this fraction of min(R_A,R_B).
  double install_gap_ratio = 0.01;
  void validate(const std::string& prefix = "bond.") const;
  /// The case-facing table of the fields (docs/DESIGN.md §7): validate() checks its ranges.
  static const params::Descriptor<BondParams>& descriptor();
};

/// Derived constants of one bond, fixed at installation.
struct BondGeometry {
  double radius_m;       ///< R̄_b = λ min(R_A,R_B)
  double area_m2;        ///< Ā = 2R̄_b t
  double inertia_m4;     ///< Ī = (2/3) R̄_b³ t
  double kn_area_N_m;    ///< k̄ₙĀ (normal stiffness)
  double ks_area_N_m;    ///< k̄ₛĀ (shear stiffness)
  double kn_inertia_Nm;  ///< k̄ₙĪ (bending stiffness) [N·m/rad]
  double inv_area_m2;    ///< 1/Ā (the stress kernel multiplies instead of dividing)
  double radius_over_inertia_m3;  ///< R̄_b/Ī
};
BondGeometry bond_geometry(const BondParams& p, double ra_m, double rb_m);

/// Bond forces, compression positive: F̄ₙ pushes B along +n, F̄ₛ acts on B along +t, M̄ on B.
struct BondState {
  double fn_N = 0.0;
  double fs_N = 0.0;
  double m_Nm = 0.0;
};

/// P&C (2004) incremental update: ΔF̄ₙ = k̄ₙĀΔuₙ, ΔF̄ₛ = −k̄ₛĀΔuₛ, ΔM̄ = −k̄ₙĪΔθ, with
/// Δuₙ the overlap increment (approach positive), Δuₛ the tangential displacement increment of
/// B relative to A along t, Δθ = (ω_B − ω_A)Δt.
inline BondState bond_update(const BondGeometry& g, const BondState& s, double du_n, double du_s,
                             double dtheta) {
  return {s.fn_N + g.kn_area_N_m * du_n, s.fs_N - g.ks_area_N_m * du_s, s.m_Nm - g.kn_inertia_Nm * dtheta};
}

struct BondStress {
  double sigma_Pa;  ///< σ̄ = −F̄ₙ/Ā + |M̄|R̄_b/Ī, tension positive (F̄ₙ is compression positive)
  double tau_Pa;    ///< τ̄ = |F̄ₛ|/Ā
};
/// Peak bond stresses (P&C 2004 Eq. 11–12 in 2D). The sign of F̄ₙ matters: a compressed bond
/// needs a larger moment to fail in tension (not |F̄ₙ|, a known bug of two open codes).
inline BondStress bond_stress(const BondGeometry& g, const BondState& s) {
  return {-s.fn_N * g.inv_area_m2 + std::abs(s.m_Nm) * g.radius_over_inertia_m3, std::abs(s.fs_N) * g.inv_area_m2};
}

enum class BreakMode { Tension, Shear };
/// Failure test σ̄ ≥ σ_c or τ̄ ≥ τ_c; when both hold, the larger of σ̄/σ_c and τ̄/τ_c names the mode.
/// Strengths are positive (validated), so the test compares without dividing.
inline std::optional<BreakMode> bond_failure(const BondStress& st, double sigma_c_Pa, double tau_c_Pa) {
  if (st.sigma_Pa < sigma_c_Pa && st.tau_Pa < tau_c_Pa) return std::nullopt;
  return st.sigma_Pa / sigma_c_Pa >= st.tau_Pa / tau_c_Pa ? BreakMode::Tension : BreakMode::Shear;
}

/// Elastic energy of a bond: F̄ₙ²/(2k̄ₙĀ) + F̄ₛ²/(2k̄ₛĀ) + M̄²/(2k̄ₙĪ).
inline double bond_energy(const BondGeometry& g, const BondState& s) {
  return 0.5 * (s.fn_N * s.fn_N / g.kn_area_N_m + s.fs_N * s.fs_N / g.ks_area_N_m + s.m_Nm * s.m_Nm / g.kn_inertia_Nm);
}

// ──────────────────────────────── rate dependency ───────────────────────────────────

/// Rate dependency driven by the macroscopic speed v chosen by the scene (seed §3.4):
///  Strategy C: σ_c(v) = σ_c · [1 + c_σ (v − v_ref)] (all bond tensile strengths scaled);
///  Strategy D: δ_p(v) = δ_p,ref + c_δ (v − v_ref).
/// Both slopes 0 (default) is the rate-independent model.
struct RateDependency {
  double reference_speed_m_s = 1.0;          ///< v_ref; > 0
  double tensile_strength_slope_s_m = 0.0;   ///< c_σ [1/(m/s)]
  double yield_overlap_ref_m = 2e-6;         ///< δ_p(v_ref) (seed: 2e-6 m); > 0
  double yield_overlap_slope_s = 0.0;        ///< c_δ [m/(m/s)]
  void validate(const std::string& prefix = "rate.") const;
};

struct RateFactors {
  double tensile_strength_scale;  ///< σ_c(v)/σ_c
  double yield_overlap_m;         ///< δ_p(v)
};
/// Evaluate both strategies at speed v; throws ParameterError when the result is not positive
/// (v outside the linear model's range).
RateFactors rate_factors(const RateDependency& r, double speed_m_s);

// ──────────────────────────────── composition ───────────────────────────────────────

/// Everything that acts between two particles. Disabled aspects cost nothing: the force kernel
/// is a template on the set of enabled aspects, chosen once per step.
struct ContactModel {
  LinearContactParams linear;
  ElastoplasticParams elastoplastic;
  RollingParams rolling;
  DampingParams damping;
  BondParams bond;
  void validate() const;
};

}  // namespace drillsim::dem
