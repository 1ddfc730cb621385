#include "integrator_internal.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace drillsim::ds {

namespace detail {

namespace {
[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("make_integrator: " + what);
}
}  // namespace

void validate_problem(const OdeSystem& sys, const IntegratorOptions& opt, double t0,
                      const Eigen::VectorXd& y0) {
  const int n = sys.size();
  if (n <= 0) fail("system size must be positive (got " + std::to_string(n) + ")");
  if (y0.size() != n) {
    fail("initial state has size " + std::to_string(y0.size()) + ", system size is " +
         std::to_string(n));
  }
  if (!std::isfinite(t0)) fail("initial time is not finite");
  if (!y0.allFinite()) fail("initial state contains non-finite values");

  if (opt.atol.size() != 1 && opt.atol.size() != static_cast<std::size_t>(n)) {
    fail("IntegratorOptions::atol has size " + std::to_string(opt.atol.size()) +
         "; expected 1 or the system size " + std::to_string(n));
  }
  for (double a : opt.atol) {
    if (!(std::isfinite(a) && a > 0.0)) fail("IntegratorOptions::atol entries must be finite and > 0");
  }
  if (!(std::isfinite(opt.rtol) && opt.rtol >= 0.0)) {
    fail("IntegratorOptions::rtol must be finite and >= 0");
  }
  if (!(std::isfinite(opt.max_step) && opt.max_step >= 0.0)) {
    fail("IntegratorOptions::max_step must be finite and >= 0 (0 = unlimited)");
  }
  if (!(std::isfinite(opt.initial_step) && opt.initial_step >= 0.0)) {
    fail("IntegratorOptions::initial_step must be finite and >= 0 (0 = automatic)");
  }
  if (opt.max_steps <= 0) fail("IntegratorOptions::max_steps must be > 0");
  if (opt.max_order < 0) fail("IntegratorOptions::max_order must be >= 0 (0 = method default)");
  if (opt.method == Method::BDF && opt.max_order > 5) fail("max_order for BDF must be <= 5");
  if (opt.method == Method::Adams && opt.max_order > 12) fail("max_order for Adams must be <= 12");

  const auto [mu, ml] = sys.bandwidth();
  const bool dense = (mu == -1 && ml == -1);
  if (!dense && (mu < 0 || ml < 0)) {
    fail("OdeSystem::bandwidth() must be {-1,-1} or two non-negative half-bandwidths (got {" +
         std::to_string(mu) + "," + std::to_string(ml) + "})");
  }
  if (opt.method == Method::BDF && opt.linear_solver == LinearSolver::Band && dense) {
    fail("LinearSolver::Band requested but the system declares no bandwidth");
  }
  if (opt.method == Method::BDF && opt.linear_solver == LinearSolver::Schur) {
    if (dense) fail("LinearSolver::Schur requested but the system declares no bandwidth");
    if (!sys.velocity_pairs() || n % 2 != 0)
      fail("LinearSolver::Schur requested but the system's state is not (position, velocity) pairs");
  }
  if (sys.num_events() < 0) fail("OdeSystem::num_events() must be >= 0");
}

std::pair<int, int> effective_bandwidth(const OdeSystem& sys) {
  const auto [mu, ml] = sys.bandwidth();
  if (mu == -1 && ml == -1) return {-1, -1};
  const int nm1 = sys.size() - 1;
  return {std::clamp(mu, 0, nm1), std::clamp(ml, 0, nm1)};
}

}  // namespace detail

std::unique_ptr<Integrator> make_integrator(const OdeSystem& sys, const IntegratorOptions& opt,
                                            double t0, const Eigen::VectorXd& y0) {
  detail::validate_problem(sys, opt, t0, y0);
  switch (opt.method) {
    case Method::BDF:
    case Method::Adams:
      return detail::make_cvode_integrator(sys, opt, t0, y0);
    case Method::DoPri5:
      return detail::make_dopri_integrator(sys, opt, t0, y0);
  }
  throw std::invalid_argument("make_integrator: unknown Method");
}

void accumulate(IntegratorStats& a, const IntegratorStats& b) {
  a.steps += b.steps;
  a.rhs_evals += b.rhs_evals;
  a.jac_evals += b.jac_evals;
  a.linear_setups += b.linear_setups;
  a.nonlinear_iters += b.nonlinear_iters;
  a.nonlinear_conv_fails += b.nonlinear_conv_fails;
  a.error_test_fails += b.error_test_fails;
  a.root_evals += b.root_evals;
  a.roots_found += b.roots_found;
  a.resets += b.resets;
}

std::string to_string(Method m) {
  switch (m) {
    case Method::BDF:
      return "bdf";
    case Method::Adams:
      return "adams";
    case Method::DoPri5:
      return "dopri5";
  }
  return "unknown";
}

}  // namespace drillsim::ds
