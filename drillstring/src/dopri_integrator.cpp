// Boost.odeint runge_kutta_dopri5 (dense output) backend of drillsim::ds::Integrator.
//
// The dense-output stepper runs ahead of the reported time t_: advance(t_out) takes internal
// steps until the step window [previous_time, current_time] covers t_out and interpolates there.
// Events are checked on every processed segment (t_, min(current_time, t_out)] by comparing the
// signs of g at both ends; a sign change is located by bisection on the dense-output
// interpolant. After a root the stepper is re-initialised at the root state.
//
// Vector absolute tolerances: odeint's error checker takes one scalar atol, so the stepper
// integrates the scaled state z_i = y_i / s_i with s_i = atol_i / max_k atol_k and the scalar
// atol max_k atol_k. Because the relative part of the test is scale-invariant, the error test
// |err_z_i| <= atol_max + rtol (|z_i| + dt |z'_i|) is exactly |err_y_i| <= atol_i + rtol (...).
#include "integrator_internal.hpp"

#include <boost/numeric/odeint/stepper/controlled_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/dense_output_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/generation.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>
#include <boost/numeric/odeint/util/odeint_error.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace drillsim::ds::detail {
namespace {

namespace odeint = boost::numeric::odeint;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr int kMaxRootIterations = 60;
constexpr long kEvalsPerTry = 6;  // dopri5 is FSAL: 6 new rhs evaluations per step attempt

/// g changed sign from ga to gb (ga == 0 means "inactive": no reference sign).
bool crossed(double ga, double gb) { return (ga > 0.0 && gb <= 0.0) || (ga < 0.0 && gb >= 0.0); }

bool any_crossed(const std::vector<double>& ga, const std::vector<double>& gb) {
  for (std::size_t k = 0; k < ga.size(); ++k) {
    if (crossed(ga[k], gb[k])) return true;
  }
  return false;
}

class DopriIntegrator final : public Integrator {
 public:
  DopriIntegrator(const OdeSystem& sys, const IntegratorOptions& opt, double t0,
                  const Eigen::VectorXd& y0);
  DopriIntegrator(const DopriIntegrator&) = delete;
  DopriIntegrator& operator=(const DopriIntegrator&) = delete;

  void reset(double t0, const Eigen::VectorXd& y0) override;
  AdvanceResult advance(double t_out, Eigen::VectorXd& y) override;
  double time() const override { return t_; }
  IntegratorStats stats() const override;

 private:
  using State = std::vector<double>;
  using Stepper = odeint::runge_kutta_dopri5<State>;
  using Dense = odeint::result_of::make_dense_output<Stepper>::type;

  /// Light-weight system functor (odeint copies it by value).
  struct Rhs {
    DopriIntegrator* self;
    void operator()(const State& z, State& dzdt, double t) const { self->eval_rhs(z, dzdt, t); }
  };

  void eval_rhs(const State& z, State& dzdt, double t);
  void eval_events(double t, const Eigen::VectorXd& y, std::vector<double>& g);
  void to_y(const State& z, Eigen::VectorXd& y) const;
  void to_z(const Eigen::VectorXd& y, State& z) const;
  /// y at t inside the current step window (exact at its end points).
  void state_at(double t, Eigen::VectorXd& y);
  double initial_step_estimate();
  void start_stepper();
  void take_step();
  bool locate_root(double te, AdvanceResult& res);
  [[noreturn]] void fail(const std::string& what, const std::string& hint, double t) const;

  const OdeSystem& sys_;
  const int n_;
  int n_events_;
  double rtol_;
  double atol_ref_;
  double max_step_;
  double initial_step_;
  long max_steps_;
  bool scaled_ = false;
  State scale_, inv_scale_;  ///< y = scale .* z (only when scaled_)

  Dense dense_;
  bool need_init_ = true;  ///< (re)initialise the stepper at (t_, y_) on the next advance
  bool have_step_ = false;  ///< dense_ holds a valid step window
  bool first_step_after_init_ = false;
  double resume_dt_ = 0.0;  ///< step size to restart with after a root (0 = estimate)

  double t_ = 0.0;          ///< reported time
  Eigen::VectorXd y_;       ///< state at t_
  std::vector<double> g_;   ///< events at t_

  // scratch (no allocation in the stepping loop)
  State z_tmp_, z1_, ybuf_, f0_, f1_;
  Eigen::VectorXd y_e_, y_m_, y_b_;
  std::vector<double> g_e_, g_a_, g_m_, g_b_;

