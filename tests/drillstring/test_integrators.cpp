// Integrator layer (CVODE BDF/Adams, odeint DoPri5) against closed-form solutions.
#include <catch2/catch.hpp>

#include "drillsim/drillstring/ode.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

using namespace drillsim::ds;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// m x'' + c x' + k x = 0, state {x, v}; optional analytic Jacobian, bandwidth and event g = x.
struct Oscillator final : OdeSystem {
  double m = 2.0, k = 800.0, zeta = 0.05;
  double c = 2.0 * zeta * std::sqrt(k * m);  // 4 N s/m
  bool with_jacobian = false;
  std::pair<int, int> band{-1, -1};
  bool with_event = false;
  mutable long jac_calls = 0;

  int size() const override { return 2; }
  void rhs(double, const double* y, double* f) const override {
    f[0] = y[1];
    f[1] = -(c * y[1] + k * y[0]) / m;
  }
  bool jacobian(double, const double*, Eigen::MatrixXd& J) const override {
    if (!with_jacobian) return false;
    ++jac_calls;
    J(0, 1) = 1.0;
    J(1, 0) = -k / m;
    J(1, 1) = -c / m;
    return true;
  }
  std::pair<int, int> bandwidth() const override { return band; }
  int num_events() const override { return with_event ? 1 : 0; }
  void events(double, const double* y, double* g) const override { g[0] = y[0]; }

  double wn() const { return std::sqrt(k / m); }
  double sigma() const { return zeta * wn(); }
  double wd() const { return wn() * std::sqrt(1.0 - zeta * zeta); }
  /// Exact solution at t of the IVP x(t0) = x0, v(t0) = v0 (underdamped).
  Eigen::Vector2d exact(double t, double t0, double x0, double v0) const {
    const double tau = t - t0, s = sigma(), w = wd(), e = std::exp(-s * tau);
    const double cs = std::cos(w * tau), sn = std::sin(w * tau);
    return {e * (x0 * cs + (v0 + s * x0) / w * sn),
            e * (v0 * cs - (wn() * wn() * x0 + s * v0) / w * sn)};
  }
};

/// Three masses in a chain between two walls, state {x1, v1, x2, v2, x3, v3}; springs and
/// dampers between neighbours give half-bandwidths mu = 2, ml = 3.
struct Chain final : OdeSystem {
  double m[3] = {1.0, 2.0, 1.5};
  double k = 400.0, c = 0.8;
  bool with_jacobian = false;
  std::pair<int, int> band{-1, -1};
  mutable long jac_calls = 0;
  bool pairs = false;  ///< declare the (x, v) pairs (LinearSolver::Schur)

  bool velocity_pairs() const override { return pairs; }
  int size() const override { return 6; }
  void rhs(double, const double* y, double* f) const override {
    for (int i = 0; i < 3; ++i) {
      const double xl = i > 0 ? y[2 * i - 2] : 0.0, vl = i > 0 ? y[2 * i - 1] : 0.0;
      const double xr = i < 2 ? y[2 * i + 2] : 0.0, vr = i < 2 ? y[2 * i + 3] : 0.0;
      const double x = y[2 * i], v = y[2 * i + 1];
      f[2 * i] = v;
      f[2 * i + 1] = (k * (xl - 2.0 * x + xr) + c * (vl - 2.0 * v + vr)) / m[i];
    }
  }
  bool jacobian(double, const double*, Eigen::MatrixXd& J) const override {
    if (!with_jacobian) return false;
    ++jac_calls;
    for (int i = 0; i < 3; ++i) {
      const int r = 2 * i + 1;
      J(2 * i, 2 * i + 1) = 1.0;
      J(r, 2 * i) = -2.0 * k / m[i];
      J(r, 2 * i + 1) = -2.0 * c / m[i];
      if (i > 0) {
        J(r, 2 * i - 2) = k / m[i];
        J(r, 2 * i - 1) = c / m[i];
      }
      if (i < 2) {
        J(r, 2 * i + 2) = k / m[i];
        J(r, 2 * i + 3) = c / m[i];
      }
    }
    return true;
  }
  std::pair<int, int> bandwidth() const override { return band; }
};

