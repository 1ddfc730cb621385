// Linear stability: the one-DOF boundary s = −c, eigenvalues vs the time-domain growth rate,
// the Hohl et al. (2015) criterion, and the analytic Jacobian against finite differences.
#include "drillsim/drillstring/metrics.hpp"
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/drillstring/time_domain.hpp"
#include "test_doubles.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>

using namespace drillsim;


TEST_CASE("one-DOF torsional oscillator loses stability exactly at s = -c", "[stability]") {
  const ds::StringParams p = test::one_dof(0.05, 50e3);
  const ds::StringFE fe = ds::discretise(p);
  const double J = fe.torsion.M.coeff(1, 1), k = fe.torsion.K.coeff(1, 1);
  const double c = 2 * 0.05 * std::sqrt(k * J);
  const double w0 = p.top.omega_rad_s();
  for (double f : {0.5, 0.999999, 1.000001, 2.0}) {
    const double s = -c * f;
    auto law = std::make_shared<test::LinearLaw>(3000.0, s, w0);
    ds::DrillStringSystem sys(p, law, {});
    ds::StabilityAnalyzer an(sys, {}, 1);
    const ds::StabilityPoint P = an.at(p.top.rpm, p.axial.wob_N);
    INFO("s/c = " << -f);
    // Re λ = −(c + s)/(2J), exact to rounding (1e-9 relative to c/2J).
    CHECK(P.max_growth_rate == Approx(-(c + s) / (2 * J)).margin(1e-9 * c / (2 * J)));
    CHECK(P.stable == (f < 1.0));
    CHECK(P.modes.at(0).hohl_unstable == (f > 1.0));
  }
}

TEST_CASE("analytic Jacobian matches finite differences of the right-hand side", "[stability]") {
  struct Variant { const char* name; ds::AxialMode axial; ds::DocModel doc; ds::MassModel mass; };
  const Variant variants[] = {
      {"constant WOB, lumped", ds::AxialMode::ConstantWob, ds::DocModel::QuasiStatic, ds::MassModel::Lumped},
      {"constant WOB, consistent", ds::AxialMode::ConstantWob, ds::DocModel::QuasiStatic, ds::MassModel::Consistent},
      {"hook load, quasi-static", ds::AxialMode::HookLoad, ds::DocModel::QuasiStatic, ds::MassModel::Lumped},
      {"top velocity, regenerative", ds::AxialMode::TopVelocity, ds::DocModel::Regenerative, ds::MassModel::Lumped},
  };
  for (const auto& v : variants) {
    ds::StringParams p = test::short_string();
    p.sections[0].max_element_m = 100.0;
    p.sections[1].max_element_m = 20.0;
    p.axial.mode = v.axial;
    p.axial.top_velocity_m_s = 0.004;
    p.mass = v.mass;
    p.damping.torsional_viscous_N_m_s = 0.5;
    ds::ModelOptions o;
    o.doc = v.doc;
    o.delay_cells = 12;
    auto law = std::make_shared<ds::CuttingFrictionLaw>(test::rate_law(0.3));
    ds::DrillStringSystem sys(p, law, o);
    Eigen::VectorXd y = sys.steady_state();
    // Perturb away from the steady state (small, so smoothing kinks are not crossed).
    for (int i = 0; i < y.size(); ++i) y[i] += 1e-4 * std::sin(1.7 * i + 0.3);
    const int n = sys.size();
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n), Jfd(n, n);
    sys.jacobian(0.0, y.data(), J);
    Eigen::VectorXd f0(n), f1(n), f2(n);
    for (int j = 0; j < n; ++j) {
      const double h = 1e-6 * std::max(1e-2, std::abs(y[j]));
      Eigen::VectorXd yp = y, ym = y;
      yp[j] += h;
      ym[j] -= h;
      sys.rhs(0.0, yp.data(), f1.data());
      sys.rhs(0.0, ym.data(), f2.data());
      Jfd.col(j) = (f1 - f2) / (2 * h);
    }
    INFO(v.name);
    // Central differences: agreement within 1e-5 of the Jacobian's scale.
    CHECK((J - Jfd).cwiseAbs().maxCoeff() <= 1e-5 * J.cwiseAbs().maxCoeff());
    // And the steady state is an equilibrium of the unperturbed system.
    const Eigen::VectorXd ys = sys.steady_state();
    sys.rhs(0.0, ys.data(), f0.data());
    CHECK(f0.cwiseAbs().maxCoeff() < 1e-8 * J.cwiseAbs().maxCoeff() * std::max(1.0, ys.cwiseAbs().maxCoeff()));
  }
}

