// The end-of-run report's headlines (from summary.json objects), and what string_modes and
// string_stability write for the plots: every unstable mode, and a Campbell diagram that agrees
// with the operating point's own eigenvalues.
#include "drillsim/app/report.hpp"

#include "../support/cli_harness.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

using namespace drillsim::app;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

std::string lines(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& l : v) s += l + "\n";
  return s;
}

/// A 1-D or 2-D double dataset, flattened row-major, with its shape.
std::vector<double> read(const fs::path& file, const std::string& path, std::vector<hsize_t>* shape = nullptr) {
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  REQUIRE(d >= 0);
  hid_t sp = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(sp);
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp));
  std::vector<double> v(n);
  REQUIRE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  if (shape) *shape = dims;
  return v;
}

}  // namespace

TEST_CASE("report: string_stability headline names the verdict, the mode and the growth with units", "[app][report]") {
  Json s = Json::parse(R"j({"point": {"rpm": 60.0, "wob_N": 100000.0, "max_growth_rate_1_s": 3.1,
      "frequency_Hz": 62.05, "stable": false, "torque_slope_N_m_s": -537.0, "slope_se_N_m_s": 0.0,
      "p_unstable": 1.0, "critical_slope_N_m_s": null, "unstable_modes": "62.05 Hz (+3.1 1/s)"},
      "map": {"points": 200, "unstable_fraction": 0.555, "p_unstable_max": 1.0, "p_unstable_mean": 0.555}})j");
  const std::string t = lines(scene_headlines("string_stability", s.dump()));
  CHECK_THAT(t, Contains("at 60 rpm / 100 kN: UNSTABLE, least-stable mode 62 Hz grows at 3.1 1/s; unstable modes: 62.05 Hz (+3.1 1/s)"));
  CHECK_THAT(t, Contains("torque slope dTOB/dOmega -537 N m s\n"));  // an exact law: no error, no P
  CHECK_THAT(t, Contains("map of 200 points: 55.5 % unstable\n"));
  // With the map's errors the probability is reported, for the point and the map.
  s["point"]["slope_se_N_m_s"] = 80.3;
  s["point"]["critical_slope_N_m_s"] = -240.0;
  s["point"]["p_unstable"] = 0.0025;
  s["point"]["stable"] = true;
  s["point"]["max_growth_rate_1_s"] = -0.601;
  const std::string u = lines(scene_headlines("string_stability", s.dump()));
  CHECK_THAT(u, Contains(": stable, least-stable mode 62 Hz decays at 0.601 1/s"));
  CHECK_THAT(u, Contains("-537 ± 80.3 N m s, critical -240 N m s: P(unstable) 0.0025"));
  CHECK_THAT(u, Contains("P(unstable) up to 1 (mean 0.555)"));
}

