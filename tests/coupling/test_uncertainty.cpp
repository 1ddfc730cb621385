// Errors through the chain (coupling/uncertainty.hpp): the linearised standard errors of an
// operating point against a Monte Carlo over map realisations, the coverage of the 95 %
// interval on noisy synthetic maps with a known true law, the map realisations' statistics,
// the coverage shares of the bit law, and the probability of instability against the exact
// threshold of a one-DOF string and against brute-force sampling.
#include "../drillstring/test_doubles.hpp"
#include "coupling_fixtures.hpp"
#include "drillsim/coupling/uncertainty.hpp"
#include "drillsim/drillstring/stability.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using namespace drillsim;
using namespace drillsim::coupling;

namespace {
constexpr double kRpm = 2 * M_PI / 60;

MapOptions extrapolating() { return test::extrapolating_speed_doc(); }

// A synthetic map with relative errors `rel` on every node and Ft–Fn correlation rho.
ForceMapData noisy_errors(const SyntheticRateLaw& law, double rel, double rho) {
  ForceMapData m = test::sample_map(law, {0.1, 0.3, 0.6, 1.2}, {0.2e-3, 0.6e-3, 1.2e-3, 2.4e-3});
  for (std::size_t k = 0; k < m.size(); ++k) {
    m.ft_se_N_m[k] = rel * m.ft_N_m[k];
    m.fn_se_N_m[k] = rel * m.fn_N_m[k];
  }
  m.ft_fn_corr.assign(m.size(), rho);
  return m;
}

struct Moments {
  double mean = 0, sd = 0;
};
Moments moments(const std::vector<double>& x) {
  Moments m;
  for (double v : x) m.mean += v;
  m.mean /= static_cast<double>(x.size());
  for (double v : x) m.sd += (v - m.mean) * (v - m.mean);
  m.sd = std::sqrt(m.sd / static_cast<double>(x.size() - 1));
  return m;
}
}  // namespace

TEST_CASE("map realisations have the stored errors and correlation", "[coupling][uncertainty]") {
  SyntheticRateParams sp;
  const ForceMapData m = noisy_errors(SyntheticRateLaw(sp), 0.1, 0.7);
  const int n = 4000;
  std::vector<double> zt, zn;
  for (int r = 0; r < n; ++r) {
    const ForceMapData q = map_realisation(m, 1000 + r);
    for (std::size_t k = 0; k < m.size(); ++k) {
      zt.push_back((q.ft_N_m[k] - m.ft_N_m[k]) / m.ft_se_N_m[k]);
      zn.push_back((q.fn_N_m[k] - m.fn_N_m[k]) / m.fn_se_N_m[k]);
    }
    CHECK(q.ft_se_N_m == m.ft_se_N_m);
  }
  const Moments t = moments(zt), u = moments(zn);
  double c = 0;
  for (std::size_t i = 0; i < zt.size(); ++i) c += (zt[i] - t.mean) * (zn[i] - u.mean);
  c /= static_cast<double>(zt.size() - 1) * t.sd * u.sd;
  // 64 000 standardised draws: mean within 4/sqrt(N) = 0.016, sd within 0.02, corr within 0.01.
  CHECK(std::abs(t.mean) < 0.016);
  CHECK(std::abs(u.mean) < 0.016);
  CHECK(t.sd == Approx(1).margin(0.02));
  CHECK(u.sd == Approx(1).margin(0.02));
  CHECK(c == Approx(0.7).margin(0.01));
  // Deterministic in the seed.
  CHECK(map_realisation(m, 5).fn_N_m == map_realisation(m, 5).fn_N_m);
}

