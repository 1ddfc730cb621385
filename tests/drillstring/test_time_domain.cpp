// Time-domain checks through the full drill-string ODE path: a damped 1-DOF oscillator against
// its exact solution (CVODE BDF, Adams and odeint Dormand–Prince), energy conservation of the
// undamped, unforced string, and the extremes (stick, very high RPM, WOB → 0, stiff elements,
// integrator failure).
#include "drillsim/drillstring/metrics.hpp"
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/drillstring/time_domain.hpp"
#include "test_doubles.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace drillsim;


TEST_CASE("damped one-DOF string matches the exact free vibration", "[time]") {
  const double zeta = 0.05;
  const ds::StringParams p = test::one_dof(zeta, 0.0);  // unforced: free vibration
  ds::DrillStringSystem sys(p, std::make_shared<test::ZeroLaw>(), {});
  const double J = sys.fe().torsion.M.coeff(1, 1), k = sys.fe().torsion.K.coeff(1, 1);
  const double wn = std::sqrt(k / J), wd = wn * std::sqrt(1 - zeta * zeta);
  const double x0 = 1e-3;
  const int ib = sys.theta_index(1);
  for (auto m : {ds::Method::BDF, ds::Method::Adams, ds::Method::DoPri5}) {
    Eigen::VectorXd y0 = Eigen::VectorXd::Zero(sys.size());
    y0[ib] = x0;
    ds::TimeRunOptions o;
    o.duration_s = 20 * 2 * M_PI / wn;
    o.sample_rate_Hz = 50 * wn / (2 * M_PI);
    o.integrator.method = m;
    o.integrator.rtol = 1e-10;
    o.integrator.atol = {1e-14};
    double err = 0;
    ds::run_time(sys, y0, o, [&](double t, const Eigen::VectorXd& y) {
      const double ex = x0 * std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta * wn / wd * std::sin(wd * t));
      err = std::max(err, std::abs(y[ib] - ex));
      return true;
    });
    INFO(ds::to_string(m) << " max error " << err);
    CHECK(err < 1e-6 * x0);  // rtol 1e-10 over 20 periods: global error well below 1e-6 x0
  }
}

TEST_CASE("undamped, unforced string conserves mechanical energy", "[time]") {
  ds::StringParams p = test::short_string();
  p.top.mode = ds::TopMode::Prescribed;  // a fixed end does no work in the rotating frame
  p.axial.mode = ds::AxialMode::TopVelocity;
  p.axial.top_velocity_m_s = 0.0;
  p.axial.gravity_m_s2 = 0.0;
  p.damping.torsional_ratios = {0.0};
  p.damping.axial_ratios = {0.0};
  ds::DrillStringSystem sys(p, std::make_shared<test::ZeroLaw>(), {});
  Eigen::VectorXd y0 = Eigen::VectorXd::Zero(sys.size());
  for (int i = 1; i < sys.nodes(); ++i) {
    y0[sys.theta_index(i)] = 0.1 * std::sin(0.05 * i);
    y0[sys.axial_index(i) + 1] = 0.01 * std::cos(0.07 * i);
  }
  const double E0 = sys.mechanical_energy(y0.data());
  REQUIRE(E0 > 0);
  for (auto m : {ds::Method::BDF, ds::Method::DoPri5}) {
    ds::TimeRunOptions o;
    o.duration_s = 2.0;
    o.sample_rate_Hz = 200.0;
    o.integrator.method = m;
    o.integrator.rtol = 1e-10;
    o.integrator.atol = {1e-13};
    double drift = 0;
    ds::run_time(sys, y0, o, [&](double, const Eigen::VectorXd& y) {
      drift = std::max(drift, std::abs(sys.mechanical_energy(y.data()) / E0 - 1));
      return true;
    });
    INFO(ds::to_string(m) << " relative energy drift " << drift);
    CHECK(drift < 1e-6);
  }
}

