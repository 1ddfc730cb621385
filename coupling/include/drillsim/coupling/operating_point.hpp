#pragma once
// Operating points of a bit law: the depth of cut that carries a target WOB at a bit speed,
// and the torque characteristic T(Ω) at constant WOB or constant rate of penetration with its
// slope. Works with any ds::BitRockLaw; for the map law the bracket is the map's depth range.
//
//   constant WOB:  W(Ω, d) = W*  →  d(Ω);  dd/dΩ = −(∂W/∂Ω)/(∂W/∂d)  (implicit function)
//                  dT/dΩ|_W = ∂T/∂Ω + (∂T/∂d) dd/dΩ
//   constant ROP:  d = 2π V/Ω  →  dT/dΩ|_V = ∂T/∂Ω − (∂T/∂d) d/Ω
#include "drillsim/coupling/force_map.hpp"
#include "drillsim/drillstring/bit_rock.hpp"

#include <stdexcept>
#include <string>

namespace drillsim::coupling {

class MapBitLaw;

/// The target cannot be reached inside the law's range. A std::invalid_argument so that the
/// app reports it as bad input when it shows up while validating a case.
class OperatingPointError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct OperatingPoint {
  double omega_rad_s = 0, wob_N = 0, doc_m = 0, tob_N_m = 0, rop_m_s = 0;
  double slope = 0;      ///< dTOB/dΩ along the curve (constant WOB or constant ROP) [N·m·s/rad]
  double dd_domega = 0;  ///< d(doc)/dΩ along the curve [m·s/rad]
  double dW_domega = 0;  ///< dWOB/dΩ along the curve (0 at constant WOB) [N·s/rad]
  ds::BitLoad load;      ///< the law's partial derivatives at the point
  int iterations = 0;    ///< root-finder iterations (constant WOB)
};

struct WobSolveOptions {
  double rtol = 1e-12;  ///< on WOB
  int max_iter = 200;
};

/// d with W(Ω, d) = wob, d in [doc.lo, doc.hi] (an infinite end is bracketed by doubling, to ±10 m/rev).
/// wob ≤ 0: off bottom (d = 0, no load). Throws OperatingPointError when wob lies outside
/// [W(lo), W(hi)], naming the target, the speed, the depth range and the WOB range.
OperatingPoint solve_at_wob(const ds::BitRockLaw& law, double omega_rad_s, double wob_N, Range doc,
                            const WobSolveOptions& opt = {});
/// The map law with its own depth range.
OperatingPoint solve_at_wob(const MapBitLaw& law, double omega_rad_s, double wob_N, const WobSolveOptions& opt = {});

/// Constant rate of penetration V > 0 at Ω ≠ 0: d = 2π V/|Ω|.
OperatingPoint at_rop(const ds::BitRockLaw& law, double omega_rad_s, double rop_m_s);

/// Detournay–Defourny (1992) diagram coordinates of a bit state: specific energy
/// E = 2 TOB/(a² d) and drilling strength S = WOB/(a d) [Pa], d per revolution, a bit radius.
struct EsPoint {
  double E_Pa = 0, S_Pa = 0;
};
EsPoint es_point(double tob_N_m, double wob_N, double radius_m, double doc_m);

}  // namespace drillsim::coupling
