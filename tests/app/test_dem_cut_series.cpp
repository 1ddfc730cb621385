// dem_cut_series through the CLI on cases/dem_cut_series_quick.toml: every point runs, the
// points table and per-point groups exist, each group's trend is the weighted least-squares
// line through its points (recomputed here from the table), strategy C raises the bond strength
// only at the speeds it should, results do not depend on the worker count, and bad
// [cut_series] input exits 2 naming the field.
#include "drillsim/h5/h5.hpp"
#include "../support/cli_harness.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
namespace h5 = drillsim::h5;

namespace {

const fs::path kQuick = fs::path(DRILLSIM_SOURCE_DIR) / "cases" / "dem_cut_series_quick.toml";

drillsim::test::Result run_quick(const fs::path& dir, const std::string& name, const std::vector<std::string>& sets = {},
                                 int threads = 2) {
  std::vector<std::string> a{"run",   kQuick.string(), "--quiet", "--out", (dir / name).string(), "--threads",
                             std::to_string(threads), "--set", "specimen.cache_dir=" + (dir / "cache").string()};
  for (const auto& s : sets) a.insert(a.end(), {"--set", s});
  return drillsim::test::exe(a);
}

struct Table {
  std::vector<double> m;
  std::size_t cols = 0;
  double at(std::size_t r, std::size_t c) const { return m[r * cols + c]; }
};

Table points(const fs::path& h5file, const std::string& name = "points") {
  h5::Handle f = h5::open_file(h5file.string(), h5::Mode::Read);
  const auto dims = h5::shape(f.get(), "/dem_cut_series/" + name);
  REQUIRE(dims.size() == 2u);
  return {h5::read_f64(f.get(), "/dem_cut_series/" + name), dims[1]};
}

}  // namespace

TEST_CASE("dem_cut_series quick: all points run, trends are the weighted fits of the points", "[app][dem_cut]") {
  drillsim::test::TempDir t;
  const auto r = run_quick(t.path, "run");
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = nlohmann::json::parse(drillsim::test::slurp(t.path / "run" / "summary.json"));
  REQUIRE(s["status"] == "complete");
  const auto& u = s["dem_cut_series"];
  CHECK(u["points"] == 4.0);
  CHECK(u["points_done"] == 4.0);
  CHECK(u["groups_count"] == 2.0);
  const Table p = points(t.path / "run" / "dem_cut_series_quick.h5");
  REQUIRE(p.m.size() == 4 * p.cols);
  // columns: group rpm replicate speed target depth depth_se ft ft_se fn fn_se ...
  constexpr std::size_t kGroup = 0, kRpm = 1, kRep = 2, kSpeed = 3, kFn = 9, kFnSe = 10, kWall = 24;  // wall_s: not reproducible
  for (std::size_t k = 0; k < 4; ++k) {
    CHECK(p.at(k, kGroup) == static_cast<double>(k / 2));
    CHECK(p.at(k, kRep) == 0.0);
    CHECK(p.at(k, kRpm) == (k % 2 == 0 ? 180.0 : 360.0));
    CHECK(p.at(k, kSpeed) == Approx(2 * M_PI * 0.1 * p.at(k, kRpm) / 60).epsilon(1e-12));
    CHECK(p.at(k, kFn) > 0);
    CHECK(p.at(k, kFnSe) > 0);
  }
  // With two points the weighted line passes through both: slope = ΔFn/Δrpm exactly, its
  // standard error sqrt(s1² + s2²)/Δrpm.
  for (std::size_t g = 0; g < 2; ++g) {
    const auto& tr = u["groups"][std::to_string(g)]["fn_N_m"];
    const double a = p.at(2 * g, kFn), b = p.at(2 * g + 1, kFn);
    const double sa = p.at(2 * g, kFnSe), sb = p.at(2 * g + 1, kFnSe);
    CHECK(static_cast<double>(tr["slope_per_rpm"]) == Approx((b - a) / 180.0).epsilon(1e-9));
    CHECK(static_cast<double>(tr["slope_se_per_rpm"]) == Approx(std::hypot(sa, sb) / 180.0).epsilon(1e-9));
    CHECK(static_cast<double>(tr["rel_change"]) == Approx((b - a) / a).epsilon(1e-9));
  }
  CHECK(u["groups"]["0"]["rate_model"] == "none");
  CHECK(u["groups"]["1"]["rate_model"] == "C");
  // Strategy C with v_ref = 270 rpm: below it the bonds are weaker, above stronger, so Fn
  // differs from the rate-independent cut at the same rpm (same specimen, same path).
  CHECK(p.at(2, kFn) != p.at(0, kFn));
  CHECK(p.at(3, kFn) != p.at(1, kFn));
  CHECK(fs::exists(t.path / "run" / "dem_cut_series_quick.h5"));

  SECTION("one worker gives the same table as two") {
    const auto r1 = run_quick(t.path, "run1", {}, 1);  // the four cuts one after the other
    INFO(r1.err);
    REQUIRE(r1.code == 0);
    const Table q = points(t.path / "run1" / "dem_cut_series_quick.h5");
    REQUIRE(q.m.size() == p.m.size());
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t c = 0; c < p.cols; ++c)
        if (c != kWall) CHECK(q.at(k, c) == p.at(k, c));
  }
}

TEST_CASE("dem_cut_series replicates: one specimen per seed, the cell mean and its spread error", "[app][dem_cut]") {
  drillsim::test::TempDir t;
  const auto r = run_quick(t.path, "rep", {"cut_series.replicates=2", "cut_series.rate_models=none", "cut_series.rpm=[360]"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const fs::path h5 = t.path / "rep" / "dem_cut_series_quick.h5";
  const Table p = points(h5), m = points(h5, "means");
  REQUIRE(p.m.size() == 2 * p.cols);
  REQUIRE(m.m.size() == m.cols);
  constexpr std::size_t kRep = 2, kFn = 9, kFnSe = 10;
  CHECK(p.at(0, kRep) == 0.0);
  CHECK(p.at(1, kRep) == 1.0);
  const double a = p.at(0, kFn), b = p.at(1, kFn);
  CHECK(a != b);  // different specimens
  // means columns: group rpm n fn fn_se ... fn_spread_se (11)
  CHECK(m.at(0, 2) == 2.0);
  CHECK(m.at(0, 3) == Approx(0.5 * (a + b)).epsilon(1e-12));
  const double spread = std::abs(a - b) / 2.0;  // s/sqrt(2) with s = |a - b|/sqrt(2)
  CHECK(m.at(0, 11) == Approx(spread).epsilon(1e-9));
  CHECK(m.at(0, 4) == Approx(std::max(spread, std::hypot(p.at(0, kFnSe), p.at(1, kFnSe)) / 2.0)).epsilon(1e-9));
}

TEST_CASE("dem_cut_series: bad input names the field and exits 2", "[app][dem_cut]") {
  drillsim::test::TempDir t;
  auto r = run_quick(t.path, "bad1", {"cut_series.rate_models=none,X"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("cut_series.rate_models") && Contains("'X'"));
  r = run_quick(t.path, "bad2", {"cut_series.variants=sharp,sharp"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("cut_series.variants") && Contains("repeats"));
  r = run_quick(t.path, "bad3", {"cut.speed_m_s=1.0"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("cut.speed_m_s"));
  r = run_quick(t.path, "bad4", {"cut_series.rpm=[30, -5]"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("cut_series.rpm"));
}