TEST_CASE("extremes: RPM -> 0 sticks the bit with the event-driven stick", "[time][extremes]") {
  ds::StringParams p = test::short_string();
  p.sections[0].max_element_m = 50.0;  // sticking is a first-mode phenomenon: coarse mesh
  p.sections[1].max_element_m = 10.0;
  p.top.rpm = 5.0;
  ds::CuttingFrictionParams b = test::rate_law(0.8);
  b.regularisation_rad_s = 0.0;  // exact sign with the event-driven stick
  ds::ModelOptions o;
  o.event_stick = true;
  ds::DrillStringSystem sys(p, std::make_shared<ds::CuttingFrictionLaw>(b), o);
  Eigen::VectorXd y0 = sys.steady_state();
  const int ib = sys.theta_index(sys.nodes() - 1);
  y0[ib + 1] -= 0.4;  // kick the bit towards rest
  ds::TimeRunOptions t;
  t.duration_s = 0.05;
  t.sample_rate_Hz = 2000.0;
  bool exact_rest = true;
  long stuck_samples = 0;
  const auto r = ds::run_time(sys, y0, t, [&](double, const Eigen::VectorXd& y) {
    if (sys.stuck()) {
      ++stuck_samples;
      exact_rest = exact_rest && sys.node_omega(y.data(), sys.nodes() - 1) == 0.0;
    }
    return true;
  });
  INFO("stick events " << r.stick_events << " slip events " << r.slip_events);
  CHECK(r.stick_events >= 1);   // the kicked bit comes to rest and holds (|T| < T_static)
  CHECK(stuck_samples > 10);
  CHECK(exact_rest);            // while stuck, φ̇_bit is exactly 0
  // Static torque at rest exceeds the sliding torque (velocity weakening): the bit holds.
  CHECK(sys.law().static_torque_N_m(sys.law().doc_for_wob(0.0, p.axial.wob_N)) > sys.operating_point().tob_N_m);
}

namespace {
// 2000 m string at 40 rpm on a velocity-weakening bit (β = 0.5): a full stick-slip limit cycle
// (long sticks while the pipe winds up at ~480 N·m/rad). Coarse mesh: stick-slip lives in the
// first torsional mode.
struct StickSlipRun {
  double stick_fraction = 0, max_rpm = 0, max_abs_top_torque = 0;
  ds::TimeRunResult r;
  bool rest_exact = true;
};
StickSlipRun stick_slip(bool event, double eps_rad_s) {
  ds::StringParams p;
  p.sections = {{"drill pipe", 1800.0, 0.127, 0.1086, 210e9, 80.8e9, 7850.0, 50.0},
                {"collars", 200.0, 0.1715, 0.0714, 210e9, 80.8e9, 7850.0, 20.0}};
  p.top.mode = ds::TopMode::PI;
  p.top.rpm = 40.0;
  p.top.inertia_kg_m2 = 500.0;
  p.top.kp_N_m_s = 1000.0;
  p.top.ki_N_m = 5000.0;
  p.axial.mode = ds::AxialMode::ConstantWob;
  p.axial.wob_N = 100e3;
  p.bit.inertia_kg_m2 = 2.0;
  p.damping.torsional_ratios = {0.01};
  ds::CuttingFrictionParams b = test::rate_law(0.5);
  b.regularisation_rad_s = event ? 0.0 : eps_rad_s;
  ds::ModelOptions o;
  o.event_stick = event;
  ds::DrillStringSystem sys(p, std::make_shared<ds::CuttingFrictionLaw>(b), o);
  Eigen::VectorXd y0 = sys.steady_state();
  const int b_node = sys.nodes() - 1;
  y0[sys.theta_index(b_node) + 1] += 0.5;
  ds::TimeRunOptions t;
  t.duration_s = 20.0;
  t.sample_rate_Hz = 200.0;
  StickSlipRun s;
  long n = 0, stuck = 0;
  const double w_stick = 0.01 * p.top.omega_rad_s();
  s.r = ds::run_time(sys, y0, t, [&](double, const Eigen::VectorXd& y) {
    const double w = sys.node_omega(y.data(), b_node);
    ++n;
    if (std::abs(w) < w_stick) ++stuck;
    if (sys.stuck()) s.rest_exact = s.rest_exact && w == 0.0;
    s.max_rpm = std::max(s.max_rpm, w * 60 / (2 * M_PI));
    s.max_abs_top_torque = std::max(s.max_abs_top_torque, std::abs(sys.top_torque(y.data())));
    return true;
  });
  s.stick_fraction = static_cast<double>(stuck) / static_cast<double>(n);
  return s;
}
}  // namespace

