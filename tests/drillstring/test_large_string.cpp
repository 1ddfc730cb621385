// The sparse path for large strings (docs/STRING_NUMERICS.md, "Large strings") against the
// dense reference on small strings: Lanczos modes, the low-rank modal damping, the
// shift-invert Arnoldi stability search and the time run with a sparse band Jacobian; and a
// test-sized long string (2.5 km, 1 m elements) on the sparse path against the exact modes
// of the discrete chain.
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/drillstring/time_domain.hpp"
#include "test_doubles.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <utility>
#include <vector>

using namespace drillsim;

namespace {
using test::hfto_string;
std::shared_ptr<ds::BitRockLaw> hfto_law() { return std::make_shared<ds::CuttingFrictionLaw>(test::rate_law(0.5)); }

ds::ModelOptions path(ds::MatrixPath m, int damping_modes) {
  ds::ModelOptions o;
  o.matrices = m;
  o.damping_modes = damping_modes;
  return o;
}
}  // namespace

TEST_CASE("sparse Lanczos modes equal the dense solve", "[large]") {
  for (auto mass : {ds::MassModel::Lumped, ds::MassModel::Consistent}) {
    ds::StringParams p = hfto_string(10.0, 1.0);  // 381 nodes
    p.mass = mass;
    const ds::StringFE fe = ds::discretise(p);
    for (int first : {0, 1}) {  // free top (a rigid mode) and fixed top
      const ds::Modes d = ds::modal_analysis(Eigen::MatrixXd(fe.torsion.K), Eigen::MatrixXd(fe.torsion.M), first);
      const ds::Modes s = ds::lowest_modes(fe.torsion.K, fe.torsion.M, first, 40);
      REQUIRE(s.omega_rad_s.size() == 40);
      const double wmax = s.omega_rad_s[39];
      for (int k = 0; k < 40; ++k) {
        INFO("mass " << static_cast<int>(mass) << " first " << first << " mode " << k);
        if (k == 0 && first == 0) {  // the rigid rotation: ω is the square root of rounding
          CHECK(s.omega_rad_s[0] <= 1e-6 * d.omega_rad_s.maxCoeff());
          continue;
        }
        // Rounding of the shifted factorisation: 1e-9 of the band's top frequency.
        CHECK(std::abs(s.omega_rad_s[k] - d.omega_rad_s[k]) <= 1e-9 * wmax);
        // The same shape (sign fixed at the bit).
        CHECK((s.shapes.col(k) - d.shapes.col(k)).norm() <= 1e-6 * d.shapes.col(k).norm());
      }
    }
  }
}

TEST_CASE("a 2.5 km bar with 1 m elements on the sparse path has the exact modes of its chain", "[large]") {
  // Fixed–free lumped chain of n equal elements (end mass m/2): ω_k = 2 √(k_e/m_e) ·
  // sin((2k − 1)π / (4n)) exactly (the discrete wave of the chain; the continuous bar's
  // (2k − 1)πc/(2L) is its limit).
  const double L = 2500.0;
  const ds::StringParams p = test::uniform_bar(L, 1.0, ds::MassModel::Lumped);
  const ds::DrillStringSystem sys(p, std::make_shared<test::ZeroLaw>(), {});
  REQUIRE(sys.sparse());  // 2500 free DOFs: above the dense limit
  const ds::Section& s = p.sections[0];
  const double ke = s.shear_modulus_Pa * s.polar_moment_m4() / 1.0, me = s.density_kg_m3 * s.polar_moment_m4() * 1.0;
  const ds::Modes m = ds::string_modes(sys.torsion_K_free(), sys.torsion_M_free(), 0, 200);
  REQUIRE(m.omega_rad_s.size() == 200);
  for (int k = 1; k <= 200; ++k) {
    const double exact = 2.0 * std::sqrt(ke / me) * std::sin((2 * k - 1) * M_PI / (4.0 * 2500));
    INFO("mode " << k);
    CHECK(m.omega_rad_s[k - 1] == Approx(exact).epsilon(1e-9));
  }
}

