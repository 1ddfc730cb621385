// dem_brazilian and dem_calibrate through the CLI on tiny specimens: the Brazilian outputs
// (sigma_t = 2F/(pi D t) of the series' peak), a rock file read by [rock] file, the
// calibration's prescribed summary and its restart from the evaluations file, and bad input
// (exit code 2 naming the field, before any output).
#include "../support/cli_harness.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using drillsim::test::exe;
using drillsim::test::Result;
using drillsim::test::slurp;
using drillsim::test::TempDir;

namespace {

const fs::path kCases = fs::path(DRILLSIM_SOURCE_DIR) / "cases";
const fs::path kTiny = fs::path(DRILLSIM_SOURCE_DIR) / "tests" / "app" / "data" / "dem_tiny" / "ucs_tiny.toml";

nlohmann::json summary(const fs::path& run) { return nlohmann::json::parse(slurp(run / "summary.json")); }

Result run(const fs::path& kase, const fs::path& out, std::vector<std::string> sets) {
  std::vector<std::string> a{"run", kase.string(), "--quiet", "--out", out.string()};
  for (const auto& s : sets) a.insert(a.end(), {"--set", s});
  return exe(a);
}

// The quick calibration cut to its design stage (3 evaluations x 3 seeds x 2 rigs on 4 x 8 mm
// specimens): the machinery, in seconds.
const std::vector<std::string> kQuick{"calibrate.max_evaluations=3", "calibrate.sensitivities=false"};

}  // namespace

TEST_CASE("dem_brazilian tiny run: sigma_t is 2F/(pi D t) at the series' peak", "[app][dem]") {
  TempDir t;
  const Result r = run(kTiny, t.path / "b",
                       {"scene=dem_brazilian", "specimen.width_m=0.006", "specimen.height_m=0.006",
                        "specimen.cache_dir=" + (t.path / "cache").string()});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = summary(t.path / "b");
  REQUIRE(s["status"] == "complete");
  const auto& b = s["dem_brazilian"];
  const double st = b["tensile_strength_Pa"], F = b["peak_force_N"], D = b["diameter_m"];
  CHECK(st > 0);
  CHECK(b["peak_reached"] == true);
  CHECK(st == Approx(2.0 * F / (std::numbers::pi * D * 1.0)).epsilon(1e-12));
  // The disk's height: within two grain diameters of the box (whole grains, flats at R cos 10 deg).
  CHECK(D <= 0.006);
  CHECK(D >= 0.006 - 4 * 300e-6);
  CHECK(static_cast<double>(b["particles"]) < static_cast<double>(b["specimen_particles"]));
  CHECK_THAT(r.out + r.err, !Contains("error"));
}