TEST_CASE("report: time run, torque curve and DEM cut headlines", "[app][report]") {
  const Json st = Json::parse(R"j({"simulated_s": 3.0, "amplitude_rpm": 58.2, "dominant_frequency_Hz": 62.0,
      "stick_fraction": 0.027, "growth_rate_fit_1_s": 3.11, "growth_rate_predicted_1_s": 3.1, "steps": 36954,
      "method": "CVODE BDF"})j");
  const std::string t = lines(scene_headlines("string_time", st.dump()));
  CHECK_THAT(t, Contains("3 s simulated: bit speed oscillates at 62 Hz with amplitude 58.2 rpm, stick fraction 0.027"));
  CHECK_THAT(t, Contains("growth rate fitted 3.11 1/s, predicted 3.1 1/s"));
  Json quiet = st;
  quiet["amplitude_rpm"] = 4e-4;
  quiet["growth_rate_fit_1_s"] = nullptr;
  CHECK_THAT(lines(scene_headlines("string_time", quiet.dump())), Contains("no sustained oscillation (bit speed amplitude 0.0004 rpm)"));
  CHECK_THAT(lines(scene_headlines("string_time", quiet.dump())), Contains("growth rate not fitted"));

  const Json tc = Json::parse(R"j({"point_rpm": 100.0, "point_wob_N": 100000.0, "tob_N_m": 8599.9, "tob_se_N_m": 427.7,
      "slope_N_m_s": -10.3, "slope_se_N_m_s": 80.3, "coverage_outside_map": 0.0206})j");
  CHECK_THAT(lines(scene_headlines("torque_curve", tc.dump())),
             Contains("at 100 rpm / 100 kN: TOB 8.6 ± 0.428 kN m, dTOB/dOmega -10.3 ± 80.3 N m s, 2.06 % of the torque outside the map's data"));

  Json cut = Json::parse(R"j({"ft_mean_N_m": 1234.0, "ft_mean_N_m_se": 21.0, "fn_mean_N_m": 2345.0, "fn_mean_N_m_se": 50.0,
      "speed_m_s": 0.5, "doc_m": 0.001, "specific_energy_Pa": 1.2e9, "specific_energy_Pa_se": 2e7,
      "window_start_m": 0.005, "window_end_m": 0.02, "travel_m": 0.02, "window_usable": true, "window_settled": false})j");
  const std::string c = lines(scene_headlines("dem_cut", cut.dump()));
  CHECK_THAT(c, Contains("Ft 1234 ± 21 N/m, Fn 2345 ± 50 N/m at 0.5 m/s, depth 1 mm; specific energy 1200 ± 20 MPa"));
  CHECK_THAT(c, Contains("steady window 5–20 mm of 20 mm travel: NOT settled"));
  // A calibration's targets in MPa / GPa, plain numbers without a unit.
  const Json cal = Json::parse(R"j({"evaluations": 21, "specimens_per_evaluation": 3, "optimizer_result": "targets met",
      "converged": true, "targets": [
      {"name": "ucs_Pa", "target": 8e7, "tolerance": 8e6, "achieved": 7.3027e7, "se": 3.1e5, "within_tolerance": true},
      {"name": "youngs_modulus_Pa", "target": 5e10, "tolerance": 5e9, "achieved": 5.19e10, "se": 5.5e8, "within_tolerance": true},
      {"name": "poisson_ratio", "target": 0.25, "tolerance": 0.04, "achieved": 0.3, "se": 0.001, "within_tolerance": false},
      {"name": "friction_angle_deg", "target": 38, "tolerance": 3, "achieved": 36.2, "se": 0.8, "within_tolerance": true},
      {"name": "triaxial_peak_Pa", "confinement_Pa": 1e7, "target": 1.27e8, "tolerance": 1e7, "achieved": 1.2e8, "se": 2e6,
       "within_tolerance": true}]})j");
  const std::string k = lines(scene_headlines("dem_calibrate", cal.dump()));
  CHECK_THAT(k, Contains("ucs 73 ± 0.31 MPa (target 80 ± 8 MPa, met)"));
  CHECK_THAT(k, Contains("youngs_modulus 51.9 ± 0.55 GPa (target 50 ± 5 GPa, met)"));
  CHECK_THAT(k, Contains("poisson_ratio 0.3 ± 0.001 (target 0.25 ± 0.04, NOT met)"));
  CHECK_THAT(k, Contains("friction_angle 36.2 ± 0.8° (target 38 ± 3°, met)"));
  CHECK_THAT(k, Contains("triaxial_peak at σ3 = 10 MPa 120 ± 2 MPa (target 127 ± 10 MPa, met)"));
  CHECK(scene_headlines("no_such_scene", cut.dump()).empty());
  CHECK(scene_headlines("dem_cut", "{}").empty());  // interrupted before its summary
}

TEST_CASE("report: status line first, headlines per scene, every warning, files", "[app][report]") {
  RunReport r;
  r.status_line = "drillsim: complete: c.toml (string_time) in 1 s";
  r.scenes = {"string_time"};
  r.summary_json = R"j({"string_time": {"simulated_s": 1.0, "amplitude_rpm": 2.0, "dominant_frequency_Hz": 5.0,
      "stick_fraction": 0.0, "growth_rate_predicted_1_s": -1.0, "steps": 10, "method": "m"}})j";
  for (int i = 0; i < 23; ++i) {
    std::string w = "w";  // not "w" + to_string(i): g++ 12 warns falsely (-Wrestrict) on that
    w += std::to_string(i);
    r.warnings.push_back({"string_time", w});
  }
  r.files = {"o/c.h5", "o/summary.json"};
  r.plot_hint = "drillsim plot o";
  const std::string t = format_report(r);
  CHECK(t.rfind("drillsim: complete: c.toml (string_time) in 1 s\n  string_time: 1 s simulated", 0) == 0);
  CHECK_THAT(t, Contains("warnings (23):\n  string_time: w0\n"));
  CHECK_THAT(t, Contains("  string_time: w19\n  … and 3 more"));
  CHECK_FALSE(t.find("w20") != std::string::npos);
  CHECK_THAT(t, Contains("files: o/c.h5 o/summary.json\nplots: drillsim plot o\n"));
}

