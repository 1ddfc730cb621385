// Checkpoints of a cutting run (state_io.hpp): a run restored from its saved state continues
// bitwise as the original does, through servo intervals, tile placements and slab deletions
// of the conveyor domain; a state that is truncated, damaged or saved by another set-up is
// refused with a StateError, never loaded half.
#include "drillsim/dem/dem.hpp"
#include "drillsim/dem/state_io.hpp"
#include "steady_fixtures.hpp"

#include <catch2/catch.hpp>

#include <cstring>
#include <sstream>
#include <string>

using namespace drillsim::dem;

namespace {
const Specimen& rock() { return test::quick_rock(); }
CuttingParams conveyor() { return test::conveyor_params(1.0); }

std::string saved(const CuttingRun& r) {
  std::ostringstream os;
  r.save_state(os);
  return os.str();
}

// Force-controlled coupling intervals at a changing speed (the servo retunes), as the co-simulation drives them.
void intervals(CuttingRun& r, int n, double v0) {
  for (int k = 0; k < n; ++k) {
    IntervalCommand c;
    c.duration_s = 2e-5;
    c.speed_m_s = v0 * (1.0 + 0.1 * ((k % 3) - 1));
    c.control = AxialControl::ConstantForce;
    c.target_force_N_m = 4e5;
    (void)r.advance_interval(c);
  }
}

bool same(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}
}  // namespace

TEST_CASE("a restored cutting run continues bitwise through tiles and slabs", "[state][conveyor]") {
  const CuttingParams p = conveyor();
  CuttingRun a(rock(), p);
  a.advance_distance(4e-3);
  intervals(a, 10, 3.0);
  const std::string blob = saved(a);
  std::istringstream is(blob);
  CuttingRun b = CuttingRun::restore(p, is);
  // Everything read back: the restored run saves the same bytes.
  CHECK(saved(b) == blob);
  const std::size_t tiles0 = a.domain().recycled_tiles, slabs0 = a.domain().deleted_slabs;
  // On to 10 mm of travel: past the next tile placement and the first slab deletion.
  for (CuttingRun* r : {&a, &b}) {
    intervals(*r, 20, 3.0);
    r->advance_distance(4.5e-3);
  }
  INFO("tiles " << tiles0 << " -> " << a.domain().recycled_tiles << ", slabs " << slabs0 << " -> " << a.domain().deleted_slabs);
  CHECK(a.domain().recycled_tiles > tiles0);
  CHECK(a.domain().deleted_slabs > slabs0);
  CHECK(a.simulation().counters().steps == b.simulation().counters().steps);
  REQUIRE(a.simulation().size() == b.simulation().size());
  CHECK(same(a.simulation().particles().x, b.simulation().particles().x));
  CHECK(same(a.simulation().particles().omega, b.simulation().particles().omega));
  CHECK(same(a.series().ft_N_m, b.series().ft_N_m));
  CHECK(same(a.series().fn_N_m, b.series().fn_N_m));
  CHECK(a.last_ft_N_m() == b.last_ft_N_m());
  CHECK(a.servo().integral() == b.servo().integral());
  CHECK(a.simulation().energy().dissipated() == b.simulation().energy().dissipated());
  CHECK(saved(a) == saved(b));
}

TEST_CASE("a damaged or foreign cutting-run state is refused", "[state][errors]") {
  const CuttingParams p = conveyor();
  CuttingRun a(rock(), p);
  a.advance_distance(0.3e-3);
  const std::string blob = saved(a);
  auto refused = [&](const std::string& b, const CuttingParams& q) -> std::string {
    std::istringstream is(b);
    try {
      (void)CuttingRun::restore(q, is);
    } catch (const StateError& e) {
      return e.what();
    }
    return "loaded";
  };
  CHECK_THAT(refused(blob.substr(0, blob.size() / 2), p), Catch::Matchers::Contains("truncated") ||
                                                               Catch::Matchers::Contains("runs past its end"));
  CHECK_THAT(refused(blob.substr(0, blob.size() - 3), p), Catch::Matchers::Contains("truncated") ||
                                                              Catch::Matchers::Contains("runs past its end"));
  std::string bad = blob;
  bad[8] ^= 0x5A;  // inside the first tag
  CHECK_THAT(refused(bad, p), Catch::Matchers::Contains("expected section"));
  CuttingParams q = p;
  q.sim.seed = p.sim.seed + 1;
  CHECK_THAT(refused(blob, q), Catch::Matchers::Contains("engine seed"));
  q = p;
  q.conveyor.tile.seed = 43;
  CHECK_THAT(refused(blob, q), Catch::Matchers::Contains("tile seed"));
}
