// Window statistics (coupling/window_stats.hpp): trapezoidal area weights and the stable area
// against hand-computed areas, type-7 quantiles, variance shares that sum to the variance, and
// the draws of the map errors against the normal probabilities they sample.
#include "drillsim/coupling/window_stats.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>

using namespace drillsim;
using namespace drillsim::coupling;

TEST_CASE("area weights integrate the window; the stable area sums the stable nodes' weights", "[window]") {
  Eigen::VectorXd rpm(5), wob(3);
  rpm << 20, 40, 60, 80, 100;  // h = 20 rpm
  wob << 50e3, 75e3, 150e3;    // non-uniform
  const Eigen::MatrixXd w = area_weights(rpm, wob);
  CHECK(w.sum() == Approx(80.0 * 100e3).epsilon(1e-14));
  CHECK(w(0, 0) == Approx(10.0 * 12.5e3).epsilon(1e-14));
  CHECK(w(1, 2) == Approx(20.0 * 50e3).epsilon(1e-14));  // (25 + 75)/2 kN x 20 rpm
  // Stable below 50 rpm: nodes 20 and 40 rpm carry 10 + 20 rpm of each row.
  Eigen::MatrixXd G(3, 5);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 5; ++j) G(i, j) = rpm[j] - 50.0;
  CHECK(stable_area(G, rpm, wob) == Approx(30.0 * 100e3).epsilon(1e-14));
  G(0, 0) = std::nan("");  // not computed: not stable
  CHECK(stable_area(G, rpm, wob) == Approx(30.0 * 100e3 - 10.0 * 12.5e3).epsilon(1e-14));
}

TEST_CASE("quantile: linear between order statistics (type 7)", "[window]") {
  const std::vector<double> v{5, 1, 4, 2, 3};
  CHECK(quantile(v, 0.5) == 3.0);
  CHECK(quantile(v, 0.25) == 2.0);
  CHECK(quantile(v, 0.1) == Approx(1.4).epsilon(1e-14));
  CHECK(quantile(v, 1.0) == 5.0);
  CHECK(quantile(v, 0.0) == 1.0);
  CHECK(std::isnan(quantile({}, 0.5)));
}

TEST_CASE("variance shares: each node's own Ft, Fn and correlation over the variance", "[window]") {
  Sensitivity s{{1.0, 2.0}, {0.0, 2.0}};
  auto shares = variance_shares(s, {});
  CHECK(shares[0] == Approx(1.0 / 9.0).epsilon(1e-14));  // var = 1 + (4 + 4)
  CHECK(shares[1] == Approx(8.0 / 9.0).epsilon(1e-14));
  shares = variance_shares(s, {0.0, 0.5});  // node 1: 4 + 4 + 2 x 0.5 x 2 x 2 = 12
  CHECK(shares[0] == Approx(1.0 / 13.0).epsilon(1e-14));
  CHECK(shares[1] == Approx(12.0 / 13.0).epsilon(1e-14));
  CHECK(variance_shares(Sensitivity{{0.0}, {0.0}}, {})[0] == 0.0);
}

TEST_CASE("window draws: stable areas and slopes sample the map's normal errors", "[window]") {
  ForceMapData d;
  d.speed_m_s = {0.5, 1.0};
  d.doc_m = {1e-3, 2e-3};
  d.ft_N_m = {100, 200, 300, 400};
  d.fn_N_m = {150, 250, 350, 450};
  d.ft_se_N_m = {1, 1, 1, 1};
  d.fn_se_N_m = {0, 0, 0, 0};
  // A 1 x 2 window: node 0 unstable when its slope shift z_0 <= 0 (p = 1/2), node 1 without a
  // single critical shift, stable by its p_unstable = 0.2; the common point's slope 5 + z_1.
  WindowUnderErrors a;
  a.map_key = "map.h5";
  a.data = &d;
  a.growth = Eigen::MatrixXd::Constant(1, 2, -1.0);
  a.p_unstable = (Eigen::MatrixXd(1, 2) << 0.5, 0.2).finished();
  a.critical_shift = (Eigen::MatrixXd(1, 2) << 0.0, std::nan("")).finished();
  a.sensitivities = {Sensitivity{{1, 0, 0, 0}, {0, 0, 0, 0}}, Sensitivity{{0, 0, 0, 0}, {0, 0, 0, 0}}};
  a.point_sensitivity = Sensitivity{{0, 1, 0, 0}, {0, 0, 0, 0}};
  a.point_slope = 5.0;
  WindowUnderErrors same = a;  // another bit on the same map: the same draws
  WindowUnderErrors nominal = a;
  nominal.data = nullptr;
  nominal.growth(0, 1) = 0.3;  // nominal: only node 0 stable
  const Eigen::MatrixXd w = (Eigen::MatrixXd(1, 2) << 2.0, 3.0).finished();
  const int n = 4000;
  const WindowDraws D = window_draws({a, same, nominal}, w, n, 7);
  REQUIRE(D.stable_area.size() == 3);
  REQUIRE(D.stable_area[0].size() == static_cast<std::size_t>(n));
  CHECK(D.stable_area[0] == D.stable_area[1]);
  CHECK(D.point_slope[0] == D.point_slope[1]);
  for (int r = 0; r < n; ++r) {
    CHECK(D.stable_area[2][static_cast<std::size_t>(r)] == 2.0);
    CHECK(D.point_slope[2][static_cast<std::size_t>(r)] == 5.0);
  }
  // Mean area 3 + 2 P(z > 0) = 4 (SE of the mean 0.016); slope mean 5, SD 1 (SE 0.016, 0.011).
  const double mean_area = std::accumulate(D.stable_area[0].begin(), D.stable_area[0].end(), 0.0) / n;
  CHECK(mean_area == Approx(4.0).margin(0.07));
  double m = 0, m2 = 0;
  for (double s : D.point_slope[0]) {
    m += s / n;
    m2 += s * s / n;
  }
  CHECK(m == Approx(5.0).margin(0.07));
  CHECK(std::sqrt(m2 - m * m) == Approx(1.0).margin(0.05));
  // Deterministic in the seed.
  CHECK(window_draws({a}, w, 50, 7).stable_area[0] == window_draws({a}, w, 50, 7).stable_area[0]);
  CHECK(window_draws({a}, w, 50, 7).point_slope[0] != window_draws({a}, w, 50, 8).point_slope[0]);
}

TEST_CASE("boundary error: largest and mean shift of matched crossings, +inf when unmatched", "[window]") {
  const std::vector<std::vector<double>> ref{{60.0, 120.0}, {80.0}, {}};
  BoundaryError e = boundary_error({{61.0, 118.5}, {80.5}, {}}, ref);
  CHECK(e.matched);
  CHECK(e.max_rpm == 1.5);
  CHECK(e.mean_rpm == Approx(3.0 / 3.0).epsilon(1e-15));
  e = boundary_error({{61.0, 118.5}, {}, {}}, ref);  // the second WOB lost its crossing
  CHECK_FALSE(e.matched);
  CHECK(std::isinf(e.max_rpm));
  CHECK(e.mean_rpm == Approx(2.5 / 2.0).epsilon(1e-15));
  CHECK(boundary_error({{}, {}, {}}, {{}, {}, {}}).mean_rpm == 0.0);
}