/// y' = A y with a given matrix: analytic Jacobian, declared bandwidth and pairs; exact solution
/// from the eigen decomposition of A.
struct LinearOde final : OdeSystem {
  Eigen::MatrixXd A;
  std::pair<int, int> band{-1, -1};
  bool pairs = false, with_jacobian = true;

  int size() const override { return static_cast<int>(A.rows()); }
  void rhs(double, const double* y, double* f) const override {
    Eigen::Map<Eigen::VectorXd>(f, size()) = A * Eigen::Map<const Eigen::VectorXd>(y, size());
  }
  bool jacobian(double, const double*, Eigen::MatrixXd& J) const override {
    if (with_jacobian) J = A;
    return with_jacobian;
  }
  std::pair<int, int> bandwidth() const override { return band; }
  bool velocity_pairs() const override { return pairs; }
  Eigen::VectorXd exact(double t, const Eigen::VectorXd& y0) const {
    const Eigen::EigenSolver<Eigen::MatrixXd> es(A);
    const Eigen::VectorXcd e = (es.eigenvalues() * t).array().exp();
    const Eigen::MatrixXcd V = es.eigenvectors();
    return (V * e.asDiagonal() * V.inverse() * y0.cast<std::complex<double>>()).real();
  }
};

/// y' = y^2, y(0) = 1: y = 1 / (1 - t) blows up at t = 1.
struct BlowUp final : OdeSystem {
  int size() const override { return 1; }
  void rhs(double, const double* y, double* f) const override { f[0] = y[0] * y[0]; }
};

/// y' = -y, throws from rhs once t > 0.3 while armed.
struct Throwing final : OdeSystem {
  mutable bool armed = true;
  int size() const override { return 1; }
  void rhs(double t, const double* y, double* f) const override {
    if (armed && t > 0.3) throw std::runtime_error("boom: rhs failed on purpose");
    f[0] = -y[0];
  }
};

IntegratorOptions options(Method m, double rtol, double atol) {
  IntegratorOptions o;
  o.method = m;
  o.rtol = rtol;
  o.atol = {atol};
  return o;
}

struct Errors {
  double x = 0.0, v = 0.0;
};

/// Integrates the oscillator from (0, x0, 0) to 1 s, 200 outputs; max errors vs. exact.
Errors oscillator_errors(const Oscillator& sys, const IntegratorOptions& opt, double x0) {
  Eigen::VectorXd y(2);
  y << x0, 0.0;
  auto integ = make_integrator(sys, opt, 0.0, y);
  Errors e;
  for (int i = 1; i <= 200; ++i) {
    const double t = i / 200.0;
    const AdvanceResult r = integ->advance(t, y);
    REQUIRE_FALSE(r.root);
    REQUIRE(r.t == t);
    const Eigen::Vector2d ex = sys.exact(t, 0.0, x0, 0.0);
    e.x = std::max(e.x, std::abs(y[0] - ex[0]));
    e.v = std::max(e.v, std::abs(y[1] - ex[1]));
  }
  REQUIRE(integ->time() == 1.0);
  return e;
}

}  // namespace

TEST_CASE("integrators reproduce the damped oscillator", "[integrator]") {
  const double x0 = 1e-3;  // [m]
  Oscillator dense_sys;
  Oscillator band_sys;
  band_sys.band = {1, 1};

  struct Case {
    const char* name;
    const Oscillator* sys;
    Method method;
    const char* method_text;
  };
  const Case cases[] = {
      {"BDF dense", &dense_sys, Method::BDF, "CVODE BDF, dense Newton"},
      {"BDF band", &band_sys, Method::BDF, "CVODE BDF, band Newton (mu=1, ml=1)"},
      {"Adams", &dense_sys, Method::Adams, "CVODE Adams, fixed point"},
      {"DoPri5", &dense_sys, Method::DoPri5, "odeint runge_kutta_dopri5 (dense output)"},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    // rtol 1e-8, atol 1e-12: bound max |x - x_exact| <= 1e-6 x0 = 1e-9 m and
    // max |v - v_exact| <= 1e-6 x0 wn = 2e-8 m/s over 200 outputs in [0, 1] s (~3.2 periods).
    const Errors e = oscillator_errors(*c.sys, options(c.method, 1e-8, 1e-12), x0);
    CAPTURE(e.x, e.v);
    CHECK(e.x <= 1e-6 * x0);
    CHECK(e.v <= 1e-6 * x0 * dense_sys.wn());

    Eigen::VectorXd y(2);
    y << x0, 0.0;
    auto integ = make_integrator(*c.sys, options(c.method, 1e-8, 1e-12), 0.0, y);
    integ->advance(1.0, y);
    const IntegratorStats s = integ->stats();
    CHECK(s.method == c.method_text);
    CHECK(s.steps > 0);
    CHECK(s.rhs_evals > s.steps);
    CHECK(s.last_step > 0.0);
  }
}

