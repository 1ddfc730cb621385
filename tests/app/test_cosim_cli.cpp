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
#include <fstream>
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

namespace {
std::string run_line(const fs::path& dir, const std::string& name, const std::vector<std::string>& sets) {
  std::string cmd = drillsim::test::quoted(DRILLSIM_EXE) + " run " + drillsim::test::quoted(kCase.string()) +
                    " --quiet --threads 1 --out " + drillsim::test::quoted((dir / name).string()) + " --set " +
                    drillsim::test::quoted("specimen.cache_dir=" + (dir / "cache").string());
  for (const auto& s : sets) cmd += " --set " + drillsim::test::quoted(s);
  return cmd;
}
/// Intervals the checkpoint in OUT holds (its header's progress line).
long checkpoint_intervals(const fs::path& out) {
  const std::string s = drillsim::test::slurp(out / "cosim.checkpoint");
  const auto p = s.find("\nprogress ");
  return p == std::string::npos ? -1 : std::stol(s.substr(p + 10));
}
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && !a.empty() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
void same_outputs(const fs::path& a, const fs::path& b) {
  for (const char* p : {"/cosim/series", "/cosim/cutters/ft_N_m", "/cosim/cutters/fn_N_m", "/cosim/cutters/ft_sd_N_m",
                        "/cosim/cutters/speed_m_s", "/cosim/cutters/mean_depth_m", "/cosim/energy/work_cutters_J"}) {
    INFO(p);
    CHECK(same_bits(drillsim::test::h5_doubles(a / "cosim_quick.h5", p), drillsim::test::h5_doubles(b / "cosim_quick.h5", p)));
  }
}
}  // namespace

TEST_CASE("cosim interrupted by SIGINT, then killed, resumes to the uninterrupted run bitwise", "[app][cosim][checkpoint]") {
  // 30 intervals of one live DEM cutter. SIGINT after 4 s (set-up and warm-up take ~2.5 s):
  // the run stops after its interval, writes the checkpoint and exits 130. The rerun resumes
  // with a checkpoint every interval and is killed (SIGKILL) 2 s in: the checkpoint left is a
  // complete one (written aside and renamed). The third run finishes; every series equals the
  // straight run's bit for bit.
  drillsim::test::TempDir t;
  const std::vector<std::string> sets{"cosim.duration_s=3e-3"};
  const auto straight = run_cosim(t.path, "straight", sets);
  INFO(straight.err);
  REQUIRE(straight.code == 0);
  const auto a = drillsim::test::shell("timeout --preserve-status -s INT 4 " + run_line(t.path, "r", sets));
  INFO(a.err);
  REQUIRE(a.code == 130);
  const auto s1 = nlohmann::json::parse(drillsim::test::slurp(t.path / "r" / "summary.json"));
  CHECK(s1["status"] == "interrupted");
  const long k1 = checkpoint_intervals(t.path / "r");
  CHECK(k1 >= 1);
  CHECK(k1 < 30);
  CHECK(s1["cosim"]["intervals"] == k1);  // everything computed is written, and checkpointed
  const auto b = drillsim::test::shell("timeout -s KILL 2 " +
                                       run_line(t.path, "r", {"cosim.duration_s=3e-3", "cosim.checkpoint_every_intervals=1"}));
  CHECK(b.code == 137);
  const long k2 = checkpoint_intervals(t.path / "r");
  CHECK(k2 >= k1);
  CHECK(!fs::exists(t.path / "r" / "cosim.checkpoint.tmp"));
  const auto c = run_cosim(t.path, "r", sets);
  INFO(c.err);
  REQUIRE(c.code == 0);
  const auto s3 = nlohmann::json::parse(drillsim::test::slurp(t.path / "r" / "summary.json"));
  CHECK(s3["status"] == "complete");
  CHECK(s3["cosim"]["resumed_from_intervals"] == k2);
  CHECK(s3["cosim"]["intervals"] == 30);
  INFO("interrupted at " << k1 << " intervals, killed at " << k2);
  same_outputs(t.path / "straight", t.path / "r");
}

