// Numerical honesty and input checks before any work (docs/STRING_NUMERICS.md,
// docs/FILE_SAFETY.md): the fitted HFTO growth against Re(lambda), warnings that mark runs
// whose numbers cannot be trusted (loose tolerances, stiffness for dopri5, torsional yield),
// the Hohl report over every mode up to the unstable ones, resource estimates and time windows
// refused with exit 2, `check` doing what `run` checks, and runs that write only inside --out.
#include "drillsim/app/cli.hpp"

#include "../support/cli_harness.hpp"
#include "../support/h5_read.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

using drillsim::test::exe;
using drillsim::test::quoted;
using drillsim::test::Result;
using drillsim::test::shell;
using drillsim::test::slurp;
using drillsim::test::TempDir;

const fs::path kCases = fs::path(DRILLSIM_SOURCE_DIR) / "cases";

/// a + b (not "literal" + rvalue: GCC 12 -Wrestrict false positive, PR 105329).
std::string cat(std::string a, const std::string& b) {
  a += b;
  return a;
}

nlohmann::json summary(const fs::path& run) { return nlohmann::json::parse(slurp(run / "summary.json")); }

/// hfto_quick (the 62 Hz BHA mode grows at 60 rpm, 100 kN) with other scenes.
std::string hfto_case(const TempDir& t, const std::string& name, const std::string& scenes) {
  std::string text = slurp(kCases / "hfto_quick.toml");
  text = std::regex_replace(text, std::regex("^scene = .*$", std::regex::multiline), "scene = " + scenes);
  if (scenes.find("string_time") == std::string::npos) text = text.substr(0, text.find("\n[time]"));  // not read
  return t.file(name, text);
}

using drillsim::test::h5_doubles;
using drillsim::test::h5_int_attr;

}  // namespace

// ---------------------------------------------------------------------------------------------
// Growth rates and warnings

TEST_CASE("string_time: the fitted growth is within 2 % of Re lambda at three unstable HFTO points",
          "[app][honesty][slow]") {
  // Three operating points where the 62 Hz BHA mode is unstable (Re lambda 1.6 to 3.1 1/s).
  // The envelope is demodulated at the predicted frequency and fitted after the kick
  // transient; the old window from t = 0 on the half peak-to-peak was 16 % low at 60 rpm.
  TempDir t;
  const std::string c = hfto_case(t, "g.toml", "\"string_time\"");
  const std::vector<std::pair<double, double>> points{{60.0, 100e3}, {48.42, 60e3}, {133.68, 200e3}};
  int k = 0;
  for (const auto& [rpm, wob] : points) {
    const fs::path o = t.path / cat("o", std::to_string(k++));
    const Result r = exe({"run", c, "--quiet", "--out", o.string(), "--set", cat("top_drive.rpm=", std::to_string(rpm)),
                          "--set", cat("axial.wob_N=", std::to_string(wob)), "--set", "time.duration_s=2.5"});
    REQUIRE(r.code == 0);
    const auto s = summary(o)["string_time"];
    const double pred = s["growth_rate_predicted_1_s"], fit = s["growth_rate_fit_1_s"];
    INFO(rpm << " rpm, " << wob << " N: fitted " << fit << ", Re lambda " << pred);
    CHECK(pred > 1.0);
    CHECK(fit == Approx(pred).epsilon(0.02));
    CHECK(s["warnings"] == "none");
    CHECK(h5_int_attr(o / "g.h5", "/string_time", "warnings") == 0);
  }
}