TEST_CASE("BDF error falls when rtol is tightened", "[integrator]") {
  const double x0 = 1e-3;
  Oscillator sys;
  for (LinearSolver ls : {LinearSolver::Dense, LinearSolver::Band}) {
    Oscillator s = sys;
    if (ls == LinearSolver::Band) s.band = {1, 1};
    IntegratorOptions loose = options(Method::BDF, 1e-5, 1e-14);
    IntegratorOptions tight = options(Method::BDF, 1e-9, 1e-14);
    loose.linear_solver = tight.linear_solver = ls;
    const Errors el = oscillator_errors(s, loose, x0);
    const Errors et = oscillator_errors(s, tight, x0);
    INFO("BDF rtol 1e-5: " << el.x << " m, rtol 1e-9: " << et.x << " m");
    // Four decades of rtol must buy at least two decades of accuracy.
    CHECK(et.x * 100.0 <= el.x);
  }
  // Same for DoPri5 (explicit RK: the error scales ~ rtol, so expect more than 2 decades).
  const Errors dl = oscillator_errors(sys, options(Method::DoPri5, 1e-5, 1e-14), x0);
  const Errors dt = oscillator_errors(sys, options(Method::DoPri5, 1e-9, 1e-14), x0);
  INFO("DoPri5 rtol 1e-5: " << dl.x << " m, rtol 1e-9: " << dt.x << " m");
  CHECK(dt.x * 100.0 <= dl.x);
}

TEST_CASE("vector absolute tolerances", "[integrator]") {
  // Per-component atol (x in m, v in m/s) must give the same accuracy bound as test 1.
  const double x0 = 1e-3;
  Oscillator sys;
  for (Method m : {Method::BDF, Method::Adams, Method::DoPri5}) {
    INFO(to_string(m));
    IntegratorOptions o = options(m, 1e-8, 1e-12);
    o.atol = {1e-12, 2e-11};
    const Errors e = oscillator_errors(sys, o, x0);
    CAPTURE(e.x, e.v);
    CHECK(e.x <= 1e-6 * x0);
    CHECK(e.v <= 1e-6 * x0 * sys.wn());
  }
}

