// The lab-test library (app/labtest): cutter geometry against closed forms and a brute-force
// shadow, the zero-phase filter, noise statistics, the regression and its confidence intervals
// (coverage over many synthetic tests), record reading, the DS / SE ratio and the weighted mean.
#include "drillsim/labtest/analysis.hpp"

#include "../support/labtest_synth.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

namespace lt = drillsim::labtest;
using namespace drillsim::test;

// ---------------------------------------------------------------------------------------------
// Geometry

TEST_CASE("cutter_test geometry: a sharp cutter without rake cuts the circular segment",
          "[labtest]") {
  lt::CutterGeometry g;
  g.chamfer_width_m = 0;
  g.back_rake_rad = 0;
  const lt::CutterProfile p(g);
  const double r = 0.008;
  CHECK(p.side_height_m() == Approx(r).epsilon(1e-14));
  for (double y : {0.0, 0.001, 0.004, 0.0079})
    CHECK(p.height(y) == Approx(r - std::sqrt(r * r - y * y)).margin(1e-15));
  // Flat groove (first pass into a flat surface): S(h) is the circular segment; tolerance 1e-9.
  for (double h : {1e-6, 1e-5, 2e-4, 1e-3, 3e-3, 6e-3, 7.99e-3}) {
    INFO("h = " << h);
    CHECK(p.segment_area(h) == Approx(lt::circular_segment_area(r, h)).epsilon(1e-9));
  }
  // Above the side (h > r) the shadow is 2 r wide.
  CHECK(p.segment_area(0.009) == Approx(M_PI * r * r / 2 + 2 * r * 0.001).epsilon(1e-9));
  // In the groove of the previous pass: the crescent S(H) - S(H - doc).
  CHECK(p.area_of_cut(2e-3, 1.5e-3) ==
        Approx(lt::circular_segment_area(r, 2e-3) - lt::circular_segment_area(r, 1.5e-3))
            .epsilon(1e-9));
  CHECK(p.area_of_cut(1e-3, 2e-3) == 0.0);  // above the groove bottom: no cut
  CHECK(p.area_of_cut(1e-3, -1.0) == Approx(lt::circular_segment_area(r, 1e-3)).epsilon(1e-9));
}

TEST_CASE("cutter_test geometry: chamfered cutter at a back rake cuts the rim's elliptic segment",
          "[labtest]") {
  // alpha + beta < 90 deg: the lowest outline is the cylinder rim behind the chamfer, an ellipse
  // with semi-axes r and r cos(beta) (docs/CUTTER_TEST.md). Tolerance 1e-9 relative.
  for (double rake : {10.0, 20.0, 30.0}) {
    for (double w : {0.0004064, 0.001}) {
      lt::CutterGeometry g;
      g.back_rake_rad = rake * kDeg;
      g.chamfer_width_m = w;
      const lt::CutterProfile p(g);
      const double a = 0.008, b = a * std::cos(rake * kDeg);
      INFO("back rake " << rake << " deg, chamfer " << w << " m");
      CHECK(p.side_height_m() == Approx(b).epsilon(1e-12));
      for (double h : {2e-5, 3e-4, 1e-3, 2.5e-3, 0.5 * b, 0.99 * b}) {
        INFO("h = " << h);
        CHECK(p.segment_area(h) == Approx(lt::elliptic_segment_area(a, b, h)).epsilon(1e-9));
      }
    }
  }
}

