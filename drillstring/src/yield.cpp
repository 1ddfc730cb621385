#include "drillsim/drillstring/yield.hpp"

#include <cmath>

namespace drillsim::ds {

YieldRatio steady_yield_ratio(const DrillStringSystem& sys, double tob_N_m) {
  const StringParams& p = sys.params();
  const double omega = sys.operating_point().omega_rad_s;
  YieldRatio w;
  double below = 0;  // string length below the current section's top
  for (const Section& s : p.sections) below += s.length_m;
  for (std::size_t i = 0; i < p.sections.size(); ++i) {
    const Section& s = p.sections[i];
    const double T = std::abs(tob_N_m) + p.damping.torsional_viscous_N_m_s * std::abs(omega) * below;
    const double r = T / s.torsional_yield_torque_N_m();
    if (r > w.ratio) w = {r, static_cast<int>(i)};
    below -= s.length_m;
  }
  return w;
}

TorsionalYieldMonitor::TorsionalYieldMonitor(const DrillStringSystem& sys) : sys_(sys) {
  const StringFE& fe = sys.fe();
  for (int e = 0; e + 1 < sys.nodes(); ++e) {
    k_.push_back(-fe.torsion.K.coeff(e, e + 1));
    const int s = fe.section_of_element[static_cast<std::size_t>(e)];
    yield_.push_back(sys.params().sections[static_cast<std::size_t>(s)].torsional_yield_torque_N_m());
  }
}

void TorsionalYieldMonitor::sample(const Eigen::VectorXd& y) {
  for (std::size_t e = 0; e < k_.size(); ++e) {
    const int i0 = sys_.theta_index(static_cast<int>(e)), i1 = sys_.theta_index(static_cast<int>(e) + 1);
    const double twist = (i1 >= 0 ? y[i1] : 0.0) - (i0 >= 0 ? y[i0] : 0.0);
    const double ratio = k_[e] * std::abs(twist) / yield_[e];
    if (ratio > peak_) {
      peak_ = ratio;
      element_ = static_cast<int>(e);
    }
  }
}

int TorsionalYieldMonitor::peak_section() const {
  return element_ < 0 ? -1 : sys_.fe().section_of_element[static_cast<std::size_t>(element_)];
}

}  // namespace drillsim::ds