TEST_CASE("time-domain growth rate matches Re(lambda) within 2 %", "[stability][time]") {
  ds::StringParams p = test::short_string();
  p.top.rpm = 40.0;  // a 62 Hz BHA mode is the most unstable here
  auto law = std::make_shared<ds::CuttingFrictionLaw>(test::rate_law(0.6));
  ds::DrillStringSystem sys(p, law, {});
  ds::StabilityAnalyzer an(sys, {}, 30);
  const ds::StabilityPoint P = an.at(p.top.rpm, p.axial.wob_N);
  REQUIRE(P.max_growth_rate > 0);  // this point is unstable (HFTO)
  INFO("predicted growth " << P.max_growth_rate << " 1/s at " << P.max_growth_frequency_Hz << " Hz");
  // Linear regime: steady drilling plus a tiny multiple of the most unstable eigenvector, so
  // the response is that one mode (λ and its conjugate) growing at Re λ.
  Eigen::EigenSolver<Eigen::MatrixXd> es(an.state_matrix());
  int kmax = 0;
  for (int k = 0; k < es.eigenvalues().size(); ++k)
    if (es.eigenvalues()[k].real() > es.eigenvalues()[kmax].real()) kmax = k;
  const int ib = sys.theta_index(sys.nodes() - 1);
  const Eigen::VectorXcd vc = es.eigenvectors().col(kmax);
  // Rotate the phase so that the bit-velocity entry is real, then scale it to 1e-7 rad/s: far
  // above the rounding of the right-hand side at the static twist (~1e-8 rad/s² against
  // |λ| 1e-7 ≈ 4e-5 rad/s²; a 1e-9 kick was within a few per cent of that noise), and after
  // the growth e^12 still 0.4 % of the bit speed (linear).
  const Eigen::VectorXd v = (vc * std::conj(vc[ib + 1]) / std::norm(vc[ib + 1])).real();
  Eigen::VectorXd y0 = sys.steady_state() + 1e-7 * v;
  ds::TimeRunOptions o;
  o.sample_rate_Hz = 40.0 * std::max(10.0, P.max_growth_frequency_Hz);
  // Long enough for the unstable mode to dominate; short enough to stay linear.
  o.duration_s = std::min(6.0, 12.0 / P.max_growth_rate);
  o.integrator.rtol = 1e-9;
  o.integrator.atol = ds::state_tolerances(sys, 1e-14, 1e-12, 1e-14, 1e-12);
  std::vector<double> t, w;
  ds::run_time(sys, y0, o, [&](double tt, const Eigen::VectorXd& y) {
    t.push_back(tt);
    w.push_back(y[ib + 1]);
    return true;
  });
  const Eigen::VectorXd T = Eigen::Map<Eigen::VectorXd>(t.data(), t.size());
  const Eigen::VectorXd W = Eigen::Map<Eigen::VectorXd>(w.data(), w.size());
  const double sigma = ds::envelope_growth_rate(T, W, 0.5 * o.duration_s, o.duration_s);
  INFO("samples " << T.size() << " w(end) " << W[W.size() - 1] << " w(mid) " << W[W.size() / 2]);
  CHECK(sigma == Approx(P.max_growth_rate).epsilon(0.02));
}

TEST_CASE("Hohl criterion agrees with the eigenvalues for lightly damped modes", "[stability]") {
  ds::StringParams p = test::short_string();
  auto law = std::make_shared<ds::CuttingFrictionLaw>(test::rate_law(0.3));
  ds::DrillStringSystem sys(p, law, {});
  ds::StabilityAnalyzer an(sys, {}, 12);
  const ds::StabilityPoint P = an.at(p.top.rpm, p.axial.wob_N);
  int checked = 0;
  for (std::size_t k = 1; k < P.modes.size(); ++k) {  // skip the controller mode
    const auto& m = P.modes[k];
    INFO("mode " << k << " f=" << m.frequency_Hz << " D=" << m.damping_ratio << " hohl=" << m.hohl_growth_rate
                 << " eig=" << m.growth_rate);
    // The verdict agrees for every mode; the growth rate to first order (within 5 % of 2Dω)
    // for the lightly damped ones (D < 2 %; the controller-affected first mode has D ≈ 3 %).
    CHECK(m.hohl_unstable == (m.growth_rate > 0));
    if (m.damping_ratio < 0.02) {
      CHECK(std::abs(m.growth_rate - m.hohl_growth_rate) < 0.05 * m.hohl_damping);
      ++checked;
    }
  }
  CHECK(checked >= 9);
}