TEST_CASE("analytic Jacobian gives the same solution as the difference-quotient one",
          "[integrator]") {
  Eigen::VectorXd y0(6);
  y0 << 1e-3, 0.0, -5e-4, 0.02, 0.0, -0.01;
  const double rtol = 1e-9, atol = 1e-13;
  // Both runs satisfy the same tolerances, so they must agree to ~ the error bound:
  // |y_analytic - y_dq| <= 1e-7 * max|y0| over 100 outputs in [0, 0.5] s.
  const double bound = 1e-7 * 1e-3 * 50.0;  // velocities are up to ~50x the displacements

  struct Case {
    const char* name;
    std::pair<int, int> band;
  };
  for (const Case& c : {Case{"dense", {-1, -1}}, Case{"band", {2, 3}}}) {
    INFO(c.name);
    Chain analytic, dq;
    analytic.with_jacobian = true;
    analytic.band = dq.band = c.band;
    auto ia = make_integrator(analytic, options(Method::BDF, rtol, atol), 0.0, y0);
    auto id = make_integrator(dq, options(Method::BDF, rtol, atol), 0.0, y0);
    Eigen::VectorXd ya, yd;
    double max_diff = 0.0;
    for (int i = 1; i <= 100; ++i) {
      const double t = 0.005 * i;
      ia->advance(t, ya);
      id->advance(t, yd);
      max_diff = std::max(max_diff, (ya - yd).cwiseAbs().maxCoeff());
    }
    INFO(c.name << ": max |analytic - DQ| = " << max_diff);
    CHECK(max_diff <= bound);
    const IntegratorStats sa = ia->stats(), sd = id->stats();
    CHECK(sa.jac_evals > 0);
    // Every CVODE Jacobian evaluation went through OdeSystem::jacobian (+1 construction probe).
    CHECK(analytic.jac_calls == sa.jac_evals + 1);
    CHECK(dq.jac_calls == 0);
    CHECK(sd.jac_evals > 0);  // CVODE's difference quotients ...
    CHECK(sd.rhs_evals > sa.rhs_evals);  // ... cost extra rhs evaluations
  }

  // Banded Newton with the analytic band Jacobian vs. dense Newton: same solution.
  Chain band_sys, dense_sys;
  band_sys.with_jacobian = dense_sys.with_jacobian = true;
  band_sys.band = {2, 3};
  auto ib = make_integrator(band_sys, options(Method::BDF, rtol, atol), 0.0, y0);
  auto idn = make_integrator(dense_sys, options(Method::BDF, rtol, atol), 0.0, y0);
  Eigen::VectorXd yb, ydn;
  ib->advance(0.5, yb);
  idn->advance(0.5, ydn);
  CHECK((yb - ydn).cwiseAbs().maxCoeff() <= bound);
  CHECK(ib->stats().method == "CVODE BDF, band Newton (mu=2, ml=3)");

  // Oscillator: analytic-Jacobian BDF against the exact solution (same bound as test 1).
  Oscillator osc;
  osc.with_jacobian = true;
  const Errors e = oscillator_errors(osc, options(Method::BDF, 1e-8, 1e-12), 1e-3);
  CHECK(e.x <= 1e-9);
}

TEST_CASE("Schur Newton solve: the band LU's solution on a mass chain, exact, with a fallback off q' = v",
          "[integrator]") {
  Eigen::VectorXd y0(6);
  y0 << 1e-3, 0.0, -5e-4, 0.02, 0.0, -0.01;
  Chain chain;
  chain.with_jacobian = true;
  LinearOde sys;
  sys.A = Eigen::MatrixXd::Zero(6, 6);
  chain.jacobian(0.0, y0.data(), sys.A);
  sys.band = {2, 3};
  sys.pairs = true;
  const double rtol = 1e-9, atol = 1e-13;
  const double bound = 1e-7 * 1e-3 * 50.0;  // as for the analytic-Jacobian test above
  auto run = [&](const LinearOde& s, LinearSolver ls, std::vector<Eigen::VectorXd>* path, std::string* method) {
    IntegratorOptions o = options(Method::BDF, rtol, atol);
    o.linear_solver = ls;
    auto integ = make_integrator(s, o, 0.0, y0);
    Eigen::VectorXd y;
    double err = 0.0;
    for (int i = 1; i <= 100; ++i) {
      const double t = 0.005 * i;
      integ->advance(t, y);
      err = std::max(err, (y - s.exact(t, y0)).cwiseAbs().maxCoeff());
      if (path) path->push_back(y);
    }
    if (method) *method = integ->stats().method;
    return err;
  };
  std::vector<Eigen::VectorXd> pb, ps;
  std::string mb, ms;
  const double eb = run(sys, LinearSolver::Band, &pb, &mb), es = run(sys, LinearSolver::Schur, &ps, &ms);
  CHECK(mb == "CVODE BDF, band Newton (mu=2, ml=3)");
  CHECK(ms == "CVODE BDF, band Newton on the velocities (Schur, mu=2, ml=3)");
  INFO("max error vs exact: band " << eb << ", Schur " << es);
  CHECK(eb <= bound);
  CHECK(es <= bound);
  // The same Newton matrix, solved exactly either way: the runs differ by rounding only
  // (a linear system with its exact Jacobian; step sizes follow the same error estimates),
  // accumulated over the steps: 1e-11 of the largest state (0.05), measured 6e-14 absolute,
  // four decades below the integration error.
  double diff = 0.0;
  for (std::size_t i = 0; i < pb.size(); ++i) diff = std::max(diff, (pb[i] - ps[i]).cwiseAbs().maxCoeff());
  INFO("max |Schur - band| = " << diff);
  CHECK(diff <= 1e-11 * 0.05);
  // Auto picks Schur for a banded system with pairs.
  std::string ma;
  run(sys, LinearSolver::Auto, nullptr, &ma);
  CHECK(ma == ms);

  // Rows 2k that are not exactly (1, -γ) fall back to the full band LU: a system whose first
  // row is not x' = v runs bit for bit as with LinearSolver::Band (and exactly), and so does
  // CVODE's difference-quotient Jacobian within the bound.
  LinearOde skew = sys;
  skew.A(0, 0) = -1e4;  // x1' = v1 - 1e4 x1: declared as a pair, but it is not one
  std::vector<Eigen::VectorXd> kb, ks;
  CHECK(run(skew, LinearSolver::Band, &kb, nullptr) <= bound);
  CHECK(run(skew, LinearSolver::Schur, &ks, nullptr) <= bound);
  CHECK(kb == ks);
  LinearOde dq = sys;
  dq.with_jacobian = false;
  CHECK(run(dq, LinearSolver::Schur, nullptr, nullptr) <= bound);
}

