// The RPM x WOB stability grid (coupling/stability_grid.hpp): on a one-DOF string every cell is
// the exact growth rate -(c + s)/(2J) of its torque slope s; the grid is bitwise the same for
// any thread count and task split; continuation agrees with fresh solves; a stop ends it.
#include "../drillstring/test_doubles.hpp"
#include "coupling_fixtures.hpp"
#include "drillsim/coupling/stability_grid.hpp"
#include "drillsim/coupling/uncertainty.hpp"

#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <memory>
#include <vector>

using namespace drillsim;
using namespace drillsim::coupling;

namespace {

struct OneDof {
  ds::StringParams p;
  std::shared_ptr<MapBitLaw> law;
  double c = 0, J = 0;
};

/// The one-DOF string of test_uncertainty.cpp on a synthetic map law whose slope at 60 rpm and
/// 50 kN is -0.9 c (stable, near the threshold s = -c).
OneDof one_dof_on_map() {
  const double wob = 50e3, zeta_d = 0.05, r = 0.05, w = 0.02;
  OneDof o;
  o.p = test::one_dof(zeta_d, wob);
  const ds::StringFE fe = ds::discretise(o.p);
  o.J = fe.torsion.M.coeff(1, 1);
  const double k = fe.torsion.K.coeff(1, 1);
  o.c = 2 * zeta_d * std::sqrt(k * o.J);
  const double Om0 = o.p.top.omega_rad_s();
  SyntheticRateParams sp;
  sp.reference_speed_m_s = Om0 * r;
  sp.rate_sensitivity = 0.9 * o.c * sp.reference_speed_m_s * sp.ds_ratio / (r * r * wob);
  const ForceMapData m =
      test::sample_map(SyntheticRateLaw(sp), {0, 0.5 * sp.reference_speed_m_s, 2 * sp.reference_speed_m_s}, {1e-4, 5e-3, 5e-2});
  o.law = std::make_shared<MapBitLaw>(std::make_shared<ForceMap>(m, test::extrapolating_speed_doc()), test::one_cutter_bit(r, w),
                                      MapLawOptions{0.0});
  return o;
}

struct Grid {
  Eigen::MatrixXd G, S;  ///< growth rate, torque slope (wob x rpm)
  std::vector<int> rows_done;
  std::size_t tasks = 0;
};

Grid solve(const OneDof& o, const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob, StabilityGridOptions opt) {
  Grid g;
  g.G = Eigen::MatrixXd::Constant(wob.size(), rpm.size(), std::nan(""));
  g.S = g.G;
  g.rows_done.assign(static_cast<std::size_t>(wob.size()), 0);
  const int n = stability_grid_workers(rpm.size(), wob.size(), opt);
  std::vector<std::unique_ptr<ds::DrillStringSystem>> systems;
  std::vector<std::unique_ptr<ds::StabilityAnalyzer>> analyzers;
  for (int w = 0; w < n; ++w) {
    systems.push_back(std::make_unique<ds::DrillStringSystem>(o.p, o.law, ds::ModelOptions{}));
    analyzers.push_back(std::make_unique<ds::StabilityAnalyzer>(*systems.back(), ds::StabilityOptions{}, 1));
  }
  g.tasks = stability_grid(rpm, wob, opt, [&](int w) {
    REQUIRE(w < n);
    StabilityGridWorker sw;
    sw.analyzer = analyzers[static_cast<std::size_t>(w)].get();
    sw.point = [&](Eigen::Index i, Eigen::Index j, const ds::StabilityPoint& q) {
      g.G(i, j) = q.max_growth_rate;
      g.S(i, j) = q.torque_slope;
    };
    sw.row_done = [&](Eigen::Index i) {
      for (Eigen::Index j = 0; j < rpm.size(); ++j) CHECK(std::isfinite(g.G(i, j)));  // after the row's points
      ++g.rows_done[static_cast<std::size_t>(i)];
    };
    return sw;
  });
  return g;
}

/// The one-DOF string and an RPM x WOB window of n_rpm x n_wob points.
struct Window {
  OneDof o = one_dof_on_map();
  Eigen::VectorXd rpm, wob;
};
Window window(long n_rpm, double rpm_lo, double rpm_hi, long n_wob, double wob_lo, double wob_hi) {
  Window w;
  w.rpm = Eigen::VectorXd::LinSpaced(n_rpm, rpm_lo, rpm_hi);
  w.wob = Eigen::VectorXd::LinSpaced(n_wob, wob_lo, wob_hi);
  return w;
}

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index k = 0; k < a.size(); ++k)
    if (!(a(k) == b(k))) return false;
  return true;
}

}  // namespace