TEST_CASE("stick-slip limit cycle: event-driven stick agrees with regularised friction", "[time][stick]") {
  const StickSlipRun ev = stick_slip(true, 0.0);
  const StickSlipRun rg = stick_slip(false, 0.01);
  INFO("event: stick fraction " << ev.stick_fraction << ", max " << ev.max_rpm << " rpm, "
       << ev.r.stick_events << " sticks / " << ev.r.slip_events << " slips, " << ev.r.stats.steps << " steps");
  INFO("regularised: stick fraction " << rg.stick_fraction << ", max " << rg.max_rpm << " rpm, "
       << rg.r.stats.steps << " steps");
  // A developed cycle: sticks and slips alternate (here also a ~22 Hz stick-slip rattle of the
  // collar mode during the first seconds, which the regularised run shows too).
  CHECK(ev.r.stick_events >= 2);
  CHECK(std::abs(ev.r.stick_events - ev.r.slip_events) <= 1);
  CHECK(ev.rest_exact);
  // No chattering at ω = 0: the sliding direction is held between roots, so the event run
  // costs about as many steps as the smooth one (measured 24.7k vs 34.2k; before the fix,
  // Newton failures at the sign jump took ~2M steps).
  CHECK(ev.r.stats.steps < 2 * rg.r.stats.steps);
  CHECK(ev.max_rpm > 2.0 * 40.0);  // slip phases overshoot the set speed (classic stick-slip)
  // Regularised friction with Ω_ε = 0.01 rad/s approximates the set-valued law: the cycle
  // agrees to a few per cent (measured: stick fraction 0.738 vs 0.737, peak 372.6 rpm both).
  CHECK(rg.stick_fraction == Approx(ev.stick_fraction).margin(0.03));
  CHECK(rg.max_rpm == Approx(ev.max_rpm).epsilon(0.03));
  CHECK(rg.max_abs_top_torque == Approx(ev.max_abs_top_torque).epsilon(0.03));
}

TEST_CASE("extremes: very high RPM, WOB -> 0 and off-bottom depth of cut", "[time][extremes]") {
  auto law = std::make_shared<ds::CuttingFrictionLaw>(test::rate_law(0.3));
  SECTION("1000 rpm runs and the rate law stays positive") {
    ds::StringParams p = test::short_string();
    p.top.rpm = 1000.0;
    ds::DrillStringSystem sys(p, law, {});
    CHECK(sys.operating_point().tob_N_m > 0);
    CHECK(sys.operating_point().dT_domega_at_wob < 0);
    ds::TimeRunOptions t;
    t.duration_s = 0.2;
    const auto r = ds::run_time(sys, sys.steady_state(), t, [](double, const Eigen::VectorXd&) { return true; });
    CHECK(r.t_end_s == Approx(0.2));
  }
  SECTION("WOB = 0: no torque, no cut") {
    const auto a = law->at_wob(10.0, 0.0);
    CHECK(a.tob_N_m == 0.0);
    CHECK(a.doc_m == 0.0);
    // Tiny WOB: depth of cut per revolution tends to 0 from above, never negative loads.
    const auto b = law->at_wob(10.0, 1.0);
    CHECK(b.tob_N_m >= 0.0);
    for (double d : {-1e-2, -1e-4, 0.0}) {
      const auto L = law->evaluate(10.0, d);
      CHECK(L.wob_N >= 0.0);
      CHECK(L.tob_N_m >= 0.0);
    }
  }
  SECTION("hook load with the bit lifting off: WOB stays >= 0") {
    ds::StringParams p = test::short_string();
    p.axial.mode = ds::AxialMode::HookLoad;
    p.axial.wob_N = 2e3;  // nearly off bottom
    ds::DrillStringSystem sys(p, law, {});
    Eigen::VectorXd y0 = sys.steady_state();
    y0[sys.axial_index(sys.nodes() - 1) + 1] -= 0.05;  // bit moving up
    ds::TimeRunOptions t;
    t.duration_s = 0.5;
    t.sample_rate_Hz = 1000;
    double wob_min = 1e9;
    ds::run_time(sys, y0, t, [&](double, const Eigen::VectorXd& y) {
      wob_min = std::min(wob_min, sys.bit_load(y.data()).wob_N);
      return true;
    });
    CHECK(wob_min >= 0.0);
  }
}

