// The coupling scenes through the drillsim executable: bad map and bit files (exit 2 with a
// clear message), the force_map sweep (threads = serial, a stopped sweep resumes to the same
// map, foreign results refused, 2 MPI ranks = 1 process), torque_curve, and the map law in
// string_stability against the analytical law it reproduces.
#include "../../app/scenes/coupling_case.hpp"

#include "../support/cli_harness.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace drillsim;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

const fs::path kCases = fs::path(DRILLSIM_SOURCE_DIR) / "cases";

using drillsim::test::exe;
using drillsim::test::quoted;
using drillsim::test::Result;
using drillsim::test::shell;
using drillsim::test::slurp;
using drillsim::test::TempDir;

nlohmann::json summary(const std::string& dir) { return nlohmann::json::parse(slurp(fs::path(dir) / "summary.json")); }

std::string map_case(const std::string& map_file, const std::string& extra = {}) {
  return "scene = \"force_map\"\n[force_map]\nspeed_m_s = [0.0, 0.5, 1.0, 2.0]\ndoc_m = [0.5e-3, 1e-3, 2e-3]\n"
         "wear_m = [0.0, 1e-3]\nseed = 7\nmap_file = \"" + map_file + "\"\n" + extra +
         "[force_map.analytic]\nform = \"saturating\"\nnoise_rel = 0.02\n";
}

std::string torque_case(const std::string& map_file, const std::string& bit_file, const std::string& extra = {}) {
  return "scene = \"torque_curve\"\n[bit]\nradius_m = 0.10795\nblades = 5\n[bit_rock]\nlaw = \"map\"\nmap_file = \"" +
         map_file + "\"\nbit_file = \"" + bit_file + "\"\nmap_speed_high = \"linear\"\nmap_doc_low = \"origin\"\n"
         "map_doc_high = \"linear\"\n" + extra + "[torque_curve]\nrpm_count = 5\nwob_N = [60e3]\nes_count = 3\n";
}

const std::string kMap = (kCases / "maps" / "synthetic_rate_map.h5").string();
const std::string kSharp = (kCases / "bits" / "pdc_8.5in_5blade_sharp.toml").string();

void same_map(const coupling::ForceMapData& a, const coupling::ForceMapData& b) {
  // Bitwise: every point's numbers depend only on its seed.
  CHECK(a.ft_N_m == b.ft_N_m);
  CHECK(a.fn_N_m == b.fn_N_m);
  CHECK(a.ft_se_N_m == b.ft_se_N_m);
  CHECK(a.fn_se_N_m == b.fn_se_N_m);
  CHECK(a.wear_m == b.wear_m);
}

}  // namespace

TEST_CASE("bad map files: missing, not HDF5, wrong schema, lacking an axis -> exit 2", "[coupling][cli]") {
  TempDir t;
  const std::string bit = kSharp;
  auto run = [&](const std::string& map) { return exe({"check", t.file("c.toml", torque_case(map, bit))}); };
  Result r = run(t / "nothing.h5");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("nothing.h5: force-map file not found") && Contains("bit_rock.map_file"));
  r = run(t.file("text.h5", "not hdf5\n"));
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("text.h5: not an HDF5 file"));
  {
    const hid_t f = H5Fcreate((t / "other.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    H5Fclose(f);
  }
  r = run(t / "other.h5");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("other.h5: not a drillsim force map: the root attribute 'schema' is missing"));
  // A valid map with its depth axis removed.
  const std::string cut = t / "no_doc_axis.h5";
  fs::copy_file(kMap, cut);
  {
    const hid_t f = H5Fopen(cut.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(f >= 0);
    H5Ldelete(f, "/axes/doc_m", H5P_DEFAULT);
    H5Fclose(f);
  }
  r = run(cut);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("no_doc_axis.h5: the force map lacks the axis '/axes/doc_m' (depth of cut [m])"));
  // A run output is HDF5 but not a map.
  const std::string out = t / "run";
  REQUIRE(exe({"run", t.file("m.toml", map_case(t / "m.h5")), "--out", out, "--quiet"}).code == 0);
  r = run(out + "/m.h5");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("not a drillsim force map"));
  CHECK(run(t / "m.h5").code == 0);  // the map it wrote is fine
}