TEST_CASE("cutter_test geometry: steep rake against a brute-force shadow of the 3D cutter",
          "[labtest]") {
  // At 60 deg back rake with a 45 deg, 1 mm chamfer (alpha + beta > 90 deg) the chamfer cone
  // forms the outline. Reference: the 3D surfaces sampled densely, projected along the cutting
  // direction, lower envelope per lateral bin, area summed. Tolerance 0.5 % (sampling).
  for (double rake : {20.0, 60.0}) {
    lt::CutterGeometry g;
    g.back_rake_rad = rake * kDeg;
    g.chamfer_width_m = 0.001;
    const lt::CutterProfile p(g);
    const double r = 0.008, rf = r - g.chamfer_width_m, tb = std::tan(g.chamfer_angle_rad);
    const int bins = 1601;
    std::vector<double> low(bins, 1e9);
    auto put = [&](double rho, double phi, double s) {
      const double y = rho * std::cos(phi);
      const double z =
          rho * std::sin(phi) * std::cos(g.back_rake_rad) + s * std::sin(g.back_rake_rad);
      const int k = static_cast<int>(std::lround((y + r) / (2 * r) * (bins - 1)));
      if (k >= 0 && k < bins)
        low[static_cast<std::size_t>(k)] = std::min(low[static_cast<std::size_t>(k)], z);
    };
    for (int i = 0; i <= 4000; ++i) {
      const double phi = M_PI + M_PI * i / 4000.0;                   // lower half
      for (int j = 0; j <= 200; ++j) put(rf * j / 200.0, phi, 0.0);  // face
      for (int j = 0; j <= 200; ++j) {                               // chamfer
        const double rho = rf + (r - rf) * j / 200.0;
        put(rho, phi, (rho - rf) * tb);
      }
      for (int j = 0; j <= 50; ++j) put(r, phi, (r - rf) * tb + 0.005 * j / 50.0);  // side
    }
    const double zmin = *std::min_element(low.begin(), low.end());
    const double dy = 2 * r / (bins - 1);
    for (double h : {2e-4, 5e-4, 1e-3, 2e-3}) {
      double S = 0;
      for (double z : low) S += std::max(0.0, h - (z - zmin)) * dy;
      INFO("back rake " << rake << " deg, h = " << h);
      CHECK(p.segment_area(h) == Approx(S).epsilon(5e-3));
    }
  }
}

TEST_CASE("cutter_test geometry: the groove of the previous revolution", "[labtest]") {
  // Constant depth of cut d per revolution: after the first revolution the groove is the
  // penetration one revolution earlier, and the area is S(H) - S(H - d). Tolerance 1e-6.
  const lt::CutterProfile p = default_profile();
  const int n = 2001;
  Eigen::VectorXd th(n), D(n);
  for (int i = 0; i < n; ++i) {
    th[i] = 2 * M_PI * 5.0 * i / (n - 1);  // 5 revolutions
    D[i] = 0.4e-3 * th[i] / (2 * M_PI);
  }
  const lt::CutTrack c = lt::cut_track(p, th, D);
  for (int i : {100, 400, 401, 900, 1500, 2000}) {
    const double turns = th[i] / (2 * M_PI);
    const double g = turns >= 1 ? D[i] - 0.4e-3 : 0.0;
    INFO("sample " << i);
    CHECK(c.groove_depth_m[i] == Approx(g).margin(1e-12));
    CHECK(c.doc_m[i] == Approx(turns >= 1 ? 0.4e-3 : D[i]).margin(1e-12));
    CHECK(c.aoc_m2[i] == Approx(p.segment_area(D[i]) - p.segment_area(g)).epsilon(1e-6));
  }
}

// ---------------------------------------------------------------------------------------------
// Filter and noise statistics

TEST_CASE("cutter_test filter: zero-phase Butterworth", "[labtest]") {
  const double fs = 1000, fc = 20;
  for (int order : {1, 2, 4, 5}) {
    const auto sos = lt::butterworth_lowpass(order, fc, fs);
    CHECK(lt::magnitude(sos, 0.0, fs) == Approx(1.0).epsilon(1e-12));
    CHECK(lt::magnitude(sos, fc, fs) == Approx(1 / std::sqrt(2.0)).epsilon(1e-9));
  }
  CHECK_THROWS(lt::butterworth_lowpass(4, 500, 1000));  // at Nyquist
  CHECK_THROWS(lt::butterworth_lowpass(4, 600, 1000));
  const auto sos = lt::butterworth_lowpass(4, fc, fs);
  const int n = 4000;
  Eigen::VectorXd slow(n), fast(n), ramp(n);
  for (int i = 0; i < n; ++i) {
    slow[i] = std::sin(2 * M_PI * 2.0 * i / fs + 0.3);  // 0.1 fc: passes with no lag
    fast[i] = std::sin(2 * M_PI * 100.0 * i / fs);      // 5 fc: |H|^2 = 1 / (1 + 5^8)
    ramp[i] = 3.0 + 0.01 * i;
  }
  const double settle = lt::settle_samples(4, fc, fs);
  const Eigen::VectorXd ys = lt::filtfilt(sos, slow, settle), yf = lt::filtfilt(sos, fast, settle),
                        yr = lt::filtfilt(sos, ramp, settle);
  CHECK((ys - slow).cwiseAbs().maxCoeff() < 1e-3);                 // everywhere, ends included
  CHECK(yf.segment(1000, n - 2000).cwiseAbs().maxCoeff() < 1e-5);  // 2.0e-6 expected
  // A ramp passes both passes unchanged (the lags cancel) up to the start-up transient left
  // after the padding (e^-8 of slope x delay).
  CHECK((yr - ramp).cwiseAbs().maxCoeff() < 1e-4);
}

