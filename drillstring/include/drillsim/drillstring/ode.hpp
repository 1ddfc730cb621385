#pragma once
// Generic ODE interface and the two integrators drillsim offers:
//  - SUNDIALS CVODE 6.4 (BDF with dense or banded Newton, or Adams with fixed-point iteration)
//  - Boost.odeint explicit Dormand–Prince 5(4) with dense output (for cost/accuracy comparison).
// The right-hand side is a pure function of (t, y): discrete modes (e.g. stick/slip) are changed
// by the caller between segments, followed by Integrator::reset().
#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace drillsim::ds {

/// A first-order system y' = f(t, y).
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  virtual int size() const = 0;
  /// ydot = f(t, y); must not keep state between calls.
  virtual void rhs(double t, const double* y, double* ydot) const = 0;
  /// Dense Jacobian J(i,j) = ∂f_i/∂y_j (J is pre-sized n×n and zeroed). Return false when not
  /// provided: CVODE then uses its difference-quotient Jacobian.
  virtual bool jacobian(double /*t*/, const double* /*y*/, Eigen::MatrixXd& /*J*/) const {
    return false;
  }
  /// Jacobian entries (i, j, ∂f_i/∂y_j) without an n×n matrix, for large systems with a band
  /// solver (entries outside the band are ignored; duplicates are summed). Return false when not
  /// provided: the dense jacobian() is used.
  virtual bool sparse_jacobian(double /*t*/, const double* /*y*/,
                               std::vector<Eigen::Triplet<double>>& /*J*/) const {
    return false;
  }
  /// Half-bandwidths {upper, lower} of the Jacobian; {-1,-1} when dense. With the band solver
  /// only entries of jacobian() inside the band are used.
  virtual std::pair<int, int> bandwidth() const { return {-1, -1}; }
  /// True when the state is pairs (q_0, v_0, q_1, v_1, ...) with q_k' = v_k exactly (row 2k of
  /// the Jacobian is the unit row e_{2k+1}): a mechanical system in first-order form.
  /// LinearSolver::Schur then solves the band Newton system on the velocities only.
  virtual bool velocity_pairs() const { return false; }
  /// Event (root) functions g_k(t, y), k < num_events(). Integration stops at a sign change.
  virtual int num_events() const { return 0; }
  virtual void events(double /*t*/, const double* /*y*/, double* /*g*/) const {}
};

enum class Method { BDF, Adams, DoPri5 };
/// BDF Newton linear solver. Schur: the band matrix I − γJ of a system with velocity_pairs()
/// reduced to its velocity rows, (I − γJ_vv − γ²J_vq) Δv = r_v + γ J_vq r_q, Δq = r_q + γ Δv
/// (the Schur complement of the rows Δq − γΔv = r_q; half the size and about half the
/// bandwidth, the same solution as Band to rounding); falls back to the full band LU when
/// the rows q_k' = v_k are not exactly unit rows (e.g. a difference-quotient Jacobian).
enum class LinearSolver { Auto, Dense, Band, Schur };

/// make_integrator() throws std::invalid_argument for invalid options (see each member).
struct IntegratorOptions {
  Method method = Method::BDF;
  /// BDF only (Adams uses fixed-point iteration, DoPri5 is explicit). Auto: Schur when
  /// bandwidth() and velocity_pairs() are given, Band when only bandwidth() is, else Dense
  /// (docs/PERFORMANCE.md: Schur takes ~17 % less time than Band). Band or Schur without a declared
  /// bandwidth, or Schur without velocity_pairs(), is invalid.
  LinearSolver linear_solver = LinearSolver::Auto;
  double rtol = 1e-6;                               ///< relative tolerance [-], >= 0
  /// Absolute tolerance [state units]: size 1 (all components) or n (per component); entries
  /// finite and > 0; any other size is std::invalid_argument.
  /// DoPri5: odeint's error checker takes a single scalar atol, so a per-component atol is
  /// honoured by integrating the scaled state z_i = y_i / s_i, s_i = atol_i / max_k atol_k, with
  /// scalar atol max_k atol_k. The relative part of the test is scale-invariant, so this is
  /// exactly the per-component test |err_i| <= atol_i + rtol (|y_i| + dt |y'_i|).
  std::vector<double> atol{1e-9};
  double max_step = 0.0;                            ///< largest step [s]; 0 = unlimited
  double initial_step = 0.0;                        ///< first step [s]; 0 = integrator's choice
  /// Most internal steps per advance() call (CVodeSetMaxNumSteps; same meaning for DoPri5);
  /// must be > 0. Exceeding it throws IntegrationError.
  long max_steps = 10'000'000;
  /// 0 = method default (BDF 5, Adams 12); at most 5 for BDF, 12 for Adams; ignored by DoPri5.
  int max_order = 0;
  /// CVODE BDF: stability-limit detection (CVodeSetStabLimDet; Hindmarsh et al., ACM TOMS 31,
  /// 2005, §2.1): lowers the order when BDF3-5 would be unstable for lightly damped modes with
  /// large |λh| (the discretised delay of the regenerative model). Ignored by other methods.
  bool stability_limit_detection = false;
};