TEST_CASE("low-rank modal damping: every mode gives the dense matrix, fewer modes the stated residual", "[large]") {
  const ds::StringParams p = hfto_string(20.0, 2.0);
  const ds::StringFE fe = ds::discretise(p);
  const std::vector<double> ratios{0.01, 0.02, 0.005};
  const int n = fe.nodes();
  const Eigen::MatrixXd Cd = ds::modal_damping_matrix(Eigen::MatrixXd(fe.torsion.K), Eigen::MatrixXd(fe.torsion.M), ratios);
  const ds::LowRankDamping all = ds::low_rank_modal_damping(fe.torsion.K, fe.torsion.M, ratios, n);
  CHECK(all.beta == 0.0);
  CHECK((all.dense() - Cd).norm() <= 1e-10 * Cd.norm());
  const int m = 30;
  const ds::LowRankDamping lr = ds::low_rank_modal_damping(fe.torsion.K, fe.torsion.M, ratios, m);
  const ds::Modes d = ds::modal_analysis(Eigen::MatrixXd(fe.torsion.K), Eigen::MatrixXd(fe.torsion.M), 0);
  const Eigen::MatrixXd D = d.shapes.transpose() * lr.dense() * d.shapes;
  // Mode 0 is the rigid rotation (free top): undamped. Modes 1..m−1 exact, above ζ = β ω / 2.
  CHECK(std::abs(D(0, 0)) <= 1e-9 * D(1, 1));
  for (int k = 1; k < m; ++k)
    CHECK(D(k, k) / (2 * d.omega_rad_s[k]) == Approx(ds::modal_ratio(ratios, k - 1)).epsilon(1e-8));
  const double wm = d.omega_rad_s[m - 1];
  CHECK(lr.beta == Approx(2 * 0.005 / wm).epsilon(1e-12));
  for (int k : {m, m + 10, n - 1})
    CHECK(D(k, k) / (2 * d.omega_rad_s[k]) == Approx(0.005 * d.omega_rad_s[k] / wm).epsilon(1e-7));
  CHECK(std::abs(D(m - 1, m + 3)) <= 1e-8 * D(m + 3, m + 3));  // still diagonal in modal coordinates
}

TEST_CASE("shift-invert Arnoldi finds the least-stable eigenvalue of the dense solve", "[large]") {
  // 40 m / 2 m mesh of the HFTO string: 106 DOFs, 212 states (the map of docs/PERFORMANCE.md),
  // at three corners of the map and the unstable HFTO point (60 rpm, 100 kN), incl. the
  // +164 1/s real root at 20 rpm / 200 kN.
  const ds::StringParams p = hfto_string(40.0, 2.0);
  ds::StabilityOptions so;
  so.low_rank_update = false;
  for (int dm : {200, 40}) {  // every mode exactly damped; 40 modes + the residual
    const ds::DrillStringSystem sp(p, hfto_law(), path(ds::MatrixPath::Sparse, dm));
    const ds::DrillStringSystem de(p, hfto_law(), path(ds::MatrixPath::Dense, dm));
    ds::StabilityAnalyzer as(sp, so, 5), ad(de, so, 5);
    double worst = 0, worst_model = 0;
    int verdicts = 0, points = 0;
    // The residual model at the two points that matter most (the real root, the HFTO point).
    std::vector<std::pair<double, double>> pts{{20.0, 200e3}, {60.0, 100e3}, {200.0, 20e3}, {20.0, 20e3}};
    if (dm < 106) pts.resize(2);
    for (const auto& [rpm, wob] : pts) {
        const ds::StabilityPoint Ps = as.at(rpm, wob);
        // Reference for the same state matrix (the sparse path's damping), dense eigen solve.
        Eigen::EigenSolver<Eigen::MatrixXd> es(as.state_matrix(), false);
        double ref = -1e300;
        for (int i = 0; i < es.eigenvalues().size(); ++i)
          if (std::abs(es.eigenvalues()[i]) > 1e-10 * es.eigenvalues().cwiseAbs().maxCoeff())
            ref = std::max(ref, es.eigenvalues()[i].real());
        const ds::StabilityPoint Pd = ad.at(rpm, wob);
        INFO("damping modes " << dm << " at " << rpm << " rpm, " << wob << " N: sparse " << Ps.max_growth_rate
                              << ", same matrix dense " << ref << ", dense modal " << Pd.max_growth_rate);
        CHECK(std::abs(Ps.max_growth_rate - ref) <= 1e-7);
        worst = std::max(worst, std::abs(Ps.max_growth_rate - ref));
        worst_model = std::max(worst_model, std::abs(Ps.max_growth_rate - Pd.max_growth_rate));
        verdicts += Ps.stable == Pd.stable ? 0 : 1;
        ++points;
        if (dm >= 106) CHECK(std::abs(Ps.max_growth_rate - Pd.max_growth_rate) <= 1e-7);  // the same model
      }
    CHECK(verdicts == 0);
    WARN("damping modes " << dm << ": search error " << worst << " 1/s, damping-model error " << worst_model
                          << " 1/s over " << points << " points");
  }
}

