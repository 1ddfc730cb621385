// Scene cutter_test and the lab-test library (app/labtest): cutter geometry against closed
// forms and a brute-force shadow, the zero-phase filter, noise statistics, the regression and
// its confidence intervals (coverage over many synthetic tests), and the CLI end to end on
// synthetic records made here (known DS, SE, noise and a spectral tone) and on bad input.
#include "drillsim/app/cli.hpp"
#include "drillsim/labtest/analysis.hpp"

#include "../support/cli_harness.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace lt = drillsim::labtest;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

constexpr double kDeg = M_PI / 180.0;

// ---------------------------------------------------------------------------------------------
// Synthetic records

/// A single-cutter test with a known answer: constant depth of cut per revolution, F = k A(t)
/// + white Gaussian noise (+ an optional tone on Fn). A(t) from the closed-form elliptic
/// segment of the cutter rim (valid for chamfer angle + back rake < 90 deg).
struct Synth {
  double rpm = 60, fs = 200, revs = 8, doc = 0.5e-3;
  double ds = 150e6, se = 120e6, noise = 20;  // [Pa], [Pa], [N]
  double tone_Hz = 0, tone_amp = 0;           // [Hz], [N] on Fn
  double diameter = 0.016, back_rake_deg = 20;
  unsigned seed = 1;
};

struct Columns {
  Eigen::VectorXd t, disp_mm, angle_deg, fn, ft, fr;
};

Columns synth(const Synth& s) {
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> N01(0.0, 1.0);
  const double rev_s = 60.0 / s.rpm;
  const auto n = static_cast<Eigen::Index>(std::llround(s.revs * rev_s * s.fs)) + 1;
  const double a = 0.5 * s.diameter, b = a * std::cos(s.back_rake_deg * kDeg);
  Columns c;
  for (Eigen::VectorXd* v : {&c.t, &c.disp_mm, &c.angle_deg, &c.fn, &c.ft, &c.fr}) v->resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / s.fs, turns = t / rev_s;
    const double depth = s.doc * turns, groove = std::max(0.0, depth - s.doc);
    const double A =
        lt::elliptic_segment_area(a, b, depth) - lt::elliptic_segment_area(a, b, groove);
    c.t[i] = t;
    c.disp_mm[i] = 1e3 * depth;
    c.angle_deg[i] = std::fmod(360.0 * turns, 360.0);
    c.fn[i] = s.ds * A + s.noise * N01(rng) + s.tone_amp * std::sin(2 * M_PI * s.tone_Hz * t);
    c.ft[i] = s.se * A + s.noise * N01(rng);
    c.fr[i] = 0.1 * s.ds * A + 0.5 * s.noise * N01(rng);
  }
  return c;
}

lt::Record to_record(const Columns& c) {
  lt::ColumnSpec spec;
  return lt::make_record("synthetic", spec, lt::SurfaceSpec{}, c.t, c.disp_mm, c.angle_deg, c.fn,
                         c.ft, &c.fr);
}

lt::CutterProfile default_profile(double back_rake_deg = 20) {
  lt::CutterGeometry g;
  g.back_rake_rad = back_rake_deg * kDeg;
  return lt::CutterProfile(g);
}

void write_csv(const fs::path& p, const Columns& c,
               const std::string& header = "time_s,displacement_mm,angle_deg,fn_N,ft_N,fr_N") {
  std::ofstream out(p);
  out << "# synthetic record written by test_cutter_test\n" << header << "\n";
  char line[256];
  for (Eigen::Index i = 0; i < c.t.size(); ++i) {
    std::snprintf(line, sizeof line, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", c.t[i], c.disp_mm[i],
                  c.angle_deg[i], c.fn[i], c.ft[i], c.fr[i]);
    out << line;
  }
}

// ---------------------------------------------------------------------------------------------
// Running the executable

using drillsim::test::Result;
using drillsim::test::slurp;
using drillsim::test::TempDir;
Result run_exe(const std::vector<std::string>& args) { return drillsim::test::exe(args); }

