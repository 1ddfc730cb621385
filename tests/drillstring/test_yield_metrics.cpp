// Torsional yield of the string (drillstring/yield.hpp) against the hand-computed section yield
// torques, and the time-run metrics (speed_metrics, fit_growth_rate in metrics.hpp) on signals
// whose amplitude, frequency, stick fraction and growth rate are known exactly.
#include "drillsim/drillstring/metrics.hpp"
#include "drillsim/drillstring/yield.hpp"
#include "test_doubles.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace drillsim;

namespace {
/// τ_y J / (OD/2), τ_y = σ_y/√3, J = π(OD⁴ − ID⁴)/32.
double yield_torque(double od, double id, double sigma_y) {
  return sigma_y / std::sqrt(3.0) * M_PI * (std::pow(od, 4) - std::pow(id, 4)) / 32 / (od / 2);
}
}  // namespace

TEST_CASE("steady yield ratio: TOB plus the viscous drag below each section over its yield torque", "[yield]") {
  ds::StringParams p = test::short_string();  // 600 m drill pipe on 100 m collars, 100 rpm
  p.damping.torsional_viscous_N_m_s = 3.0;
  const double tob = 40e3;
  ds::DrillStringSystem sys(p, std::make_shared<test::LinearLaw>(tob, -10.0, 100 * M_PI / 30), {});
  const double omega = sys.operating_point().omega_rad_s;
  REQUIRE(omega == Approx(100 * M_PI / 30).epsilon(1e-12));
  // Drill pipe: the whole 700 m drags below its top; collars: 100 m.
  const double r_dp = (tob + 3.0 * omega * 700.0) / yield_torque(0.127, 0.1086, 517e6);
  const double r_dc = (tob + 3.0 * omega * 100.0) / yield_torque(0.1715, 0.0714, 517e6);
  REQUIRE(r_dp > r_dc);
  const ds::YieldRatio y = ds::steady_yield_ratio(sys, tob);
  CHECK(y.section == 0);
  CHECK(y.ratio == Approx(r_dp).epsilon(1e-12));
  // A negative TOB loads the string as much as a positive one.
  CHECK(ds::steady_yield_ratio(sys, -tob).ratio == Approx(r_dp).epsilon(1e-12));
}

TEST_CASE("yield monitor: the largest element torque k |twist| over its section's yield torque", "[yield]") {
  // Two 50 m elements of one bar, prescribed top: element 0 twists by theta_1, element 1 by
  // theta_2 - theta_1.
  const ds::StringParams p = test::uniform_bar(100.0, 50.0, ds::MassModel::Lumped);
  ds::DrillStringSystem sys(p, std::make_shared<test::ZeroLaw>(), {});
  REQUIRE(sys.nodes() == 3);
  REQUIRE(sys.theta_index(0) < 0);
  const ds::Section& s = p.sections[0];
  const double k = s.shear_modulus_Pa * s.polar_moment_m4() / 50.0;
  const double Ty = yield_torque(s.od_m, s.id_m, s.yield_strength_Pa);
  ds::TorsionalYieldMonitor mon(sys);
  CHECK(mon.peak_element() == -1);
  CHECK(mon.peak_section() == -1);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(sys.size());
  y[sys.theta_index(1)] = 0.2;
  y[sys.theta_index(2)] = 0.2 - 0.5;  // element 1 twists by -0.5 rad: the larger torque
  mon.sample(y);
  CHECK(mon.peak_element() == 1);
  CHECK(mon.peak_section() == 0);
  CHECK(mon.peak_ratio() == Approx(k * 0.5 / Ty).epsilon(1e-12));
  // A later, smaller twist keeps the peak; a larger one in element 0 replaces it.
  y *= 0.1;
  mon.sample(y);
  CHECK(mon.peak_ratio() == Approx(k * 0.5 / Ty).epsilon(1e-12));
  y.setZero();
  y[sys.theta_index(1)] = 0.8;
  y[sys.theta_index(2)] = 0.8;
  mon.sample(y);
  CHECK(mon.peak_element() == 0);
  CHECK(mon.peak_ratio() == Approx(k * 0.8 / Ty).epsilon(1e-12));
}

