#pragma once
// Evenly spaced axes of the scenes' windows (RPM, WOB, depth of cut).
#include <Eigen/Dense>

namespace drillsim::util {

/// n evenly spaced values from a to b inclusive; n == 1 gives {a}.
inline Eigen::VectorXd linspace(double a, double b, long n) {
  if (n == 1) return Eigen::VectorXd::Constant(1, a);
  return Eigen::VectorXd::LinSpaced(n, a, b);
}

}  // namespace drillsim::util
