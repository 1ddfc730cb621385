// Operating points: the constant-WOB root, the implicit-function slope against finite
// differences and against the analytic slope of the linear synthetic law, constant ROP, the
// out-of-reach error, and the one-DOF stability threshold s = −c with the map-based law.
#include "../drillstring/test_doubles.hpp"
#include "coupling_fixtures.hpp"
#include "drillsim/coupling/operating_point.hpp"
#include "drillsim/drillstring/stability.hpp"

#include <catch2/catch.hpp>

using namespace drillsim;
using namespace drillsim::coupling;
using Catch::Matchers::Contains;

namespace {
constexpr double kRpm = 2 * M_PI / 60;
MapOptions extrapolating() { return test::extrapolating_speed_doc(); }
}  // namespace

TEST_CASE("constant-WOB solver finds the root, slope = implicit-function derivative = finite differences",
          "[coupling][operating]") {
  SyntheticRateParams sp;
  sp.form = RateForm::Saturating;
  sp.doc_exponent = 0.85;
  sp.normal_doc_exponent = 0.7;
  const SyntheticRateLaw law(sp);
  const auto map = std::make_shared<ForceMap>(
      test::sample_map(law, test::linspace(0, 3, 16), test::linspace(0.2e-3, 5e-3, 12)), extrapolating());
  const MapBitLaw bit(map, test::tiled_bit(), {0.01});
  for (double rpm : {25.0, 80.0, 180.0})
    for (double wob : {20e3, 90e3, 200e3}) {
      const OperatingPoint P = solve_at_wob(bit, rpm * kRpm, wob);
      INFO(rpm << " rpm, " << wob << " N: d = " << P.doc_m << " after " << P.iterations << " iterations");
      CHECK(bit.evaluate(rpm * kRpm, P.doc_m).wob_N == Approx(wob).epsilon(1e-11));
      CHECK(P.iterations < 30);
      const double h = 1e-5 * rpm * kRpm;
      const double Tp = solve_at_wob(bit, rpm * kRpm + h, wob).tob_N_m, Tm = solve_at_wob(bit, rpm * kRpm - h, wob).tob_N_m;
      // Central difference of solved torques (rtol 1e-12 on WOB): agreement to 1e-5 relative.
      CHECK(P.slope == Approx((Tp - Tm) / (2 * h)).epsilon(1e-5));
      CHECK(P.slope < 0);  // drilling strength rising with speed: a falling characteristic
      // The drill-string base class solver gives the same depth.
      CHECK(static_cast<const ds::BitRockLaw&>(bit).doc_for_wob(rpm * kRpm, wob) == Approx(P.doc_m).epsilon(1e-10));
    }
  CHECK(solve_at_wob(bit, 5.0, 0.0).doc_m == 0.0);  // off bottom
}

TEST_CASE("linear synthetic law: torque slope at constant WOB equals the analytic one", "[coupling][operating]") {
  SyntheticRateParams sp;
  sp.rate_sensitivity = 0.3;
  sp.reference_speed_m_s = 0.4;
  const SyntheticRateLaw law(sp);
  const auto map = std::make_shared<ForceMap>(test::sample_map(law, {0, 1, 4}, {1e-4, 2e-3, 1e-2}), extrapolating());
  SECTION("one cutter: T = r W / zeta(Omega r)") {
    const double r = 0.06, w = 0.011;
    const MapBitLaw bit(map, test::one_cutter_bit(r, w), {0.0});
    for (double rpm : {30.0, 100.0, 250.0}) {
      const double W = 60e3 * w / 0.011 / 10, Om = rpm * kRpm;
      double dz = 0;
      const double z = law.zeta(Om * r, &dz);
      const OperatingPoint P = solve_at_wob(bit, Om, W);
      CHECK(P.tob_N_m == Approx(r * W / z).epsilon(1e-12));
      CHECK(P.slope == Approx(-r * W * dz * r / (z * z)).epsilon(1e-10));
    }
  }
  SECTION("tiled bit: T = W Σrws / Σws zeta(Omega r)") {
    const BitDesign b = test::tiled_bit(5, 7, 0.108);
    const MapBitLaw bit(map, b, {0.0});
    for (double rpm : {30.0, 100.0, 250.0}) {
      const double Om = rpm * kRpm, W = 120e3;
      double A = 0, B = 0, Bp = 0;
      for (const Cutter& c : b.cutters) {
        double dz = 0;
        const double z = law.zeta(Om * c.radius_m, &dz);
        A += c.radius_m * c.width_m * b.share(c);
        B += c.width_m * b.share(c) * z;
        Bp += c.width_m * b.share(c) * dz * c.radius_m;
      }
      const OperatingPoint P = solve_at_wob(bit, Om, W);
      CHECK(P.tob_N_m == Approx(W * A / B).epsilon(1e-12));
      CHECK(P.slope == Approx(-W * A * Bp / (B * B)).epsilon(1e-10));
    }
  }
}

