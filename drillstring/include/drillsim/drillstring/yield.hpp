#pragma once
// Torsional yield of the string's sections: the steady torque at an operating point and the
// largest element torque during a time run, each over the section's torsional yield torque
// (Section::torsional_yield_torque_N_m, von Mises shear yield at the outer fibre).
#include "drillsim/drillstring/system.hpp"

#include <vector>

namespace drillsim::ds {

struct YieldRatio {
  double ratio = 0.0;  ///< torque over the yield torque of the worst section (> 1: above yield)
  int section = -1;    ///< index into StringParams::sections of that section (-1: none)
};

/// Steady drilling: the torque at a section's top is |TOB| plus the viscous drag
/// c_visc |Ω| over the string length below it; the worst section's ratio to its yield torque.
YieldRatio steady_yield_ratio(const DrillStringSystem& sys, double tob_N_m);

/// The largest element torque k_e |θ_{e+1} − θ_e| over its section's yield torque seen in the
/// states sampled so far (a prescribed top node has θ = 0).
class TorsionalYieldMonitor {
 public:
  explicit TorsionalYieldMonitor(const DrillStringSystem& sys);
  void sample(const Eigen::VectorXd& y);
  double peak_ratio() const { return peak_; }
  int peak_element() const { return element_; }  ///< -1 until a positive ratio was seen
  int peak_section() const;                       ///< section of peak_element (-1: none)

 private:
  const DrillStringSystem& sys_;
  std::vector<double> k_, yield_;
  double peak_ = 0.0;
  int element_ = -1;
};

}  // namespace drillsim::ds