/// A case with one [[cutter_test.test]] per (file, rpm); extra lines go into [cutter_test].
std::string write_case(const fs::path& dir,
                       const std::vector<std::pair<std::string, double>>& tests,
                       const std::string& extra = "", const std::string& columns = "") {
  std::ostringstream s;
  s << "scene = \"cutter_test\"\n[cutter_test]\n"
    << (extra.find("cutoff_Hz") == std::string::npos ? "cutoff_Hz = 10.0\n" : "") << extra << "\n";
  s << "[cutter_test.cutter]\ndiameter_m = 0.016\nchamfer_m = 0.0004064\nback_rake_deg = 20.0\n";
  s << "[cutter_test.columns]\n" << columns << "\n";
  for (const auto& [file, rpm] : tests)
    s << "[[cutter_test.test]]\nfile = \"" << file << "\"\nrpm = " << rpm << "\n";
  const fs::path p = dir / "case.toml";
  std::ofstream(p) << s.str();
  return p.string();
}

}  // namespace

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
  spec.displacement_unit = "m";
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

// ---------------------------------------------------------------------------------------------
// The scene through the executable

TEST_CASE("drillsim run cutter_test recovers DS, SE and the rate hardening, flags the tone",
          "[app][cutter_test]") {
  // Three tests with DS = 150 MPa (1 + 0.25 (rpm/60 - 1)), SE = 120 MPa, 20 N white noise; the
  // 60 rpm record carries a 37 Hz tone of 15 N on Fn. 99 % intervals must hold the truth.
  TempDir tmp;
  std::vector<std::pair<std::string, double>> tests;
  const std::vector<double> rpms{30, 60, 120};
  for (std::size_t k = 0; k < rpms.size(); ++k) {
    Synth s;
    s.rpm = rpms[k];
    s.fs = 400;
    s.revs = 6;
    s.ds = 150e6 * (1 + 0.25 * (s.rpm / 60 - 1));
    s.seed = 11 + static_cast<unsigned>(k);
    if (s.rpm == 60) {
      s.tone_Hz = 37;
      s.tone_amp = 15;
    }
    const std::string name = "rec_" + std::to_string(static_cast<int>(s.rpm)) + ".csv";
    write_csv(tmp.path / name, synth(s));
    tests.push_back({name, s.rpm});
  }
  const std::string file = write_case(tmp.path, tests, "confidence = 0.99\n");
  const fs::path out = tmp.path / "out";
  const Result r = run_exe({"run", file, "--out", out.string(), "--quiet"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "summary.json"))["cutter_test"];
  REQUIRE(j["tests"] == 3.0);
  for (std::size_t k = 0; k < rpms.size(); ++k) {
    char key[16];
    std::snprintf(key, sizeof key, "test_%02zu", k);
    const auto& t = j[key];
    const double ds_true = 150e6 * (1 + 0.25 * (rpms[k] / 60 - 1));
    INFO(key << ": DS " << t["drilling_strength_Pa"] << " +- " << t["drilling_strength_ci_Pa"]
             << ", SE " << t["specific_energy_Pa"] << " +- " << t["specific_energy_ci_Pa"]);
    CHECK(std::fabs(t["drilling_strength_Pa"].get<double>() - ds_true) <=
          t["drilling_strength_ci_Pa"].get<double>());
    CHECK(std::fabs(t["specific_energy_Pa"].get<double>() - 120e6) <=
          t["specific_energy_ci_Pa"].get<double>());
    CHECK(t["drilling_strength_ci_Pa"].get<double>() < 0.02 * ds_true);
    CHECK(t["noise_normal"] == true);
    if (rpms[k] == 60) {
      CHECK(t["tone"] == true);
      CHECK(t["tone_channel"] == "fn");
      CHECK(t["tone_frequency_Hz"].get<double>() == Approx(37.0).margin(400.0 / 256));
    } else {
      CHECK(t["tone"] == false);
    }
  }
  const auto& rate = j["rate"];
  const double slope = 150e6 * 0.25 / 60;
  INFO("DS slope " << rate["drilling_strength_Pa_per_rpm"] << " +- "
                   << rate["drilling_strength_Pa_per_rpm_ci"]);
  CHECK(std::fabs(rate["drilling_strength_Pa_per_rpm"].get<double>() - slope) <=
        rate["drilling_strength_Pa_per_rpm_ci"].get<double>());
  CHECK(std::fabs(rate["specific_energy_Pa_per_rpm"].get<double>()) <=
        rate["specific_energy_Pa_per_rpm_ci"].get<double>());
  CHECK(rate["aggressiveness_per_rpm"].get<double>() < 0);  // falling characteristic (§2.2)
  CHECK(j["calibration"]["ds_ratio"].get<double>() == Approx(1.25).epsilon(0.01));
  CHECK(j["calibration"]["rate_sensitivity"].get<double>() == Approx(0.25).margin(0.02));

  hid_t f = H5Fopen((out / "case.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  for (const char* d :
       {"/cutter_test/test_00/series/fn_N", "/cutter_test/test_01/blocks/aoc_m2",
        "/cutter_test/test_01/noise/fn/psd_N2_Hz", "/cutter_test/rate/drilling_strength_Pa",
        "/cutter_test/rate/fit/drilling_strength/linear_slope"})
    CHECK(H5Lexists(f, d, H5P_DEFAULT) > 0);
  H5Fclose(f);
}

TEST_CASE("drillsim run cutter_test reads HDF5 records", "[app][cutter_test]") {
  TempDir tmp;
  Synth s;
  s.fs = 300;
  const Columns c = synth(s);
  const fs::path h5 = tmp.path / "rec.h5";
  {
    hid_t f = H5Fcreate(h5.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t g = H5Gcreate2(f, "/test", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t n = static_cast<hsize_t>(c.t.size());
    const std::vector<std::pair<const char*, const Eigen::VectorXd*>> cols{
        {"t", &c.t}, {"z", &c.disp_mm}, {"a", &c.angle_deg}, {"fn", &c.fn}, {"ft", &c.ft}};
    for (const auto& [name, v] : cols) {
      hid_t sp = H5Screate_simple(1, &n, nullptr);
      hid_t d = H5Dcreate2(g, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v->data());
      H5Dclose(d);
      H5Sclose(sp);
    }
    H5Gclose(g);
    H5Fclose(f);
  }
  const std::string cols =
      "time = \"t\"\ndisplacement = \"z\"\nrotation = \"a\"\naxial = \"fn\"\ntangential = \"ft\"\n"
      "radial = \"\"\nh5_group = \"/test\"\n";
  const std::string file = write_case(tmp.path, {{"rec.h5", 60}}, "", cols);
  const Result r = run_exe({"run", file, "--out", (tmp.path / "o").string(), "--quiet"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto t =
      nlohmann::json::parse(slurp(tmp.path / "o" / "summary.json"))["cutter_test"]["test_00"];
  CHECK(t["drilling_strength_Pa"].get<double>() == Approx(150e6).epsilon(0.01));
  CHECK(t["specific_energy_Pa"].get<double>() == Approx(120e6).epsilon(0.01));

  const std::string bad = write_case(tmp.path, {{"rec.h5", 60}}, "", "h5_group = \"/test\"\n");
  const Result e = run_exe({"check", bad});
  CHECK(e.code == 2);
  CHECK_THAT(
      e.err,
      Contains("rec.h5: dataset 'time_s' (cutter_test.columns.time) is missing: allowed one of "
               "the datasets present: a, fn, ft, t, z"));
}

TEST_CASE("drillsim cutter_test rejects bad records with exit code 2", "[app][cutter_test]") {
  TempDir tmp;
  Synth s;
  s.fs = 100;
  s.revs = 4;
  const Columns good = synth(s);
  auto run_bad = [&](const std::string& name, const Columns& c, const std::string& extra = "",
                     const std::string& header =
                         "time_s,displacement_mm,angle_deg,fn_N,ft_N,fr_N") {
    write_csv(tmp.path / name, c, header);
    const std::string file = write_case(tmp.path, {{name, s.rpm}}, extra);
    const fs::path out = tmp.path / ("out_" + name);
    const Result r = run_exe({"run", file, "--out", out.string()});
    CHECK(r.code == 2);
    CHECK_FALSE(fs::exists(out));  // nothing written for bad input
    CHECK_THAT(r.err, Contains("drillsim: error: "));
    return r.err;
  };
  const std::string rec = (tmp.path / "").string();

  SECTION("missing column") {
    const std::string err =
        run_bad("missing.csv", good, "", "time_s,displacement_mm,angle_deg,fn_N,Ft,fr_N");
    CHECK_THAT(
        err,
        Contains(rec + "missing.csv: column 'ft_N' (cutter_test.columns.tangential) is missing: "
                       "allowed one of the columns present: time_s, displacement_mm, angle_deg, "
                       "fn_N, Ft, fr_N"));
  }
  SECTION("non-monotonic time") {
    Columns c = good;
    c.t[40] = c.t[38];
    const std::string err = run_bad("time.csv", c);
    CHECK_THAT(
        err,
        Contains(rec +
                 "time.csv: line 43, column 'time_s' = 0.38 is not after the previous time 0.39: "
                 "allowed strictly increasing times [s]"));
  }
  SECTION("NaN value") {
    Columns c = good;
    c.fn[57] = std::nan("");
    const std::string err = run_bad("nan.csv", c);
    CHECK_THAT(
        err,
        Contains(
            rec +
            "nan.csv: line 60, column 'fn_N' = nan is not finite: allowed a finite number [N]"));
  }
  SECTION("not a number") {
    write_csv(tmp.path / "text.csv", good);
    std::string body = slurp(tmp.path / "text.csv");
    body.replace(body.find("\n0.05,"), 6, "\nabc,");
    std::ofstream(tmp.path / "text.csv") << body;
    const std::string file = write_case(tmp.path, {{"text.csv", s.rpm}});
    const Result r = run_exe({"check", file});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("text.csv: line 8, column 'time_s' = 'abc' is not a number: allowed "
                               "a finite number [s]"));
  }
  SECTION("fewer than two revolutions") {
    Synth sh = s;
    sh.revs = 1.5;
    const std::string err = run_bad("short.csv", synth(sh));
    CHECK_THAT(
        err,
        Contains(
            rec +
            "short.csv: column 'angle_deg' (cutter_test.columns.rotation) covers 1.5 "
            "revolutions after the first contact: allowed at least 3 (cutter_test.drop_revolutions "
            "= 1 dropped, then 2 regression blocks at 1 per revolution)"));
  }
  SECTION("cutoff above the Nyquist frequency") {
    const std::string err = run_bad("nyquist.csv", good, "cutoff_Hz = 60.0\n");
    CHECK_THAT(
        err,
        Contains(
            "case.toml: field 'cutter_test.cutoff_Hz' = 60 is out of range: allowed < 50 [Hz], the "
            "Nyquist frequency of " +
            rec + "nyquist.csv (sampled at 100 Hz)"));
    // The same through --set, named as such.
    write_csv(tmp.path / "ok.csv", good);
    const Result r = run_exe(
        {"check", write_case(tmp.path, {{"ok.csv", s.rpm}}), "--set", "cutter_test.cutoff_Hz=50"});
    CHECK(r.code == 2);
    CHECK_THAT(
        r.err,
        Contains("--set: field 'cutter_test.cutoff_Hz' = 50 is out of range: allowed < 50 [Hz]"));
  }
  SECTION("rotation speed inconsistent with the test's rpm") {
    write_csv(tmp.path / "rpm.csv", good);
    const std::string file = write_case(tmp.path, {{"rpm.csv", 6.0}});
    const Result r = run_exe({"check", file});
    CHECK(r.code == 2);
    CHECK_THAT(
        r.err,
        Contains(
            "rpm.csv: column 'angle_deg' (cutter_test.columns.rotation) gives a mean rock speed of "
            "60 rev/min: allowed within 25 % of cutter_test.test[0].rpm = 6 rev/min"));
  }
  SECTION("missing record file and missing rpm") {
    const std::string file = write_case(tmp.path, {{"nope.csv", 60}});
    const Result r = run_exe({"check", file});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains(rec + "nope.csv: cannot read record: No such file or directory"));
    std::ofstream(tmp.path / "norpm.toml")
        << "scene = \"cutter_test\"\n[[cutter_test.test]]\nfile = \"x.csv\"\n";
    const Result m = run_exe({"check", (tmp.path / "norpm.toml").string()});
    CHECK(m.code == 2);
    CHECK_THAT(
        m.err,
        Contains("norpm.toml: field 'cutter_test.test[0].rpm' is missing: allowed the nominal rock "
                 "speed in (0, 10000] [rev/min]"));
  }
}