TEST_CASE("a time run on the sparse path follows the dense path", "[large]") {
  // The quickstart mesh (211 nodes) at the unstable 60 rpm / 100 kN point, 0.5 s of the
  // linear growth; every mode exactly damped, so both paths integrate the same ODE.
  const ds::StringParams p = hfto_string(20.0, 1.0);
  const ds::DrillStringSystem sp(p, hfto_law(), path(ds::MatrixPath::Sparse, 1000));
  const ds::DrillStringSystem de(p, hfto_law(), path(ds::MatrixPath::Dense, 1000));
  auto run = [&](const ds::DrillStringSystem& sys, std::string& method) {
    ds::TimeRunOptions o;
    o.duration_s = 0.5;
    o.sample_rate_Hz = 2000;
    o.integrator = ds::default_integrator_options(sys);
    o.integrator.rtol = 1e-9;
    for (double& a : o.integrator.atol) a *= 1e-3;
    Eigen::VectorXd y0 = sys.steady_state();
    const int b = sys.nodes() - 1;
    y0[sys.theta_index(b) + 1] += 0.01;
    std::vector<double> w;
    const ds::TimeRunResult r = ds::run_time(sys, y0, o, [&](double, const Eigen::VectorXd& y) {
      w.push_back(sys.node_omega(y.data(), b));
      return true;
    });
    method = r.stats.method;
    return w;
  };
  std::string ms, md;
  const std::vector<double> ws = run(sp, ms), wd = run(de, md);
  CHECK(ms.find("band") != std::string::npos);
  REQUIRE(ws.size() == wd.size());
  double err = 0;
  for (std::size_t i = 0; i < ws.size(); ++i) err = std::max(err, std::abs(ws[i] - wd[i]));
  // 1e-9 tolerances: the two runs agree to 1e-4 of the 0.01 rad/s kick.
  CHECK(err <= 1e-6);
}

TEST_CASE("continuation along map rows gives the dense map's least-stable eigenvalues", "[stability]") {
  // The 212-state string on a 12 × 6 map (RPM 20–200 × WOB 20–200 kN): each row's first
  // point by the rank-one update afresh, the others continued from their neighbour, against
  // the dense eigen solve. Exact to the checks of the rank-one update (1e-7 1/s), same verdicts.
  const ds::DrillStringSystem sys(hfto_string(40.0, 2.0), hfto_law(), {});
  ds::StabilityOptions dense;
  dense.low_rank_update = false;
  ds::StabilityAnalyzer ac(sys, {}, 1), ad(sys, dense, 1);
  const int n = 12, rows = 6;
  double worst = 0;
  int verdicts = 0;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < n; ++j) {
      const double rpm = 20.0 + 180.0 * j / (n - 1), wob = 20e3 + 180e3 * i / (rows - 1);
      const ds::StabilityPoint Pc = j == 0 ? ac.at(rpm, wob) : ac.next(rpm, wob);
      const ds::StabilityPoint Pd = ad.at(rpm, wob);
      INFO(rpm << " rpm, " << wob << " N: continued " << Pc.max_growth_rate << ", dense " << Pd.max_growth_rate);
      CHECK(std::abs(Pc.max_growth_rate - Pd.max_growth_rate) <= 1e-7);
      worst = std::max(worst, std::abs(Pc.max_growth_rate - Pd.max_growth_rate));
      verdicts += Pc.stable == Pd.stable ? 0 : 1;
    }
  CHECK(verdicts == 0);
  // Most points are solved by continuation (84 % on a 12 × 12 grid, 16 rpm steps; the rest
  // by the fresh search, counted).
  // (A point after a dense fallback has no roots to continue from: it is solved afresh.)
  CHECK(ac.continuation_points() + ac.continuation_failures() + ac.dense_fallbacks() >= rows * (n - 1));
  CHECK(ac.continuation_points() >= rows * (n - 1) * 3 / 4);
  WARN("continuation: max error " << worst << " 1/s, " << ac.continuation_failures() << " of " << rows * (n - 1)
                                   << " continued points solved afresh, " << ac.dense_fallbacks() << " dense");
}
