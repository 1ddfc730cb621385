// The bit summation and the map-based bit law: one-cutter sums, derivatives against finite
// differences, sign symmetry, static torque, design validation, and the exact reduction to
// drillstring's Detournay–Defourny law for a tiled bit with the linear synthetic rate law.
#include "coupling_fixtures.hpp"
#include "drillsim/coupling/operating_point.hpp"

#include <catch2/catch.hpp>

using namespace drillsim;
using namespace drillsim::coupling;
using Catch::Matchers::Contains;

namespace {
SyntheticRateParams saturating() {
  SyntheticRateParams p;
  p.form = RateForm::Saturating;
  p.rate_sensitivity = 0.4;
  p.saturation_speed_m_s = 0.6;
  p.doc_exponent = 0.8;
  return p;
}
MapOptions extrapolating() {
  MapOptions o;
  o.speed = {Extrapolation::Linear, Extrapolation::Linear};
  o.doc = {Extrapolation::Origin, Extrapolation::Linear};
  o.wear = {Extrapolation::Clamp, Extrapolation::Clamp};
  return o;
}
}  // namespace

TEST_CASE("one-cutter bit: TOB and WOB are the per-length forces times the width (and r)", "[coupling][bit]") {
  const SyntheticRateLaw law(saturating());
  const auto map = std::make_shared<ForceMap>(
      test::sample_map(law, test::linspace(0, 3, 13), test::linspace(0.25e-3, 4e-3, 9)), extrapolating());
  const double r = 0.07, w = 0.013, share = 0.5;
  const MapBitLaw bit(map, test::one_cutter_bit(r, w, share), {0.0});
  for (double rpm : {30.0, 90.0, 170.0})
    for (double d : {0.6e-3, 2.2e-3, 5.0e-3}) {
      const double W = rpm * 2 * M_PI / 60;
      const CutterForces F = map->at(W * r, share * d, 0.0);
      const ds::BitLoad L = bit.evaluate(W, d);
      // Same arithmetic up to the summation order: 1e-14 relative.
      CHECK(L.tob_N_m == Approx(r * w * F.ft_N_m).epsilon(1e-14));
      CHECK(L.wob_N == Approx(w * F.fn_N_m).epsilon(1e-14));
      CHECK(L.dT_domega == Approx(r * w * F.dft_dv * r).epsilon(1e-14).margin(1e-12));
      CHECK(L.dW_ddoc == Approx(w * F.dfn_dd * share).epsilon(1e-14));
    }
  CHECK(bit.evaluate(5.0, 0.0).wob_N == 0.0);   // off bottom
  CHECK(bit.evaluate(5.0, -1e-3).tob_N_m == 0.0);
}

TEST_CASE("map_doc_low = origin keeps the wear-flat force of worn layers below the map's depths", "[coupling][bit]") {
  // Linear synthetic law: Ft = eps d + mu sigma l, Fn = zeta eps d + sigma l. Below the
  // smallest depth of the map (0.5 mm) the origin extrapolation must reproduce it in every
  // wear layer: 0 at d = 0 only without wear, the wear-flat contact force with it.
  const SyntheticRateLaw law(SyntheticRateParams{});
  const std::vector<double> wear{0.0, 0.5e-3, 1e-3};
  MapOptions o;
  o.speed = {Extrapolation::Linear, Extrapolation::Linear};
  o.doc = {Extrapolation::Origin, Extrapolation::Linear};
  const auto map = std::make_shared<ForceMap>(
      test::sample_map(law, test::linspace(0, 3, 7), test::linspace(0.5e-3, 4e-3, 8), wear), o);
  for (double l : wear)
    for (double d : {0.0, 0.05e-3, 0.2e-3, 0.45e-3}) {
      if (d == 0.0 && l == 0.0) continue;
      const CutterForces m = map->at(0.8, d, l), x = law.at(0.8, d, l);
      INFO("wear " << l << " m, depth " << d << " m");
      CHECK(m.ft_N_m == Approx(x.ft_N_m).epsilon(1e-9).margin(1e-9));
      CHECK(m.fn_N_m == Approx(x.fn_N_m).epsilon(1e-9).margin(1e-9));
      if (d > 0) CHECK(m.dfn_dd == Approx(x.dfn_dd).epsilon(1e-9));
    }
  CHECK(map->at(0.8, 0.0, 0.0).fn_N_m == Approx(0.0).margin(1e-9));
  CHECK(map->at(0.8, 0.0, 1e-3).fn_N_m == Approx(60e6 * 1e-3).epsilon(1e-9));  // sigma l
  // A one-cutter worn bit drilling 0.2 mm per revolution (below the map): torque of the law.
  BitDesign b = test::one_cutter_bit(0.07, 0.013);
  b.cutters[0].wear_flat_m = 1e-3;
  const MapBitLaw bit(map, b, {0.0});
  const double W = 60 * 2 * M_PI / 60, d = 0.2e-3;
  const CutterForces x = law.at(W * 0.07, d, 1e-3);
  CHECK(bit.evaluate(W, d).tob_N_m == Approx(0.07 * 0.013 * x.ft_N_m).epsilon(1e-9));
}