TEST_CASE("events stop at the zero crossing and integration continues after reset",
          "[integrator]") {
  const double x0 = 1e-3;
  Oscillator sys;
  sys.with_event = true;
  const double A = x0, B = sys.sigma() * x0 / sys.wd();
  const double t_root1 = (kPi - std::atan(A / B)) / sys.wd();  // first x = 0 (falling)
  const double restitution = 0.7;

  for (Method m : {Method::BDF, Method::Adams, Method::DoPri5}) {
    INFO(to_string(m));
    Eigen::VectorXd y(2);
    y << x0, 0.0;
    auto integ = make_integrator(sys, options(m, 1e-10, 1e-14), 0.0, y);

    // Outputs before the root are ordinary.
    AdvanceResult r = integ->advance(0.05, y);
    REQUIRE_FALSE(r.root);
    REQUIRE(r.root_dir == std::vector<int>{0});
    r = integ->advance(1.0, y);
    REQUIRE(r.root);
    // Root time within 1e-8 s of the exact crossing, falling.
    INFO(to_string(m) << ": root time error " << (r.t - t_root1) << " s");
    CHECK(std::abs(r.t - t_root1) <= 1e-8);
    CHECK(r.root_dir == std::vector<int>{-1});
    CHECK(integ->time() == r.t);
    CHECK(std::abs(y[0]) <= 1e-12);  // x at the root [m]
    const double v_root = y[1];
    CHECK(std::abs(v_root - sys.exact(t_root1, 0.0, x0, 0.0)[1]) <= 1e-9);

    // Impact at the wall: discrete state change x = 0, v -> -e v, then restart.
    const double t_r = r.t;
    const double v_new = -restitution * v_root;
    Eigen::VectorXd y_new(2);
    y_new << 0.0, v_new;
    integ->reset(t_r, y_new);
    CHECK(integ->time() == t_r);

    // The restart sits on g = 0: no spurious root; next crossing (falling) after half a
    // damped period. States on the way against the exact solution of the new IVP:
    // |x err| <= 1e-6 * max|x| (~ |v_new| / wd).
    const double t_root2 = t_r + kPi / sys.wd();
    const double x_scale = std::abs(v_new) / sys.wd();
    double max_err = 0.0;
    for (int i = 1; i <= 10; ++i) {
      const double t = t_r + 0.09 * (t_root2 - t_r) * i;
      r = integ->advance(t, y);
      REQUIRE_FALSE(r.root);
      max_err = std::max(max_err, std::abs(y[0] - sys.exact(t, t_r, 0.0, v_new)[0]));
    }
    CHECK(max_err <= 1e-6 * x_scale);
    r = integ->advance(t_r + 10.0, y);
    REQUIRE(r.root);
    CHECK(std::abs(r.t - t_root2) <= 1e-8);
    CHECK(r.root_dir == std::vector<int>{-1});

    // Without a reset, the next advance continues past the root (rising crossing next).
    const double t_root3 = t_root2 + kPi / sys.wd();
    r = integ->advance(t_r + 10.0, y);
    REQUIRE(r.root);
    CHECK(std::abs(r.t - t_root3) <= 1e-8);
    CHECK(r.root_dir == std::vector<int>{+1});

    const IntegratorStats s = integ->stats();
    CHECK(s.roots_found == 3);
    CHECK(s.resets == 1);
    CHECK(s.root_evals > 0);
  }
}