  long steps_this_advance_ = 0;
  long steps_ = 0, rhs_evals_ = 0, root_evals_ = 0, error_test_fails_ = 0, roots_found_ = 0,
       resets_ = 0;
  double last_step_ = 0.0;
};

DopriIntegrator::DopriIntegrator(const OdeSystem& sys, const IntegratorOptions& opt, double t0,
                                 const Eigen::VectorXd& y0)
    : sys_(sys),
      n_(sys.size()),
      n_events_(sys.num_events()),
      rtol_(opt.rtol),
      atol_ref_(*std::max_element(opt.atol.begin(), opt.atol.end())),
      max_step_(opt.max_step),
      initial_step_(opt.initial_step),
      max_steps_(opt.max_steps),
      dense_(odeint::make_dense_output(atol_ref_, rtol_, max_step_, Stepper())),
      t_(t0),
      y_(y0) {
  if (opt.atol.size() != 1 && opt.atol.size() != static_cast<std::size_t>(n_)) {
    throw std::invalid_argument("DoPri5 integrator: atol must have size 1 or " +
                                std::to_string(n_));
  }
  if (y0.size() != n_) throw std::invalid_argument("DoPri5 integrator: wrong initial state size");
  const auto n = static_cast<std::size_t>(n_);
  if (opt.atol.size() == n && n > 1 &&
      std::any_of(opt.atol.begin(), opt.atol.end(), [&](double a) { return a != atol_ref_; })) {
    scaled_ = true;
    scale_.resize(n);
    inv_scale_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      scale_[i] = opt.atol[i] / atol_ref_;
      inv_scale_[i] = 1.0 / scale_[i];
    }
  }
  z_tmp_.resize(n);
  z1_.resize(n);
  ybuf_.resize(n);
  f0_.resize(n);
  f1_.resize(n);
  y_e_.resize(n_);
  y_m_.resize(n_);
  y_b_.resize(n_);
  if (n_events_ < 0) throw std::invalid_argument("OdeSystem::num_events() must be >= 0");
  const auto ne = static_cast<std::size_t>(n_events_);
  g_.assign(ne, 0.0);
  g_e_ = g_a_ = g_m_ = g_b_ = g_;
  if (n_events_ > 0) eval_events(t_, y_, g_);
}

void DopriIntegrator::eval_rhs(const State& z, State& dzdt, double t) {
  ++rhs_evals_;
  if (!scaled_) {
    sys_.rhs(t, z.data(), dzdt.data());
    return;
  }
  for (int i = 0; i < n_; ++i) ybuf_[i] = z[i] * scale_[i];
  sys_.rhs(t, ybuf_.data(), dzdt.data());
  for (int i = 0; i < n_; ++i) dzdt[i] *= inv_scale_[i];
}

void DopriIntegrator::eval_events(double t, const Eigen::VectorXd& y, std::vector<double>& g) {
  ++root_evals_;
  sys_.events(t, y.data(), g.data());
}

void DopriIntegrator::to_y(const State& z, Eigen::VectorXd& y) const {
  for (int i = 0; i < n_; ++i) y[i] = scaled_ ? z[i] * scale_[i] : z[i];
}

void DopriIntegrator::to_z(const Eigen::VectorXd& y, State& z) const {
  for (int i = 0; i < n_; ++i) z[i] = scaled_ ? y[i] * inv_scale_[i] : y[i];
}

void DopriIntegrator::state_at(double t, Eigen::VectorXd& y) {
  if (t == dense_.current_time()) {
    to_y(dense_.current_state(), y);
  } else if (t == dense_.previous_time()) {
    to_y(dense_.previous_state(), y);
  } else {
    dense_.calc_state(t, z_tmp_);
    to_y(z_tmp_, y);
  }
}

void DopriIntegrator::fail(const std::string& what, const std::string& hint, double t) const {
  std::ostringstream os;
  os.precision(10);
  os << "odeint runge_kutta_dopri5 failed at t = " << t << " s after " << steps_this_advance_
     << " steps in this advance (" << steps_ << " in total): " << what;
  if (!hint.empty()) os << ". Hint: " << hint;
  throw IntegrationError(os.str(), t);
}