TEST_CASE("map bit law: analytic derivatives match central differences, sign symmetry", "[coupling][bit]") {
  const SyntheticRateLaw law(saturating());
  const auto map = std::make_shared<ForceMap>(
      test::sample_map(law, test::linspace(0, 3, 13), test::linspace(0.25e-3, 4e-3, 9), {0, 0.5e-3, 1e-3}),
      extrapolating());
  BitDesign b = test::tiled_bit(5, 7, 0.108);
  for (std::size_t i = 0; i < b.cutters.size(); ++i) b.cutters[i].wear_flat_m = 0.7e-3 * b.cutters[i].radius_m / 0.108;
  const MapBitLaw bit(map, b, {0.01});
  for (double W : {-9.0, -0.004, 0.003, 2.0, 12.0})
    for (double d : {1e-3, 6e-3, 15e-3}) {
      const ds::BitLoad L = bit.evaluate(W, d);
      const double hw = 1e-6 * std::max(0.01, std::abs(W)), hd = 1e-7 * d;
      const ds::BitLoad a = bit.evaluate(W + hw, d), c = bit.evaluate(W - hw, d);
      const ds::BitLoad e = bit.evaluate(W, d + hd), f = bit.evaluate(W, d - hd);
      INFO("omega " << W << " rad/s, d " << d << " m");
      // C¹ map, smooth regularisation: central differences agree to 1e-6 of each scale.
      const double Ts = std::abs(L.tob_N_m) / std::max(0.01, std::abs(W)), Ws = L.wob_N / std::max(0.01, std::abs(W));
      CHECK(L.dT_domega == Approx((a.tob_N_m - c.tob_N_m) / (2 * hw)).epsilon(1e-6).margin(1e-6 * Ts));
      CHECK(L.dW_domega == Approx((a.wob_N - c.wob_N) / (2 * hw)).epsilon(1e-6).margin(1e-6 * Ws));
      CHECK(L.dT_ddoc == Approx((e.tob_N_m - f.tob_N_m) / (2 * hd)).epsilon(1e-6));
      CHECK(L.dW_ddoc == Approx((e.wob_N - f.wob_N) / (2 * hd)).epsilon(1e-6));
      const ds::BitLoad M = bit.evaluate(-W, d);
      CHECK(M.tob_N_m == Approx(-L.tob_N_m).epsilon(1e-14));
      CHECK(M.wob_N == Approx(L.wob_N).epsilon(1e-14));
      CHECK(M.dT_domega == Approx(L.dT_domega).epsilon(1e-12));
      CHECK(M.dW_domega == Approx(-L.dW_domega).epsilon(1e-12).margin(1e-9));
    }
}

TEST_CASE("tiled bit + linear synthetic law = drillstring's rate-dependent Detournay law", "[coupling][bit]") {
  const double a = 0.108, rpm_ref = 60.0;
  SyntheticRateParams sp;
  sp.rate_sensitivity = 0.5;
  sp.reference_speed_m_s = rpm_ref * 2 * M_PI / 60 * a / 2;  // v_ref = Ω_ref a/2
  const SyntheticRateLaw law(sp);
  ds::CuttingFrictionParams dp;
  dp.radius_m = a;
  dp.rate_sensitivity = 0.5;
  dp.reference_rpm = rpm_ref;
  dp.mobilisation_doc_m = 0.0;  // exact max(d, 0), no ramp (the map law has none)
  const ds::CuttingFrictionLaw dd(dp);
  // The exact cutter model, and a coarse map of it (bilinear data: reproduced exactly).
  const auto exact = std::make_shared<SyntheticRateLaw>(law);
  const auto map = std::make_shared<ForceMap>(test::sample_map(law, {0, 1, 2.5}, {1e-4, 3e-3}), extrapolating());
  for (const auto& model : {std::shared_ptr<const CutterForceModel>(exact), std::shared_ptr<const CutterForceModel>(map)}) {
    const MapBitLaw bit(model, test::tiled_bit(5, 7, a), {dp.regularisation_rad_s});
    for (double rpm : {-40.0, 1.0, 20.0, 60.0, 200.0})
      for (double d : {0.5e-3, 5e-3, 20e-3}) {
        const double W = rpm * 2 * M_PI / 60;
        const ds::BitLoad A = bit.evaluate(W, d), B = dd.evaluate(W, d);
        INFO(model->describe() << ": " << rpm << " rpm, d = " << d);
        // Same law, different arithmetic: 1e-12 relative (1e-9 absolute on slopes near 0).
        CHECK(A.tob_N_m == Approx(B.tob_N_m).epsilon(1e-12));
        CHECK(A.wob_N == Approx(B.wob_N).epsilon(1e-12));
        CHECK(A.dT_domega == Approx(B.dT_domega).epsilon(1e-10).margin(1e-9));
        CHECK(A.dW_domega == Approx(B.dW_domega).epsilon(1e-10).margin(1e-9));
        CHECK(A.dT_ddoc == Approx(B.dT_ddoc).epsilon(1e-12));
        CHECK(A.dW_ddoc == Approx(B.dW_ddoc).epsilon(1e-12));
      }
    // E–S: sharp bit → E = ε, S = ζ(Ω) ε.
    const ds::BitLoad L = bit.evaluate(2 * M_PI, 4e-3);
    const EsPoint es = es_point(L.tob_N_m, L.wob_N, a, 4e-3);
    CHECK(es.E_Pa == Approx(sp.specific_energy_Pa).epsilon(1e-12));
    CHECK(es.S_Pa == Approx(dd.zeta(2 * M_PI) * sp.specific_energy_Pa).epsilon(1e-12));
  }
}