TEST_CASE("rock files: [rock] file gives the defaults, the case's fields override them", "[app][dem]") {
  TempDir t;
  // table1.toml is the default rock: the same UCS as no file at all, bit for bit.
  const std::string cache = "specimen.cache_dir=" + (t.path / "cache").string();
  REQUIRE(run(kTiny, t.path / "a", {cache}).code == 0);
  REQUIRE(run(kTiny, t.path / "b", {cache, "rock.file=" + (kCases / "rocks" / "table1.toml").string()}).code == 0);
  CHECK(summary(t.path / "a")["dem_ucs"]["ucs_Pa"] == summary(t.path / "b")["dem_ucs"]["ucs_Pa"]);
  // A rock file with a weaker bond: the case's own value wins over the file's.
  const fs::path weak = t.path / "weak.toml";
  std::ofstream(weak) << "[rock]\nbond_tensile_strength_Pa = 60e6\nbond_shear_strength_Pa = 60e6\n"
                       "bond_tensile_strength_spread_Pa = 12e6\nbond_shear_strength_spread_Pa = 12e6\n";
  REQUIRE(run(kTiny, t.path / "c", {cache, "rock.file=" + weak.string()}).code == 0);
  REQUIRE(run(kTiny, t.path / "d", {cache, "rock.file=" + weak.string(), "rock.bond_tensile_strength_Pa=125e6",
                                    "rock.bond_shear_strength_Pa=125e6", "rock.bond_tensile_strength_spread_Pa=25e6",
                                    "rock.bond_shear_strength_spread_Pa=25e6"})
              .code == 0);
  CHECK(static_cast<double>(summary(t.path / "c")["dem_ucs"]["ucs_Pa"]) <
        0.8 * static_cast<double>(summary(t.path / "a")["dem_ucs"]["ucs_Pa"]));
  CHECK(summary(t.path / "d")["dem_ucs"]["ucs_Pa"] == summary(t.path / "a")["dem_ucs"]["ucs_Pa"]);
  // The shipped marble keeps what its calibration measured at the standard size
  // (docs/DEM_CALIBRATION.md: UCS 73.0 against Table 1's ~205 MPa, E50 51.9 against ~68 GPa):
  // on the tiny specimen its strength and modulus relative to Table 1's are those ratios within
  // 20 % and 10 % (size effect and seed scatter; measured 0.39 and 0.74).
  REQUIRE(run(kTiny, t.path / "m", {cache, "rock.file=" + (kCases / "rocks" / "marble.toml").string()}).code == 0);
  const nlohmann::json um = summary(t.path / "m")["dem_ucs"], ut = summary(t.path / "a")["dem_ucs"];
  CHECK(static_cast<double>(um["ucs_Pa"]) / static_cast<double>(ut["ucs_Pa"]) == Approx(73.0 / 205.0).epsilon(0.2));
  CHECK(static_cast<double>(um["youngs_modulus_secant_Pa"]) / static_cast<double>(ut["youngs_modulus_secant_Pa"]) ==
        Approx(51.9 / 68.0).epsilon(0.1));
  // Bad rock files: unknown key (named with the file and line), other tables, missing file.
  const fs::path bad = t.path / "bad.toml";
  std::ofstream(bad) << "[rock]\nbond_strength = 1\n";
  Result r = run(kTiny, t.path / "e", {cache, "rock.file=" + bad.string()});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("bad.toml") && Contains("bond_strength"));
  std::ofstream(bad) << "[rock]\nfriction = 0.5\n[loading]\nmax_strain = 0.1\n";
  r = run(kTiny, t.path / "e", {cache, "rock.file=" + bad.string()});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("only a [rock] table"));
  r = run(kTiny, t.path / "e", {cache, "rock.file=" + (t.path / "none.toml").string()});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("'rock.file'") && Contains("not found"));
  CHECK_FALSE(fs::exists(t.path / "e"));
  // A cross-field check of a field the case gives names the case (or --set), not the rock file.
  const fs::path kase = t.path / "spread.toml";
  std::ofstream(kase) << "scene = \"dem_ucs\"\n[rock]\nfile = \"" << (kCases / "rocks" / "table1.toml").string()
                      << "\"\nfree_rolling_angle_spread_deg = 0.2\n";
  r = exe({"check", kase.string()});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("spread.toml: field 'rock.free_rolling_angle_spread_deg' = 0.2") && !Contains("table1.toml"));
  r = run(kTiny, t.path / "e", {cache, "rock.file=" + (kCases / "rocks" / "table1.toml").string(),
                                "rock.free_rolling_angle_spread_deg=0.2"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("--set: field 'rock.free_rolling_angle_spread_deg'") && !Contains("table1.toml"));
}