/// Solver statistics, cumulative since construction (across resets).
/// Counters a backend does not have stay 0 (DoPri5: jac_evals, linear_setups, nonlinear_*;
/// Adams: jac_evals, linear_setups).
struct IntegratorStats {
  /// "CVODE BDF, dense Newton", "CVODE BDF, band Newton (mu=4, ml=4)", "CVODE BDF, band Newton
  /// on the velocities (Schur, mu=4, ml=4)", "CVODE Adams, fixed point", "odeint
  /// runge_kutta_dopri5 (dense output)"
  std::string method;
  long steps = 0;            ///< accepted internal steps
  long rhs_evals = 0;        ///< including those for difference-quotient Jacobians
  long jac_evals = 0;        ///< analytic or difference-quotient Jacobian evaluations
  long linear_setups = 0;
  long nonlinear_iters = 0;
  long nonlinear_conv_fails = 0;
  long error_test_fails = 0; ///< DoPri5: rejected step attempts
  long root_evals = 0;       ///< evaluations of OdeSystem::events
  long roots_found = 0;
  long resets = 0;
  double last_step = 0.0;    ///< [s]
};

/// Adds b's counters (steps ... resets) to a; method and last_step are left to the caller.
void accumulate(IntegratorStats& a, const IntegratorStats& b);

/// Thrown when the integrator gives up (error test / convergence failures, too many steps, ...).
class IntegrationError : public std::runtime_error {
 public:
  IntegrationError(const std::string& what, double t) : std::runtime_error(what), t_(t) {}
  double time() const { return t_; }  ///< [s] time reached
 private:
  double t_;
};

struct AdvanceResult {
  double t = 0.0;               ///< time reached [s] (t_out, or the root time)
  bool root = false;            ///< true when stopped at an event
  /// Per event (size num_events(), all 0 unless root): 0 none, +1 rising, -1 falling.
  std::vector<int> root_dir;
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  /// (Re)start at (t0, y0), e.g. after a discrete mode change (CVodeReInit). Events that are
  /// exactly zero at t0 do not trigger at t0 (e.g. a restart on the root just found).
  virtual void reset(double t0, const Eigen::VectorXd& y0) = 0;
  /// Integrate to t_out or to the first event, whichever comes first; y receives the state
  /// (resized to n). Forward only: t_out < time() is std::invalid_argument; t_out == time()
  /// returns the current state. After a root, calling advance again continues past it.
  /// Failures (too many steps, error-test / convergence failures, step size underflow,
  /// non-finite state) throw IntegrationError with the reason and a hint. An exception thrown
  /// by an OdeSystem callback propagates unchanged (CVODE: rethrown after CVode returns). After
  /// any exception the integrator can be reset(); DoPri5 also restarts from the last reported
  /// state if advanced again, CVODE from the time it reached.
  virtual AdvanceResult advance(double t_out, Eigen::VectorXd& y) = 0;
  virtual double time() const = 0;
  virtual IntegratorStats stats() const = 0;
};

/// Build an integrator for sys (which must outlive it), started at (t0, y0). Throws
/// std::invalid_argument for invalid options, a y0 of the wrong size or non-finite (t0, y0).
/// For BDF the system's jacobian() is called once at (t0, y0) to find out whether an analytic
/// Jacobian is provided.
std::unique_ptr<Integrator> make_integrator(const OdeSystem& sys, const IntegratorOptions& opt,
                                            double t0, const Eigen::VectorXd& y0);

/// "bdf", "adams", "dopri5".
std::string to_string(Method m);
}  // namespace drillsim::ds