TEST_CASE("cutter_test noise: Jarque-Bera and the spectral tone check", "[labtest]") {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N01(0.0, 1.0);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const int n = 20000;
  const double fs = 1000;
  Eigen::VectorXd white(n), uniform(n), toned(n);
  for (int i = 0; i < n; ++i) {
    white[i] = N01(rng);
    uniform[i] = U(rng);
    toned[i] = N01(rng) + 0.5 * std::sin(2 * M_PI * 137.0 * i / fs);  // ~ +10 dB over the floor
  }
  const lt::Normality w = lt::jarque_bera(white);
  CHECK(w.mean == Approx(0.0).margin(0.03));
  CHECK(w.sd == Approx(1.0).epsilon(0.02));
  CHECK(w.p_value > 0.01);
  const lt::Normality u = lt::jarque_bera(uniform);  // excess kurtosis -1.2
  CHECK(u.excess_kurtosis == Approx(-1.2).margin(0.05));
  CHECK(u.p_value < 1e-10);

  const lt::Psd pw = lt::welch_psd(white, fs, 256);
  CHECK(pw.segments == 155);
  // One-sided PSD of unit white noise: 2 / fs; mean over bins within 3 %.
  CHECK(pw.psd.segment(5, 100).mean() == Approx(2.0 / fs).epsilon(0.03));
  const lt::Tone tw = lt::spectral_peak(pw, 40.0, 1e-3, 6.0);
  CHECK_FALSE(tw.tone);
  CHECK(tw.peak_to_floor_dB < tw.threshold_dB);
  const lt::Tone tt = lt::spectral_peak(lt::welch_psd(toned, fs, 256), 40.0, 1e-3, 6.0);
  CHECK(tt.tone);
  CHECK(tt.peak_frequency_Hz == Approx(137.0).margin(fs / 256));
}

// ---------------------------------------------------------------------------------------------
// Regression and confidence intervals

TEST_CASE("cutter_test regression: DS and SE recovered, intervals with nominal coverage",
          "[labtest]") {
  // 60 synthetic tests with white noise: the 95 % intervals must hold the true DS and SE in
  // 51..60 of them (binomial, p = 0.95: mean 57, sd 1.7) and the 50 % intervals in 18..42 of
  // them (mean 30, sd 3.9): neither too narrow nor too wide.
  const lt::CutterProfile p = default_profile();
  lt::AnalysisOptions o;
  o.cutoff_Hz = 10;
  int in95_ds = 0, in95_se = 0, in95_ag = 0, in50_ds = 0, in50_se = 0;
  const int m = 60;
  for (int k = 0; k < m; ++k) {
    Synth s;
    s.seed = 100 + static_cast<unsigned>(k);
    s.noise = 40;
    const lt::TestResult r = lt::analyse_test(to_record(synth(s)), p, o);
    const double t50 = lt::t_factor(0.5, static_cast<double>(r.fn_fit.dof)) / r.t_factor;
    const double eds = std::fabs(r.drilling_strength_Pa - s.ds),
                 ese = std::fabs(r.specific_energy_Pa - s.se);
    in95_ds += eds <= r.drilling_strength_ci_Pa;
    in95_se += ese <= r.specific_energy_ci_Pa;
    in95_ag += std::fabs(r.aggressiveness - s.se / s.ds) <= r.aggressiveness_ci;
    in50_ds += eds <= t50 * r.drilling_strength_ci_Pa;
    in50_se += ese <= t50 * r.specific_energy_ci_Pa;
    if (k == 0) {
      CHECK(r.blocks.aoc_m2.size() == 7);  // 8 revolutions, the first dropped
      CHECK(r.fn_fit.dof == 6);
      CHECK(r.drilling_strength_ci_Pa < 0.01 * s.ds);
      CHECK(r.mean_doc_m == Approx(s.doc).epsilon(1e-3));
      CHECK(r.all_normal);
      CHECK_FALSE(r.any_tone);
    }
  }
  INFO("95 %: DS " << in95_ds << ", SE " << in95_se << ", aggressiveness " << in95_ag
                   << "; 50 %: DS " << in50_ds << ", SE " << in50_se << " of " << m);
  CHECK(in95_ds >= 51);
  CHECK(in95_se >= 51);
  CHECK(in95_ag >= 51);
  CHECK(in50_ds >= 18);
  CHECK(in50_ds <= 42);
  CHECK(in50_se >= 18);
  CHECK(in50_se <= 42);
}

