#pragma once
// The bit–rock law built from single-cutter forces (a force map) and a bit design:
//   TOB = sgn(Ω) Σ_j r_j w_j Ft(v_j, d_j, ℓ_j),   WOB = Σ_j w_j Fn(v_j, d_j, ℓ_j),
//   v_j = |Ω| r_j,  d_j = s_j d   (assumptions: bit_design.hpp)
// with the four derivatives by the chain rule (∂v_j/∂Ω = r_j sgn Ω, ∂d_j/∂d = s_j).
//
// Sign symmetry: the rock resists whichever way the bit turns, so TOB(−Ω) = −TOB(Ω) and
// WOB(−Ω) = WOB(Ω). With regularisation Ω_ε > 0 (as in drillstring's CuttingFrictionLaw) the
// sign is tanh(Ω/Ω_ε) and |Ω| is √(Ω² + Ω_ε²), which keeps the law C¹ through Ω = 0; Ω_ε = 0
// gives the exact sign (event-driven stick). Near Ω = 0 the cutter speeds fall below the map's
// lowest speed: the map's low-speed extrapolation (clamp or linear) decides, or an error.
// Static torque (the torque the rock holds at rest, for stick): Σ r_j w_j Ft(v_s, d_j) at
// v_s = 0 when the low-speed extrapolation reaches it, else at the map's lowest speed.
// Off bottom (d ≤ 0) the law carries no load.
#include "drillsim/coupling/bit_design.hpp"
#include "drillsim/coupling/force_map.hpp"
#include "drillsim/drillstring/bit_rock.hpp"

#include <memory>
#include <string>
#include <vector>

namespace drillsim::coupling {

struct MapLawOptions {
  double regularisation_rad_s = 0.01;  ///< Ω_ε; 0 = exact sign
};

/// Shares of the bit's load carried by cutters whose (speed, depth, wear) lies outside the
/// force model's data, where its values are extrapolated (or clamped): fractions of Σ r w |Ft|
/// (torque) and Σ w |Fn| (WOB). A cutter outside on several axes counts once in the totals and
/// under each reason.
struct MapCoverage {
  double tob_outside = 0, wob_outside = 0;
  double tob_speed_low = 0, tob_speed_high = 0, tob_doc_low = 0, tob_doc_high = 0, tob_wear = 0;
};

/// The load with the map's standard errors summed at a fixed depth (Σ r w SE(Ft), Σ w SE(Fn)):
/// the fully correlated bound at that depth. At constant WOB the depth moves with an Fn error
/// too; the errors of an operating point are in uncertainty.hpp.
struct BitLoadDetail {
  ds::BitLoad load;
  double tob_se_N_m = 0, wob_se_N = 0;
  MapCoverage coverage;
};

class MapBitLaw : public ds::BitRockLaw {
 public:
  /// Validates the design; throws BitDesignError, or std::invalid_argument when a cutter's wear
  /// flat differs from the wear of a map without wear axis.
  MapBitLaw(std::shared_ptr<const CutterForceModel> forces, BitDesign bit, MapLawOptions opt = {},
            std::string name = "map");

  ds::BitLoad evaluate(double omega_rad_s, double doc_m) const override;
  double static_torque_N_m(double doc_m) const override;
  std::string name() const override { return name_; }

  BitLoadDetail evaluate_detail(double omega_rad_s, double doc_m) const;
  /// Depth of cut per revolution for which every cutter stays in the force model's depth range
  /// (lo may be 0; hi may be +inf with extrapolation).
  Range doc_range() const;
  /// Bit speeds [rad/s] for which every cutter stays in the speed range (|Ω|).
  Range omega_range() const;
  /// Constant-WOB depth solved within doc_range() (bracketed Newton; throws
  /// OperatingPointError when wob is out of reach). Same signature as BitRockLaw's: if that
  /// becomes virtual, this overrides it and the drill-string model brackets inside the map.
  double doc_for_wob(double omega_rad_s, double wob_N) const override;

  const BitDesign& bit() const { return bit_; }
  const CutterForceModel& forces() const { return *forces_; }
  const MapLawOptions& options() const { return opt_; }

  /// Cutters with the same (r, s, ℓ) are evaluated once with their widths summed.
  struct Group {
    double radius_m, share, wear_m, width_m;
    std::vector<int> cutters;  ///< 0-based indices into bit().cutters
  };
  const std::vector<Group>& groups() const { return groups_; }

 private:
  BitLoadDetail eval(double omega, double doc, bool want_se) const;
  std::shared_ptr<const CutterForceModel> forces_;
  BitDesign bit_;
  MapLawOptions opt_;
  std::string name_;
  std::vector<Group> groups_;
};

/// Geometry the map was made for against the bit's cutters: one line per mismatch (back rake
/// beyond 0.5°, chamfer beyond 0.01 mm); nothing when the map does not state its geometry.
std::vector<std::string> geometry_mismatches(const BitDesign& bit, const Provenance& map);

}  // namespace drillsim::coupling