TEST_CASE("stability grid: each cell is the one-DOF growth rate of its slope, for any threads and task split",
          "[coupling][stability_grid]") {
  const auto [o, rpm, wob] = window(5, 30.0, 120.0, 4, 30e3, 70e3);
  StabilityGridOptions opt;
  const Grid ref = solve(o, rpm, wob, opt);
  CHECK(ref.tasks == 4);
  bool stable = false, unstable = false;
  for (Eigen::Index i = 0; i < wob.size(); ++i) {
    CHECK(ref.rows_done[static_cast<std::size_t>(i)] == 1);
    for (Eigen::Index j = 0; j < rpm.size(); ++j) {
      // J theta'' + (c + s) theta' + k theta = 0: Re(lambda) = -(c + s)/(2J) while underdamped.
      const double exact = -(o.c + ref.S(i, j)) / (2 * o.J);
      CHECK(ref.G(i, j) == Approx(exact).margin(1e-8 * o.c / (2 * o.J)));
      stable = stable || ref.G(i, j) < 0;
      unstable = unstable || ref.G(i, j) > 0;
    }
  }
  CHECK(stable);  // the window holds both sides of the threshold
  CHECK(unstable);
  for (int threads : {2, 3, 8}) {
    opt.threads = threads;
    opt.tasks = StabilityGridOptions::Tasks::Rows;
    const Grid rows = solve(o, rpm, wob, opt);
    CHECK(same_bits(rows.G, ref.G));
    opt.tasks = StabilityGridOptions::Tasks::Points;
    const Grid points = solve(o, rpm, wob, opt);
    CHECK(points.tasks == 20);
    CHECK(same_bits(points.G, ref.G));
    CHECK(same_bits(points.S, ref.S));
  }
  CHECK(stability_grid_workers(rpm.size(), wob.size(), opt) == 8);
  opt.tasks = StabilityGridOptions::Tasks::Rows;
  CHECK(stability_grid_workers(rpm.size(), wob.size(), opt) == 4);  // one worker per row at most
}

TEST_CASE("stability grid: continuation along the rows agrees with fresh solves; a stop ends the grid",
          "[coupling][stability_grid]") {
  const auto [o, rpm, wob] = window(6, 40.0, 100.0, 3, 40e3, 60e3);
  StabilityGridOptions opt;
  opt.threads = 2;
  const Grid fresh = solve(o, rpm, wob, opt);
  opt.continuation = true;
  const Grid cont = solve(o, rpm, wob, opt);
  for (Eigen::Index k = 0; k < fresh.G.size(); ++k)
    CHECK(cont.G(k) == Approx(fresh.G(k)).margin(1e-9 * o.c / (2 * o.J)));
  opt.continuation = true;
  opt.tasks = StabilityGridOptions::Tasks::Points;
  CHECK_THROWS_AS(solve(o, rpm, wob, opt), std::invalid_argument);
  opt.continuation = false;
  std::atomic<int> asked{0};
  opt.proceed = [&] { return ++asked <= 5; };  // five tasks, then stop
  opt.threads = 1;
  const Grid stopped = solve(o, rpm, wob, opt);
  CHECK(stopped.tasks == 5);
  long solved = 0;
  for (Eigen::Index k = 0; k < stopped.G.size(); ++k) solved += std::isfinite(stopped.G(k)) ? 1 : 0;
  CHECK(solved == 5);
}