TEST_CASE("cutter_test records: given surface, speed column, units, sign", "[labtest]") {
  // The cutter approaches from 0.2 mm above the surface (reading in m, positive up) and the
  // rotation is recorded as a speed in rad/s; contact is found at 0.4 revolutions and DS, SE
  // come out within 1 % (noise 20 N).
  Synth s;
  const Columns c = synth(s);
  const double lead = 0.4;  // revolutions of approach at the same feed
  const Eigen::Index shift = static_cast<Eigen::Index>(std::llround(lead * 60.0 / s.rpm * s.fs));
  const Eigen::Index n = c.t.size();
  Eigen::VectorXd t(n + shift), up(n + shift), omega(n + shift), fn(n + shift), ft(n + shift);
  for (Eigen::Index i = 0; i < n + shift; ++i) {
    const Eigen::Index j = std::max<Eigen::Index>(0, i - shift);
    t[i] = static_cast<double>(i) / s.fs;
    up[i] = -(s.doc * (t[i] * s.rpm / 60.0 - lead));  // reading [m], grows upwards, 0 at contact
    omega[i] = s.rpm * 2 * M_PI / 60;
    fn[i] = i < shift ? 0.0 : c.fn[j];
    ft[i] = i < shift ? 0.0 : c.ft[j];
  }
  lt::ColumnSpec spec;
  spec.displacement_unit = std::string("m");  // not = "m": g++ 12 warns falsely (-Wrestrict)
  spec.displacement_down = false;
  spec.rotation_unit = "rad_s";
  lt::SurfaceSpec surf;
  surf.first_sample = false;
  surf.displacement_m = 0.0;
  const lt::Record rec = lt::make_record("approach", spec, surf, t, up, omega, fn, ft, nullptr);
  CHECK_FALSE(rec.has_radial);
  CHECK(rec.depth_m[0] == Approx(-0.2e-3).epsilon(1e-9));
  lt::AnalysisOptions o;
  o.cutoff_Hz = 10;
  const lt::TestResult r = lt::analyse_test(rec, default_profile(), o);
  CHECK(r.cut_start_s == Approx(lead).margin(2.0 / s.fs));
  CHECK(r.noise.size() == 2);
  CHECK(r.drilling_strength_Pa == Approx(s.ds).epsilon(0.01));
  CHECK(r.specific_energy_Pa == Approx(s.se).epsilon(0.01));
  CHECK(r.rpm_measured == Approx(s.rpm).epsilon(1e-9));
}

TEST_CASE("cutter_test first contact: a rest on the surface before the feed does not fool it", "[labtest]") {
  // The cutter rests on the surface (depth 0, sensor noise only) for 1.5 s, then feeds at
  // doc per revolution. Noise and the zero-phase filter's ringing ahead of that kink make the
  // smoothed depth positive long before the contact (here from the first sample), so the old
  // rule "first smoothed sample above 0" started the count of revolutions early and the first
  // analysed block held the entry transient. The contact is found within two samples, the
  // mean depth of cut and DS, SE within 1 %.
  Synth s;
  s.revs = 8;
  const Columns c = synth(s);
  const double rest_s = 1.5, depth_noise_m = 2e-6;
  const Eigen::Index shift = static_cast<Eigen::Index>(std::llround(rest_s * s.fs));
  const Eigen::Index n = c.t.size();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N01(0.0, 1.0);
  Eigen::VectorXd t(n + shift), disp(n + shift), ang(n + shift), fn(n + shift), ft(n + shift);
  for (Eigen::Index i = 0; i < n + shift; ++i) {
    const Eigen::Index j = std::max<Eigen::Index>(0, i - shift);
    t[i] = static_cast<double>(i) / s.fs;
    const double depth = i < shift ? 0.0 : 1e-3 * c.disp_mm[j];
    disp[i] = 1e3 * (depth + depth_noise_m * N01(rng));  // [mm], down positive
    ang[i] = std::fmod(360.0 * t[i] * s.rpm / 60.0, 360.0);
    fn[i] = i < shift ? s.noise * N01(rng) : c.fn[j];
    ft[i] = i < shift ? s.noise * N01(rng) : c.ft[j];
  }
  lt::SurfaceSpec surf;
  surf.first_sample = false;  // the surface reading is known: 0
  const lt::Record rec = lt::make_record("rest", lt::ColumnSpec{}, surf, t, disp, ang, fn, ft, nullptr);
  lt::AnalysisOptions o;  // 5 Hz cutoff
  const lt::TestResult r = lt::analyse_test(rec, default_profile(), o);
  INFO("contact found at " << r.cut_start_s << " s, true " << rest_s << " s");
  CHECK(r.cut_start_s == Approx(rest_s).margin(2.0 / s.fs));
  CHECK(r.mean_doc_m == Approx(s.doc).epsilon(0.01));
  CHECK(r.drilling_strength_Pa == Approx(s.ds).epsilon(0.01));
  CHECK(r.specific_energy_Pa == Approx(s.se).epsilon(0.01));
  // The old rule on this record.
  const Eigen::VectorXd sm = lt::filtfilt(lt::butterworth_lowpass(o.filter_order, o.cutoff_Hz, rec.sample_rate_Hz),
                                          rec.depth_m, lt::settle_samples(o.filter_order, o.cutoff_Hz, rec.sample_rate_Hz));
  Eigen::Index first_positive = 0;
  while (first_positive < sm.size() && !(sm[first_positive] > 0)) ++first_positive;
  INFO("first smoothed sample above 0 at " << rec.time_s[first_positive] << " s");
  CHECK(rec.time_s[first_positive] < rest_s - 0.2);
}

