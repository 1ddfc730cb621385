#pragma once
// Bit–rock interaction laws: (Ω_bit, depth of cut per revolution d) → (TOB, WOB) with their
// first derivatives. The drill-string model calls them through BitRockLaw only; the map-based
// law of coupling/ plugs in the same way.
#include "drillsim/drillstring/error.hpp"

#include <memory>
#include <string>

namespace drillsim::ds {

struct BitLoad {
  double tob_N_m = 0.0;   ///< torque on bit, resisting rotation (positive for Ω > 0)
  double wob_N = 0.0;     ///< weight on bit (rock reaction, positive upward on the bit)
  double dT_domega = 0.0; ///< ∂TOB/∂Ω [N·m·s/rad]
  double dT_ddoc = 0.0;   ///< ∂TOB/∂d [N·m/m]
  double dW_domega = 0.0; ///< ∂WOB/∂Ω [N·s/rad]
  double dW_ddoc = 0.0;   ///< ∂WOB/∂d [N/m]
};

class BitRockLaw {
 public:
  virtual ~BitRockLaw() = default;
  /// omega_rad_s: bit angular speed; doc_m: depth of cut per revolution (may be ≤ 0: off
  /// bottom, the law returns no load). Torque direction follows the sign of Ω (regularised).
  virtual BitLoad evaluate(double omega_rad_s, double doc_m) const = 0;
  /// Torque the bit can hold at rest before it slips (event-driven stick), at depth d.
  virtual double static_torque_N_m(double doc_m) const = 0;
  virtual std::string name() const = 0;

  /// Depth of cut per revolution at which WOB(Ω, d) = wob (constant-WOB operation); 0 when the
  /// bit carries wob on its wear flats alone. Monotone root find (bracketing Newton). Virtual so
  /// that a law with a bounded depth range (a force map) can bracket inside it.
  virtual double doc_for_wob(double omega_rad_s, double wob_N) const;

  /// TOB and dTOB/dΩ at constant WOB: the torque characteristic T(Ω) that drives HFTO.
  struct AtWob {
    double doc_m, tob_N_m, dT_domega;
  };
  AtWob at_wob(double omega_rad_s, double wob_N) const;

  /// The law while the bit slides in a fixed direction (±1), for event-driven stick: the torque
  /// keeps the sign of the sliding direction and Ω enters through |Ω| reflected onto that side,
  /// so the right-hand side stays continuous when Newton iterates try Ω slightly past zero
  /// (the direction changes only at a root of Ω, in the event handler).
  BitLoad evaluate_sliding(double omega_rad_s, double doc_m, int direction) const;
  AtWob at_wob_sliding(double omega_rad_s, double wob_N, int direction) const;
};

/// Detournay & Defourny (1992) / Detournay, Richard & Shepherd (2008) bit law:
///   cutting  W_c = ζ ε a d,  T_c = ½ ε a² d
///   friction W_f = σ a ℓ,    T_f = ½ μ γ a W_f  (mobilised as the bit cuts)
/// with ε the intrinsic specific energy, ζ = DS/ε the drilling-strength ratio, σ the contact
/// strength, ℓ the wear-flat length, μ the friction coefficient and γ the bit-geometry factor.
/// Rate dependence (the single-cutter finding of the seed paper, Fig. 4: drilling strength rises
/// with cutting speed, specific energy stays constant):
///   ζ(Ω) = ζ_ref [1 + β (|Ω|/Ω_ref − 1)],  0 ≤ β < 1,
/// so that at constant WOB the torque T = a W_c / (2ζ(Ω)) + T_f falls with RPM. β = 0 is the
/// classic rate-independent law.
struct CuttingFrictionParams {
  double radius_m = 0.108;
  double specific_energy_Pa = 100e6;   ///< ε
  double ds_ratio = 0.8;               ///< ζ at the reference speed
  double contact_strength_Pa = 60e6;   ///< σ
  double wear_flat_m = 0.0;            ///< ℓ (0 = sharp bit)
  double friction = 0.6;               ///< μ
  double gamma = 1.0;                  ///< γ
  double rate_sensitivity = 0.0;       ///< β
  double reference_rpm = 60.0;         ///< Ω_ref in rev/min
  double regularisation_rad_s = 0.01;  ///< torque sign ~ tanh(Ω/Ω_ε); 0 = exact sign
  double mobilisation_doc_m = 1e-4;    ///< depth per rev over which d→0 loads ramp in smoothly
  /// The case-facing table (docs/DESIGN.md §7; radius_m is the bit's and not in it); the
  /// law's constructor checks its ranges.
  static const params::Descriptor<CuttingFrictionParams>& descriptor();
};

class CuttingFrictionLaw : public BitRockLaw {
 public:
  explicit CuttingFrictionLaw(const CuttingFrictionParams& p, std::string name = "detournay");
  BitLoad evaluate(double omega_rad_s, double doc_m) const override;
  double static_torque_N_m(double doc_m) const override;
  std::string name() const override { return name_; }
  const CuttingFrictionParams& params() const { return p_; }
  /// ζ(Ω) and dζ/dΩ.
  double zeta(double omega_rad_s, double* dzeta = nullptr) const;

 private:
  CuttingFrictionParams p_;
  std::string name_;
};

/// Smooth helpers shared by the model (C¹, documented at definition).
double smooth_ramp(double x, double width, double* dfdx = nullptr);  ///< ≈ max(x, 0)
double smooth_sign(double x, double width, double* dfdx = nullptr);  ///< tanh(x/width)

}  // namespace drillsim::ds