TEST_CASE("static torque: at v = 0 with low-speed extrapolation, else at the lowest map speed", "[coupling][bit]") {
  const SyntheticRateLaw law(saturating());
  const auto data = test::sample_map(law, {0.2, 1, 2}, test::linspace(0.25e-3, 4e-3, 6));
  MapOptions clamp = extrapolating();
  clamp.speed.low = Extrapolation::Clamp;
  MapOptions strict = extrapolating();
  strict.speed.low = Extrapolation::Error;
  const auto bit = test::one_cutter_bit(0.05, 0.01, 1.0);
  const MapLawOptions exact_sign{0.0};
  const MapBitLaw A(std::make_shared<ForceMap>(data, clamp), bit, exact_sign),
      B(std::make_shared<ForceMap>(data, strict), bit, exact_sign),
      C(std::make_shared<ForceMap>(data, extrapolating()), bit, exact_sign);
  const auto m = std::make_shared<ForceMap>(data, clamp);
  CHECK(A.static_torque_N_m(2e-3) == Approx(0.05 * 0.01 * m->at(0.2, 2e-3, 0).ft_N_m).epsilon(1e-14));
  CHECK(B.static_torque_N_m(2e-3) == Approx(A.static_torque_N_m(2e-3)).epsilon(1e-14));
  const auto ml = std::make_shared<ForceMap>(data, extrapolating());
  CHECK(C.static_torque_N_m(2e-3) == Approx(0.05 * 0.01 * ml->at(0.0, 2e-3, 0).ft_N_m).epsilon(1e-14));
  // Strict low speed: the bit at rest is outside the map.
  CHECK_THROWS_WITH(B.evaluate(0.5, 2e-3), Contains("cutting speed 0.025 m/s") && Contains("cutter(s) 1 at r = 0.05 m"));
}

TEST_CASE("bit design validation: overlapping, negative or zero-width cutters are refused", "[coupling][bit]") {
  BitDesign b = test::tiled_bit(2, 3, 0.1);
  b.name = "test bit";
  CHECK_NOTHROW(validate(b));
  CHECK(b.coverage() == Approx(1.0).epsilon(1e-12));  // 2 blades x (a/2 each)
  BitDesign o = b;
  o.cutters[1].radius_m = o.cutters[0].radius_m + 0.5 * o.cutters[0].width_m;
  CHECK_THROWS_WITH(validate(o), Contains("bit 'test bit': cutters 1 and 2 on blade 0 overlap"));
  o = b;
  o.cutters[4].radius_m = -0.01;
  CHECK_THROWS_WITH(validate(o), Contains("cutter 5 (blade 1, r = -0.01 m): radius -0.01 m is negative"));
  o = b;
  o.cutters[2].width_m = 0.0;
  CHECK_THROWS_WITH(validate(o), Contains("cutter 3") && Contains("engagement width 0 m must be > 0"));
  o = b;
  o.cutters[2].blade = 2;
  CHECK_THROWS_WITH(validate(o), Contains("blade index 2 outside [0, 1]"));
  o = b;
  o.cutters[0].radius_m = 0.2;
  CHECK_THROWS_WITH(validate(o), Contains("beyond the bit radius"));
  o = b;
  o.cutters.clear();
  CHECK_THROWS_WITH(validate(o), Contains("has no cutters"));
  // A worn cutter on a map without wear axis.
  const SyntheticRateLaw law(saturating());
  const auto map = std::make_shared<ForceMap>(test::sample_map(law, {0, 1, 2}, {1e-4, 1e-3, 4e-3}), extrapolating());
  o = b;
  o.cutters[3].wear_flat_m = 0.5e-3;
  CHECK_THROWS_WITH(MapBitLaw(map, o), Contains("cutter 4 has a wear flat of 0.0005 m, but the force map has no wear axis"));
}
