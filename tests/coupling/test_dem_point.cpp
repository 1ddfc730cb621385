// The DEM force-map point (coupling/dem_point.hpp) on a small specimen (the ≈200-particle
// block of test_cutting_run.cpp, a fast cutter): the point's cut is the base cut at the point's
// constant depth and speed, a worn point cuts with the dull cutter of the base's dimensions,
// the forces are the cut's steady-window means and its work the particle-steps of a
// constant-grain-count block; no motion or a refused cut gives NaN forces with a note; the
// runner builds its specimen once for every point.
#include "drillsim/coupling/dem_point.hpp"
#include "drillsim/dem/dem.hpp"

#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>

using namespace drillsim;

namespace {
const dem::Specimen& small_rock() {
  static const dem::Specimen s = [] {
    dem::SpecimenParams sp;
    sp.width_m = 14e-3;
    sp.height_m = 5e-3;
    sp.seed = 42;
    sp.confining_pressure_Pa = 20.68e6;
    return dem::generate_specimen(sp, dem::cutting_rock_model()).specimen;
  }();
  return s;
}

dem::CuttingParams base_cut() {
  dem::CuttingParams p;
  p.control = dem::AxialControl::ConstantForce;  // the point's cut is at constant depth
  p.target_force_N_m = 1e5;
  p.depth_of_cut_m = 0.5e-3;
  p.speed = dem::CuttingSpeed::direct(1.0);
  p.cut_length_m = 2.5e-3;
  p.sample_every = 50;
  p.steady.skip_distance_m = 0.5e-3;
  p.conveyor.enabled = false;
  p.cuttings.enabled = false;
  return p;
}
}  // namespace

TEST_CASE("DEM point: the point's cut is the base cut at its depth, speed, wear and seed", "[dem_point]") {
  const dem::CuttingParams base = base_cut();
  coupling::SweepPoint pt;
  pt.speed_m_s = 3.0;
  pt.doc_m = 1.3e-3;
  dem::CuttingParams p = coupling::dem_point_params(base, pt);
  CHECK(p.control == dem::AxialControl::ConstantDepth);
  CHECK(p.speed.value() == 3.0);
  CHECK(p.depth_of_cut_m == 1.3e-3);
  CHECK(p.allow_shallow_cut);
  CHECK(p.cutter.wear_flat_m == base.cutter.wear_flat_m);
  CHECK(p.sim.seed == base.sim.seed);
  pt.wear_m = 0.4e-3;
  pt.seed = 99;
  p = coupling::dem_point_params(base, pt);
  CHECK(p.cutter.wear_flat_m == 0.4e-3);
  CHECK(p.cutter.chamfer_size_m == 0.0);
  CHECK(p.cutter.diameter_m == base.cutter.diameter_m);
  CHECK(p.cutter.back_rake_deg == base.cutter.back_rake_deg);
  CHECK(p.sim.seed == 99u);
  CHECK(p.conveyor.tile.seed == 99u);
}

TEST_CASE("DEM point: steady-window forces of the cut, NaN with a note when not run", "[dem_point]") {
  const dem::CuttingParams base = base_cut();
  coupling::SweepPoint pt;
  pt.speed_m_s = 3.0;
  pt.doc_m = 1.3e-3;
  const coupling::PointResult r = coupling::run_dem_point(small_rock(), base, pt);
  INFO(r.note);
  // The same cut run directly gives the same numbers (the engine is deterministic).
  dem::CuttingRun direct(small_rock(), coupling::dem_point_params(base, pt));
  direct.run();
  const dem::CuttingSummary s = direct.summary();
  REQUIRE(s.window.usable);
  CHECK(r.ft_N_m == s.ft_N_m.mean);
  CHECK(r.fn_N_m == s.fn_N_m.mean);
  CHECK(r.ft_se_N_m == s.ft_N_m.se);
  CHECK(r.fn_se_N_m == s.fn_N_m.se);
  CHECK(r.ft_fn_corr == s.ft_fn_error_corr);
  // Cutting resists the motion and pushes the cutter up, with finite errors below the means.
  CHECK(r.ft_N_m > 0.0);
  CHECK(r.fn_N_m > 0.0);
  CHECK(r.ft_se_N_m > 0.0);
  CHECK(r.ft_se_N_m < r.ft_N_m);
  CHECK(std::abs(r.ft_fn_corr) <= 1.0);
  // A finite block keeps its grains: work = steps x particles.
  CHECK(r.work == static_cast<double>(s.cost.steps * small_rock().size()));

  pt.speed_m_s = 0.0;
  const coupling::PointResult still = coupling::run_dem_point(small_rock(), base, pt);
  CHECK(std::isnan(still.ft_N_m));
  CHECK(std::isnan(still.fn_se_N_m));
  CHECK(still.note == "not run: cutting speed must be > 0");
  pt.speed_m_s = 3.0;
  pt.doc_m = 4e-3;  // deeper than half the 5 mm block: the library refuses it
  const coupling::PointResult deep = coupling::run_dem_point(small_rock(), base, pt);
  CHECK(std::isnan(deep.ft_N_m));
  CHECK(deep.note.rfind("refused: ", 0) == 0);
}

TEST_CASE("DEM point runner: one specimen for every point", "[dem_point]") {
  std::atomic<int> made{0};
  const coupling::PointRunner run = coupling::dem_point_runner(base_cut(), [&] {
    ++made;
    return small_rock();
  });
  coupling::SweepPoint pt;
  pt.speed_m_s = 0.0;  // not run: cheap, and the specimen is still made once
  (void)run(pt);
  (void)run(pt);
  CHECK(made == 1);
}