// Starting step from the usual two-evaluation estimate (Hairer, Nørsett & Wanner, Sec. II.4),
// in the weighted RMS norm of the error test.
double DopriIntegrator::initial_step_estimate() {
  to_z(y_, z_tmp_);
  eval_rhs(z_tmp_, f0_, t_);
  double d0 = 0.0, d1 = 0.0;
  for (int i = 0; i < n_; ++i) {
    const double sc = atol_ref_ + rtol_ * std::abs(z_tmp_[i]);
    d0 += (z_tmp_[i] / sc) * (z_tmp_[i] / sc);
    d1 += (f0_[i] / sc) * (f0_[i] / sc);
  }
  d0 = std::sqrt(d0 / n_);
  d1 = std::sqrt(d1 / n_);
  if (!std::isfinite(d1)) {
    fail("the right-hand side is not finite at the initial state", "check the model inputs", t_);
  }
  const double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  for (int i = 0; i < n_; ++i) z1_[i] = z_tmp_[i] + h0 * f0_[i];
  eval_rhs(z1_, f1_, t_ + h0);
  double d2 = 0.0;
  for (int i = 0; i < n_; ++i) {
    const double sc = atol_ref_ + rtol_ * std::abs(z_tmp_[i]);
    d2 += ((f1_[i] - f0_[i]) / sc) * ((f1_[i] - f0_[i]) / sc);
  }
  d2 = std::sqrt(d2 / n_) / h0;
  const double dmax = std::max(d1, d2);
  const double h1 = (!std::isfinite(dmax)) ? h0
                    : (dmax <= 1e-15)      ? std::max(1e-6, h0 * 1e-3)
                                           : std::pow(0.01 / dmax, 1.0 / 5.0);
  return std::min(100.0 * h0, h1);
}

void DopriIntegrator::start_stepper() {
  double dt = resume_dt_ > 0.0 ? resume_dt_ : (initial_step_ > 0.0 ? initial_step_
                                                                    : initial_step_estimate());
  if (max_step_ > 0.0) dt = std::min(dt, max_step_);
  to_z(y_, z_tmp_);
  dense_.initialize(z_tmp_, t_, dt);
  need_init_ = false;
  have_step_ = false;
  first_step_after_init_ = true;
}

void DopriIntegrator::take_step() {
  if (steps_this_advance_ >= max_steps_) {
    fail("too many steps (max_steps = " + std::to_string(max_steps_) + " per advance)",
         "raise solver.max_steps or loosen tolerances", dense_.current_time());
  }
  const long evals_before = rhs_evals_;
  try {
    dense_.do_step(Rhs{this});
  } catch (const odeint::odeint_error& e) {
    fail(std::string("step size control failed (") + e.what() + ")",
         "the solution may be singular, or the problem stiff (use BDF)", dense_.current_time());
  }
  ++steps_this_advance_;
  ++steps_;
  have_step_ = true;

  const double ta = dense_.previous_time();
  const double tb = dense_.current_time();
  last_step_ = tb - ta;
  long evals = rhs_evals_ - evals_before - (first_step_after_init_ ? 1 : 0);
  first_step_after_init_ = false;
  if (evals > 0 && evals % kEvalsPerTry == 0) error_test_fails_ += evals / kEvalsPerTry - 1;

  const State& z = dense_.current_state();
  if (!std::all_of(z.begin(), z.end(), [](double v) { return std::isfinite(v); })) {
    fail("non-finite state",
         "the solution is blowing up or the right-hand side returned inf/NaN", ta);
  }
  if (!(tb > ta) || last_step_ <= 4.0 * kEps * std::abs(tb)) {
    std::ostringstream os;
    os << "step size too small (dt = " << last_step_ << " s)";
    fail(os.str(), "the solution may be singular (blowing up) or the tolerances too tight", ta);
  }
}

