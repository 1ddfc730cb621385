// The options that make the HFTO time run faster (docs/PERFORMANCE.md, HFTO time run): the
// Schur Newton solve, the dopri5 -> BDF integrator switch at a bit-speed root, and the
// event-driven stick with dopri5, each against a tight reference of the same model by the
// bench's matched criterion (limit-cycle amplitude and frequency within 1 %, the linear growth
// within 1 % of its amplitude at every sample); and the switch's hand-over of the state.
#include "drillsim/drillstring/metrics.hpp"
#include "drillsim/drillstring/time_domain.hpp"
#include "test_doubles.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <optional>
#include <vector>

using namespace drillsim;

namespace {

// The bench's 2000 m HFTO string (rate-dependent bit, β = 0.5) on a coarse mesh (40 m pipe and
// 2 m collar elements, 212 states): a 30.8 Hz BHA mode grows from a 1 rad/s kick into
// stick-slip HFTO (the bit sticks every cycle from ~0.8 s).
ds::StringParams coarse_hfto() { return test::hfto_string(40.0, 2.0); }

ds::DrillStringSystem coarse_system(bool event) {
  ds::CuttingFrictionParams b = test::rate_law(0.5);
  if (event) b.regularisation_rad_s = 0.0;
  ds::ModelOptions mo;
  mo.event_stick = event;
  return ds::DrillStringSystem(coarse_hfto(), std::make_shared<ds::CuttingFrictionLaw>(b), mo);
}

constexpr double kDuration = 1.5, kRate = 2000.0, kKick = 1.0;

struct Run {
  std::vector<double> w;               ///< bit speed per sample [rad/s]
  std::vector<Eigen::VectorXd> states;  ///< per sample, when asked for
  ds::TimeRunResult r;
};

/// Steady drilling with the bit-speed kick.
Eigen::VectorXd kicked(const ds::DrillStringSystem& sys) {
  Eigen::VectorXd y0 = sys.steady_state();
  y0[sys.theta_index(sys.nodes() - 1) + 1] += kKick;
  return y0;
}

/// Tolerance level τ as in the bench: rtol τ, the case-default absolute tolerances × τ/1e-6.
ds::IntegratorOptions at_tau(const ds::DrillStringSystem& sys, ds::Method m, double tau) {
  ds::IntegratorOptions o;
  o.method = m;
  o.rtol = tau;
  const double f = tau / 1e-6;
  o.atol = ds::state_tolerances(sys, 1e-7 * f, 1e-5 * f, 1e-8 * f, 1e-6 * f);
  return o;
}

Run run(const ds::DrillStringSystem& sys, const ds::IntegratorOptions& o,
        std::optional<ds::IntegratorOptions> after = std::nullopt, double fraction = 0.1,
        double duration = kDuration, bool keep_states = false) {
  ds::TimeRunOptions t;
  t.duration_s = duration;
  t.sample_rate_Hz = kRate;
  t.integrator = o;
  t.after_switch = after;
  t.switch_bit_speed_fraction = fraction;
  const int b = sys.nodes() - 1;
  Run out;
  out.r = ds::run_time(sys, kicked(sys), t, [&](double, const Eigen::VectorXd& y) {
    out.w.push_back(sys.node_omega(y.data(), b));
    if (keep_states) out.states.push_back(y);
    return true;
  });
  return out;
}

/// The bench's matched criterion on this run: limit cycle over [0.9, 1.5] s, linear phase the
/// first 0.4 s (until the reference oscillation exceeds 10 % of its limit-cycle amplitude).
struct Errors {
  double linear = 0, amplitude = 0, frequency = 0;
};
Errors errors(const Run& r, const Run& ref) {
  const auto i0 = static_cast<Eigen::Index>(0.9 * kRate);
  auto metrics = [&](const std::vector<double>& w) {
    const Eigen::VectorXd W = Eigen::Map<const Eigen::VectorXd>(w.data(), static_cast<Eigen::Index>(w.size()));
    return std::pair{ds::oscillation_amplitude(W, static_cast<int>(i0)),
                     ds::dominant_frequency(ds::amplitude_spectrum(W.tail(W.size() - i0), kRate), 1.0)};
  };
  const auto [a, f] = metrics(r.w);
  const auto [ra, rf] = metrics(ref.w);
  const double w_set = coarse_hfto().top.omega_rad_s();
  std::size_t n_lin = 0;
  double amp_lin = 0, e_lin = 0;
  while (n_lin < ref.w.size() && std::abs(ref.w[n_lin] - w_set) <= 0.1 * ra) ++n_lin;
  for (std::size_t i = 0; i < n_lin; ++i) {
    amp_lin = std::max(amp_lin, std::abs(ref.w[i] - w_set));
    e_lin = std::max(e_lin, std::abs(r.w[i] - ref.w[i]));
  }
  REQUIRE(static_cast<double>(n_lin) > 0.3 * kRate);  // a linear phase exists (measured 0.40 s)
  REQUIRE(ra > w_set);           // a stick-slip limit cycle (the bit stops each cycle)
  return {e_lin / amp_lin, std::abs(a / ra - 1), std::abs(f / rf - 1)};
}

void check_matched(const Errors& e) {
  CHECK(e.linear <= 0.01);
  CHECK(e.amplitude <= 0.01);
  CHECK(e.frequency <= 0.01);
}

/// The system plus the switch's root g = Ω_bit − f Ω_ref, as run_time adds it.
struct WithSwitchEvent final : ds::OdeSystem {
  const ds::DrillStringSystem& sys;
  double omega;
  WithSwitchEvent(const ds::DrillStringSystem& s, double w) : sys(s), omega(w) {}
  int size() const override { return sys.size(); }
  void rhs(double t, const double* y, double* f) const override { sys.rhs(t, y, f); }
  bool jacobian(double t, const double* y, Eigen::MatrixXd& J) const override { return sys.jacobian(t, y, J); }
  bool sparse_jacobian(double t, const double* y, std::vector<Eigen::Triplet<double>>& J) const override {
    return sys.sparse_jacobian(t, y, J);
  }
  std::pair<int, int> bandwidth() const override { return sys.bandwidth(); }
  bool velocity_pairs() const override { return sys.velocity_pairs(); }
  int num_events() const override { return 1; }
  void events(double, const double* y, double* g) const override { g[0] = sys.node_omega(y, sys.nodes() - 1) - omega; }
};

}  // namespace

