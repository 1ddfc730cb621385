// The regenerative depth of cut through the command line: the delay cells chosen by the
// resolution rule, and a fixed count that under-resolves the delay warned about and marked.
#include "../support/cli_harness.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

using Catch::Matchers::Contains;
namespace fs = std::filesystem;
using drillsim::test::exe;
using drillsim::test::Result;
using drillsim::test::slurp;
using drillsim::test::TempDir;

namespace {
const std::string kCase = (fs::path(DRILLSIM_SOURCE_DIR) / "cases" / "regenerative_quick.toml").string();
}

TEST_CASE("regenerative case: the rule chooses the delay cells, the run is resolved", "[app][regenerative]") {
  TempDir tmp;
  const Result r = exe({"run", kCase, "--out", tmp / "o", "--set", "time.duration_s=0.5"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err, !Contains("warning"));
  const nlohmann::json j = nlohmann::json::parse(slurp(fs::path(tmp / "o") / "summary.json"));
  for (const char* scene : {"string_stability", "string_time"}) {
    const auto& d = j[scene]["delay_resolution"];
    INFO(scene << ": " << d.dump());
    CHECK(d["under_resolved"] == false);
    CHECK(d["cells"] == d["cells_needed"]);
    CHECK(d["cells_per_wavelength"].get<double>() >= 40.0);
  }
}

TEST_CASE("regenerative case: a fixed cell count that under-resolves the delay warns and marks the run",
          "[app][regenerative]") {
  // 100 cells at 5 rpm: the 2.4 s delay spans 236 periods of the fastest reported mode (98 Hz).
  TempDir tmp;
  const Result r = exe({"run", kCase, "--out", tmp / "o", "--set", "top_drive.rpm=5", "--set",
                        "depth_of_cut.cells=100", "--set", "axial.top_velocity_m_s=1.25e-4", "--set",
                        "time.duration_s=0.2"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err, Contains("drillsim: warning: string_stability: depth_of_cut.cells = 100"));
  CHECK_THAT(r.err, Contains("drillsim: warning: string_time: depth_of_cut.cells = 100"));
  CHECK_THAT(r.err, Contains("under-resolved"));
  const nlohmann::json j = nlohmann::json::parse(slurp(fs::path(tmp / "o") / "summary.json"));
  for (const char* scene : {"string_stability", "string_time"}) {
    INFO(scene);
    CHECK(j[scene]["delay_resolution"]["under_resolved"] == true);
    CHECK(j[scene]["delay_resolution"]["cells"] == 100.0);
    CHECK_THAT(j[scene]["warnings"].get<std::string>(), Contains("under-resolved"));
  }
}

TEST_CASE("regenerative case: 1-3 delay cells are bad input naming the field", "[app][regenerative]") {
  const Result r = exe({"check", kCase, "--set", "depth_of_cut.cells=3"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("field 'depth_of_cut.cells' = 3 is out of range: allowed 0 (the resolution rule) or >= 4"));
}