TEST_CASE("cosim checkpoint: a longer run extends it, another case or a torn or damaged file exits 2 naming it",
          "[app][cosim][checkpoint][errors]") {
  // The analytic stand-in (fast): the checkpoint machinery is the same.
  drillsim::test::TempDir t;
  const std::string an = "cosim.cutter=\"analytic\"";
  REQUIRE(run_cosim(t.path, "straight", {an, "cosim.duration_s=2e-3"}).code == 0);
  REQUIRE(run_cosim(t.path, "r", {an, "cosim.duration_s=1e-3"}).code == 0);
  const fs::path ck = t.path / "r" / "cosim.checkpoint";
  REQUIRE(checkpoint_intervals(t.path / "r") == 10);
  const std::string good = drillsim::test::slurp(ck);
  struct Bad {
    std::vector<std::string> sets;
    std::string file;  // replaces the checkpoint ("" keeps it)
    std::vector<std::string> says;
  };
  std::string damaged = good;
  damaged[damaged.size() - 100] ^= 0x01;
  const std::vector<Bad> bad{
      {{an, "cosim.duration_s=2e-3", "cosim.scheme=\"extrapolate\""}, "", {"cosim.checkpoint", "different case", "cosim.restart"}},
      {{an, "cosim.duration_s=2e-3", "axial.wob_N=110e3"}, "", {"different case"}},
      {{an, "cosim.duration_s=5e-4"}, "", {"cosim.duration_s", "10 of 10 intervals"}},
      {{an, "cosim.duration_s=2e-3"}, good.substr(0, good.size() - 10), {"cosim.checkpoint", "torn"}},
      {{an, "cosim.duration_s=2e-3"}, damaged, {"cosim.checkpoint", "checksum"}},
      {{an, "cosim.duration_s=2e-3"}, "drillsim checkpoint v1\nkind cosim\n", {"cosim.checkpoint", "not a complete"}},
  };
  for (const auto& x : bad) {
    if (!x.file.empty()) {
      std::ofstream(ck, std::ios::binary | std::ios::trunc) << x.file;
    }
    const auto r = run_cosim(t.path, "r", x.sets);
    INFO(r.err);
    CHECK(r.code == 2);
    for (const auto& s : x.says) CHECK_THAT(r.err, Contains(s));
    CHECK(drillsim::test::slurp(ck) == (x.file.empty() ? good : x.file));  // refused, not touched
    std::ofstream(ck, std::ios::binary | std::ios::trunc) << good;
  }
  // The same case, longer: resumed from interval 10, the straight run's numbers.
  const auto r = run_cosim(t.path, "r", {an, "cosim.duration_s=2e-3"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = nlohmann::json::parse(drillsim::test::slurp(t.path / "r" / "summary.json"));
  CHECK(s["cosim"]["resumed_from_intervals"] == 10);
  CHECK(s["cosim"]["intervals"] == 20);
  same_outputs(t.path / "straight", t.path / "r");
  // restart = "fresh" discards it.
  const auto f = run_cosim(t.path, "r", {an, "cosim.duration_s=1e-3", "cosim.restart=\"fresh\""});
  REQUIRE(f.code == 0);
  CHECK(nlohmann::json::parse(drillsim::test::slurp(t.path / "r" / "summary.json"))["cosim"]["resumed_from_intervals"] == 0);
  CHECK(checkpoint_intervals(t.path / "r") == 10);
}

TEST_CASE("cosim on 2 MPI ranks, checkpointed and resumed, equals one process", "[app][cosim][mpi][checkpoint]") {
  // Two live DEM cutters: cutter 1 on rank 0 (which integrates the string), cutter 2 on rank 1.
  // 5 intervals on two ranks, then a rerun (two ranks again) that resumes from the checkpoint
  // rank 0 wrote with rank 1's cutter state in it and runs to 10: the series of one process
  // (two threads) for 10 intervals, bit for bit.
  const std::string mpiexec = DRILLSIM_MPIEXEC;
  if (mpiexec.empty() || !fs::exists(mpiexec)) {
    WARN("skipped: this build has no MPI (mpirun not found at configure time)");
    return;
  }
  drillsim::test::TempDir t;
  const std::vector<std::string> sets{"cosim.live_cutters=2", "cosim.warmup_m=5e-4"};
  auto with = [&](const char* d) {
    auto v = sets;
    v.push_back(std::string("cosim.duration_s=") + d);
    return v;
  };
  const auto one = run_cosim(t.path, "one", with("1e-3"), "2");
  INFO(one.err);
  REQUIRE(one.code == 0);
  const std::string root = ::geteuid() == 0 ? " --allow-run-as-root" : "";
  const std::string mpi = drillsim::test::quoted(mpiexec) + " -np 2 --oversubscribe" + root + " ";
  const auto a = drillsim::test::shell(mpi + run_line(t.path, "two", with("5e-4")));
  INFO(a.err);
  REQUIRE(a.code == 0);
  CHECK(checkpoint_intervals(t.path / "two") == 5);
  CHECK(fs::exists(t.path / "two" / "rank1" / "run.log"));
  CHECK(!fs::exists(t.path / "two" / "rank1" / "cosim.checkpoint"));  // rank 0 writes it, with every cutter
  const auto b = drillsim::test::shell(mpi + run_line(t.path, "two", with("1e-3")));
  INFO(b.err);
  REQUIRE(b.code == 0);
  const auto s = nlohmann::json::parse(drillsim::test::slurp(t.path / "two" / "summary.json"));
  CHECK(s["cosim"]["ranks"] == 2);
  CHECK(s["cosim"]["resumed_from_intervals"] == 5);
  same_outputs(t.path / "one", t.path / "two");
}
