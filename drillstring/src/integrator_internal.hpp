#pragma once
// Private to drillsim_drillstring: backend factories behind make_integrator().
#include "drillsim/drillstring/ode.hpp"

#include <memory>
#include <utility>

namespace drillsim::ds::detail {

/// Throws std::invalid_argument when (sys, opt, t0, y0) is not a valid problem (sizes, signs, finiteness).
void validate_problem(const OdeSystem& sys, const IntegratorOptions& opt, double t0,
                      const Eigen::VectorXd& y0);

/// Half-bandwidths {mu, ml} clamped to [0, n-1], or {-1,-1} when the system declares none.
std::pair<int, int> effective_bandwidth(const OdeSystem& sys);

/// Preconditions checked by validate_problem().
std::unique_ptr<Integrator> make_cvode_integrator(const OdeSystem& sys, const IntegratorOptions& opt,
                                                  double t0, const Eigen::VectorXd& y0);
std::unique_ptr<Integrator> make_dopri_integrator(const OdeSystem& sys, const IntegratorOptions& opt,
                                                  double t0, const Eigen::VectorXd& y0);

}  // namespace drillsim::ds::detail
