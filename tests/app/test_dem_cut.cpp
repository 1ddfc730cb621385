// dem_cut scene through the CLI on cases/dem_cut_quick.toml: finite positive steady forces with
// finite standard errors within the bands of a stored reference run, SE = Ft/(d 1 m) and
// DS = Fn/(d 1 m) consistent with the reported means, the HDF5 groups, bad [cut] input
// (exit code 2 naming the field), and the cutter in the ParaView snapshots.
#include "../support/cli_harness.hpp"
#include "../support/h5_read.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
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
  // An engine check of a described field (the steady window needs >= 4 samples, the case allows
  // 2) names the case key through the struct's descriptor, not the engine's name.
  const CliResult window = run_quick(t.path, {"cut.steady_min_samples=3"});
  CHECK(window.code == 2);
  CHECK_THAT(window.err, Contains("field 'cut.steady_min_samples' = 3 is out of range: allowed >= 4"));
  CHECK_THAT(window.err, !Contains("steady.min_samples"));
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

namespace {

// Distance from (x, y) to the closed polygon (vx, vy), negative inside (even-odd rule).
double signed_distance(const std::vector<double>& vx, const std::vector<double>& vy, double x, double y) {
  double d = 1e300;
  bool inside = false;
  for (std::size_t k = 0, n = vx.size(); k < n; ++k) {
    const std::size_t j = (k + 1) % n;
    const double ex = vx[j] - vx[k], ey = vy[j] - vy[k];
    const double s = std::clamp(((x - vx[k]) * ex + (y - vy[k]) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
    d = std::min(d, std::hypot(x - vx[k] - s * ex, y - vy[k] - s * ey));
    if ((vy[k] > y) != (vy[j] > y) && x < vx[k] + (y - vy[k]) * ex / ey) inside = !inside;
  }
  return inside ? -d : d;
}

}  // namespace

TEST_CASE("dem_cut snapshots: the cutter is an XDMF polygon that moves with the cut and bounds the grains",
          "[app][dem_cut]") {
  CutTmp t;
  const CliResult r = run_quick(t.path, {"dem.snapshot_every_steps=4000"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const fs::path run = t.path / "run";
  const auto s = nlohmann::json::parse(slurp(run / "summary.json"));
  const std::string h5_name = s["dem_cut"]["snapshots_h5"];
  const fs::path h5 = run / h5_name;
  const std::string stem = h5_name.substr(0, h5_name.size() - std::string("_snapshots.h5").size());
  const std::string xmf = slurp(run / (stem + "_cut.xmf"));

  // One cutter grid per time step; every DataItem it names exists with the stated shape.
  const std::regex step_re("<Time Value=\"([^\"]+)\"/>");
  std::vector<double> times;
  for (auto it = std::sregex_iterator(xmf.begin(), xmf.end(), step_re); it != std::sregex_iterator(); ++it)
    times.push_back(std::stod((*it)[1]));
  REQUIRE(times.size() >= 3);
  const std::regex grid_re("<Grid Name=\"cutter\" GridType=\"Uniform\">\\s*<Topology TopologyType=\"Polygon\" "
                           "NumberOfElements=\"1\" NodesPerElement=\"([0-9]+)\">\\s*<DataItem Dimensions=\"([0-9]+)\"[^>]*>"
                           "[^:<]+:([^<]+)</DataItem>\\s*</Topology>\\s*<Geometry GeometryType=\"XYZ\">\\s*"
                           "<DataItem Dimensions=\"([0-9]+) 3\"[^>]*>[^:<]+:([^<]+)</DataItem>");
  std::vector<std::string> positions;
  std::size_t nv = 0;
  for (auto it = std::sregex_iterator(xmf.begin(), xmf.end(), grid_re); it != std::sregex_iterator(); ++it) {
    nv = std::stoul((*it)[1]);
    CHECK(std::stoul((*it)[2]) == nv);
    CHECK(std::stoul((*it)[4]) == nv);
    std::vector<hsize_t> dims;
    CHECK(drillsim::test::h5_doubles(h5, (*it)[3], &dims).size() == nv);
    CHECK(drillsim::test::h5_doubles(h5, (*it)[5], &dims).size() == 3 * nv);
    positions.push_back((*it)[5]);
  }
  REQUIRE(positions.size() == times.size());
  REQUIRE(nv >= 3);

  // A rigid translation at the cutting speed (constant DOC: horizontal), exact to rounding.
  const double speed = drillsim::test::h5_doubles(run / std::string(s["h5_file"]), "/dem_cut/setup/speed_m_s").at(0);
  const std::vector<double> p0 = drillsim::test::h5_doubles(h5, positions.front());
  for (std::size_t k = 1; k < positions.size(); ++k) {
    const std::vector<double> p = drillsim::test::h5_doubles(h5, positions[k]);
    REQUIRE(p.size() == 3 * nv);
    const double dx = speed * (times[k] - times[0]);
    for (std::size_t v = 0; v < nv; ++v) {
      INFO("snapshot " << k << " vertex " << v);
      CHECK(std::abs(p[3 * v] - p0[3 * v] - dx) <= 1e-12 + 1e-9 * dx);
      CHECK(std::abs(p[3 * v + 1] - p0[3 * v + 1]) <= 1e-12);
    }
  }

  // The polygon is the contact geometry: at the last snapshot, mid-cut, grains touch it, and by no
  // more than the overlap of a stiff wall contact (a few % of the radius; 25 % allowed): a
  // polygon off by a grain size would hold grains inside it or touch none.
  const std::string last = positions.back().substr(0, positions.back().rfind('/'));
  const std::vector<double> p = drillsim::test::h5_doubles(h5, positions.back());
  std::vector<double> vx(nv), vy(nv);
  for (std::size_t v = 0; v < nv; ++v) vx[v] = p[3 * v], vy[v] = p[3 * v + 1];
  const std::vector<double> xy = drillsim::test::h5_doubles(h5, last + "/position");
  std::vector<double> radius = drillsim::test::h5_doubles(h5, last + "/radius");
  if (radius.empty()) radius = drillsim::test::h5_doubles(h5, "/cut/radius");
  REQUIRE(radius.size() * 3 == xy.size());
  std::size_t touching = 0;
  double min_gap_ratio = 1e300;
  for (std::size_t i = 0; i < radius.size(); ++i) {
    const double gap = signed_distance(vx, vy, xy[3 * i], xy[3 * i + 1]) - radius[i];
    min_gap_ratio = std::min(min_gap_ratio, gap / radius[i]);
    if (gap < 0.0) ++touching;
  }
  INFO("grains overlapping the cutter: " << touching << ", smallest gap / radius " << min_gap_ratio);
  CHECK(touching >= 1);
  CHECK(min_gap_ratio > -0.25);
}
