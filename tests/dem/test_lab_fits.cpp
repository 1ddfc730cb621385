// Evaluation of lab tests and cut series (dem/lab_fits.hpp) against closed forms: moduli of a
// known curve, the Mohr-Coulomb fit, the weighted trend of means against the rate and the
// mean over replicate specimens.
#include "drillsim/dem/lab_fits.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

using namespace drillsim::dem;

TEST_CASE("dem evaluation: moduli of a known curve and the Mohr-Coulomb fit", "[dem]") {
  std::vector<double> ea, q, el;
  for (int k = 0; k <= 100; ++k) {  // linear to 100 MPa at 2e-3 (E = 50 GPa, nu = 0.25), then softening
    const double e = 2e-5 * k;
    ea.push_back(e);
    q.push_back(k <= 80 ? 50e9 * e : 50e9 * 1.6e-3 - 20e9 * (e - 1.6e-3));
    el.push_back(-0.25 * e);
  }
  const CurveMetrics m = curve_metrics(ea, q, el);
  REQUIRE(m.valid);
  CHECK(m.peak_index == 80u);
  CHECK(m.peak_q_Pa == Approx(80e6));
  CHECK(m.secant_modulus_Pa == Approx(50e9).epsilon(1e-9));
  CHECK(m.tangent_modulus_Pa == Approx(50e9).epsilon(1e-9));
  CHECK(m.poisson_ratio == Approx(0.25).epsilon(1e-9));
  // sigma1 = 100 MPa + 3 sigma3: phi = asin(1/2) = 30 deg, c = 100/(2 sqrt 3) MPa.
  const MohrCoulombFit f = fit_mohr_coulomb({0, 10e6, 20e6}, {100e6, 130e6, 160e6});
  REQUIRE(f.valid);
  CHECK(f.friction_angle_deg == Approx(30.0).epsilon(1e-12));
  CHECK(f.cohesion_Pa == Approx(100e6 / (2 * std::sqrt(3.0))).epsilon(1e-12));
  CHECK(f.residual_rms_Pa < 1e-6);
  const MohrCoulombFit g = fit_mohr_coulomb({0, 10e6, 20e6}, {100e6, 133e6, 160e6});
  CHECK(g.residual_rms_Pa == Approx(std::sqrt((1.0 + 4.0 + 1.0) / 3.0) * 1e6).epsilon(1e-9));
  CHECK_FALSE(fit_mohr_coulomb({10e6}, {100e6}).valid);
}

TEST_CASE("dem evaluation: the weighted trend of means against the rate", "[dem]") {
  // Exactly on a line y = 100 + 0.5 x with unequal errors: slope exact, chi2 = 0, the SE is the
  // weighted-LS closed form 1/sqrt(sum w (x - xbar_w)^2) (not scaled: chi2/dof < 1).
  const std::vector<double> x{30, 60, 90}, s{1.0, 2.0, 4.0};
  std::vector<double> y;
  for (double xi : x) y.push_back(100 + 0.5 * xi);
  const Trend t = fit_trend(x, y, s, 2.0);
  CHECK(t.slope == Approx(0.5).epsilon(1e-12));
  const double w[3] = {1.0, 0.25, 0.0625}, sw = w[0] + w[1] + w[2];
  const double xb = (w[0] * 30 + w[1] * 60 + w[2] * 90) / sw;
  double sxx = 0;
  for (int i = 0; i < 3; ++i) sxx += w[i] * (x[i] - xb) * (x[i] - xb);
  CHECK(t.slope_se == Approx(1 / std::sqrt(sxx)).epsilon(1e-12));
  CHECK(t.chi2_dof == Approx(0.0).margin(1e-20));
  CHECK(t.rel_change == Approx((145.0 - 115.0) / 115.0).epsilon(1e-12));
  CHECK(t.rel_change_se == Approx(145.0 / 115.0 * std::hypot(4.0 / 145.0, 1.0 / 115.0)).epsilon(1e-12));
  CHECK(t.verdict == "rises");
  // Scatter 3x the stated errors: the SE grows by sqrt(chi2/dof), and slope/SE then follows
  // Student's t with n - 2 = 4 degrees of freedom: +-2.776 SE covers the true slope in 95 % of
  // 4000 synthetic series (within 1.5 points; binomial sd 0.34 %). (+-1.96 SE covers only
  // ~88 %: with six speeds a |z| > 2 verdict is less certain than a normal quantile says.)
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N(0.0, 1.0);
  const std::vector<double> xs{30, 45, 60, 75, 90, 105}, ss(6, 1.0);
  int covered = 0;
  const int trials = 4000;
  for (int k = 0; k < trials; ++k) {
    std::vector<double> ys;
    for (double xi : xs) ys.push_back(10 - 0.02 * xi + 3.0 * N(rng));
    const Trend r = fit_trend(xs, ys, ss, 2.0);
    covered += std::abs(r.slope + 0.02) <= 2.776 * r.slope_se;
  }
  CHECK(static_cast<double>(covered) / trials == Approx(0.95).margin(0.015));
  // A flat series has no trend; bad errors or one point give n/a.
  CHECK(fit_trend(x, {100, 100.5, 99.8}, {1, 1, 1}, 2.0).verdict == "no trend");
  CHECK(fit_trend(x, y, {1, 0, 1}, 2.0).verdict == "n/a");
  CHECK(std::isnan(fit_trend({30}, {1}, {1}, 2.0).slope));
  CHECK(fit_trend({60, 60}, {1, 2}, {1, 1}, 2.0).verdict == "n/a");
}

TEST_CASE("dem evaluation: the replicate mean takes the larger of the window and spread errors", "[dem]") {
  // Three specimens 10, 12, 14 +- 0.3: sample SD 2, spread SE 2/sqrt(3) = 1.155 > sqrt(3 x 0.09)/3.
  ReplicateMean r = replicate_mean({10, 12, 14}, {0.3, 0.3, 0.3});
  CHECK(r.mean == Approx(12.0).epsilon(1e-15));
  CHECK(r.spread_se == Approx(2.0 / std::sqrt(3.0)).epsilon(1e-14));
  CHECK(r.se == r.spread_se);
  // Replicates that agree within their errors: the window errors' sqrt(sum se^2)/n wins.
  r = replicate_mean({10.0, 10.1}, {3.0, 4.0});
  CHECK(r.se == Approx(5.0 / 2.0).epsilon(1e-14));
  CHECK(r.spread_se == Approx(0.05).epsilon(1e-12));
  // One specimen: its own error, no spread; none: NaN.
  r = replicate_mean({7.0}, {0.5});
  CHECK(r.mean == 7.0);
  CHECK(r.se == 0.5);
  CHECK(std::isnan(r.spread_se));
  r = replicate_mean({}, {});
  CHECK(std::isnan(r.mean));
  CHECK(std::isnan(r.se));
}