TEST_CASE("bad bit designs: overlapping or negative radii, zero width -> exit 2", "[coupling][cli]") {
  TempDir t;
  const std::string head = "name = \"bad\"\nradius_m = 0.10795\nblades = 5\n[defaults]\nwidth_m = 0.015\n";
  auto run = [&](const std::string& cutters) {
    return exe({"check", t.file("c.toml", torque_case(kMap, t.file("bit.toml", head + cutters)))});
  };
  Result r = run("[[cutter]]\nradius_m = 0.02\nblade = 0\n[[cutter]]\nradius_m = 0.03\nblade = 0\n");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("bit.toml: bit 'bad': cutters 1 and 2 on blade 0 overlap: radii 0.02 and 0.03 m are 0.01 m apart"));
  r = run("[[cutter]]\nradius_m = -0.02\nblades = [0, 1]\n");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("cutter 1 (blade 0, r = -0.02 m): radius -0.02 m is negative"));
  r = run("[[cutter]]\nradius_m = 0.05\nblade = 1\nwidth_m = 0.0\n");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("engagement width 0 m must be > 0"));
  r = run("[[cutter]]\nradius_m = 0.05\nblade = 1\nwidht_m = 0.01\n");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("unknown key 'widht_m'"));
  r = exe({"check", t.file("c2.toml", torque_case(kMap, t / "missing_bit.toml"))});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("missing_bit.toml: bit design file not found"));
  // The string's [bit] must have the design's blade count.
  r = exe({"check", t.file("c3.toml", torque_case(kMap, kSharp) + "")});
  CHECK(r.code == 0);
  std::string six = torque_case(kMap, kSharp);
  six.replace(six.find("blades = 5"), 10, "blades = 6");
  r = exe({"check", t.file("c4.toml", six)});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("bit.blades") && Contains("the blade count of the bit design"));
}

