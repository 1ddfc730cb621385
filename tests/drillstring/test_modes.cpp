// Modal analysis of a uniform fixed–free bar against ω_k = (2k−1)πc/(2L), and the
// convergence order of the FE discretisation (lumped and consistent mass: O(h²)).
#include "drillsim/drillstring/system.hpp"
#include "test_doubles.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace drillsim;

namespace {
double exact(int k, double c, double L) { return (2 * k - 1) * M_PI * c / (2 * L); }

// Relative error of mode k (1-based) for the torsional or axial bar with ne elements.
double mode_error(bool torsion, ds::MassModel mass, int ne, int k) {
  const double L = 1000.0;
  const ds::StringParams p = test::uniform_bar(L, L / ne, mass);
  const ds::StringFE fe = ds::discretise(p);
  const ds::BarModel& b = torsion ? fe.torsion : fe.axial;
  const ds::Modes m = ds::modal_analysis(b.K, b.M, 1);  // node 0 fixed
  const double c = torsion ? p.sections[0].torsional_wave_speed_m_s() : p.sections[0].axial_wave_speed_m_s();
  return m.omega_rad_s[k - 1] / exact(k, c, L) - 1.0;
}
}  // namespace

TEST_CASE("uniform bar eigenfrequencies match the fixed-free solution", "[modes]") {
  for (bool torsion : {true, false}) {
    for (auto mass : {ds::MassModel::Lumped, ds::MassModel::Consistent}) {
      // 400 elements: first five modes within 1e-4 (discretisation error ~ (kπh/L)²/24).
      for (int k = 1; k <= 5; ++k) {
        const double e = mode_error(torsion, mass, 400, k);
        INFO("torsion=" << torsion << " consistent=" << (mass == ds::MassModel::Consistent) << " k=" << k);
        CHECK(std::abs(e) < 1e-4);
      }
      // Lumped mass underestimates, consistent mass overestimates (Rayleigh quotient bound).
      const double e1 = mode_error(torsion, mass, 50, 3);
      if (mass == ds::MassModel::Lumped) CHECK(e1 < 0);
      else CHECK(e1 > 0);
    }
  }
}

TEST_CASE("eigenfrequency error falls at second order under refinement", "[modes]") {
  for (bool torsion : {true, false}) {
    for (auto mass : {ds::MassModel::Lumped, ds::MassModel::Consistent}) {
      for (int k : {1, 3}) {
        const double e1 = std::abs(mode_error(torsion, mass, 40, k));
        const double e2 = std::abs(mode_error(torsion, mass, 80, k));
        const double e3 = std::abs(mode_error(torsion, mass, 160, k));
        const double p1 = std::log2(e1 / e2), p2 = std::log2(e2 / e3);
        INFO("k=" << k << " orders " << p1 << " " << p2);
        // Observed order 2 within ±0.1.
        CHECK(p1 == Approx(2.0).margin(0.1));
        CHECK(p2 == Approx(2.0).margin(0.1));
      }
    }
  }
}

TEST_CASE("modal damping matrix gives the requested ratios and leaves rigid modes free", "[modes]") {
  ds::StringParams p = test::uniform_bar(500.0, 10.0, ds::MassModel::Lumped);
  const ds::StringFE fe = ds::discretise(p);
  // Free–free bar (no constraint): one rigid mode.
  const Eigen::MatrixXd C = ds::modal_damping_matrix(fe.torsion.K, fe.torsion.M, {0.01, 0.02, 0.05});
  const ds::Modes m = ds::modal_analysis(fe.torsion.K, fe.torsion.M, 0);
  const Eigen::MatrixXd D = m.shapes.transpose() * C * m.shapes;
  CHECK(std::abs(D(0, 0)) < 1e-9 * D(1, 1));  // rigid mode undamped
  CHECK(D(1, 1) / (2 * m.omega_rad_s[1]) == Approx(0.01).epsilon(1e-9));
  CHECK(D(2, 2) / (2 * m.omega_rad_s[2]) == Approx(0.02).epsilon(1e-9));
  CHECK(D(5, 5) / (2 * m.omega_rad_s[5]) == Approx(0.05).epsilon(1e-9));  // last ratio repeats
  CHECK(std::abs(D(1, 2)) < 1e-9 * D(2, 2));  // diagonal in modal coordinates
}

TEST_CASE("string geometry is validated", "[modes]") {
  ds::StringParams p = test::uniform_bar(100.0, 10.0, ds::MassModel::Lumped);
  p.sections[0].id_m = p.sections[0].od_m;
  CHECK_THROWS_WITH(ds::discretise(p), Catch::Contains("id_m"));
  p = test::uniform_bar(100.0, 10.0, ds::MassModel::Lumped);
  p.sections[0].length_m = 0.0;
  CHECK_THROWS_WITH(ds::discretise(p), Catch::Contains("length_m"));
}