TEST_CASE("dem_calibrate quick: the prescribed summary, the rock file, and a restart from the evaluations file",
          "[app][dem]") {
  TempDir t;
  const fs::path kase = kCases / "dem_calibrate_quick.toml";
  const Result r = run(kase, t.path / "c", kQuick);
  INFO(r.err);
  // Three design points rarely meet both targets: a failed run (exit 1) keeps its outputs.
  REQUIRE((r.code == 0 || r.code == 1));
  const auto s = summary(t.path / "c");
  const auto& d = s["dem_calibrate"];
  REQUIRE(d["evaluations"] == 3);
  REQUIRE(d["targets"].is_array());
  REQUIRE(d["targets"].size() == 2);
  bool all = true;
  for (const auto& x : d["targets"]) {
    CHECK(x.contains("name"));
    CHECK(x["achieved"].is_number());
    CHECK(x["se"].is_number());
    CHECK(static_cast<double>(x["se"]) > 0);  // 3 seeds scatter
    const bool within = std::abs(static_cast<double>(x["achieved"]) - static_cast<double>(x["target"])) <=
                        static_cast<double>(x["tolerance"]);
    CHECK(x["within_tolerance"] == within);
    all = all && within;
  }
  CHECK(d["converged"] == all);
  CHECK(r.code == (all ? 0 : 1));
  CHECK(s["status"] == (all ? "complete" : "failed"));
  // The rock file loads as a rock of a case (UCS on the tiny specimen).
  const std::string rock = d["rock_file"];
  REQUIRE(fs::exists(rock));
  CHECK_THAT(slurp(rock), Contains("[rock]") && Contains("bond_tensile_strength_Pa"));
  // Its header states the verdict of the run that wrote it.
  CHECK_THAT(slurp(rock), Contains(all ? "(every target within its tolerance)" : "(NOT every target within its tolerance)"));
  const Result u = run(kTiny, t.path / "u", {"rock.file=" + rock});
  INFO(u.err);
  CHECK(u.code == 0);
  // Restart: the same case into the same directory takes every evaluation from the file and
  // gives the same best point.
  const Result r2 = run(kase, t.path / "c", kQuick);
  CHECK(r2.code == r.code);
  const auto d2 = summary(t.path / "c")["dem_calibrate"];
  CHECK(d2["evaluations_from_file"] == 3);
  CHECK(d2["targets"] == d["targets"]);
  CHECK(d2["particle_steps"] == 0.0);
  // Another calibration into the same directory is refused (exit 2) unless restart = "fresh".
  const Result r3 = run(kase, t.path / "c", {"calibrate.max_evaluations=3", "specimen.seed=2"});
  CHECK(r3.code == 2);
  CHECK_THAT(r3.err, Contains("different calibration") && Contains("restart"));
}

TEST_CASE("dem_calibrate triaxial targets: the Mohr-Coulomb fit per seed equals dem_biaxial's on the same specimens",
          "[app][dem]") {
  // The start point only: 3 seeds x (UCS + one test at sigma3 = 10 MPa) on 5 x 10 mm specimens.
  TempDir t;
  const fs::path kase = fs::path(DRILLSIM_SOURCE_DIR) / "tests" / "app" / "data" / "dem_tiny" / "calibrate_triaxial_tiny.toml";
  const Result r = run(kase, t.path / "c", {});
  INFO(r.err);
  REQUIRE((r.code == 0 || r.code == 1));
  const auto d = summary(t.path / "c")["dem_calibrate"];
  REQUIRE(d["evaluations"] == 1);
  REQUIRE(d["targets"].size() == 3);
  // dem_biaxial on each seed's specimen, sigma3 = 0 and 10 MPa: its own Mohr-Coulomb fit.
  std::vector<double> c, phi, s1;
  for (int seed : {3, 4, 5}) {
    const fs::path o = t.path / ("b" + std::to_string(seed));
    const Result b = run(kTiny, o, {"scene=dem_biaxial", "biaxial.confining_pressures_Pa=[0, 10e6]",
                                    "specimen.seed=" + std::to_string(seed)});
    INFO(b.err);
    REQUIRE(b.code == 0);
    const auto x = summary(o)["dem_biaxial"];
    c.push_back(x["cohesion_Pa"]);
    phi.push_back(x["friction_angle_deg"]);
    s1.push_back(x["test_1"]["peak_axial_stress_Pa"]);
    // Two sigma3 give the line through both peaks: c = UCS / (2 sqrt b), b = (sigma1 - UCS) / sigma3
    // (Jaeger, Cook & Zimmerman §4.6).
    const double ucs = x["test_0"]["peak_axial_stress_Pa"], slope = (s1.back() - ucs) / 10e6;
    CHECK(c.back() == Approx(ucs / (2.0 * std::sqrt(slope))).epsilon(1e-9));
    CHECK(std::sin(phi.back() * std::numbers::pi / 180.0) == Approx((slope - 1) / (slope + 1)).epsilon(1e-9));
  }
  auto mean_se = [](const std::vector<double>& v) {
    double m = 0, ss = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    for (double x : v) ss += (x - m) * (x - m);
    return std::pair<double, double>{m, std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()))};
  };
  const std::vector<std::vector<double>> per_seed{c, phi, s1};
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& x = d["targets"][k];
    const auto [m, se] = mean_se(per_seed[k]);
    INFO(x.dump());
    CHECK(static_cast<double>(x["achieved"]) == Approx(m).epsilon(1e-9));
    CHECK(static_cast<double>(x["se"]) == Approx(se).epsilon(1e-9));
  }
  CHECK(d["targets"][2]["confinement_Pa"] == 10e6);
  // Restart: the confined peaks are read back from the evaluations file.
  const Result r2 = run(kase, t.path / "c", {});
  CHECK(r2.code == r.code);
  const auto d2 = summary(t.path / "c")["dem_calibrate"];
  CHECK(d2["evaluations_from_file"] == 1);
  CHECK(d2["targets"] == d["targets"]);
}

