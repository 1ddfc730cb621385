#pragma once
// Synthetic single-cutter lab records with a known answer, for the labtest unit tests and the
// cutter_test scene's CLI tests: constant depth of cut per revolution, F = k A(t) + white
// Gaussian noise (+ an optional tone on Fn), A(t) from the closed-form elliptic segment of the
// cutter rim (valid for chamfer angle + back rake < 90 deg).
#include "drillsim/labtest/analysis.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace drillsim::test {

namespace lt = drillsim::labtest;

inline constexpr double kDeg = M_PI / 180.0;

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

inline Columns synth(const Synth& s) {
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

inline lt::Record to_record(const Columns& c) {
  lt::ColumnSpec spec;
  return lt::make_record("synthetic", spec, lt::SurfaceSpec{}, c.t, c.disp_mm, c.angle_deg, c.fn,
                         c.ft, &c.fr);
}

inline lt::CutterProfile default_profile(double back_rake_deg = 20) {
  lt::CutterGeometry g;
  g.back_rake_rad = back_rake_deg * kDeg;
  return lt::CutterProfile(g);
}

inline void write_csv(const std::filesystem::path& p, const Columns& c,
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

}  // namespace drillsim::test
