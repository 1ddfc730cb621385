#pragma once
// PDC bit design: the cutter layout that scales single-cutter forces per unit length to the
// bit's torque and weight (docs/DESIGN.md §4).
//
// Assumptions (stated because the bit law depends on them):
//  - Cutter faces lie in planes through the bit axis, on a flat bottom profile: the cutting
//    speed of cutter j is v_j = Ω r_j, its tangential force resists rotation with lever arm
//    r_j, and its normal force is axial (profile and side-rake angles are not modelled).
//  - Engagement width w_j [m] is the radial extent of the cutter's groove: the length by which
//    the DEM's per-unit-length forces are multiplied.
//  - Depth of cut per cutter: d_j = s_j d with d the bit's depth of cut per revolution and
//    s_j = 1/N_blades by default: the N blades are evenly spaced and every radial track a cutter
//    cuts is cut by one cutter on each blade (a redundant layout), so each pass removes the
//    rock the bit advanced in 1/N of a revolution. For a single-set layout (each track cut by
//    one cutter per revolution) give doc_share = 1 (in general 1/cutters on that track).
#include <stdexcept>
#include <string>
#include <vector>

namespace drillsim::coupling {

struct Cutter {
  double radius_m = 0;          ///< radial position of the cutter centre
  int blade = 0;                ///< 0-based blade index
  double back_rake_deg = 20.0;
  double chamfer_m = 0.406e-3;  ///< 45° chamfer width (0 = sharp)
  double wear_flat_m = 0.0;     ///< wear-flat length ℓ (0 = new)
  double width_m = 0.0;         ///< engagement width w
  double doc_share = 0.0;       ///< s_j; 0 = 1/blades
};

struct BitDesign {
  std::string name;
  double radius_m = 0.10795;  ///< 8.5 in / 2
  int blades = 5;
  std::vector<Cutter> cutters;
  double share(const Cutter& c) const { return c.doc_share > 0 ? c.doc_share : 1.0 / blades; }
  /// Σ w_j s_j / a: 1 when the cutters cut every radius exactly once per revolution in total.
  double coverage() const;
};

class BitDesignError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Throws BitDesignError naming the cutter (1-based, with its blade and radius) for: bit radius
/// or blade count ≤ 0, no cutters, a negative or non-finite radius, a radius beyond the bit's,
/// zero or negative width, a blade index outside [0, blades), back rake outside [0, 90),
/// negative chamfer or wear flat, doc_share outside [0, 1], and two cutters on the same blade
/// whose grooves overlap (|r_i − r_k| < (w_i + w_k)/2, 1 nm tolerance).
void validate(const BitDesign& b);

}  // namespace drillsim::coupling
