// dem_cut scene through the CLI on cases/dem_cut_quick.toml: finite positive steady forces with
// finite standard errors within the bands of a stored reference run, SE = Ft/(d 1 m) and
// DS = Fn/(d 1 m) consistent with the reported means, the HDF5 groups, and bad [cut] input
// (exit code 2 naming the field).
#include "../support/cli_harness.hpp"
#include "../support/h5_read.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {

const fs::path kQuick = fs::path(DRILLSIM_SOURCE_DIR) / "cases" / "dem_cut_quick.toml";

using CutTmp = drillsim::test::TempDir;
using CliResult = drillsim::test::Result;
using drillsim::test::slurp;
CliResult run_cli(const std::vector<std::string>& args) { return drillsim::test::exe(args); }

CliResult run_quick(const fs::path& dir, const std::vector<std::string>& sets = {}) {
  std::vector<std::string> a{"run", kQuick.string(), "--quiet", "--out", (dir / "run").string(), "--set",
                             "specimen.cache_dir=" + (dir / "cache").string()};
  for (const auto& s : sets) a.insert(a.end(), {"--set", s});
  return run_cli(a);
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(a), std::abs(b)); }

}  // namespace

TEST_CASE("dem_cut quick case: positive steady forces with errors, SE and DS consistent", "[app][dem_cut]") {
  CutTmp t;
  const CliResult r = run_quick(t.path);
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = nlohmann::json::parse(slurp(t.path / "run" / "summary.json"));
  REQUIRE(s["status"] == "complete");
  const auto& u = s["dem_cut"];
  const double ft = u["ft_mean_N_m"], fn = u["fn_mean_N_m"], ft_se = u["ft_mean_N_m_se"], fn_se = u["fn_mean_N_m_se"];
  const double d = u["depth_mean_m"], se = u["specific_energy_Pa"], ds = u["drilling_strength_Pa"];
  INFO("Ft " << ft << " +- " << ft_se << " N/m, Fn " << fn << " +- " << fn_se << " N/m, d " << d << " m");
  CHECK(std::isfinite(ft));
  CHECK(std::isfinite(fn));
  CHECK(ft > 0);
  CHECK(fn > 0);
  CHECK(std::isfinite(ft_se));
  CHECK(std::isfinite(fn_se));
  CHECK(ft_se >= 0);
  CHECK(fn_se >= 0);
  CHECK(std::isfinite(static_cast<double>(u["specific_energy_Pa_se"])));
  CHECK(std::isfinite(static_cast<double>(u["drilling_strength_Pa_se"])));
  REQUIRE(d > 0);
  CHECK(rel(se, ft / (d * 1.0)) <= 1e-12);
  CHECK(rel(ds, fn / (d * 1.0)) <= 1e-12);
  CHECK(static_cast<double>(u["particle_steps"]) > 0);
  CHECK(static_cast<double>(u["particle_steps_per_s"]) > 0);
  CHECK(u["window_usable"] == true);

  // Against the stored reference run (tests/data/dem_cut_quick_reference.json; how to
  // regenerate it is in the file): within 3 combined standard errors, errors within 3x.
  {
    const auto ref = nlohmann::json::parse(slurp(fs::path(DRILLSIM_SOURCE_DIR) / "tests" / "data" / "dem_cut_quick_reference.json"));
    for (const char* k : {"ft_mean_N_m", "fn_mean_N_m"}) {
      const double x = u[k], x_se = u[std::string(k) + "_se"], r0 = ref[k], r0_se = ref[std::string(k) + "_se"];
      INFO(k << " = " << x << " +- " << x_se << " against the reference " << r0 << " +- " << r0_se);
      CHECK(std::abs(x - r0) < 3.0 * std::hypot(x_se, r0_se));
      CHECK(x_se < 3.0 * r0_se);
      CHECK(x_se > r0_se / 3.0);
    }
  }

  // HDF5 layout.
  const fs::path h5 = t.path / "run" / std::string(s["h5_file"]);
  hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  for (const char* p : {"/dem_cut/series", "/dem_cut/steady/ft_N_m", "/dem_cut/steady/fn_N_m_se",
                        "/dem_cut/steady/specific_energy_Pa", "/dem_cut/damage/chips", "/dem_cut/fields/normal_force_N",
                        "/dem_cut/fields/volumetric_stress_Pa", "/dem_cut/cost/particle_steps", "/dem_cut/warnings"}) {
    // Walk the path one link at a time (H5Lexists needs the parents).
    std::string cur;
    bool ok = true;
    std::stringstream ss(std::string(p).substr(1));
    for (std::string part; ok && std::getline(ss, part, '/');) {
      cur += "/" + part;
      ok = H5Lexists(f, cur.c_str(), H5P_DEFAULT) > 0;
    }
    INFO(p);
    CHECK(ok);
  }
  H5Fclose(f);
}

