// Long strings on the sparse path through the command line (docs/STRING_NUMERICS.md, large
// strings): the 2 km HFTO string of cases/hfto_quick.toml meshed with 1 m elements throughout
// (2001 nodes, 4002 states, above the dense limit) runs string_modes, string_stability and
// string_time; its first mode agrees with the coarse dense mesh, the time run grows at the
// predicted Re(lambda), and its memory estimate is the sparse one.
#include "../support/cli_harness.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <regex>
#include <string>

using Catch::Matchers::Contains;
namespace fs = std::filesystem;
using drillsim::test::exe;
using drillsim::test::Result;
using drillsim::test::slurp;
using drillsim::test::TempDir;

namespace {
const fs::path kCases = fs::path(DRILLSIM_SOURCE_DIR) / "cases";
nlohmann::json summary(const fs::path& run) { return nlohmann::json::parse(slurp(run / "summary.json")); }
std::string fine_hfto(const TempDir& t) {
  std::string text = slurp(kCases / "hfto_quick.toml");
  text = std::regex_replace(text, std::regex("max_element_m = [0-9.]+"), "max_element_m = 1.0");
  return t.file("fine.toml", text);
}
}  // namespace

TEST_CASE("a 2 km string with 1 m elements runs modes, stability and a time run on the sparse path",
          "[app][large]") {
  TempDir t;
  const std::string fine = fine_hfto(t);
  const fs::path o = t.path / "o", oc = t.path / "oc";
  // 120 exactly damped modes (to ~75 Hz) hold the 62 Hz BHA mode (mode 99) at a third of the
  // cost of the default 200.
  const Result r = exe({"run", fine, "--quiet", "--out", o.string(), "--set", "modes.count=200", "--set",
                        "stability.map=false", "--set", "time.duration_s=1.2", "--set", "damping.exact_modes=120"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = summary(o);
  CHECK(s["string_modes"]["nodes"] == 2001.0);
  CHECK(s["string_time"]["dofs"] == 4002.0);
  // The coarse dense mesh (20 m pipe elements) for comparison: the first mode (0.3 Hz, a
  // wavelength of 10 km) is converged on both meshes to the lumped-mass error (ωh/c)²/24 < 1e-4.
  REQUIRE(exe({"run", (kCases / "hfto_quick.toml").string(), "--quiet", "--out", oc.string(), "--set",
               "stability.map=false", "--set", "time.duration_s=0.1"}).code == 0);
  const auto sc = summary(oc);
  const double f1 = s["string_modes"]["torsion_first_Hz"], f1c = sc["string_modes"]["torsion_first_Hz"];
  CHECK(f1 == Approx(f1c).epsilon(1e-4));
  // The BHA mode is unstable on the fine mesh too, and the sparse time run grows at the sparse
  // stability's prediction (the fit of the honesty tests, 2 %).
  const auto st = s["string_time"];
  const double pred = st["growth_rate_predicted_1_s"], fit = st["growth_rate_fit_1_s"];
  INFO("fine mesh: Re lambda " << pred << " 1/s, fitted " << fit << "; coarse "
                               << sc["string_stability"]["point"]["max_growth_rate_1_s"]);
  CHECK(pred > 1.0);
  CHECK(s["string_stability"]["point"]["max_growth_rate_1_s"] == Approx(pred).epsilon(1e-9));
  CHECK(fit == Approx(pred).epsilon(0.02));
  CHECK_THAT(std::string(st["method"]), Contains("band"));
}

TEST_CASE("the memory estimate of a 10 km string follows the matrix path", "[app][large]") {
  TempDir t;
  const std::string big = t.file("big.toml", "scene = \"string_stability\"\n[[string.section]]\nlength_m = 10000\n"
                                             "max_element_m = 1.0\n[stability]\nmap = false\n");
  // Sparse (auto above 2000 DOFs): ~0.45 GB, under the default limit; refused below it.
  CHECK(exe({"check", big}).code == 0);
  Result r = exe({"check", big, "--max-memory", "0.1"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("string_stability needs an estimated") && Contains("sparse string matrices") &&
                        Contains("N = 10001 nodes") && Contains("200 exactly damped modes"));
  // More exactly damped modes cost memory in proportion.
  r = exe({"check", big, "--set", "damping.exact_modes=5000"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("5000 exactly damped modes"));
  // Consistent mass has no sparse path: refused by name.
  const std::string mid = t.file("mid.toml", "scene = \"string_stability\"\n[[string.section]]\nlength_m = 3000\n"
                                             "max_element_m = 1.0\n[stability]\nmap = false\n");
  r = exe({"check", mid, "--set", "string.mass=consistent", "--set", "string.matrices=sparse"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("string.matrices") && Contains("lumped"));
}
