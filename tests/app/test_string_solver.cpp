// The [solver] options of the faster HFTO time run (docs/PERFORMANCE.md, HFTO time run):
// solver.linear_solver = "schur", the integrator switch solver.switch_to /
// switch_bit_speed_fraction. Bad values exit 2 naming the field before any work; a switched
// run reports when it switched.
#include "../support/cli_harness.hpp"
#include "../support/h5_read.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <regex>
#include <string>
#include <vector>

using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

using drillsim::test::exe;
using drillsim::test::Result;
using drillsim::test::slurp;
using drillsim::test::TempDir;

/// cases/hfto_quick.toml with string_time only (the 62 Hz BHA mode grows at 60 rpm, 100 kN).
std::string time_case(const TempDir& t) {
  const std::string text = slurp(fs::path(DRILLSIM_SOURCE_DIR) / "cases" / "hfto_quick.toml");
  return t.file("c.toml", std::regex_replace(text, std::regex("^scene = .*$", std::regex::multiline),
                                             "scene = [\"string_time\"]"));
}

}  // namespace

TEST_CASE("string_time: bad integrator-switch and Schur settings exit 2 naming the field, before any work",
          "[app][solver]") {
  TempDir t;
  const std::string c = time_case(t);
  struct Bad {
    std::vector<std::string> set;
    std::string message;
  };
  const std::vector<Bad> bad{
      {{"solver.switch_to=bdf"}, "field 'solver.switch_to' = \"bdf\" is out of range: allowed \"none\" or a method "
                                 "other than solver.method = \"bdf\""},
      {{"solver.switch_to=rk4"}, "field 'solver.switch_to' = \"rk4\" is not a valid choice"},
      {{"solver.method=dopri5", "solver.switch_to=bdf", "solver.switch_bit_speed_fraction=1"},
       "field 'solver.switch_bit_speed_fraction' = 1 is out of range: allowed (0, 1)"},
      {{"solver.method=dopri5", "solver.switch_to=bdf", "solver.switch_bit_speed_fraction=0"},
       "field 'solver.switch_bit_speed_fraction' = 0 is out of range: allowed (0, 1)"},
      {{"solver.method=adams", "solver.max_order=8", "solver.switch_to=bdf"},
       "field 'solver.max_order' = 8 is out of range: allowed 0..5 for switch_to = bdf"},
      {{"solver.linear_solver=schur", "string.mass=consistent"},
       "field 'solver.linear_solver' = \"schur\" is out of range: allowed auto or dense for this model"},
  };
  for (const Bad& b : bad) {
    for (const char* cmd : {"check", "run"}) {
      std::vector<std::string> args{cmd, c, "--quiet", "--out", (t.path / "o").string()};
      for (const std::string& s : b.set) {
        args.push_back("--set");
        args.push_back(s);
      }
      const Result r = exe(args);
      INFO(cmd << " " << b.set.front() << ": " << r.err);
      CHECK(r.code == 2);
      CHECK_THAT(r.err, Contains(b.message));
      CHECK_FALSE(fs::exists(t.path / "o"));
    }
  }
}

TEST_CASE("string_time: a dopri5 -> bdf switch runs and reports when it switched", "[app][solver]") {
  // A 1 rad/s kick: the bit speed first falls to half the set speed after ~1 s of growth.
  TempDir t;
  const std::string c = time_case(t);
  const fs::path o = t.path / "o";
  const Result r = exe({"run", c, "--quiet", "--out", o.string(), "--set", "solver.method=dopri5", "--set",
                        "solver.switch_to=bdf", "--set", "solver.switch_bit_speed_fraction=0.5", "--set",
                        "time.perturbation_rad_s=1", "--set", "time.duration_s=1.5"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = nlohmann::json::parse(slurp(o / "summary.json"))["string_time"];
  const double ts = s["switch_time_s"];
  CHECK(ts > 0.5);
  CHECK(ts < 1.5);
  const std::string method = s["method"];
  CHECK_THAT(method, Contains("odeint runge_kutta_dopri5 (dense output), then CVODE BDF, band Newton on the velocities"));
  const std::vector<double> h5 = drillsim::test::h5_doubles(o / "c.h5", "/string_time/solver/switch_time_s");
  REQUIRE(h5.size() == 1);
  CHECK(h5[0] == Approx(ts));
}