TEST_CASE("cutter_test regression: affine model and the rate fit", "[labtest]") {
  // Affine fit of exact data F = F0 + k A recovers both; the rate fit of exact linear data
  // recovers the slope, its relative value beta and the log-RPM slope of exact log data.
  Eigen::VectorXd x(5), y(5);
  x << 1, 2, 3, 4, 5;
  y = 10.0 + 3.0 * x.array();
  const lt::LineFit f = lt::fit_line(x, y, false);
  CHECK(f.slope == Approx(3.0).epsilon(1e-12));
  CHECK(f.intercept == Approx(10.0).epsilon(1e-12));
  CHECK(f.dof == 3);
  Eigen::VectorXd rpm(4), ds(4), se(4);
  rpm << 30, 60, 90, 120;
  ds = 150e6 * (1 + 0.25 * (rpm.array() / 60 - 1));
  se.setConstant(1e6);
  const lt::RateFit r = lt::fit_rate(rpm, ds, se, 60.0, 0.95);
  CHECK(r.linear.weighted);
  CHECK(r.linear.slope == Approx(150e6 * 0.25 / 60).epsilon(1e-9));
  CHECK(r.value_ref == Approx(150e6).epsilon(1e-9));
  CHECK(r.relative_slope == Approx(0.25).epsilon(1e-9));
  const Eigen::VectorXd dl = 100e6 + 20e6 * rpm.array().log();
  CHECK(lt::fit_rate(rpm, dl, se, 60.0, 0.95).log.slope == Approx(20e6).epsilon(1e-9));
}


TEST_CASE("cutter_test zeta: DS / SE with the delta-method error of correlated slopes", "[labtest]") {
  lt::TestResult r;
  r.drilling_strength_Pa = 150e6;
  r.drilling_strength_se_Pa = 3e6;  // 2 %
  r.specific_energy_Pa = 100e6;
  r.specific_energy_se_Pa = 1.5e6;  // 1.5 %
  r.cov_ds_se_Pa2 = 0.0;
  lt::Ratio z = lt::strength_ratio(r);
  CHECK(z.value == Approx(1.5).epsilon(1e-15));
  CHECK(z.se == Approx(1.5 * 0.025).epsilon(1e-12));  // sqrt(0.02^2 + 0.015^2) = 2.5 %
  // Fully correlated errors of equal relative size cancel in the ratio.
  r.specific_energy_se_Pa = 2e6;
  r.cov_ds_se_Pa2 = 3e6 * 2e6;
  z = lt::strength_ratio(r);
  CHECK(z.se == Approx(0.0).margin(1e-6));  // uncorrelated it would be 1.5 x 2.8 % = 0.042
}

TEST_CASE("cutter_test calibration: the inverse-variance weighted mean", "[labtest]") {
  CHECK(lt::weighted_mean({1.0, 3.0}, {1.0, 1.0}) == Approx(2.0).epsilon(1e-15));
  CHECK(lt::weighted_mean({1.0, 3.0}, {1.0, 2.0}) == Approx((1.0 + 3.0 / 4) / 1.25).epsilon(1e-15));
  // A test without a usable error weighs 1.
  CHECK(lt::weighted_mean({1.0, 3.0}, {1.0, std::nan("")}) == Approx(2.0).epsilon(1e-15));
}
