#pragma once
// A synthetic single-cutter rate law with exactly known forces: the `analytic` point runner of
// the force_map sweep and the reference of the map-resolution study.
//
// Per unit length of cutting edge (Detournay & Defourny 1992 at the cutter scale, with the
// seed paper's finding that the drilling strength rises with speed while the specific energy
// stays constant, its Fig. 4):
//   Ft = ε φ(d; n) + μ σ ℓ,    Fn = ζ(v) ε φ(d; n_n) + σ ℓ,    φ(d; n) = d_ref (d/d_ref)^n
// ε intrinsic specific energy, ζ(v) drilling-strength ratio, σ wear-flat contact stress,
// ℓ wear-flat length, μ wear-flat friction; n = n_n = 1 is the classical proportional cut
// (n < 1: a size effect; n_n ≠ n: an aggressiveness Ft/Fn that changes with depth, which
// makes the forces non-separable in (v, d) — needed to see depth-axis errors in the
// resolution study). The rate laws, both with ζ(v_ref) = ζ₀ and ζ'(v_ref) = ζ₀β/v_ref:
//   linear:     ζ(v) = ζ₀ [1 + β (v/v_ref − 1)]
//   saturating: ζ(v) = ζ₀ [1 + β (v_c/v_ref)(1 − exp(−(v − v_ref)/v_c))]
// A bit of cutters tiling its radius a (each radius cut once per revolution in total, e.g. d/N
// on each of N blades at the same radii) with the linear law and v_ref = Ω_ref a/2 has exactly
// the bit-level law of drillstring's CuttingFrictionLaw: W_c = ζ(Ω) ε a d, T_c = ½ ε a² d,
// ζ(Ω) = ζ₀[1 + β(Ω/Ω_ref − 1)].
//
// As a point runner it may add seeded pseudo-noise (relative standard deviation noise_rel,
// reported as the standard error) to stand in for the scatter of DEM points in the sweep tests;
// the noise depends only on the point's seed.
#include "drillsim/coupling/force_map.hpp"
#include "drillsim/coupling/sweep.hpp"

namespace drillsim::coupling {

enum class RateForm { Linear, Saturating };

struct SyntheticRateParams {
  double specific_energy_Pa = 100e6;   ///< ε
  double ds_ratio = 0.8;               ///< ζ₀ = ζ(v_ref)
  double rate_sensitivity = 0.5;       ///< β
  double reference_speed_m_s = 0.3393; ///< v_ref (60 rpm at half an 8.5-in bit's radius)
  RateForm form = RateForm::Linear;
  double saturation_speed_m_s = 0.5;   ///< v_c (saturating)
  double doc_exponent = 1.0;           ///< n (Ft)
  double normal_doc_exponent = -1.0;   ///< n_n (Fn); < 0: the same as n
  double reference_doc_m = 1e-3;       ///< d_ref (only matters for n ≠ 1)
  double contact_strength_Pa = 60e6;   ///< σ
  double friction = 0.6;               ///< μ
  double noise_rel = 0.0;              ///< runner only: relative pseudo-noise and standard error
  double point_cost_s = 0.0;           ///< runner only: sleep per point (to exercise long sweeps)
};

class SyntheticRateLaw : public CutterForceModel {
 public:
  /// Throws std::invalid_argument unless ε, ζ₀, v_ref, v_c, d_ref > 0, n, n_n ∈ (0, 2], σ, μ ≥ 0,
  /// noise ≥ 0, and ζ(v) > 0 for all v ≥ 0.
  explicit SyntheticRateLaw(const SyntheticRateParams& p);
  CutterForces at(double v_m_s, double doc_m, double wear_m, bool with_se = true) const override;
  std::string describe() const override;
  /// ζ(v) and dζ/dv.
  double zeta(double v_m_s, double* dzeta = nullptr) const;
  /// The point runner: exact forces (+ seeded noise), cost measured.
  PointResult run(const SweepPoint& p) const;
  PointRunner runner() const;
  const SyntheticRateParams& params() const { return p_; }

 private:
  SyntheticRateParams p_;
};

}  // namespace drillsim::coupling