TEST_CASE("string_modes writes every unstable mode; the Campbell diagram agrees with the point", "[app][report]") {
  drillsim::test::TempDir t;
  const std::string cs = (fs::path(DRILLSIM_SOURCE_DIR) / "cases" / "hfto_quick.toml").string();
  // The analytic HFTO case at 60 rpm: its 62 Hz BHA mode and others up to ~92 Hz grow. The
  // Campbell speeds 20, 40, 60, 80, 100 rpm include the operating speed.
  const auto r = drillsim::test::exe({"run", cs, "--out", (t.path / "o").string(), "--quiet", "--set",
                                      "time.duration_s=0.01", "--set", "stability.map=false",
                                      "--set", "stability.rpm_min=20", "--set", "stability.rpm_max=100", "--set",
                                      "stability.rpm_count=5"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const fs::path h5 = t.path / "o" / "hfto_quick.h5";
  const auto f_modes = read(h5, "/string_modes/torsion/frequency_Hz");
  const auto f_pt = read(h5, "/string_stability/point/modes/frequency_Hz");
  const auto g_pt = read(h5, "/string_stability/point/modes/growth_rate_1_s");
  double f_unstable = 0;
  for (std::size_t k = 0; k < g_pt.size(); ++k)
    if (g_pt[k] > 0) f_unstable = std::max(f_unstable, f_pt[k]);
  REQUIRE(f_unstable > 60.0);  // the BHA mode is among them
  // Every mode up to 1.2 x the highest unstable one is written, and not many more (the next).
  CHECK(f_modes.back() <= 1.2 * f_unstable);
  CHECK(f_modes.size() >= 20);
  CHECK(f_modes.back() >= f_unstable);
  // Campbell row of 60 rpm = the point's oscillatory eigenvalues (the same solve, fresh) up to
  // the diagram's frequency ceiling, in ascending frequency; the unstable 62 Hz BHA mode in it.
  std::vector<hsize_t> shape;
  const auto G = read(h5, "/string_stability/campbell/growth_rate_1_s", &shape);
  const auto F = read(h5, "/string_stability/campbell/frequency_Hz");
  const auto rpm = read(h5, "/string_stability/campbell/rpm");
  const double f_cut = read(h5, "/string_stability/campbell/frequency_ceiling_Hz")[0];
  REQUIRE(shape.size() == 2);
  REQUIRE(shape[0] == 5);
  REQUIRE(rpm[2] == Approx(60.0));
  CHECK(f_cut >= 1.2 * f_unstable - 1e-9);
  const auto m = static_cast<std::size_t>(shape[1]);
  std::vector<hsize_t> eshape;
  const auto ev = read(h5, "/string_stability/point/eigenvalues", &eshape);  // [Re, Im] rows
  std::vector<std::pair<double, double>> osc;  // (frequency, growth)
  for (std::size_t i = 0; i < eshape[0]; ++i)
    if (ev[2 * i + 1] > 0 && ev[2 * i + 1] / (2 * M_PI) <= f_cut) osc.emplace_back(ev[2 * i + 1] / (2 * M_PI), ev[2 * i]);
  std::sort(osc.begin(), osc.end());
  REQUIRE(osc.size() <= m);
  bool bha = false;
  for (std::size_t k = 0; k < osc.size(); ++k) {
    CHECK(F[2 * m + k] == Approx(osc[k].first).margin(1e-9));
    CHECK(G[2 * m + k] == Approx(osc[k].second).margin(1e-9));
    bha = bha || (std::abs(F[2 * m + k] - 62.0) < 0.5 && G[2 * m + k] == Approx(3.1).margin(0.05));
  }
  CHECK(bha);
  // No eigenvalue twice: the frequencies of a row strictly increase.
  for (std::size_t k = 1; k < osc.size(); ++k) CHECK(F[2 * m + k] > F[2 * m + k - 1]);
}