TEST_CASE("linearised operating-point errors agree with a Monte Carlo over map realisations",
          "[coupling][uncertainty]") {
  SyntheticRateParams sp;
  sp.rate_sensitivity = 0.4;
  sp.normal_doc_exponent = 0.8;  // non-separable: depth-axis errors matter
  const SyntheticRateLaw law(sp);
  for (double rho : {0.0, 0.8}) {
    // 3 % node errors: the slope's SE is ~15 % of the slope. At 5 % (SE 25 %) the Monte Carlo
    // sd is 10 % above the linearised SE and the mean 0.12 SE below: the ratio W_Omega/W_d in
    // the slope is not linear in the errors any more (docs/COUPLING.md).
    const ForceMapData m = noisy_errors(law, 0.03, rho);
    const auto nominal = std::make_shared<MapBitLaw>(std::make_shared<ForceMap>(m, extrapolating()), test::tiled_bit());
    const MapLawErrors E(*nominal);
    REQUIRE(E.has_errors());
    const double Om = 60 * kRpm, W = 80e3, V = 15.0 / 3600;
    const PointErrors pw = E.at_wob(Om, W), pr = E.at_rop(Om, V);
    std::vector<double> T, S, D, rT, rS, rW;
    for (int r = 0; r < 2000; ++r) {
      const auto law_r = law_on(*nominal, map_realisation(m, 77 + r));
      const OperatingPoint P = solve_at_wob(*law_r, Om, W), Q = at_rop(*law_r, Om, V);
      T.push_back(P.tob_N_m);
      S.push_back(P.slope);
      D.push_back(P.doc_m);
      rT.push_back(Q.tob_N_m);
      rS.push_back(Q.slope);
      rW.push_back(Q.wob_N);
    }
    INFO("rho = " << rho << ": slope " << pw.point.slope << " +- " << pw.slope_se << " (MC sd " << moments(S).sd << ")");
    // Within 10 % of the SE (the Monte Carlo's own sd of an sd at 2000 samples: 1.6 %).
    CHECK(moments(T).sd == Approx(pw.tob_se_N_m).epsilon(0.10));
    CHECK(moments(S).sd == Approx(pw.slope_se).epsilon(0.10));
    CHECK(moments(D).sd == Approx(pw.doc_se_m).epsilon(0.10));
    CHECK(moments(rT).sd == Approx(pr.tob_se_N_m).epsilon(0.10));
    CHECK(moments(rS).sd == Approx(pr.slope_se).epsilon(0.10));
    CHECK(moments(rW).sd == Approx(pr.wob_se_N).epsilon(0.10));
    // Means: unbiased to a tenth of the SE.
    CHECK(moments(S).mean == Approx(pw.point.slope).margin(0.1 * pw.slope_se));
    // The old fully correlated bound at fixed depth is not the error at constant WOB.
    const double bound = nominal->evaluate_detail(Om, pw.point.doc_m).tob_se_N_m;
    CHECK(std::abs(bound - pw.tob_se_N_m) > 0.1 * pw.tob_se_N_m);
  }
}

TEST_CASE("95 % intervals of the slope cover the true slope of a noisy synthetic map 93-97 % of the time",
          "[coupling][uncertainty]") {
  SyntheticRateParams sp;
  sp.rate_sensitivity = 0.4;
  sp.noise_rel = 0.03;
  const SyntheticRateLaw noisy(sp);
  SyntheticRateParams exact_p = sp;
  exact_p.noise_rel = 0;
  const auto exact = std::make_shared<MapBitLaw>(std::make_shared<SyntheticRateLaw>(exact_p), test::tiled_bit());
  const double Om = 60 * kRpm, W = 80e3;
  // Bilinear law on a tensor grid: the Hermite map reproduces it exactly, so the true slope of
  // every map is the exact law's.
  const double s_true = solve_at_wob(*exact, Om, W, Range{}).slope;
  int covered = 0, covered_tob = 0;
  const int maps = 1000;
  const double T_true = solve_at_wob(*exact, Om, W, Range{}).tob_N_m;
  for (int r = 0; r < maps; ++r) {
    SweepAxes ax;
    ax.speed_m_s = {0.1, 0.4, 1.2};
    ax.doc_m = {0.3e-3, 1.0e-3, 3.0e-3};
    ax.seed = 1 + r;
    std::map<std::size_t, PointResult> res;
    for (const auto& p : sweep_points(ax)) res[p.index] = noisy.run(p);
    const auto law = std::make_shared<MapBitLaw>(std::make_shared<ForceMap>(assemble_map(ax, res, {}), extrapolating()),
                                                 test::tiled_bit());
    const PointErrors e = MapLawErrors(*law).at_wob(Om, W);
    covered += std::abs(e.point.slope - s_true) <= 1.959964 * e.slope_se ? 1 : 0;
    covered_tob += std::abs(e.point.tob_N_m - T_true) <= 1.959964 * e.tob_se_N_m ? 1 : 0;
  }
  const double f = static_cast<double>(covered) / maps, ft = static_cast<double>(covered_tob) / maps;
  INFO("coverage slope " << f << ", TOB " << ft);
  CHECK(f >= 0.93);
  CHECK(f <= 0.97);
  CHECK(ft >= 0.93);
  CHECK(ft <= 0.97);
}