// Root on the processed segment (t_, te]; y_e_/g_e_ hold the state and events at te.
bool DopriIntegrator::locate_root(double te, AdvanceResult& res) {
  double ta = t_;
  g_a_ = g_;
  // An event sitting exactly at zero at the segment start (e.g. restarted on its root) has no
  // reference sign: take it slightly later, as CVODE does.
  if (std::any_of(g_a_.begin(), g_a_.end(), [](double v) { return v == 0.0; })) {
    const double tp = ta + 100.0 * kEps * (std::abs(ta) + std::abs(te - ta));
    if (tp < te) {
      state_at(tp, y_m_);
      eval_events(tp, y_m_, g_a_);
      ta = tp;
    }
  }
  if (!any_crossed(g_a_, g_e_)) return false;

  double tb = te;
  g_b_ = g_e_;
  y_b_ = y_e_;
  for (int it = 0; it < kMaxRootIterations; ++it) {
    if (tb - ta <= 1e-12 * std::max(1.0, std::abs(tb))) break;
    const double tm = ta + 0.5 * (tb - ta);
    if (!(tm > ta && tm < tb)) break;  // interval at floating-point resolution
    state_at(tm, y_m_);
    eval_events(tm, y_m_, g_m_);
    if (any_crossed(g_a_, g_m_)) {
      tb = tm;
      g_b_.swap(g_m_);
      y_b_.swap(y_m_);
    } else {
      ta = tm;
      g_a_.swap(g_m_);
    }
  }
  // Report the root on the far side of the sign change so that it is not found again.
  for (std::size_t k = 0; k < g_a_.size(); ++k) {
    if (crossed(g_a_[k], g_b_[k])) res.root_dir[k] = g_a_[k] < 0.0 ? +1 : -1;
  }
  t_ = tb;
  y_ = y_b_;
  g_ = g_b_;
  res.t = tb;
  res.root = true;
  ++roots_found_;
  resume_dt_ = dense_.current_time_step();
  need_init_ = true;
  have_step_ = false;
  return true;
}

AdvanceResult DopriIntegrator::advance(double t_out, Eigen::VectorXd& y) {
  if (!std::isfinite(t_out) || t_out < t_) {
    std::ostringstream os;
    os.precision(17);
    os << "DoPri5 integrator: advance(t_out = " << t_out << ") must not go back from t = " << t_;
    throw std::invalid_argument(os.str());
  }
  AdvanceResult res;
  res.root_dir.assign(static_cast<std::size_t>(n_events_), 0);
  res.t = t_;
  if (t_out == t_) {
    y = y_;
    return res;
  }
  try {
    steps_this_advance_ = 0;
    if (need_init_) start_stepper();
    for (;;) {
      if (!have_step_ || dense_.current_time() <= t_) {
        take_step();
        continue;
      }
      const double te = std::min(dense_.current_time(), t_out);
      state_at(te, y_e_);
      if (n_events_ > 0) {
        eval_events(te, y_e_, g_e_);
        if (locate_root(te, res)) {
          y = y_;
          return res;
        }
        g_.swap(g_e_);
      }
      t_ = te;
      y_.swap(y_e_);
      if (te == t_out) {
        y = y_;
        res.t = t_;
        return res;
      }
    }
  } catch (...) {
    // Restart from the last reported state (t_, y_) next time.
    need_init_ = true;
    have_step_ = false;
    resume_dt_ = 0.0;
    throw;
  }
}

void DopriIntegrator::reset(double t0, const Eigen::VectorXd& y0) {
  if (y0.size() != n_) {
    throw std::invalid_argument("DoPri5 integrator: state has size " + std::to_string(y0.size()) +
                                ", expected " + std::to_string(n_));
  }
  if (!std::isfinite(t0) || !y0.allFinite()) {
    throw std::invalid_argument("DoPri5 integrator: reset() with non-finite time or state");
  }
  t_ = t0;
  y_ = y0;
  const int ne = sys_.num_events();
  if (ne != n_events_) {
    if (ne < 0) throw std::invalid_argument("OdeSystem::num_events() must be >= 0");
    n_events_ = ne;
    g_.assign(static_cast<std::size_t>(ne), 0.0);
    g_e_ = g_a_ = g_m_ = g_b_ = g_;
  }
  if (n_events_ > 0) eval_events(t_, y_, g_);
  need_init_ = true;
  have_step_ = false;
  resume_dt_ = 0.0;
  ++resets_;
}

IntegratorStats DopriIntegrator::stats() const {
  IntegratorStats s;
  s.method = "odeint runge_kutta_dopri5 (dense output)";
  s.steps = steps_;
  s.rhs_evals = rhs_evals_;
  s.error_test_fails = error_test_fails_;
  s.root_evals = root_evals_;
  s.roots_found = roots_found_;
  s.resets = resets_;
  s.last_step = last_step_;
  return s;
}

}  // namespace

std::unique_ptr<Integrator> make_dopri_integrator(const OdeSystem& sys, const IntegratorOptions& opt,
                                                  double t0, const Eigen::VectorXd& y0) {
  return std::make_unique<DopriIntegrator>(sys, opt, t0, y0);
}

}  // namespace drillsim::ds::detail