TEST_CASE("stats are cumulative across resets", "[integrator]") {
  Oscillator sys;
  for (Method m : {Method::BDF, Method::Adams, Method::DoPri5}) {
    INFO(to_string(m));
    const IntegratorOptions o = options(m, 1e-8, 1e-12);
    Eigen::VectorXd y0(2), y(2);
    y0 << 1e-3, 0.0;
    // One integrator over two segments ...
    auto two = make_integrator(sys, o, 0.0, y0);
    two->advance(0.5, y);
    const Eigen::VectorXd y_mid = y;
    two->reset(0.5, y_mid);
    const IntegratorStats after_reset = two->stats();
    two->advance(1.0, y);
    const IntegratorStats total = two->stats();
    // ... costs exactly what two fresh integrators cost for the same segments.
    auto a = make_integrator(sys, o, 0.0, y0);
    a->advance(0.5, y);
    auto b = make_integrator(sys, o, 0.5, y_mid);
    b->advance(1.0, y);
    const IntegratorStats sa = a->stats(), sb = b->stats();
    CHECK(after_reset.steps == sa.steps);
    CHECK(after_reset.rhs_evals == sa.rhs_evals);
    CHECK(total.steps == sa.steps + sb.steps);
    CHECK(total.rhs_evals == sa.rhs_evals + sb.rhs_evals);
    CHECK(total.jac_evals == sa.jac_evals + sb.jac_evals);
    CHECK(total.linear_setups == sa.linear_setups + sb.linear_setups);
    CHECK(total.nonlinear_iters == sa.nonlinear_iters + sb.nonlinear_iters);
    CHECK(total.error_test_fails == sa.error_test_fails + sb.error_test_fails);
    CHECK(total.resets == 1);
  }
}

TEST_CASE("step size options are honoured", "[integrator]") {
  Oscillator sys;
  for (Method m : {Method::BDF, Method::Adams, Method::DoPri5}) {
    INFO(to_string(m));
    IntegratorOptions o = options(m, 1e-6, 1e-10);
    o.max_step = 1e-3;      // [s]
    o.initial_step = 1e-5;  // [s]
    if (m != Method::DoPri5) o.max_order = 2;
    Eigen::VectorXd y(2);
    y << 1e-3, 0.0;
    auto integ = make_integrator(sys, o, 0.0, y);
    integ->advance(1.0, y);
    const IntegratorStats s = integ->stats();
    CHECK(s.steps >= 1000);  // 1 s with steps of at most 1 ms
    CHECK(s.last_step <= 1e-3 * (1.0 + 1e-12));
    // Still accurate: |x err| <= 1e-3 x0 at rtol 1e-6 with small steps.
    CHECK(std::abs(y[0] - sys.exact(1.0, 0.0, 1e-3, 0.0)[0]) <= 1e-6);
    CAPTURE(s.steps, s.rhs_evals, s.error_test_fails, s.last_step);
  }
}