TEST_CASE("HFTO limit cycle: the Schur Newton solve, the dopri5 -> BDF switch and event-stick dopri5 meet the matched 1 % criterion",
          "[time][hfto]") {
  // Regularised stick (Ω_ε = 0.01 rad/s): the reference is BDF with the full band LU at
  // τ = 1e-8 (it agrees with τ = 1e-9 to 4e-7 in amplitude); the runs are at the case default
  // τ = 1e-6. Measured: Schur 7.6e-3 / 2.0e-3 / 6e-5 (linear / amplitude / frequency), the
  // switch (at 0.79 s) 2.5e-4 / 3.9e-4 / 2.6e-5.
  const ds::DrillStringSystem reg = coarse_system(false);
  ds::IntegratorOptions ref_o = at_tau(reg, ds::Method::BDF, 1e-8);
  ref_o.linear_solver = ds::LinearSolver::Band;
  const Run ref = run(reg, ref_o);
  {
    const Run s = run(reg, at_tau(reg, ds::Method::BDF, 1e-6));
    CHECK(s.r.stats.method.find("Schur") != std::string::npos);  // the default for this model
    const Errors e = errors(s, ref);
    INFO("Schur BDF: linear " << e.linear << ", amplitude " << e.amplitude << ", frequency " << e.frequency);
    check_matched(e);
  }
  {
    const Run s = run(reg, at_tau(reg, ds::Method::DoPri5, 1e-6), at_tau(reg, ds::Method::BDF, 1e-6));
    INFO(s.r.stats.method);
    CHECK(s.r.switch_time_s > 0.5);  // after the linear phase, before the first stick
    CHECK(s.r.switch_time_s < 0.8);
    CHECK(s.r.stats.method.find("dopri5") != std::string::npos);
    CHECK(s.r.stats.method.find(", then CVODE BDF") != std::string::npos);
    const Errors e = errors(s, ref);
    INFO("dopri5 -> BDF: linear " << e.linear << ", amplitude " << e.amplitude << ", frequency " << e.frequency);
    check_matched(e);
  }
  // Event-driven stick (a set-valued Coulomb stick: a model change), against its own
  // reference (BDF, band LU, τ = 1e-8). Measured: dopri5 2.5e-4 / 6e-6 / 5e-8; the two models'
  // limit cycles differ by 1.1e-3 in amplitude and 4e-5 in frequency.
  const ds::DrillStringSystem ev = coarse_system(true);
  ds::IntegratorOptions ev_o = at_tau(ev, ds::Method::BDF, 1e-8);
  ev_o.linear_solver = ds::LinearSolver::Band;
  const Run ev_ref = run(ev, ev_o);
  CHECK(ev_ref.r.stick_events >= 10);
  const Run d = run(ev, at_tau(ev, ds::Method::DoPri5, 1e-6));
  CHECK(d.r.stick_events == ev_ref.r.stick_events);
  const Errors e = errors(d, ev_ref);
  INFO("event stick, dopri5: linear " << e.linear << ", amplitude " << e.amplitude << ", frequency " << e.frequency);
  check_matched(e);
  const Errors m = errors(ev_ref, ref);
  INFO("event vs regularised stick: amplitude " << m.amplitude << ", frequency " << m.frequency);
  CHECK(m.amplitude <= 0.01);
  CHECK(m.frequency <= 0.01);
}