TEST_CASE("modal projection converges to the full eigenvalues", "[stability]") {
  ds::StringParams p = test::short_string();
  auto law = std::make_shared<ds::CuttingFrictionLaw>(test::rate_law(0.6));
  ds::DrillStringSystem sys(p, law, {});
  ds::StabilityAnalyzer full(sys, {ds::StabilityMethod::Full, 0}, 10);
  for (double rpm : {40.0, 80.0, 160.0}) {
    const double ref = full.at(rpm, 80e3).max_growth_rate;
    double prev = std::numeric_limits<double>::infinity();
    for (int nm : {20, 40, 60}) {
      ds::StabilityAnalyzer red(sys, {ds::StabilityMethod::Modal, nm}, 10);
      const double err = std::abs(red.at(rpm, 80e3).max_growth_rate - ref);
      INFO("rpm " << rpm << " modes " << nm << " error " << err << " of " << ref);
      CHECK(err <= prev);  // refinement never makes it worse
      prev = err;
    }
    // 60 of 81 modes: within 0.1 % (measured 0.05 % at 40 rpm where a 62 Hz BHA mode leads).
    CHECK(prev <= 1e-3 * std::abs(ref));
  }
}

TEST_CASE("low-rank update reproduces the dense eigenvalues", "[stability]") {
  // Torsion at constant WOB (rank-one bit coupling), on the full state matrix and on the modal
  // projection, over speeds and WOBs from near-stick to fast drilling: every eigenvalue agrees
  // with the dense solve to 1e-8 relative. With axial DOFs the analyzer solves densely.
  auto law = std::make_shared<ds::CuttingFrictionLaw>(test::rate_law(0.6));
  for (bool axial : {false, true}) {
    ds::StringParams p = test::short_string();
    if (axial) p.axial.mode = ds::AxialMode::HookLoad;
    ds::DrillStringSystem sys(p, law, {});
    for (auto method : {ds::StabilityMethod::Full, ds::StabilityMethod::Modal}) {
      ds::StabilityAnalyzer fast(sys, {method, 40, true}, 5), dense(sys, {method, 40, false}, 5);
      int points = 0;
      for (double rpm : {20.0, 60.0, 120.0, 300.0})
        for (double wob : {20e3, 80e3, 150e3}) {
          const ds::StabilityPoint A = fast.at(rpm, wob), B = dense.at(rpm, wob);
          ++points;
          INFO((axial ? "axial" : "torsion") << (method == ds::StabilityMethod::Full ? " full " : " modal ")
               << rpm << " rpm " << wob << " N");
          REQUIRE(A.eigenvalues.size() == B.eigenvalues.size());
          double worst = 0;
          for (Eigen::Index i = 0; i < B.eigenvalues.size(); ++i) {
            double d = std::numeric_limits<double>::infinity();
            for (Eigen::Index j = 0; j < A.eigenvalues.size(); ++j)
              d = std::min(d, std::abs(A.eigenvalues[j] - B.eigenvalues[i]));
            worst = std::max(worst, d / std::max(1.0, std::abs(B.eigenvalues[i])));
          }
          CHECK(worst < 1e-8);
          CHECK(A.max_growth_rate == Approx(B.max_growth_rate).epsilon(1e-8).margin(1e-9));
        }
      INFO("dense fallbacks " << fast.dense_fallbacks() << " of " << points);
      if (axial) {
        CHECK(fast.low_rank_points() + fast.dense_fallbacks() == 0);
      } else {
        CHECK(fast.low_rank_points() + fast.dense_fallbacks() == points);
        CHECK(fast.dense_fallbacks() <= points / 4);  // the fast path carries the map
      }
    }
  }
}