TEST_CASE("extremes: very high WOB keeps the exact bit law and a finite, stable solve", "[time][extremes]") {
  // 1.5 MN on an 8.5-in bit (≈ 15× normal): sharp bit, so d = W/(ζ ε a) and TOB = a W/(2ζ(Ω))
  // exactly (Detournay & Defourny 1992 with the rate-dependent ζ).
  const ds::CuttingFrictionParams b = [] {
    ds::CuttingFrictionParams q = test::rate_law(0.5);
    q.wear_flat_m = 0.0;
    return q;
  }();
  auto law = std::make_shared<ds::CuttingFrictionLaw>(b);
  ds::StringParams p = test::short_string();
  p.axial.wob_N = 1.5e6;
  ds::DrillStringSystem sys(p, law, {});
  const double zeta = b.ds_ratio * (1 + b.rate_sensitivity * (p.top.rpm / b.reference_rpm - 1));
  const auto& op = sys.operating_point();
  CHECK(op.doc_m == Approx(p.axial.wob_N / (zeta * b.specific_energy_Pa * b.radius_m)).epsilon(1e-6));
  CHECK(op.tob_N_m == Approx(b.radius_m * p.axial.wob_N / (2 * zeta)).epsilon(1e-6));
  // dT/dΩ = −T β/(Ω_ref ζ/ζ_ref): the slope scales with WOB and stays finite.
  const double w_ref = b.reference_rpm * 2 * M_PI / 60;
  CHECK(op.dT_domega_at_wob == Approx(-op.tob_N_m * b.ds_ratio * b.rate_sensitivity / (w_ref * zeta)).epsilon(1e-4));
  ds::StabilityAnalyzer an(sys, {}, 5);
  const ds::StabilityPoint P = an.at(p.top.rpm, p.axial.wob_N);
  CHECK(std::isfinite(P.max_growth_rate));
  CHECK_FALSE(P.stable);  // |∂T/∂Ω| 15× larger: HFTO modes unstable
  // The time run stays finite (the bit may stick and slip: regularised friction).
  Eigen::VectorXd y0 = sys.steady_state();
  y0[sys.theta_index(sys.nodes() - 1) + 1] += 0.1;
  ds::TimeRunOptions t;
  t.duration_s = 0.2;
  t.sample_rate_Hz = 1000;
  bool finite = true;
  const auto r = ds::run_time(sys, y0, t, [&](double, const Eigen::VectorXd& y) {
    finite = finite && y.allFinite();
    return true;
  });
  CHECK(finite);
  CHECK(r.t_end_s == Approx(0.2));
}

TEST_CASE("extremes: very short stiff elements keep BDF efficient", "[time][extremes]") {
  ds::StringParams p = test::short_string();
  p.sections[1].max_element_m = 0.1;  // 1000 collar elements of 10 cm: ω_max ≈ 6e4 rad/s
  p.sections[0].max_element_m = 10.0;
  auto law = std::make_shared<ds::CuttingFrictionLaw>(test::rate_law(0.1));
  ds::DrillStringSystem sys(p, law, {ds::DocModel::QuasiStatic, ds::DampingModel::Rayleigh});
  Eigen::VectorXd y0 = sys.steady_state();
  y0[sys.theta_index(sys.nodes() - 1) + 1] += 0.1;
  ds::TimeRunOptions t;
  t.duration_s = 0.2;
  t.sample_rate_Hz = 100;
  t.integrator.rtol = 1e-6;
  t.integrator.atol = ds::state_tolerances(sys, 1e-8, 1e-6, 1e-9, 1e-7);
  const auto r = ds::run_time(sys, y0, t, [](double, const Eigen::VectorXd&) { return true; });
  t.integrator.method = ds::Method::DoPri5;
  const auto e = ds::run_time(sys, y0, t, [](double, const Eigen::VectorXd&) { return true; });
  INFO("BDF steps " << r.stats.steps << " rhs " << r.stats.rhs_evals << " (" << r.stats.method << "); "
       << "DoPri5 steps " << e.stats.steps << " rhs " << e.stats.rhs_evals);
  // The explicit method is held to Δt ≲ 3.3/ω_max by stability; BDF steps by accuracy only.
  CHECK(r.stats.rhs_evals * 5 < e.stats.rhs_evals);
  CHECK(r.stats.method.find("band") != std::string::npos);
}

TEST_CASE("extremes: an integrator failure is a clear error, not a crash", "[time][extremes]") {
  ds::StringParams p = test::short_string();
  auto law = std::make_shared<ds::CuttingFrictionLaw>(test::rate_law(0.3));
  ds::DrillStringSystem sys(p, law, {});
  ds::TimeRunOptions t;
  t.duration_s = 1.0;
  t.integrator.max_steps = 5;
  Eigen::VectorXd y0 = sys.steady_state();
  y0[sys.theta_index(sys.nodes() - 1) + 1] += 1.0;
  CHECK_THROWS_AS(ds::run_time(sys, y0, t, [](double, const Eigen::VectorXd&) { return true; }),
                  ds::IntegrationError);
}