TEST_CASE("dem_cut bad input exits 2 naming the field", "[app][dem_cut]") {
  CutTmp t;
  const CliResult neg = run_quick(t.path, {"cut.doc_m=-0.001"});
  CHECK(neg.code == 2);
  CHECK_THAT(neg.err, Contains("cut.doc_m"));
  const CliResult rake = run_quick(t.path, {"cut.back_rake_deg=60"});
  CHECK(rake.code == 2);
  CHECK_THAT(rake.err, Contains("cut.back_rake_deg"));
  const CliResult shallow = run_quick(t.path, {"cut.doc_m=0.5e-3"});
  CHECK(shallow.code == 2);
  CHECK_THAT(shallow.err, Contains("cut.doc_m"));
  const CliResult force = run_quick(t.path, {"cut.mode=constant_force"});
  CHECK(force.code == 2);
  CHECK_THAT(force.err, Contains("cut.force_N_m"));
}

TEST_CASE("force_map with the dem_cut point runner: every point finite, the rate model recorded as run",
          "[app][dem_cut][force_map]") {
  // The map asks for rate model C on a rock whose own model is "none": the cut runs C with the
  // rock's slope (one decision for every cut) and the map records it as it ran.
  CutTmp t;
  const fs::path cs = t.path / "map.toml";
  {
    std::ofstream f(cs);
    f << "scene = \"force_map\"\n"
         "[force_map]\nrunner = \"dem_cut\"\nspeed_m_s = [2.5, 3.0]\ndoc_m = [1.25e-3, 1.3e-3]\nwear_m = [0.0]\n"
         "rate_model = \"C\"\n"
         "[rock]\ndamping_ratio = 0.1\nlocal_damping = 0.0\nrate_model = \"none\"\nrate_tensile_strength_slope_s_m = 0.5\n"
         "rate_reference_speed_m_s = 2.75\n"
         "[specimen]\nwidth_m = 0.010\nheight_m = 0.004\nseed = 42\nconfining_pressure_Pa = 20.68e6\n"
         "[cut]\ncut_length_m = 1.5e-3\nsteady_skip_m = 0.5e-3\nsample_every_steps = 50\nfields = false\n";
  }
  const CliResult r = run_cli({"run", cs.string(), "--quiet", "--out", (t.path / "run").string(), "--set",
                               "specimen.cache_dir=" + (t.path / "cache").string()});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = nlohmann::json::parse(slurp(t.path / "run" / "summary.json"));
  const auto& m = s["force_map"];
  CHECK(m["runner"] == "dem_cut");
  CHECK(m["complete"] == true);
  CHECK(static_cast<double>(m["points_done"]) == 4.0);
  CHECK(std::isfinite(static_cast<double>(m["max_relative_se"])));
  CHECK_THAT(drillsim::test::h5_string_attr(t.path / "run" / "map.h5", "/force_map", "runner_doc"),
             Contains("rate model C: sigma_c(v) = sigma_c [1 + 0.5 s/m (v - 2.75 m/s)]"));
}