TEST_CASE("string_time: tolerances loose against a predicted instability are warned and mark the run",
          "[app][honesty]") {
  // rtol 1e-3 and a bit-speed tolerance of 10 % of the kick: the integrator damps the
  // predicted 3.1 1/s growth into a quiet run. Before the run the tolerances are flagged,
  // after it the fitted growth that disagrees with the prediction.
  TempDir t;
  const std::string c = hfto_case(t, "l.toml", "\"string_time\"");
  const fs::path o = t.path / "o";
  const Result r = exe({"run", c, "--quiet", "--out", o.string(), "--set", "solver.rtol=1e-3", "--set",
                        "solver.atol_rate_rad_s=1e-3", "--set", "time.duration_s=2"});
  REQUIRE(r.code == 0);
  const auto s = summary(o)["string_time"];
  CHECK(s["amplitude_rpm"].get<double>() < 1.0);  // the HFTO limit cycle is 58 rpm
  const std::string w = s["warnings"];
  CHECK_THAT(w, Contains("tolerances loose relative to the predicted instability"));
  CHECK_THAT(w, Contains("fitted and predicted growth disagree"));
  CHECK_THAT(r.err, Contains("drillsim: warning: string_time: tolerances loose"));
  CHECK(h5_int_attr(o / "l.h5", "/string_time", "warnings") == 2);
}

TEST_CASE("string_stability reports every mode up to the unstable HFTO mode; the Hohl line sees it",
          "[app][honesty]") {
  // hfto_quick's unstable mode is mode 99 (62 Hz); the old default reported the lowest 20
  // (to 15 Hz), so the map's Hohl line called the HFTO points stable.
  TempDir t;
  const std::string c = hfto_case(t, "h.toml", "\"string_stability\"");
  const fs::path o = t.path / "o";
  REQUIRE(exe({"run", c, "--quiet", "--out", o.string(), "--set", "stability.rpm_count=6", "--set",
               "stability.wob_count=3"}).code == 0);
  const fs::path h5 = o / "h.h5";
  const auto f = h5_doubles(h5, "/string_stability/point/modes/frequency_Hz");
  const auto g = h5_doubles(h5, "/string_stability/point/modes/hohl_growth_rate_1_s");
  REQUIRE(f.size() == g.size());
  CHECK(f.size() > 20);
  bool hfto_reported = false;
  for (std::size_t k = 0; k < f.size(); ++k) hfto_reported = hfto_reported || (std::abs(f[k] - 62.0) < 0.5 && g[k] > 0);
  CHECK(hfto_reported);
  CHECK(summary(o)["string_stability"]["point"]["hohl_stable"] == false);
  const auto G = h5_doubles(h5, "/string_stability/map/max_growth_rate_1_s");
  const auto H = h5_doubles(h5, "/string_stability/map/hohl_max_growth_1_s");
  REQUIRE(G.size() == H.size());
  int clear_unstable = 0;
  for (std::size_t k = 0; k < G.size(); ++k)
    if (G[k] > 0.1) {  // clear of the boundary, where first-order Hohl and Re lambda may differ
      ++clear_unstable;
      CHECK(H[k] > 0);
    }
  CHECK(clear_unstable > 0);
}

TEST_CASE("dopri5 on a stiff model is warned before it runs", "[app][honesty]") {
  // A 1 m section with 1 cm elements and a very light material: its fastest mode (~6e7 1/s)
  // limits an explicit step to ~5e-8 s, ~2e6 steps per 0.1 s. The warning comes before the
  // integration; the step limit then stops the run (exit 1), the warning kept in the summary.
  TempDir t;
  const std::string c = t.file("s.toml",
                               "scene = \"string_time\"\n"
                               "[[string.section]]\nlength_m = 500\nmax_element_m = 25\n"
                               "[[string.section]]\nname = \"stiff sub\"\nlength_m = 1\nmax_element_m = 0.01\n"
                               "density_kg_m3 = 1.0\n"
                               "[solver]\nmethod = \"dopri5\"\nmax_steps = 200\n"
                               "[time]\nduration_s = 0.1\n");
  const fs::path o = t.path / "o";
  const Result r = exe({"run", c, "--quiet", "--out", o.string()});
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Contains("stiff for an explicit method"));
  CHECK_THAT(summary(o)["string_time"]["warnings"].get<std::string>(), Contains("stiff for an explicit method"));
  // hfto_quick (1 m BHA elements, |lambda| ~ 1e4 1/s) is not stiff for dopri5: no warning.
  const std::string q = hfto_case(t, "q.toml", "\"string_time\"");
  const Result b = exe({"run", q, "--quiet", "--out", (t.path / "b").string(), "--set", "solver.method=dopri5",
                        "--set", "time.duration_s=0.1"});
  CHECK(b.code == 0);
  CHECK_THAT(summary(t.path / "b")["string_time"]["warnings"].get<std::string>(), !Contains("stiff"));
}