TEST_CASE("integrator switch: the second integrator starts from the first one's root state, bit for bit",
          "[time][hfto]") {
  // run_time with dopri5 -> BDF at half the set speed, against the same steps by hand: dopri5
  // on the system with the switch root, advanced sample by sample as run_time does, then BDF
  // started at the root's (t, y). Everything after the switch must be identical.
  const ds::DrillStringSystem sys = coarse_system(false);
  const double f = 0.5, T = 0.8;
  const ds::IntegratorOptions first = at_tau(sys, ds::Method::DoPri5, 1e-6), second = at_tau(sys, ds::Method::BDF, 1e-6);
  const Run by_run_time = run(sys, first, second, f, T, true);
  const ds::TimeRunResult& r = by_run_time.r;
  const std::vector<Eigen::VectorXd>& samples = by_run_time.states;
  Eigen::VectorXd y = kicked(sys);
  REQUIRE(r.switch_time_s > 0);
  REQUIRE(r.switch_state.size() == sys.size());
  // Ω_bit = f Ω_ref at the root (to the root finder's resolution) and falling there.
  CHECK(sys.node_omega(r.switch_state.data(), sys.nodes() - 1) == Approx(f * sys.params().top.omega_rad_s()).margin(1e-6));

  const WithSwitchEvent with_root(sys, f * sys.params().top.omega_rad_s());
  auto integ = ds::make_integrator(with_root, first, 0.0, y);
  bool switched = false;
  double tt = 0.0;
  std::size_t compared = 0;
  for (long k = 1; k < static_cast<long>(samples.size()); ++k) {
    const double t_out = static_cast<double>(k) / kRate;
    while (tt < t_out) {
      const ds::AdvanceResult a = integ->advance(t_out, y);
      tt = a.t;
      if (!a.root) break;
      REQUIRE_FALSE(switched);
      switched = true;
      CHECK(tt == r.switch_time_s);
      CHECK(y == r.switch_state);
      integ = ds::make_integrator(sys, second, tt, y);
    }
    if (switched) {
      CHECK(y == samples[static_cast<std::size_t>(k)]);
      ++compared;
    }
  }
  CHECK(switched);
  CHECK(compared > 100);
  CHECK(r.stats.steps > 0);
}

TEST_CASE("integrator switch: a bit-speed fraction outside (0, 1) is refused; a start below it starts with the second method",
          "[time][hfto]") {
  const ds::DrillStringSystem sys = coarse_system(false);
  ds::TimeRunOptions t;
  t.duration_s = 0.01;
  t.integrator = at_tau(sys, ds::Method::DoPri5, 1e-6);
  t.after_switch = at_tau(sys, ds::Method::BDF, 1e-6);
  const Eigen::VectorXd y0 = sys.steady_state();
  auto none = [](double, const Eigen::VectorXd&) { return true; };
  for (double f : {0.0, 1.0, -0.5, 2.0, std::nan("")}) {
    t.switch_bit_speed_fraction = f;
    CHECK_THROWS_AS(ds::run_time(sys, y0, t, none), std::invalid_argument);
  }
  t.switch_bit_speed_fraction = 0.5;
  Eigen::VectorXd slow = y0;
  slow[sys.theta_index(sys.nodes() - 1) + 1] -= 0.8 * sys.params().top.omega_rad_s();  // bit at 0.2 Ω_ref
  const ds::TimeRunResult r = ds::run_time(sys, slow, t, none);
  CHECK(r.switch_time_s == 0.0);
  CHECK(r.stats.method.find("CVODE BDF") == 0);
}