TEST_CASE("constant ROP: slope against finite differences, the out-of-reach WOB error", "[coupling][operating]") {
  SyntheticRateParams sp;
  sp.form = RateForm::Saturating;
  const SyntheticRateLaw law(sp);
  const auto data = test::sample_map(law, test::linspace(0, 3, 10), test::linspace(0.2e-3, 5e-3, 10));
  const MapBitLaw bit(std::make_shared<ForceMap>(data, extrapolating()), test::tiled_bit(), {0.01});
  const double rop = 20.0 / 3600;  // 20 m/h
  for (double rpm : {40.0, 120.0}) {
    const double Om = rpm * kRpm, h = 1e-5 * Om;
    const OperatingPoint P = at_rop(bit, Om, rop);
    CHECK(P.doc_m == Approx(2 * M_PI * rop / Om).epsilon(1e-14));
    CHECK(P.slope == Approx((at_rop(bit, Om + h, rop).tob_N_m - at_rop(bit, Om - h, rop).tob_N_m) / (2 * h)).epsilon(1e-6));
    CHECK(P.dW_domega == Approx((at_rop(bit, Om + h, rop).wob_N - at_rop(bit, Om - h, rop).wob_N) / (2 * h)).epsilon(1e-6));
  }
  MapOptions strict;
  strict.label = "strict map";
  strict.speed = {Extrapolation::Clamp, Extrapolation::Clamp};
  const MapBitLaw tight(std::make_shared<ForceMap>(data, strict), test::tiled_bit(), {0.01});
  // Per-cutter depths [0.2, 5] mm on 5 blades: bit depths [1, 25] mm/rev.
  CHECK(tight.doc_range().lo == Approx(1e-3).epsilon(1e-12));
  CHECK(tight.doc_range().hi == Approx(25e-3).epsilon(1e-12));
  CHECK_THROWS_AS(solve_at_wob(tight, 6.0, 2e6), OperatingPointError);
  CHECK_THROWS_WITH(solve_at_wob(tight, 6.0, 2e6),
                    Contains("target WOB 2e+06 N at 57.2958 rpm is outside what map gives for depths of cut per "
                             "revolution in [0.001, 0.025] m"));
  CHECK_THROWS_WITH(solve_at_wob(tight, 6.0, 100.0), Contains("is outside what map gives"));
}

TEST_CASE("one-DOF string with the map law loses stability exactly at s = -c", "[coupling][operating][stability]") {
  const double wob = 50e3, zeta_d = 0.05, r = 0.05, w = 0.02;
  const ds::StringParams p = test::one_dof(zeta_d, wob);
  const ds::StringFE fe = ds::discretise(p);
  const double J = fe.torsion.M.coeff(1, 1), k = fe.torsion.K.coeff(1, 1);
  const double c = 2 * zeta_d * std::sqrt(k * J);
  const double Om0 = p.top.omega_rad_s();
  for (double f : {0.5, 0.999, 1.001, 2.0}) {
    // At v_ref = Ω0 r the one-cutter slope is s = −r² W β / (v_ref ζ0): choose β for s = −f c.
    SyntheticRateParams sp;
    sp.reference_speed_m_s = Om0 * r;
    sp.rate_sensitivity = f * c * sp.reference_speed_m_s * sp.ds_ratio / (r * r * wob);
    REQUIRE(sp.rate_sensitivity < 1);
    const SyntheticRateLaw law(sp);
    const auto map = std::make_shared<ForceMap>(test::sample_map(law, {0, 0.5, 2}, {1e-4, 5e-3, 5e-2}), extrapolating());
    for (const auto& model : {std::shared_ptr<const CutterForceModel>(std::make_shared<SyntheticRateLaw>(law)),
                              std::shared_ptr<const CutterForceModel>(map)}) {
      auto bit = std::make_shared<MapBitLaw>(model, test::one_cutter_bit(r, w), MapLawOptions{0.0});
      ds::DrillStringSystem sys(p, bit, {});
      ds::StabilityAnalyzer an(sys, {}, 1);
      const ds::StabilityPoint P = an.at(p.top.rpm, wob);
      const double s = -f * c;
      INFO(model->describe() << ": s/c = " << -f);
      CHECK(P.torque_slope == Approx(s).epsilon(1e-10));
      // Re λ = −(c + s)/(2J) (exact for the one-DOF oscillator): 1e-8 relative to c/2J.
      CHECK(P.max_growth_rate == Approx(-(c + s) / (2 * J)).margin(1e-8 * c / (2 * J)));
      CHECK(P.stable == (f < 1.0));
      CHECK(P.modes.at(0).hohl_unstable == (f > 1.0));
    }
  }
}