TEST_CASE("a torque above the torsional yield of a section is flagged", "[app][honesty]") {
  // hfto_quick at 100 kN drills with 6.75 kN m; collars of 1 MPa yield strength yield at
  // 0.577 x 1e6 x J / (od / 2) = 0.6 kN m.
  TempDir t;
  const std::string c = hfto_case(t, "y.toml", "[\"string_stability\", \"string_time\"]");
  const fs::path o = t.path / "o";
  const Result r = exe({"run", c, "--quiet", "--out", o.string(), "--set", "string.section.2.yield_strength_Pa=1e6",
                        "--set", "stability.map=false", "--set", "time.duration_s=0.2"});
  REQUIRE(r.code == 0);
  const auto s = summary(o);
  CHECK(s["string_stability"]["point"]["yield_ratio"].get<double>() > 1.0);
  CHECK_THAT(s["string_stability"]["warnings"].get<std::string>(), Contains("torsional yield torque of string.section[2] (collars)"));
  CHECK_THAT(s["string_time"]["warnings"].get<std::string>(), Contains("torsional yield"));
  CHECK(s["string_time"]["peak_yield_ratio"].get<double>() > 1.0);
  // With the default (API grade E-75) nothing is flagged.
  REQUIRE(exe({"run", c, "--quiet", "--out", (t.path / "d").string(), "--set", "stability.map=false", "--set",
               "time.duration_s=0.2"}).code == 0);
  CHECK(summary(t.path / "d")["string_stability"]["point"]["yield_ratio"].get<double>() < 1.0);
  CHECK_THAT(summary(t.path / "d")["string_stability"]["warnings"].get<std::string>(), !Contains("yield"));
}

// ---------------------------------------------------------------------------------------------
// Refused before any work

