// dem_cut in the steady-state domain through the CLI on cases/dem_cut_steady_quick.toml: at
// least one recycled tile and some removed cuttings, the prescribed summary.json keys
// (stationarity, cuttings, domain) and HDF5 datasets with units, an exact mass balance, and bad
// zone or tile input refused with exit 2 naming the field before any work.
#include "../support/cli_harness.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {
const fs::path kSteady = fs::path(DRILLSIM_SOURCE_DIR) / "cases" / "dem_cut_steady_quick.toml";

drillsim::test::Result run_steady(const fs::path& dir, const std::vector<std::string>& sets = {}) {
  std::vector<std::string> a{"run", kSteady.string(), "--quiet", "--out", (dir / "run").string(), "--set",
                             "specimen.cache_dir=" + (dir / "cache").string()};
  for (const auto& s : sets) a.insert(a.end(), {"--set", s});
  return drillsim::test::exe(a);
}

bool h5_has(hid_t f, const std::string& p) {
  std::string cur;
  std::stringstream ss(p.substr(1));
  for (std::string part; std::getline(ss, part, '/');) {
    cur += "/" + part;
    if (H5Lexists(f, cur.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

std::string unit_of(hid_t f, const std::string& p) {
  const hid_t d = H5Dopen2(f, p.c_str(), H5P_DEFAULT);
  if (d < 0) return "?";
  std::string u = "?";
  if (H5Aexists(d, "unit") > 0) {
    const hid_t a = H5Aopen(d, "unit", H5P_DEFAULT);
    const hid_t t = H5Aget_type(a);
    if (H5Tis_variable_str(t) > 0) {
      char* s = nullptr;
      if (H5Aread(a, t, &s) >= 0 && s) {
        u = s;
        H5free_memory(s);
      }
    } else {
      std::vector<char> b(H5Tget_size(t) + 1, 0);
      if (H5Aread(a, t, b.data()) >= 0) u = b.data();
    }
    H5Tclose(t);
    H5Aclose(a);
  }
  H5Dclose(d);
  return u;
}
}  // namespace

TEST_CASE("dem_cut steady quick case: recycled tiles, removed cuttings, prescribed outputs", "[app][dem_cut][steady]") {
  drillsim::test::TempDir t;
  const auto r = run_steady(t.path);
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = nlohmann::json::parse(drillsim::test::slurp(t.path / "run" / "summary.json"));
  REQUIRE(s["status"] == "complete");
  const auto& u = s["dem_cut"];
  CHECK(u["domain_mode"] == "conveyor");
  const auto& st = u["stationarity"];
  for (const char* k : {"drift_fn_z", "drift_ft_z", "correlation_length_m"}) {
    INFO(k);
    REQUIRE(st.contains(k));
    CHECK(std::isfinite(static_cast<double>(st[k])));
  }
  REQUIRE(st.contains("stationary"));
  CHECK(st["stationary"].is_boolean());
  CHECK(static_cast<double>(st["correlation_length_m"]) > 0);
  const auto& c = u["cuttings"];
  CHECK(static_cast<double>(c["removed_particles"]) > 0);
  CHECK(static_cast<double>(c["removed_mass_kg"]) > 0);
  const auto& d = u["domain"];
  CHECK(static_cast<double>(d["recycled_tiles"]) >= 1);
  const double n0 = d["particles_start"], n1 = d["particles_end"];
  CHECK(n0 > 0);
  CHECK(n1 > 0.7 * n0);
  CHECK(n1 < 1.4 * n0);
  // Mass per 1 m depth of a ~100-grain block is ~0.1 kg; the balance closes to rounding.
  CHECK(std::abs(static_cast<double>(d["mass_balance_kg"])) < 1e-12);

  const fs::path h5 = t.path / "run" / std::string(s["h5_file"]);
  hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const std::vector<std::pair<std::string, std::string>> want{
      {"/dem_cut/stationarity/drift_fn_z", "-"},
      {"/dem_cut/stationarity/drift_ft_z", "-"},
      {"/dem_cut/stationarity/correlation_length_m", "m"},
      {"/dem_cut/stationarity/stationary", "-"},
      {"/dem_cut/stationarity/stretch_fn_N_m", "N/m"},
      {"/dem_cut/cuttings/removed_particles", "-"},
      {"/dem_cut/cuttings/removed_mass_kg", "kg"},
      {"/dem_cut/cuttings/event_travel_m", "m"},
      {"/dem_cut/cuttings/fragment_histogram", "-"},
      {"/dem_cut/domain/recycled_tiles", "-"},
      {"/dem_cut/domain/particles_start", "-"},
      {"/dem_cut/domain/particles_end", "-"},
      {"/dem_cut/domain/mass_balance_kg", "kg"},
      {"/dem_cut/cost/progress_wall_s", "s"}};
  for (const auto& [p, unit] : want) {
    INFO(p);
    REQUIRE(h5_has(f, p));
    CHECK(unit_of(f, p) == unit);
  }
  // Block and first ribbon are one specimen: every tile so far came with the ribbon's own
  // bonds, none through a generated join.
  auto read = [&](const char* p) {
    const hid_t ds = H5Dopen2(f, p, H5P_DEFAULT);
    double v = -1;
    H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v);
    H5Dclose(ds);
    return v;
  };
  CHECK(read("/dem_cut/domain/ribbon_bonds") > 0);
  CHECK(read("/dem_cut/domain/join_bonds") == 0);
  H5Fclose(f);
}

TEST_CASE("dem_cut steady domain: bad zones and tiles exit 2 naming the field", "[app][dem_cut][steady]") {
  drillsim::test::TempDir t;
  const auto small = run_steady(t.path, {"cut.conveyor_tile_m=1e-3"});  // < 4 grain diameters
  CHECK(small.code == 2);
  CHECK_THAT(small.err, Contains("cut.conveyor_tile_m"));
  const auto nocut = run_steady(t.path, {"cut.cuttings_removal=false"});  // the count would grow
  CHECK(nocut.code == 2);
  CHECK_THAT(nocut.err, Contains("cut.cuttings_removal"));
  const auto behind = run_steady(t.path, {"cut.conveyor_behind_m=1e-3"});  // rock under the cutter
  CHECK(behind.code == 2);
  CHECK_THAT(behind.err, Contains("cut.conveyor_behind_m"));
  const auto ahead = run_steady(t.path, {"cut.conveyor_ahead_m=0.05"});  // longer than the block
  CHECK(ahead.code == 2);
  CHECK_THAT(ahead.err, Contains("cut.conveyor_ahead_m"));
  const auto ribbon = run_steady(t.path, {"cut.conveyor_ribbon_m=4e-3"});  // < 2 tiles
  CHECK(ribbon.code == 2);
  CHECK_THAT(ribbon.err, Contains("cut.conveyor_ribbon_m"));
  const auto neg = run_steady(t.path, {"cut.cuttings_height_m=-1"});
  CHECK(neg.code == 2);
  CHECK_THAT(neg.err, Contains("cut.cuttings_height_m"));
  CHECK_FALSE(fs::exists(t.path / "run" / "summary.json"));  // refused before any output
}

TEST_CASE("dem_cut steady domain: a grain count out of bounds stops the run, failed, results kept", "[app][dem_cut][steady]") {
  // The guard at its lowest: the second tile placed exceeds 1.05 x (start + two tiles) only if
  // nothing leaves, so switch the deletion behind off by a long conveyor_behind_m and keep the
  // cuttings: the count grows until the guard fires.
  drillsim::test::TempDir t;
  const auto r = run_steady(t.path, {"cut.conveyor_max_growth=1.05", "cut.cut_length_m=0.02", "cut.conveyor_behind_m=0.0055",
                                     "cut.cuttings_height_m=0.05"});
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Contains("cannot keep its grain count bounded"));
  const auto s = nlohmann::json::parse(drillsim::test::slurp(t.path / "run" / "summary.json"));
  CHECK(s["status"] == "failed");
  const auto& u = s["dem_cut"];
  CHECK(static_cast<double>(u["travel_m"]) > 0.0);
  CHECK(static_cast<double>(u["travel_m"]) < 0.02);
  CHECK(static_cast<double>(u["rows"]) > 0);
  CHECK_THAT(std::string(u["warnings"]), Contains("failed: steady domain"));
}