TEST_CASE("dem_calibrate rejects bad targets and parameters with exit code 2 naming the field", "[app][dem]") {
  TempDir t;
  const fs::path kase = kCases / "dem_calibrate_quick.toml";
  struct Bad {
    std::string set, text;
  };
  const std::vector<Bad> bad{
      {"calibrate.target.0.name=strength", "one of: ucs_Pa"},
      {"calibrate.parameter.0.name=stiffness", "one of: modulus_Pa"},
      {"calibrate.parameter.0.min=100e9", "> min = 100000000000"},
      {"calibrate.parameter.1.min=-1", "'calibrate.parameter[1].min' = -1"},
      {"calibrate.target.0.tolerance=0", "'calibrate.target[0].tolerance' = 0"},
      {"calibrate.target.1.value=-3e9", "> 0 for youngs_modulus_Pa"},
      {"calibrate.specimens=2", "'calibrate.specimens' = 2"},
      {"dem.time_step_s=1e-9", "0 in dem_calibrate"},
      {"calibrate.target.0.confinement_Pa=5e6", "'calibrate.target[0].confinement_Pa' = 5000000"},
      {"calibrate.confining_pressures_Pa=[0, 5e6]", "'calibrate.confining_pressures_Pa'"},
  };
  // The triaxial targets' own checks, on the tiny triaxial case.
  const fs::path tri = fs::path(DRILLSIM_SOURCE_DIR) / "tests" / "app" / "data" / "dem_tiny" / "calibrate_triaxial_tiny.toml";
  const std::vector<Bad> bad_tri{
      {"calibrate.target.2.confinement_Pa=0", "'calibrate.target[2].confinement_Pa' = 0"},
      {"calibrate.target.2.value=5e6", "> confinement_Pa = 10000000 for triaxial_peak_Pa"},
      {"calibrate.target.1.value=95", "(0, 90) for friction_angle_deg"},
      {"calibrate.target.1.confinement_Pa=1e6", "0 for friction_angle_deg"},
  };
  {  // Mohr-Coulomb targets and no confined test at all (the triaxial target made a UCS one)
    const Result r = run(tri, t.path / "bad", {"calibrate.confining_pressures_Pa=[]", "calibrate.target.2.name=ucs_Pa",
                                               "calibrate.target.2.confinement_Pa=0"});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("'calibrate.confining_pressures_Pa' = []") &&
                          Contains("at least one sigma3 > 0 with cohesion_Pa or friction_angle_deg"));
    CHECK_FALSE(fs::exists(t.path / "bad"));
  }
  for (const auto& [c, list] : {std::pair{tri, bad_tri}, std::pair{kase, bad}})
    for (const Bad& b : list) {
      const Result r = run(c, t.path / "bad", {b.set});
      INFO("--set " << b.set << "\nstderr: " << r.err);
      CHECK(r.code == 2);
      CHECK_THAT(r.err, Contains(b.text));
      CHECK_FALSE(fs::exists(t.path / "bad"));
    }
}