TEST_CASE("element counts beyond an int, dense solves and output beyond the limits exit 2 with the estimate",
          "[app][honesty]") {
  TempDir t;
  const std::string base = "[[string.section]]\nlength_m = 20000\n";
  // 2e4 m / 1e-9 m = 2e13 elements: it used to overflow into one element.
  const std::string over = t.file("over.toml", "scene = \"string_modes\"\n" + base + "max_element_m = 1e-9\n");
  for (const char* cmd : {"check", "run"}) {
    const Result r = exe({cmd, over, "--out", (t.path / "o1").string()});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("string.section[0].max_element_m") && Contains("20000000000000 elements"));
  }
  CHECK_FALSE(fs::exists(t.path / "o1"));
  // 10 km of 1 m elements on the dense path: a 20002-state dense eigenvalue problem (the sparse
  // path's estimate: tests/app/test_string_large.cpp).
  const std::string big = t.file("big.toml", "scene = \"string_stability\"\n[string]\nmatrices = \"dense\"\n"
                                             "[[string.section]]\nlength_m = 10000\n"
                                             "max_element_m = 1.0\n[stability]\nmap = false\n");
  Result r = exe({"run", big, "--out", (t.path / "o2").string()});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("string_stability needs an estimated") && Contains("GB of memory") &&
                        Contains("n = 20002 states") && Contains("--max-memory"));
  CHECK_FALSE(fs::exists(t.path / "o2"));
  // The limit is overridable both ways: hfto_quick's ~30 MB pass the default, not 10 MB.
  const std::string tb = hfto_case(t, "tb.toml", "\"string_time\"");
  CHECK(exe({"check", tb}).code == 0);
  r = exe({"check", tb, "--max-memory", "0.01"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("more than the limit of 10 MB"));
  // A sample count that would write terabytes.
  r = exe({"check", tb, "--set", "time.duration_s=1e5", "--set", "time.sample_rate_Hz=1e7"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("string_time needs an estimated") && Contains("TB of output") &&
                        Contains("1000000000001 samples"));
  CHECK(exe({"check", tb, "--max-output", "0.0001"}).code == 2);  // 12001 samples x 7 x 8 B = 0.67 MB
  CHECK(exe({"check", tb, "--max-output", "nonsense"}).code == 2);
}

TEST_CASE("time windows outside the run and a sample rate without samples exit 2", "[app][honesty]") {
  TempDir t;
  const std::string c = hfto_case(t, "w.toml", "\"string_time\"");
  const std::vector<std::pair<std::string, std::string>> bad{
      {"time.metrics_start_s=5", "time.metrics_start_s"},       // the run ends at 3 s
      {"time.sample_rate_Hz=2", "time.sample_rate_Hz"},         // 6 samples in 3 s
      {"time.growth_window_s=4", "time.growth_window_s"},
      {"time.growth_start_s=3", "time.growth_start_s"},
  };
  for (const auto& [set, field] : bad) {
    const Result r = exe({"check", c, "--set", set});
    INFO(set << ": " << r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("field '" + field + "'"));
  }
  CHECK(exe({"check", c, "--set", "time.metrics_start_s=2.5"}).code == 0);
}

TEST_CASE("DEM scenes: a steady window outside the cut and output beyond the limit exit 2", "[app][honesty]") {
  const std::string quick = (kCases / "dem_cut_quick.toml").string();  // a 3 mm cut
  Result r = exe({"check", quick, "--set", "cut.steady_start_m=1e-3", "--set", "cut.steady_end_m=5e-3"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("cut.steady_end_m") && Contains("after the cut"));
  r = exe({"check", quick, "--set", "cut.steady_skip_m=3e-3"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("cut.steady_skip_m") && Contains("no steady window"));
  r = exe({"check", quick, "--max-output", "1e-5"});  // 10 kB: the series alone is larger
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("dem_cut needs an estimated") && Contains("series rows x 14 columns"));
  r = exe({"check", (kCases / "dem_ucs.toml").string(), "--set", "loading.sample_strain=1e-12"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("dem_ucs needs an estimated 2.4 TB of output"));
  CHECK(exe({"check", quick}).code == 0);
}

TEST_CASE("an echo of a huge array in an error message is cut", "[app][honesty]") {
  TempDir t;
  std::string big = "[";
  for (int i = 0; i < 200000; ++i) {
    big += i ? ", " : "";
    big += "0.01";
  }
  big += "]";
  // A list with too many items, and an array where a number belongs.
  const std::string a = t.file("a.toml", "scene = \"string_modes\"\n[damping]\ntorsional_ratios = " + big + "\n");
  const std::string b = t.file("b.toml", "scene = \"string_modes\"\n[bit]\nradius_m = " + big + "\n");
  for (const std::string& f : {a, b}) {
    const Result r = exe({"check", f});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("(200000 items)"));
    CHECK(r.err.size() < 1500);
  }
}

// ---------------------------------------------------------------------------------------------
// check does what run checks; nothing written outside --out

TEST_CASE("check refuses what run refuses: specimen files, rate models that cannot run as named",
          "[app][honesty]") {
  TempDir t;
  const std::string quick = (kCases / "dem_cut_quick.toml").string();
  const std::string junk = t.file("junk.h5", "not HDF5");
  Result r = exe({"check", quick, "--set", "specimen.file=" + junk});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("specimen.file") && Contains("cannot load it"));
  r = exe({"check", quick, "--set", cat("specimen.file=", t.path.string())});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("specimen.file") && Contains("not a directory"));
  // Rate model C without a slope is rate-independent: refused for the rock, a series and a map.
  r = exe({"check", quick, "--set", "rock.rate_model=C"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("rock.rate_tensile_strength_slope_s_m"));
  r = exe({"check", (kCases / "dem_cut_series_quick.toml").string(), "--set", "rock.rate_tensile_strength_slope_s_m=0"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("cut_series.rate_models = \"C\"") && Contains("rate-independent"));
  const std::string map = (kCases / "coupling_dem_map.toml").string();
  r = exe({"check", map, "--set", "rock.rate_model=none", "--set", "rock.rate_tensile_strength_slope_s_m=0"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("force_map.rate_model = \"C\"") && Contains("rate-independent"));
  r = exe({"check", map, "--set", "force_map.rate_model=synthetic-linear"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("not a rate model of the DEM cut"));
  // The map's C on a rock whose own model is "none" runs C with the rock's slope: accepted.
  CHECK(exe({"check", map, "--set", "rock.rate_model=none"}).code == 0);
}

TEST_CASE("force_map writes its map inside --out, never over a shipped map or an input", "[app][honesty]") {
  TempDir t;
  const fs::path shipped = kCases / "maps" / "synthetic_rate_map.h5";
  const std::string before = slurp(shipped);
  const std::string c = (kCases / "coupling_synthetic_map.toml").string();
  const fs::path o = t.path / "o";
  REQUIRE(exe({"run", c, "--quiet", "--out", o.string()}).code == 0);
  CHECK(slurp(shipped) == before);
  CHECK(fs::exists(o / "maps" / "synthetic_rate_map.h5"));
  CHECK(summary(o)["force_map"]["map_file"] == (o / "maps" / "synthetic_rate_map.h5").string());
  // A directory where the map goes: refused by check and run before the sweep.
  fs::create_directories(t.path / "d.h5");
  for (const char* cmd : {"check", "run"}) {
    const Result r = exe({cmd, c, "--out", (t.path / "o2").string(), "--set", cat("force_map.map_file=", t / "d.h5")});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("force_map.map_file") && Contains("not a directory"));
  }
  CHECK_FALSE(fs::exists(t.path / "d.h5.points"));
  CHECK_FALSE(fs::exists(t.path / "o2"));
  // The case file itself is an input.
  const Result r = exe({"run", c, "--out", (t.path / "o3").string(), "--set", "force_map.map_file=" + c});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("is an input of this run"));
}

TEST_CASE("the specimen cache goes into --out or $DRILLSIM_SPECIMEN_CACHE, not the working directory",
          "[app][honesty]") {
  TempDir t;
  const std::string tiny = (fs::path(DRILLSIM_SOURCE_DIR) / "tests" / "app" / "data" / "dem_tiny" / "ucs_tiny.toml").string();
  const fs::path cwd = t.path / "cwd";
  fs::create_directories(cwd);
  auto run = [&](const std::string& env, const fs::path& out) {
    std::string cmd = "cd " + quoted(cwd.string());
    cmd += " && " + env;
    cmd += quoted(DRILLSIM_EXE);
    cmd += " run " + quoted(tiny);
    cmd += " --quiet --out " + quoted(out.string());
    return shell(cmd);
  };
  Result r = run("", t.path / "o");
  REQUIRE(r.code == 0);
  CHECK(fs::is_empty(cwd));
  int cached = 0;
  for (const auto& e : fs::directory_iterator(t.path / "o" / "specimens")) cached += e.path().extension() == ".h5";
  CHECK(cached == 1);
  const std::string env = cat(cat("DRILLSIM_SPECIMEN_CACHE=", quoted((t.path / "shared").string())), " ");
  r = run(env, t.path / "o2");
  REQUIRE(r.code == 0);
  CHECK(fs::is_empty(cwd));
  CHECK_FALSE(fs::exists(t.path / "o2" / "specimens"));
  CHECK_FALSE(fs::is_empty(t.path / "shared"));
  CHECK(summary(t.path / "o2")["dem_ucs"]["specimen_source"] == "generated");
  // A later run with the same cache reuses the specimen.
  r = run(env, t.path / "o3");
  REQUIRE(r.code == 0);
  CHECK(summary(t.path / "o3")["dem_ucs"]["specimen_source"] == "cache");
}
