// The cosim scene through the CLI on cases/cosim_quick.toml: one live DEM cutter (the conveyor
// domain) driving and driven by the 2000 m string; the prescribed summary.json keys and HDF5
// outputs with units; the energy balance off only by the force hold's lag; threads do not
// change the result; bad input exits 2 naming the field before any output.
#include "../support/cli_harness.hpp"
#include "../support/h5_read.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {
const fs::path kCase = fs::path(DRILLSIM_SOURCE_DIR) / "cases" / "cosim_quick.toml";

drillsim::test::Result run_cosim(const fs::path& dir, const std::string& name, const std::vector<std::string>& sets = {},
                                 const std::string& threads = "1") {
  std::vector<std::string> a{"run", kCase.string(), "--quiet", "--threads", threads, "--out", (dir / name).string(),
                             "--set", "specimen.cache_dir=" + (dir / "cache").string()};
  for (const auto& s : sets) a.insert(a.end(), {"--set", s});
  return drillsim::test::exe(a);
}
}  // namespace

TEST_CASE("cosim quick case: one live DEM cutter, prescribed outputs, energy balance", "[app][cosim]") {
  drillsim::test::TempDir t;
  const auto r = run_cosim(t.path, "run");
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = nlohmann::json::parse(drillsim::test::slurp(t.path / "run" / "summary.json"));
  REQUIRE(s["status"] == "complete");
  const auto& c = s["cosim"];
  for (const char* k : {"intervals", "cutters", "coupling_interval_s", "dem_steps", "energy_balance_rel_error", "simulated_s",
                        "wall_s_per_simulated_ms"}) {
    INFO(k);
    REQUIRE(c.contains(k));
  }
  CHECK(c["intervals"] == 50);
  CHECK(c["cutters"] == 1);
  const double h = c["coupling_interval_s"];
  CHECK(std::abs(h - 1e-4) < 1e-8);  // rounded to whole DEM steps (the warning says so)
  CHECK(static_cast<double>(c["simulated_s"]) == Approx(50 * h).epsilon(1e-12));
  CHECK(static_cast<long>(c["dem_steps"]) > 50 * 1000);
  CHECK(static_cast<double>(c["wall_s_per_simulated_ms"]) > 0);
  CHECK_THAT(r.err, Contains("rounded to"));

  const fs::path h5 = t.path / "run" / "cosim_quick.h5";
  std::vector<hsize_t> dims;
  const std::vector<double> ser = drillsim::test::h5_doubles(h5, "/cosim/series", &dims);
  REQUIRE(dims.size() == 2u);
  REQUIRE(dims[0] == 50u);
  const std::size_t nc = dims[1];
  for (const char* p : {"/cosim/cutters/ft_N_m", "/cosim/cutters/fn_N_m", "/cosim/cutters/ft_sd_N_m", "/cosim/cutters/fn_sd_N_m"}) {
    INFO(p);
    CHECK(drillsim::test::h5_string_attr(h5, p, "unit") == "N/m");
    CHECK(!drillsim::test::h5_string_attr(h5, p, "doc").empty());
  }
  // The forces are the DEM's: positive means with an in-interval spread.
  const std::vector<double> ft = drillsim::test::h5_doubles(h5, "/cosim/cutters/ft_N_m");
  const std::vector<double> sd = drillsim::test::h5_doubles(h5, "/cosim/cutters/ft_sd_N_m");
  REQUIRE(ft.size() == 50u);
  double mean = 0;
  for (std::size_t i = 0; i < ft.size(); ++i) {
    mean += ft[i] / 50;
    CHECK(sd[i] > 0);
  }
  CHECK(mean > 1e5);  // N/m: a cut of ~1 mm in the Table 1 rock (docs/STEADY_CUTTING.md: 0.5-1.3 MN/m)
  // Energy: with the force hold, E_cut − E_str = Σ_k (T_k − T_{k−1}) Δφ_k (the lag of the held
  // load), up to the regularised speed r √(Ω̄² + Ω_ε²) ≈ r |Ω̄| (relative 5e-7 here). Columns:
  // 3 omega_bit_mean, 4 tob_applied, 6 tob_cutters.
  double es = 0, lag = 0;
  for (std::size_t k = 0; k < dims[0]; ++k) {
    const double dphi = ser[k * nc + 3] * h, ta = ser[k * nc + 4], tc = ser[k * nc + 6];
    es += ta * dphi;
    lag += (tc - ta) * dphi;
  }
  const double rel = c["energy_balance_rel_error"];
  INFO("energy balance " << rel << ", hold lag " << std::abs(lag / es));
  CHECK(std::abs(rel - std::abs(lag / es)) < 1e-5);
  CHECK(rel < 0.1);
}

TEST_CASE("cosim: two live DEM cutters on two threads equal one thread", "[app][cosim][threads]") {
  drillsim::test::TempDir t;
  const std::vector<std::string> sets{"cosim.live_cutters=2", "cosim.duration_s=5e-4", "cosim.warmup_m=5e-4"};
  const auto a = run_cosim(t.path, "t1", sets, "1");
  const auto b = run_cosim(t.path, "t2", sets, "2");
  INFO(a.err << b.err);
  REQUIRE(a.code == 0);
  REQUIRE(b.code == 0);
  const auto sa = drillsim::test::h5_doubles(t.path / "t1" / "cosim_quick.h5", "/cosim/series");
  const auto sb = drillsim::test::h5_doubles(t.path / "t2" / "cosim_quick.h5", "/cosim/series");
  REQUIRE(sa.size() == sb.size());
  REQUIRE(!sa.empty());
  // Bitwise (doc_m is NaN at constant WOB, where the cutters are force-controlled).
  CHECK(std::memcmp(sa.data(), sb.data(), sa.size() * sizeof(double)) == 0);
  const auto fa = drillsim::test::h5_doubles(t.path / "t1" / "cosim_quick.h5", "/cosim/cutters/ft_N_m");
  const auto fb = drillsim::test::h5_doubles(t.path / "t2" / "cosim_quick.h5", "/cosim/cutters/ft_N_m");
  CHECK(fa.size() == 10u);
  CHECK(fa == fb);
}

TEST_CASE("cosim bad input exits 2 naming the field before any output", "[app][cosim][errors]") {
  drillsim::test::TempDir t;
  struct Bad {
    std::vector<std::string> sets;
    std::vector<std::string> says;
  };
  const std::vector<Bad> bad{
      {{"cosim.live_cutters=8"}, {"cosim.live_cutters", "<= 7"}},
      {{"cut.domain=\"finite_block\""}, {"cut.domain", "conveyor"}},
      {{"axial.wob_N=30e3", "stability.wob_min_N=20e3"}, {"below what the DEM rock resolves", "allow_shallow_cut"}},
      {{"cosim.coupling_interval_s=1e-9"}, {"cosim.coupling_interval_s", "DEM step"}},
      {{"bit_rock.law=\"rate_dependent\""}, {"bit_rock.law", "map"}},
      {{"bit_rock.stick=\"event\"", "bit_rock.regularisation_rad_s=0"}, {"bit_rock.stick", "regularised"}},
  };
  int i = 0;
  for (const auto& b : bad) {
    const std::string name = "bad" + std::to_string(i++);
    const auto r = run_cosim(t.path, name, b.sets);
    INFO(r.err);
    CHECK(r.code == 2);
    for (const auto& s : b.says) CHECK_THAT(r.err, Contains(s));
    CHECK(!fs::exists(t.path / name / "summary.json"));
  }
}