TEST_CASE("coverage: the share of torque from cutters outside the map's data", "[coupling][uncertainty]") {
  SyntheticRateParams sp;  // Ft = eps d, independent of speed
  const SyntheticRateLaw law(sp);
  const ForceMapData m = test::sample_map(law, {0.3, 0.6, 1.2}, {0.5e-3, 1e-3, 2e-3});
  const auto fm = std::make_shared<ForceMap>(m, extrapolating());
  const BitDesign bit = test::tiled_bit(5, 7, 0.108);
  const MapBitLaw mlaw(fm, bit);
  const double Om = 60 * kRpm;
  // Every cutter cuts d/5: d = 5 mm puts all of them at 1 mm, inside the depth axis; cutters
  // slower than 0.3 m/s (r < 0.3/Ω) are outside, and their torque share is Σ r_j / Σ r (equal
  // widths and depth, Ft independent of speed).
  const BitLoadDetail D = mlaw.evaluate_detail(Om, 5e-3);
  double in = 0, out = 0;
  for (int j = 0; j < 7; ++j) {
    const double r = (j + 0.5) * 0.108 / 7;
    (r * Om < 0.3 ? out : in) += r;
  }
  CHECK(D.coverage.tob_speed_low == Approx(out / (in + out)).epsilon(1e-12));
  CHECK(D.coverage.tob_outside == Approx(out / (in + out)).epsilon(1e-12));
  CHECK(D.coverage.tob_doc_low == 0.0);
  CHECK(D.coverage.wob_outside > 0);
  // d = 1 mm: every cutter at 0.2 mm, below the depth axis (the origin extrapolation).
  const BitLoadDetail S = mlaw.evaluate_detail(Om, 1e-3);
  CHECK(S.coverage.tob_doc_low == Approx(1.0).epsilon(1e-12));
  CHECK(S.coverage.tob_outside == Approx(1.0).epsilon(1e-12));
  // At 200 rpm the innermost cutter (r = 7.7 mm, 0.16 m/s) is too slow, the three beyond
  // r = 1.2/Ω = 57 mm too fast: 0.5/24.5 and (4.5+5.5+6.5)/24.5 of Σ r.
  const BitLoadDetail F = mlaw.evaluate_detail(200 * kRpm, 5e-3);
  CHECK(F.coverage.tob_speed_low == Approx(0.5 / 24.5).epsilon(1e-12));
  CHECK(F.coverage.tob_speed_high == Approx(16.5 / 24.5).epsilon(1e-12));
  CHECK(F.coverage.tob_outside == Approx(17.0 / 24.5).epsilon(1e-12));
}

TEST_CASE("instability probability: root of the growth rate and the quadrature fallback", "[coupling][uncertainty]") {
  const double sigma = 40.0;
  for (double d0 : {-150.0, -30.0, 0.0, 25.0, 120.0, 400.0}) {
    auto g = [&](double d) { return -0.01 * (d - d0); };  // non-increasing, root at d0
    const InstabilityProbability p = instability_probability(g, g(0), sigma);
    const double exact = normal_cdf(d0 / sigma);
    INFO("d0 = " << d0);
    CHECK(p.monotone);
    if (std::abs(d0) > 5 * sigma) {
      CHECK(p.p_unstable == (d0 > 0 ? 1.0 : 0.0));
      CHECK(p.evaluations == 2);
    } else {
      CHECK(p.p_unstable == Approx(exact).margin(1e-3 * 0.4));  // root to 1e-3 sigma: |dp| < 0.4e-3
      CHECK(p.critical_shift == Approx(d0).margin(1e-3 * sigma));
    }
  }
  // Unstable only for |δ| < σ (not monotone): P = Φ(1) − Φ(−1) = 0.6827 to the 1/64 quadrature.
  auto bump = [&](double d) { return 1 - (d / sigma) * (d / sigma); };
  const InstabilityProbability q = instability_probability(bump, bump(0), sigma);
  CHECK_FALSE(q.monotone);
  CHECK(q.p_unstable == Approx(normal_cdf(1) - normal_cdf(-1)).margin(1.0 / 64));
  // No error: the nominal verdict.
  CHECK(instability_probability(bump, -1.0, 0.0).p_unstable == 0.0);
  CHECK(instability_probability(bump, 0.5, 0.0).p_unstable == 1.0);
}

