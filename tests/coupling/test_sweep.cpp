// Sweep machinery with the analytic point runner: seeds, threaded = serial, stop after k points
// and resume = one run, runner failures, assembly errors.
#include "coupling_fixtures.hpp"

#include <catch2/catch.hpp>

#include <atomic>
#include <set>

using namespace drillsim;
using namespace drillsim::coupling;
using Catch::Matchers::Contains;

namespace {
SweepAxes axes() {
  SweepAxes a;
  a.speed_m_s = {0.1, 0.4, 0.9, 1.6, 2.5};
  a.doc_m = {0.25e-3, 0.5e-3, 1e-3, 2e-3};
  a.wear_m = {0.0, 0.5e-3, 1e-3};
  a.seed = 42;
  return a;
}
SyntheticRateLaw noisy() {
  SyntheticRateParams p;
  p.noise_rel = 0.03;
  p.form = RateForm::Saturating;
  return SyntheticRateLaw(p);
}
std::map<std::size_t, PointResult> collect(const std::vector<SweepPoint>& todo,
                                           const std::vector<std::optional<PointResult>>& r,
                                           std::map<std::size_t, PointResult> into = {}) {
  for (std::size_t k = 0; k < todo.size(); ++k)
    if (r[k]) into[todo[k].index] = *r[k];
  return into;
}
void same_map(const ForceMapData& a, const ForceMapData& b) {
  // Bitwise: a point's numbers depend only on its seed.
  CHECK(a.ft_N_m == b.ft_N_m);
  CHECK(a.fn_N_m == b.fn_N_m);
  CHECK(a.ft_se_N_m == b.ft_se_N_m);
  CHECK(a.fn_se_N_m == b.fn_se_N_m);
}
}  // namespace

TEST_CASE("sweep points: index order, per-point seeds unique and independent of the schedule", "[coupling][sweep]") {
  const auto pts = sweep_points(axes());
  REQUIRE(pts.size() == 60);
  std::set<std::uint64_t> seeds;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    CHECK(pts[k].index == k);
    seeds.insert(pts[k].seed);
  }
  CHECK(seeds.size() == pts.size());
  CHECK(pts[17].seed == point_seed(42, 17));
  SweepAxes bad = axes();
  bad.doc_m = {1e-3, 1e-3};
  CHECK_THROWS_WITH(sweep_points(bad), Contains("'doc_m' is not strictly increasing"));
}

TEST_CASE("threaded sweep gives the same map as the serial one", "[coupling][sweep]") {
  const SyntheticRateLaw law = noisy();
  const auto pts = sweep_points(axes());
  std::vector<std::optional<PointResult>> r1, r2, r4;
  SweepRunOptions o;
  o.threads = 1;
  CHECK(run_points(pts, law.runner(), o, r1).ran == pts.size());
  o.threads = 2;
  const SweepRunStats s2 = run_points(pts, law.runner(), o, r2);
  CHECK(s2.threads == 2);
  o.threads = 4;
  run_points(pts, law.runner(), o, r4);
  const ForceMapData m1 = assemble_map(axes(), collect(pts, r1), {}), m2 = assemble_map(axes(), collect(pts, r2), {}),
                     m4 = assemble_map(axes(), collect(pts, r4), {});
  same_map(m1, m2);
  same_map(m1, m4);
  CHECK(m1.ft_se_N_m[5] > 0);  // the noise is there
}

TEST_CASE("a sweep stopped after k points resumes and gives the same map", "[coupling][sweep]") {
  const SyntheticRateLaw law = noisy();
  const auto pts = sweep_points(axes());
  std::vector<std::optional<PointResult>> full;
  run_points(pts, law.runner(), {}, full);
  const ForceMapData ref = assemble_map(axes(), collect(pts, full), {});
  for (std::size_t k : {std::size_t{1}, std::size_t{23}, std::size_t{59}}) {
    // First run: "killed" after k points (on_done records them as the results file would).
    std::map<std::size_t, PointResult> file;
    SweepRunOptions o;
    o.threads = 2;
    o.max_points = k;
    o.on_done = [&](const SweepPoint& p, const PointResult& r) { file[p.index] = r; };
    std::vector<std::optional<PointResult>> part;
    const SweepRunStats s = run_points(pts, law.runner(), o, part);
    CHECK(s.ran == k);
    CHECK(s.stopped);
    CHECK(file.size() == k);
    CHECK_THROWS_WITH(assemble_map(axes(), file, {}), Contains("has no result"));
    // Restart: skip what the file has.
    std::vector<SweepPoint> todo;
    for (const auto& p : pts)
      if (!file.count(p.index)) todo.push_back(p);
    std::vector<std::optional<PointResult>> rest;
    SweepRunOptions o2;
    o2.threads = 2;
    std::atomic<std::size_t> calls{0};
    const auto counting = [&](const SweepPoint& p) { ++calls; return law.run(p); };
    run_points(todo, counting, o2, rest);
    CHECK(calls == pts.size() - k);  // done points are not run again
    same_map(ref, assemble_map(axes(), collect(todo, rest, file), {}));
  }
}

TEST_CASE("a failing point stops the sweep and its error reaches the caller", "[coupling][sweep]") {
  const auto pts = sweep_points(axes());
  std::atomic<int> reported{0};
  SweepRunOptions o;
  o.threads = 2;
  o.on_done = [&](const SweepPoint&, const PointResult&) { ++reported; };
  std::vector<std::optional<PointResult>> r;
  const PointRunner bad = [](const SweepPoint& p) -> PointResult {
    if (p.index == 7) throw std::runtime_error("DEM point 7 diverged");
    return {};
  };
  CHECK_THROWS_WITH(run_points(pts, bad, o, r), Contains("DEM point 7 diverged"));
  CHECK(reported < static_cast<int>(pts.size()));
  // keep_going = false: nothing new is scheduled.
  SweepRunOptions stop;
  stop.keep_going = [](std::size_t done) { return done < 3; };
  const SweepRunStats s = run_points(pts, noisy().runner(), stop, r);
  CHECK(s.ran == 3);
  CHECK(s.stopped);
}