TEST_CASE("force_map: threads give the serial map, a stopped sweep resumes to the same map", "[coupling][cli]") {
  TempDir t;
  // A relative map_file lies inside --out; the resumed sweep below names an absolute path
  // (its own, shared by runs into different --out directories).
  const std::string c = t.file("m.toml", map_case("serial.h5"));
  REQUIRE(exe({"run", c, "--out", t / "o1", "--threads", "1", "--quiet"}).code == 0);
  CHECK_FALSE(fs::exists(t / "serial.h5"));
  REQUIRE(exe({"run", c, "--out", t / "o2", "--threads", "2", "--quiet", "--set", "force_map.map_file=threads.h5"}).code == 0);
  const auto serial = app::read_map_file(t / "o1/serial.h5", "test"), threads = app::read_map_file(t / "o2/threads.h5", "test");
  same_map(serial, threads);
  CHECK(serial.provenance.runner == "analytic");
  CHECK(serial.provenance.case_hash.size() == 16);
  CHECK(summary(t / "o2")["force_map"]["threads"] == 2.0);

  // Stop after 7 of 24 points (as if killed), then restart.
  const std::string resumed = "force_map.map_file=" + (t / "resumed.h5");
  const std::vector<std::string> part{"run", c, "--out", t / "o3", "--quiet", "--set", resumed,
                                      "--set", "force_map.max_new_points=7"};
  Result r = exe(part);
  CHECK(r.code == 130);  // unfinished: interrupted, partial results kept
  CHECK(summary(t / "o3")["status"] == "interrupted");
  CHECK(summary(t / "o3")["force_map"]["points_done"] == 7.0);
  CHECK(!fs::exists(t / "resumed.h5"));
  // A line torn by a kill is ignored.
  std::ofstream(t / "resumed.h5.points/rank0.txt", std::ios::app) << "P 3 0x1p-1 0x1";
  r = exe({"run", c, "--out", t / "o4", "--quiet", "--set", resumed});
  CHECK(r.code == 0);
  const auto s = summary(t / "o4")["force_map"];
  CHECK(s["points_from_file"] == 7.0);
  CHECK(s["points_run_now"] == 17.0);
  CHECK(s["torn_lines_ignored"] == 1.0);
  same_map(serial, app::read_map_file(t / "resumed.h5", "test"));

  // Results of a different sweep are refused; restart = "fresh" discards them.
  r = exe({"run", c, "--out", t / "o5", "--quiet", "--set", resumed, "--set", "force_map.seed=8"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("holds the points of a different sweep") && Contains("force_map.restart = \"fresh\""));
  CHECK_FALSE(fs::exists(t / "o5"));  // refused before any work
  // check refuses it as well.
  r = exe({"check", c, "--set", resumed, "--set", "force_map.seed=8"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("holds the points of a different sweep"));
  r = exe({"run", c, "--out", t / "o6", "--quiet", "--set", resumed, "--set", "force_map.seed=8",
           "--set", "force_map.restart=fresh"});
  CHECK(r.code == 0);
  CHECK(summary(t / "o6")["force_map"]["points_run_now"] == 24.0);
}

TEST_CASE("SIGKILL mid force_map sweep: the rerun resumes and gives the uninterrupted map", "[coupling][cli][slow]") {
  // 24 points of 0.1 s each on one thread, killed (SIGKILL) after 1.5 s: the finished points
  // are in the fsync'd points file, a torn last line is ignored, the rerun computes the rest.
  TempDir t;
  const std::string c = t.file("k.toml", map_case((t / "killed.h5")) + "point_cost_s = 0.1\n");
  const Result killed = shell("timeout -s KILL 1.5 " + quoted(DRILLSIM_EXE) + " run " + quoted(c) + " --quiet --threads 1 --out " +
                              quoted(t / "o1"));
  CHECK(killed.code == 137);  // 128 + SIGKILL: killed mid sweep
  CHECK_FALSE(fs::exists(t / "killed.h5"));
  CHECK_FALSE(fs::exists(t / "o1/summary.json"));
  const Result r = exe({"run", c, "--out", t / "o2", "--quiet", "--threads", "2"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = summary(t / "o2")["force_map"];
  CHECK(s["points_from_file"].get<double>() > 0);
  CHECK(s["points_from_file"].get<double>() + s["points_run_now"].get<double>() == 24.0);
  REQUIRE(exe({"run", c, "--out", t / "o3", "--quiet", "--set", "force_map.map_file=" + (t / "ref.h5")}).code == 0);
  same_map(app::read_map_file(t / "ref.h5", "test"), app::read_map_file(t / "killed.h5", "test"));
}

TEST_CASE("force_map on 2 MPI ranks gives the map of one process", "[coupling][cli][mpi]") {
  const std::string mpiexec = DRILLSIM_MPIEXEC;
  if (mpiexec.empty() || !fs::exists(mpiexec)) {
    WARN("skipped: this build has no MPI (mpirun not found at configure time)");
    return;
  }
  TempDir t;
  const std::string c = t.file("m.toml", map_case("one.h5") + "point_cost_s = 0.05\n");
  REQUIRE(exe({"run", c, "--out", t / "one", "--quiet"}).code == 0);
  // Plain `mpirun -np 2 drillsim run CASE --out DIR`: rank 0 writes DIR (and the map), rank 1
  // its run record in DIR/rank1.
  const std::string root = ::geteuid() == 0 ? " --allow-run-as-root" : "";
  const std::string cmd = quoted(mpiexec) + " -np 2 --oversubscribe" + root + " " + quoted(DRILLSIM_EXE) +
                          " run " + quoted(c) + " --out " + quoted(t / "two") +
                          " --progress 0.1 --threads 1 --set force_map.map_file=two.h5";
  const Result r = shell(cmd);
  INFO(r.err);
  REQUIRE(r.code == 0);
  // Rank 0 alone speaks: progress of the whole sweep (both ranks' points, 12 x 0.05 s each)
  // and one end-of-run report; rank 1 keeps its log in DIR/rank1/run.log.
  CHECK_THAT(r.err, Contains("drillsim: [force_map sweep, 2 ranks] "));
  CHECK_THAT(r.err, Contains(" of 24 points) | "));
  CHECK(r.err.find("drillsim: complete: ") == r.err.rfind("drillsim: complete: "));
  CHECK(fs::exists(t / "two/rank1/run.log"));
  CHECK_THAT(slurp(t / "two/rank1/run.log"), Contains("drillsim: complete: "));
  const auto s0 = summary(t / "two")["force_map"], s1 = summary(t / "two/rank1")["force_map"];
  CHECK(s0["ranks"] == 2.0);
  CHECK(s0["points_this_rank"] == 12.0);
  CHECK(s1["points_this_rank"] == 12.0);
  CHECK(s0["complete"] == true);
  same_map(app::read_map_file(t / "one/one.h5", "test"), app::read_map_file(t / "two/two.h5", "test"));
}

TEST_CASE("torque_curve with the shipped map and bit: falling curve, slope = finite differences", "[coupling][cli]") {
  TempDir t;
  const std::string c = t.file("tc.toml", torque_case(kMap, kSharp, "rate_sensitivity = 0.5\nreference_rpm = 60.0\n"));
  const Result r = exe({"run", c, "--out", t / "o", "--quiet"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = summary(t / "o")["torque_curve"];
  CHECK(s["falling_fraction"] == 1.0);
  CHECK(s["slope_fd_max_rel_diff"].get<double>() < 1e-6);  // central differences, step 1e-5 Omega
  CHECK(s["cutters"] == 35.0);
  CHECK(s["coverage"].get<double>() == Approx(1.0).epsilon(1e-6));
  // A WOB beyond a strict map is refused before any output, naming the point.
  std::string strict = torque_case(kMap, kSharp);
  strict.replace(strict.find("map_doc_high = \"linear\""), 23, "map_doc_high = \"error\"");
  strict.replace(strict.find("wob_N = [60e3]"), 14, "wob_N = [900e3]");
  const Result e = exe({"run", t.file("strict.toml", strict), "--out", t / "o2", "--quiet"});
  CHECK(e.code == 2);
  CHECK_THAT(e.err, Contains("torque_curve at 20 rpm, WOB 900000 N: target WOB 900000 N") && Contains("is outside what"));
  CHECK(!fs::exists(t / "o2"));
}

TEST_CASE("string_stability with the map law reproduces the analytical law it was made from", "[coupling][cli]") {
  TempDir t;
  const std::string text =
      "scene = \"string_stability\"\n"
      "[[string.section]]\nlength_m = 600.0\nod_m = 0.127\nid_m = 0.1086\nmax_element_m = 20.0\n"
      "[[string.section]]\nlength_m = 100.0\nod_m = 0.1715\nid_m = 0.0714\nmax_element_m = 2.0\n"
      "[top_drive]\nrpm = 60.0\nkp_N_m_s = 300.0\nki_N_m = 1400.0\n[axial]\nwob_N = 100e3\n"
      "[bit]\nradius_m = 0.10795\nblades = 5\n"
      "[bit_rock]\nlaw = \"rate_dependent\"\nrate_sensitivity = 0.5\nmobilisation_doc_m = 0.0\n"
      "map_file = \"" + kMap + "\"\nbit_file = \"" + kSharp + "\"\nmap_speed_high = \"linear\"\n"
      "map_doc_low = \"origin\"\nmap_doc_high = \"linear\"\n"
      "[damping]\ntorsional_ratios = [0.005]\n"
      "[stability]\nmethod = \"full\"\nrpm_count = 4\nwob_count = 3\nreport_modes = 5\n";
  const std::string c = t.file("s.toml", text);
  REQUIRE(exe({"run", c, "--out", t / "dd", "--quiet"}).code == 0);
  REQUIRE(exe({"run", c, "--out", t / "map", "--quiet", "--set", "bit_rock.law=map"}).code == 0);
  const auto a = summary(t / "dd")["string_stability"], b = summary(t / "map")["string_stability"];
  // The bit's 7 widths are rounded to 10 nm in the design file (coverage 1 + 9e-8): 1e-6.
  CHECK(b["point"]["tob_N_m"].get<double>() == Approx(a["point"]["tob_N_m"].get<double>()).epsilon(1e-6));
  CHECK(b["point"]["torque_slope_N_m_s"].get<double>() == Approx(a["point"]["torque_slope_N_m_s"].get<double>()).epsilon(1e-6));
  CHECK(b["point"]["max_growth_rate_1_s"].get<double>() == Approx(a["point"]["max_growth_rate_1_s"].get<double>()).epsilon(1e-6));
  CHECK(b["map"]["unstable_fraction"] == a["map"]["unstable_fraction"]);
  // And in the time domain (CVODE through the map law's Jacobian): the same HFTO onset.
  const std::vector<std::string> tr{"--set", "scene=string_time", "--set", "time.duration_s=0.5", "--quiet"};
  std::vector<std::string> a1{"run", c, "--out", t / "tdd"}, a2{"run", c, "--out", t / "tmap", "--set", "bit_rock.law=map"};
  a1.insert(a1.end(), tr.begin(), tr.end());
  a2.insert(a2.end(), tr.begin(), tr.end());
  REQUIRE(exe(a1).code == 0);
  REQUIRE(exe(a2).code == 0);
  const auto ta = summary(t / "tdd")["string_time"], tb = summary(t / "tmap")["string_time"];
  // Same law to 1e-7; the adaptive step sequences differ slightly: 1e-3 on the amplitude.
  CHECK(tb["dominant_frequency_Hz"].get<double>() == Approx(ta["dominant_frequency_Hz"].get<double>()).epsilon(1e-3));
  CHECK(tb["amplitude_rpm"].get<double>() == Approx(ta["amplitude_rpm"].get<double>()).epsilon(1e-3));
  CHECK(tb["growth_rate_predicted_1_s"].get<double>() ==
        Approx(ta["growth_rate_predicted_1_s"].get<double>()).epsilon(1e-6));
}

TEST_CASE("map_resolution: torque-slope and boundary errors fall as the map is refined", "[coupling][cli]") {
  TempDir t;
  const std::string text =
      "scene = \"map_resolution\"\n"
      "[[string.section]]\nlength_m = 600.0\nod_m = 0.127\nid_m = 0.1086\nmax_element_m = 50.0\n"
      "[[string.section]]\nlength_m = 100.0\nod_m = 0.1715\nid_m = 0.0714\nmax_element_m = 10.0\n"
      "[top_drive]\nrpm = 60.0\nkp_N_m_s = 300.0\nki_N_m = 1400.0\n[axial]\nwob_N = 100e3\n"
      "[bit]\nradius_m = 0.10795\nblades = 5\n"
      "[bit_rock]\nbit_file = \"" + kSharp + "\"\nmap_speed_high = \"linear\"\nmap_doc_low = \"origin\"\n"
      "map_doc_high = \"linear\"\n"
      "[damping]\ntorsional_ratios = [0.005]\n"
      "[stability]\nmethod = \"full\"\nrpm_count = 7\nwob_count = 3\n"
      "[force_map.analytic]\nform = \"saturating\"\ndoc_exponent = 0.8\nnormal_doc_exponent = 0.7\nreference_doc_m = 4e-3\n"
      "[map_resolution]\nspeed_counts = [5, 9, 17]\ndoc_counts = [5, 9, 17]\ndoc_min_m = 0.05e-3\ndoc_max_m = 16e-3\n"
      "boundary_wob_count = 2\nboundary_tol_rpm = 1e-2\n";
  const Result r = exe({"run", t.file("r.toml", text), "--out", t / "o", "--quiet"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = summary(t / "o")["map_resolution"];
  const double e5 = s["map_5x5"]["slope_max_rel_err"], e9 = s["map_9x9"]["slope_max_rel_err"],
               e17 = s["map_17x17"]["slope_max_rel_err"];
  INFO("slope errors " << e5 << ", " << e9 << ", " << e17);
  CHECK(e9 < e5);
  CHECK(e17 < 0.5 * e9);
  CHECK(e17 < 0.05);  // the docs table: ~2 % at 17 x 17 on the 2000 m string
  CHECK(s["map_17x17"]["growth_max_rel_err"].get<double>() < s["map_5x5"]["growth_max_rel_err"].get<double>());
}

TEST_CASE("quickstart: the DEM-made map drives the torque curve, the stability map and a time run", "[coupling][cli]") {
  // The README's main case, shortened: the shipped steady-state DEM map (dem_cut points with
  // their window errors) through the 2-per-track bit into the 2000 m string, with p_unstable.
  TempDir t;
  const std::string out = (t.path / "qs").string();
  const Result r = exe({"run", (kCases / "quickstart.toml").string(), "--quiet", "--out", out, "--set",
                        "time.duration_s=0.2", "--set", "stability.rpm_count=4", "--set", "stability.wob_count=3", "--set",
                        "bit_rock.map_error_samples=100"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = summary(out);
  REQUIRE(s["status"] == "complete");
  const auto pt = s["string_stability"]["point"];
  const double tob = pt["tob_N_m"], slope = pt["torque_slope_N_m_s"];
  const double lo = s["torque_curve"]["slope_min_N_m_s"], hi = s["torque_curve"]["slope_max_N_m_s"];
  INFO("TOB " << tob << " N m, slope " << slope << " in [" << lo << ", " << hi << "] N m s");
  // 100 kN over 14 cutters at ~1-2 mm each of a map with Ft ~ 0.5-1 MN/m x 15.4 mm: a few kN m.
  CHECK(tob > 1e3);
  CHECK(tob < 3e4);
  CHECK(std::isfinite(slope));
  CHECK(s["string_stability"]["map"]["points"] == 12.0);
  CHECK(s["string_time"]["simulated_s"] == Approx(0.2));
  // The verdict carries the map's errors, inside the map's coverage at the operating point.
  CHECK(pt["slope_se_N_m_s"].get<double>() > 0);
  CHECK(pt["p_unstable"].get<double>() >= 0.0);
  CHECK(pt["p_unstable"].get<double>() <= 1.0);
  CHECK(pt["coverage_outside_map"].get<double>() <= 0.05);
  CHECK(s["string_stability"]["error_model"] == "sampled");
  CHECK(s["torque_curve"]["slope_se_N_m_s"].get<double>() > 0);
  const coupling::ForceMapData m = app::read_map_file((kCases / "maps" / "dem_steady_map.h5").string(), "test");
  CHECK_THAT(m.provenance.runner, Contains("dem_cut"));
  CHECK(m.provenance.error_model == "window_se");
  CHECK(m.ft_fn_corr.size() == m.size());
}