TEST_CASE("one-DOF string: p_unstable from the slope error equals the exact threshold and brute-force sampling",
          "[coupling][uncertainty][stability]") {
  const double wob = 50e3, zeta_d = 0.05, r = 0.05, w = 0.02;
  const ds::StringParams p = test::one_dof(zeta_d, wob);
  const ds::StringFE fe = ds::discretise(p);
  const double J = fe.torsion.M.coeff(1, 1), k = fe.torsion.K.coeff(1, 1);
  const double c = 2 * zeta_d * std::sqrt(k * J);
  const double Om0 = p.top.omega_rad_s();
  SyntheticRateParams sp;
  sp.reference_speed_m_s = Om0 * r;
  // Nominal slope s = −0.9 c: stable, but within a few SE of the threshold s = −c.
  sp.rate_sensitivity = 0.9 * c * sp.reference_speed_m_s * sp.ds_ratio / (r * r * wob);
  const SyntheticRateLaw law(sp);
  ForceMapData m = test::sample_map(law, {0, 0.5 * sp.reference_speed_m_s, 2 * sp.reference_speed_m_s}, {1e-4, 5e-3, 5e-2});
  for (std::size_t i = 0; i < m.size(); ++i) {
    m.ft_se_N_m[i] = 0.01 * m.ft_N_m[i];
    m.fn_se_N_m[i] = 0.01 * m.fn_N_m[i];
  }
  const auto mlaw = std::make_shared<MapBitLaw>(std::make_shared<ForceMap>(m, extrapolating()), test::one_cutter_bit(r, w),
                                                MapLawOptions{0.0});
  const PointErrors e = MapLawErrors(*mlaw).at_wob(Om0, wob);
  REQUIRE(e.slope_se > 0);
  auto shifted = std::make_shared<SlopeShiftLaw>(mlaw);
  ds::DrillStringSystem sys(p, shifted, {});
  ds::StabilityAnalyzer an(sys, {}, 1);
  auto g = [&](double d) {
    shifted->set_shift(d);
    return an.at(p.top.rpm, wob).max_growth_rate;
  };
  const double g0 = g(0);
  CHECK(g0 == Approx(-(c + e.point.slope) / (2 * J)).margin(1e-8 * c / (2 * J)));
  const InstabilityProbability P = instability_probability(g, g0, e.slope_se);
  // Exact: unstable iff s < −c, s ~ N(ŝ, SE²).
  const double exact = normal_cdf((-c - e.point.slope) / e.slope_se);
  INFO("slope " << e.point.slope << " +- " << e.slope_se << ", c " << c << ", p " << P.p_unstable << " exact " << exact);
  REQUIRE(exact > 0.02);
  REQUIRE(exact < 0.98);
  CHECK(P.p_unstable == Approx(exact).margin(1e-3));
  CHECK(P.critical_shift == Approx(-c - e.point.slope).margin(2e-3 * e.slope_se));
  // The same through a map point's verdict (the stability map's path): p, SE and the critical
  // slope; a hint at the critical slope is confirmed by two evaluations instead of a search;
  // without errors the nominal verdict.
  const SlopeErrors E(*mlaw, {});
  const PointVerdict v = point_verdict(an, *shifted, &E, p.top.rpm, wob, e.point.slope, g0);
  CHECK(v.p_unstable == Approx(exact).margin(1e-3));
  CHECK(v.slope_se == Approx(e.slope_se).epsilon(1e-12));
  CHECK(v.critical_slope == Approx(-c).margin(2e-3 * e.slope_se));
  CHECK(v.evaluations > 2);
  const PointVerdict h = point_verdict(an, *shifted, &E, p.top.rpm, wob, e.point.slope, g0, v.critical_slope);
  CHECK(h.evaluations == 2);
  CHECK(h.p_unstable == Approx(v.p_unstable).margin(1e-6));
  const PointVerdict none = point_verdict(an, *shifted, nullptr, p.top.rpm, wob, e.point.slope, g0);
  CHECK(none.p_unstable == 0.0);  // g0 < 0: stable
  CHECK(none.critical_shift == -std::numeric_limits<double>::infinity());
  // Brute force: map realisations, each point's own slope and eigenvalues.
  shifted->set_shift(0);
  int unstable = 0;
  const int n = 3000;
  for (int i = 0; i < n; ++i) {
    auto law_i = std::make_shared<SlopeShiftLaw>(law_on(*mlaw, map_realisation(m, 500 + i)));
    ds::DrillStringSystem sys_i(p, law_i, {});
    ds::StabilityAnalyzer an_i(sys_i, {}, 1);
    unstable += an_i.at(p.top.rpm, wob).max_growth_rate >= 0 ? 1 : 0;
  }
  const double f = static_cast<double>(unstable) / n;
  const double mc_se = std::sqrt(exact * (1 - exact) / n);
  CHECK(f == Approx(P.p_unstable).margin(4 * mc_se));
}