TEST_CASE("integration failures become exceptions", "[integrator]") {
  const Method methods[] = {Method::BDF, Method::Adams, Method::DoPri5};

  SECTION("blow-up of y' = y^2 at t = 1") {
    for (Method m : methods) {
      INFO(to_string(m));
      BlowUp sys;
      Eigen::VectorXd y(1);
      y << 1.0;
      auto integ = make_integrator(sys, options(m, 1e-6, 1e-9), 0.0, y);
      try {
        integ->advance(2.0, y);
        FAIL("no IntegrationError");
      } catch (const IntegrationError& e) {
        INFO(to_string(m) << ": " << e.what());
        // It got close to the singularity (within 0.1 s) and not past it.
        CHECK(e.time() > 0.9);
        CHECK(e.time() <= 1.0 + 1e-6);
      }
    }
  }

  SECTION("exception thrown by rhs propagates") {
    for (Method m : methods) {
      INFO(to_string(m));
      Throwing sys;
      Eigen::VectorXd y(1);
      y << 1.0;
      auto integ = make_integrator(sys, options(m, 1e-8, 1e-12), 0.0, y);
      CHECK_THROWS_WITH(integ->advance(1.0, y), Catch::Contains("boom"));
      // Still usable: restart and solve y' = -y (relative error <= 1e-6).
      sys.armed = false;
      Eigen::VectorXd y0(1);
      y0 << 1.0;
      integ->reset(0.0, y0);
      integ->advance(1.0, y);
      CHECK(y[0] == Approx(std::exp(-1.0)).epsilon(1e-6));
    }
  }

  SECTION("max_steps exceeded") {
    for (Method m : methods) {
      INFO(to_string(m));
      Oscillator sys;
      IntegratorOptions o = options(m, 1e-10, 1e-14);
      o.max_steps = 10;
      Eigen::VectorXd y(2);
      y << 1e-3, 0.0;
      auto integ = make_integrator(sys, o, 0.0, y);
      try {
        integ->advance(10.0, y);
        FAIL("no IntegrationError");
      } catch (const IntegrationError& e) {
        INFO(to_string(m) << ": " << e.what());
        CHECK_THAT(e.what(), Catch::Contains("steps"));
        CHECK(e.time() < 10.0);
      }
    }
  }
}

TEST_CASE("invalid options are rejected", "[integrator]") {
  Oscillator sys;
  Eigen::VectorXd y0(2);
  y0 << 1e-3, 0.0;
  for (Method m : {Method::BDF, Method::Adams, Method::DoPri5}) {
    INFO(to_string(m));
    IntegratorOptions o = options(m, 1e-6, 1e-9);
    o.atol = {1e-9, 1e-9, 1e-9};
    CHECK_THROWS_AS(make_integrator(sys, o, 0.0, y0), std::invalid_argument);
    o.atol = {};
    CHECK_THROWS_AS(make_integrator(sys, o, 0.0, y0), std::invalid_argument);
    o.atol = {-1e-9};
    CHECK_THROWS_AS(make_integrator(sys, o, 0.0, y0), std::invalid_argument);
    o = options(m, 1e-6, 1e-9);
    Eigen::VectorXd wrong(3);
    wrong.setZero();
    CHECK_THROWS_AS(make_integrator(sys, o, 0.0, wrong), std::invalid_argument);
    auto integ = make_integrator(sys, o, 0.0, y0);
    Eigen::VectorXd y;
    integ->advance(0.1, y);
    CHECK_THROWS_AS(integ->advance(0.05, y), std::invalid_argument);  // no going back
  }
  IntegratorOptions band = options(Method::BDF, 1e-6, 1e-9);
  band.linear_solver = LinearSolver::Band;  // but the system declares no bandwidth
  CHECK_THROWS_AS(make_integrator(sys, band, 0.0, y0), std::invalid_argument);
  IntegratorOptions schur = options(Method::BDF, 1e-6, 1e-9);
  schur.linear_solver = LinearSolver::Schur;  // no bandwidth either
  CHECK_THROWS_AS(make_integrator(sys, schur, 0.0, y0), std::invalid_argument);
  Oscillator banded;
  banded.band = {1, 1};  // a bandwidth, but no (position, velocity) pairs declared
  CHECK_THROWS_AS(make_integrator(banded, schur, 0.0, y0), std::invalid_argument);
  CHECK(to_string(Method::BDF) == "bdf");
  CHECK(to_string(Method::Adams) == "adams");
  CHECK(to_string(Method::DoPri5) == "dopri5");
}