TEST_CASE("speed metrics of a pure tone: amplitude, frequency and stick fraction", "[metrics]") {
  // omega = A sin(2 pi f t) at fs = 100 f: |omega| < A/2 for a third of each period.
  const double A = 2.0, f = 10.0, fs = 1000.0;
  const int n = 4001;
  Eigen::VectorXd t(n), w(n);
  for (int i = 0; i < n; ++i) {
    t[i] = i / fs;
    w[i] = A * std::sin(2 * M_PI * f * t[i]);
  }
  const ds::SpeedMetrics m = ds::speed_metrics(t, w, fs, 1.0, 0.5 * A);
  CHECK(m.first == 1000);
  CHECK(m.spectrum.frequency_Hz.size() == (n - 1000) / 2 + 1);
  CHECK(m.dominant_frequency_Hz == Approx(f).epsilon(2e-3));
  CHECK(m.amplitude_rad_s == Approx(A).epsilon(1e-12));  // samples hit the peaks (fs = 100 f)
  // Four crossings of |omega| = A/2 per 100-sample period, each placed to within half a sample.
  CHECK(m.stick_fraction == Approx(1.0 / 3.0).margin(4 * 0.5 / 100.0));
}

TEST_CASE("growth fit: the envelope's rate of a growing and of a decaying oscillation", "[metrics]") {
  const double fs = 2000.0, f = 60.0, w_ref = 2 * M_PI, T = 2.0;
  const int n = static_cast<int>(T * fs) + 1;
  auto signal = [&](double sigma, double a0) {
    Eigen::VectorXd t(n), w(n);
    for (int i = 0; i < n; ++i) {
      t[i] = i / fs;
      w[i] = w_ref + a0 * std::exp(sigma * t[i]) * std::sin(2 * M_PI * f * t[i]);
    }
    return std::make_pair(t, w);
  };
  SECTION("growing: fitted until the envelope reaches 5 % of the reference speed") {
    const double sigma = 3.0, a0 = 0.01;
    const auto [t, w] = signal(sigma, a0);
    ds::GrowthFitOptions o;
    o.unstable = true;
    const ds::GrowthFit g = ds::fit_growth_rate(t, w, fs, f, sigma, w_ref, o);
    CHECK(g.periods == 10);  // f / sigma = 20 periods, clamped to 10
    CHECK(g.start_s == Approx(std::lround(10 * fs / f) / fs).epsilon(1e-12));
    // The moving average of a e^{sigma t} over 1/6 s is 1.04 x the envelope: the level is
    // reached ~13 ms early.
    const double t_level = std::log(0.05 * w_ref / a0) / sigma;
    CHECK(g.end_s == Approx(t_level).margin(0.02));
    CHECK(g.rate_1_s == Approx(sigma).epsilon(1e-3));
  }
  SECTION("decaying, predicted stable: fitted to the end of the run") {
    const double sigma = -2.0;
    const auto [t, w] = signal(sigma, 1.0);
    ds::GrowthFitOptions o;
    const ds::GrowthFit g = ds::fit_growth_rate(t, w, fs, f, sigma, w_ref, o);
    CHECK(g.end_s == Approx(T).epsilon(1e-12));
    CHECK(g.rate_1_s == Approx(sigma).epsilon(1e-3));
  }
  SECTION("a given window, and no fit without a frequency") {
    const auto [t, w] = signal(3.0, 0.01);
    ds::GrowthFitOptions o;
    o.start_s = 0.3;
    o.end_s = 0.6;
    o.unstable = true;
    const ds::GrowthFit g = ds::fit_growth_rate(t, w, fs, f, 3.0, w_ref, o);
    CHECK(g.start_s == 0.3);
    CHECK(g.end_s == 0.6);
    CHECK(g.rate_1_s == Approx(3.0).epsilon(1e-3));
    const ds::GrowthFit none = ds::fit_growth_rate(t, w, fs, std::nan(""), 3.0, w_ref, o);
    CHECK(none.periods == 0);
    CHECK(std::isnan(none.rate_1_s));
  }
}
