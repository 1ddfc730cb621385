// The steady-state cutting domain: particle removal leaves the rest of the system untouched
// (bitwise, for particles that touch nothing), bonds across a join are drawn from the bulk's
// strength distributions, the conveyor keeps the grain count bounded with an exact mass
// balance, and the stationarity diagnostics recover known drifts and correlation lengths.
#include "drillsim/dem/dem.hpp"
#include "steady_fixtures.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <functional>
#include <string>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

using namespace drillsim::dem;
using drillsim::dem::test::conveyor_params;
using drillsim::dem::test::quick_rock;

namespace {
// A bonded 6 × 4 mm block (≈ 80 grains) relaxed at 1 MPa, with a given rolling model.
Specimen small_block(std::uint64_t seed, const ContactModel& m, double w = 6e-3, double h = 4e-3) {
  SpecimenParams sp;
  sp.width_m = w;
  sp.height_m = h;
  sp.seed = seed;
  sp.confining_pressure_Pa = 1e6;
  return generate_specimen(sp, m).specimen;
}

// Run `steps` steps of a block that is squeezed by a moving wall (so that forces, bonds and
// contacts all change); `far` extra free disks sit 1 m away, first or last in the index order,
// and are removed before step `remove_at` (never when remove_at < 0).
Simulation squeezed(const Specimen& s, const ContactModel& m, std::size_t far, bool far_first, long remove_at,
                    std::size_t steps) {
  SimulationParams sp{m};
  sp.seed = 3;
  sp.time_step_s = 2e-9;
  Simulation sim(sp);
  auto add_far = [&] {
    for (std::size_t k = 0; k < far; ++k) sim.add_particle(1.0 + 1e-3 * static_cast<double>(k), 1.0, 3e-4, 2630.0);
  };
  if (far_first) add_far();
  sim.add_specimen(s);
  if (!far_first) add_far();
  double ymax = -1e9;
  for (std::size_t i = 0; i < s.size(); ++i) ymax = std::max(ymax, s.y[i] + s.radius[i]);
  const std::size_t top = sim.add_wall(LineWall{0.0, ymax, 0.0, -1.0, 0.0, 0.0, WallLaw{62e9, 2.5, 0.5}});
  sim.add_wall(LineWall{0.0, ymax - 4.2e-3, 0.0, 1.0, 0.0, 0.0, WallLaw{62e9, 2.5, 0.5}});
  sim.set_wall_motion(top, 0.0, -2.0);
  for (std::size_t k = 0; k < steps; ++k) {
    if (remove_at >= 0 && k == static_cast<std::size_t>(remove_at)) {
      std::vector<std::uint8_t> mask(sim.size(), 0);
      for (std::size_t i = 0; i < far; ++i) mask[far_first ? i : s.size() + i] = 1;
      const auto map = sim.remove_particles(mask);
      REQUIRE(sim.size() == s.size());
      REQUIRE(map[far_first ? 0 : s.size()] == Simulation::kRemoved);
    }
    sim.step();
  }
  return sim;
}
}  // namespace

TEST_CASE("removing particles that touch nothing leaves the system bitwise unchanged", "[steady][removal]") {
  for (const bool tergeist : {false, true}) {
    ContactModel m = cutting_rock_model();
    if (!tergeist) m.rolling.model = RollingParams::Model::None;
    const Specimen s = small_block(5, m);
    // The far disks come first, so every survivor is renumbered. Without rolling resistance
    // the reference never had them; with Tergeist rolling (α_f drawn per pair from the particle
    // ids) the reference removes them before its first step, so both runs' survivors carry the
    // same ids while their indices change: an α_f keyed on indices would differ.
    const Simulation a = squeezed(s, m, 7, true, 1500, 4000);
    const Simulation b = tergeist ? squeezed(s, m, 7, true, 0, 4000) : squeezed(s, m, 0, true, -1, 4000);
    INFO("rolling " << (tergeist ? "tergeist" : "none"));
    REQUIRE(a.size() == b.size());
    REQUIRE(a.breaks().size() == b.breaks().size());
    std::size_t moved = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      CHECK(a.particles().x[i] == b.particles().x[i]);
      CHECK(a.particles().y[i] == b.particles().y[i]);
      CHECK(a.particles().theta[i] == b.particles().theta[i]);
      moved += std::abs(b.particles().y[i] - s.y[i]) > 1e-7;
    }
    CHECK(moved > a.size() / 4);  // the squeeze did move the block (the comparison means something)
    CHECK(a.intact_bond_count() == b.intact_bond_count());
    CHECK(a.wall_load(0).fy_N == b.wall_load(0).fy_N);
  }
}

TEST_CASE("removal drops the pairs of removed particles and keeps the rest consistent", "[steady][removal]") {
  ContactModel m = cutting_rock_model();
  const Specimen s = small_block(6, m);
  SimulationParams sp{m};
  Simulation sim(sp);
  sim.add_specimen(s);
  sim.step(200);
  const std::size_t n = sim.size(), nb = sim.bond_count();
  std::vector<std::uint8_t> mask(n, 0);
  for (std::size_t i = 0; i < n; i += 3) mask[i] = 1;  // a third of the block
  const std::vector<BondRecord> before = sim.bonds();
  std::vector<std::uint64_t> id_before(n);
  for (std::size_t i = 0; i < n; ++i) id_before[i] = sim.particle_id(i);
  const auto map = sim.remove_particles(mask);
  std::size_t kept_bonds = 0;
  for (const auto& bd : before) kept_bonds += !mask[bd.i] && !mask[bd.j];
  REQUIRE(sim.bond_count() == kept_bonds);
  REQUIRE(kept_bonds < nb);
  for (std::size_t i = 0; i < n; ++i)
    if (!mask[i]) CHECK(sim.particle_id(map[i]) == id_before[i]);
  for (const auto& bd : sim.bonds()) {
    CHECK(bd.i < sim.size());
    CHECK(bd.j < sim.size());
  }
  sim.step(500);  // still runs
  for (std::size_t i = 0; i < sim.size(); ++i) CHECK(std::isfinite(sim.particles().x[i]));
}

TEST_CASE("removing touching particles without local damping: the survivors' forces and torques are a fresh evaluation's",
          "[steady][removal]") {
  // Without local damping the removal subtracts the dropped pairs' forces and torques from the
  // survivors' sums instead of evaluating them again; the next step must then be the one a fresh
  // evaluation gives (to rounding: the sums are taken in another order).
  for (const bool tergeist : {false, true}) {
    ContactModel m = cutting_rock_model();
    // No damping at all: dashpots depend on the velocity, which a fresh evaluation at the start
    // of a step takes at t, while the stored forces took it at t - h/2.
    m.damping = DampingParams{};
    if (!tergeist) m.rolling.model = RollingParams::Model::None;
    const Specimen s = small_block(5, m);
    auto run = [&](bool refresh) {
      Simulation sim = squeezed(s, m, 0, true, -1, 2000);
      std::vector<std::uint8_t> mask(sim.size(), 0);
      for (std::size_t i = 0; i < sim.size(); i += 5) mask[i] = 1;
      (void)sim.remove_particles(mask);
      if (refresh) sim.set_wall_enabled(0, true);  // no change of state; forces evaluated again
      sim.step();
      return sim;
    };
    const Simulation a = run(false), b = run(true);
    INFO("rolling " << (tergeist ? "tergeist" : "none"));
    REQUIRE(a.size() == b.size());
    double wmax = 0, vmax = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      wmax = std::max(wmax, std::abs(b.particles().omega[i]));
      vmax = std::max(vmax, std::hypot(b.particles().vx[i], b.particles().vy[i]));
    }
    REQUIRE(wmax > 0);
    for (std::size_t i = 0; i < a.size(); ++i) {
      CHECK(std::abs(a.particles().omega[i] - b.particles().omega[i]) <= 1e-9 * wmax);
      CHECK(std::abs(a.particles().vx[i] - b.particles().vx[i]) <= 1e-9 * vmax);
      CHECK(std::abs(a.particles().vy[i] - b.particles().vy[i]) <= 1e-9 * vmax);
    }
  }
}

TEST_CASE("bonds across a join are drawn from the bulk strength distributions", "[steady][join]") {
  // Two blocks side by side; bonds installed across the join only.
  ContactModel m = cutting_rock_model();
  const Specimen left = small_block(11, m, 8e-3, 16e-3), right0 = small_block(12, m, 8e-3, 16e-3);
  SimulationParams sp{m};
  Simulation sim(sp);
  sim.add_specimen(left);
  double xl = -1e9, xr = 1e9, yl = 1e9, yr = 1e9;
  for (std::size_t i = 0; i < left.size(); ++i) {
    xl = std::max(xl, left.x[i] + left.radius[i]);
    yl = std::min(yl, left.y[i] - left.radius[i]);
  }
  for (std::size_t i = 0; i < right0.size(); ++i) {
    xr = std::min(xr, right0.x[i] - right0.radius[i]);
    yr = std::min(yr, right0.y[i] - right0.radius[i]);
  }
  Specimen right = right0;
  for (std::size_t i = 0; i < right.size(); ++i) {
    right.x[i] += xl - xr - 2e-6;  // the two faces just touching
    right.y[i] += yl - yr;
  }
  const std::size_t bulk = sim.bond_count();
  const std::size_t first = sim.add_specimen(right);
  const std::size_t inner = sim.bond_count();
  // Squeeze the join shut as the conveyor's pressure does, then bond across it.
  for (std::size_t i = first; i < sim.size(); ++i) sim.set_external_load(i, -2e3, 0.0, 0.0);
  for (std::size_t i = 0; i < first; ++i) sim.set_external_load(i, 2e3, 0.0, 0.0);
  sim.step(3000);
  // Bulk: intact bonds of the left block crossing its middle line, per metre.
  double xm = 0, ymin = 1e9, ymax = -1e9;
  for (std::size_t i = 0; i < left.size(); ++i) {
    xm += left.x[i] / static_cast<double>(left.size());
    ymin = std::min(ymin, left.y[i] - left.radius[i]);
    ymax = std::max(ymax, left.y[i] + left.radius[i]);
  }
  std::size_t cross = 0;
  for (const auto& bd : left.bonds) cross += bd.intact && ((left.x[bd.i] < xm) != (left.x[bd.j] < xm));
  // The bulk's gap rule alone bonds the free faces far more sparsely than the bulk.
  std::size_t sparse = 0;
  {
    Simulation probe(sp);
    probe.add_specimen(sim.specimen());
    sparse = probe.install_bonds_across(first);
  }
  const std::size_t across = sim.install_bonds_across(first, 0.25, cross);
  INFO("bulk crossings " << cross << ", bulk gap rule " << sparse << ", matched " << across);
  // The target is the bulk's count; two flat faces have fewer pairs within 0.25 R than that,
  // so the rule gives more than the gap rule alone, never more than the bulk.
  CHECK(static_cast<double>(sparse) < 0.8 * static_cast<double>(cross));
  CHECK(across > sparse);
  CHECK(across <= cross);
  REQUIRE(across >= 15);
  REQUIRE(sim.bond_count() == inner + across);
  const auto bonds = sim.bonds();
  std::vector<double> sj, tj, sb;
  for (std::size_t k = 0; k < bonds.size(); ++k) {
    if (k >= inner) {
      CHECK(bonds[k].i < first);
      CHECK(bonds[k].j >= first);
      sj.push_back(bonds[k].sigma_c_Pa);
      tj.push_back(bonds[k].tau_c_Pa);
    } else if (k < bulk) {
      sb.push_back(bonds[k].sigma_c_Pa);
    }
  }
  // Table 1: 125 ± 25 MPa (normal, cut at ±3 sd). Mean within 3 standard errors, sd within the
  // 99 % chi-square band for this count, no value beyond the cut.
  auto mean = [](const std::vector<double>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  };
  auto sd = [&](const std::vector<double>& v) {
    const double mu = mean(v);
    double s = 0;
    for (double x : v) s += (x - mu) * (x - mu);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
  };
  const double n = static_cast<double>(sj.size());
  CHECK(std::abs(mean(sj) - 125e6) < 3.0 * 25e6 / std::sqrt(n));
  CHECK(std::abs(mean(tj) - 125e6) < 3.0 * 25e6 / std::sqrt(n));
  CHECK(sd(sj) > 25e6 * 0.55);
  CHECK(sd(sj) < 25e6 * 1.45);
  for (double v : sj) CHECK(std::abs(v - 125e6) <= 75e6 + 1.0);
  // And the same distribution as the bulk's own bonds: two-sample Kolmogorov–Smirnov at 1 %.
  std::sort(sj.begin(), sj.end());
  std::sort(sb.begin(), sb.end());
  double dmax = 0;
  for (double x : sj) {
    const double fj = static_cast<double>(std::upper_bound(sj.begin(), sj.end(), x) - sj.begin()) / static_cast<double>(sj.size());
    const double fb = static_cast<double>(std::upper_bound(sb.begin(), sb.end(), x) - sb.begin()) / static_cast<double>(sb.size());
    dmax = std::max(dmax, std::abs(fj - fb));
  }
  const double nb_ = static_cast<double>(sb.size());
  const double ne = n * nb_ / (n + nb_);
  CHECK(dmax < 1.63 / std::sqrt(ne));
}

TEST_CASE("drift and correlation length of synthetic force series", "[steady][stationarity]") {
  // AR(1) noise x_k = φ x_{k−1} + e_k: τ_int = (1+φ)/(2(1−φ)), so 2 τ_int Δs is the correlation
  // length; a linear drift of known size is found with the right slope and |z| > 2, no drift
  // gives |z| ≤ 2 in about 95 % of realisations.
  const double phi = 0.8, ds = 1e-5, mean = 500e3, sd_e = 50e3;
  const std::size_t n = 20000;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> e(0.0, sd_e);
  auto series = [&](double slope, std::vector<double>& t, std::vector<double>& x) {
    t.resize(n);
    x.resize(n);
    double a = 0;
    for (std::size_t k = 0; k < n; ++k) {
      a = phi * a + e(rng);
      t[k] = ds * static_cast<double>(k);
      x[k] = mean + slope * t[k] + a;
    }
  };
  std::vector<double> t, x, y;
  int flagged = 0;
  const int reps = 200;
  double corr_sum = 0;
  for (int r = 0; r < reps; ++r) {
    series(0.0, t, x);
    series(0.0, t, y);
    const Stationarity s = assess_stationarity(t, x, y);
    REQUIRE(s.evaluated);
    flagged += !s.stationary;
    corr_sum += s.correlation_length_m;
  }
  // Two independent tests at |z| ≤ 2 each: ≈ 9 % flagged; binomial 99 % band over 200.
  CHECK(flagged >= 5);
  CHECK(flagged <= 32);
  const double tau = (1 + phi) / (2 * (1 - phi));
  CHECK(corr_sum / reps == Approx(2 * tau * ds).epsilon(0.15));
  // A drift of +20 % over the window (the AR(1) noise's SE of the mean is ~2 %).
  const double slope = 0.2 * mean / (ds * static_cast<double>(n));
  series(slope, t, x);
  series(0.0, t, y);
  const Stationarity s = assess_stationarity(t, x, y);
  CHECK_FALSE(s.stationary);
  CHECK(s.ft.z > 5.0);
  CHECK(s.ft.slope_per_m == Approx(slope).epsilon(0.15));
  CHECK(s.ft.relative_change == Approx(0.2).margin(0.03));
  REQUIRE(s.stretch_ft.size() == 4);
  CHECK(s.stretch_ft.back().mean > s.stretch_ft.front().mean);
  CHECK(!s.note.empty());
}

namespace {
std::string field_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ParameterError& e) {
    return e.field();
  }
  return "no ParameterError";
}
}  // namespace

TEST_CASE("conveyor cut: bounded grain count, exact mass balance, cuttings and slabs leave", "[steady][conveyor]") {
  CuttingRun run(quick_rock(), conveyor_params(11e-3));
  run.run();
  const CuttingSummary s = run.summary();
  const DomainStats& d = s.domain;
  CHECK(d.recycled_tiles >= 2);
  CHECK(d.deleted_slabs >= 1);
  CHECK(d.ribbons == 1);
  CHECK(d.ribbon_bonds > 0);  // the tile-to-tile joins inside the ribbon got the ribbon's bonds
  CHECK(d.join_bonds > 0);    // and the block-to-ribbon join its generated ones
  CHECK(d.removed_particles > 0);
  CHECK(d.join_bonds > 0);
  // initial + added = remaining + cuttings + deleted slabs, to rounding.
  const double in = d.mass_start_kg + d.added_mass_kg, out = d.mass_end_kg + d.removed_mass_kg + d.deleted_mass_kg;
  CHECK(std::abs(in - out) <= 1e-12 * in);
  CHECK(d.particles_start + d.added_particles == d.particles_end + d.removed_particles + d.deleted_particles);
  // The travel (11 mm) is longer than the block (10 mm) and the grain count stays near its start.
  CHECK(s.travel_m > 10e-3);
  // Between a tile placed ahead and the next slab deleted behind, the domain holds at most two
  // tiles more than the 10 mm block it started with (one released, one held ahead).
  const double n0 = static_cast<double>(d.particles_start);
  CHECK(static_cast<double>(d.particles_max) <= (10e-3 + 2 * 3e-3) / 10e-3 * 1.05 * n0);
  CHECK(static_cast<double>(d.particles_end) >= 0.7 * n0);
  // The block moved with the cutter: nothing is left far behind it, the right wall is ahead.
  const Particles& q = run.simulation().particles();
  double xmin = 1e9;
  for (std::size_t i = 0; i < q.size(); ++i) xmin = std::min(xmin, q.x[i]);
  CHECK(xmin > run.start_tip_x_m() + 3e-3);
  CHECK(run.series().particles.size() == run.series().size());
  CHECK(s.ft_N_m.mean > 0);
  CHECK(s.fn_N_m.mean > 0);
  CHECK(s.stationarity.evaluated);
  // Every removal event is accounted for.
  std::size_t ev_cut = 0, ev_del = 0;
  for (const auto& e : run.removals()) (e.recycled ? ev_del : ev_cut) += e.particles;
  CHECK(ev_cut == d.removed_particles);
  CHECK(ev_del == d.deleted_particles);
  std::size_t hist = 0;
  for (auto h : d.fragment_histogram) hist += h;
  CHECK(hist == d.removed_clusters);
}

TEST_CASE("conveyor and cuttings zones that do not fit are refused naming the field", "[steady][conveyor]") {
  CuttingParams p = conveyor_params(5e-3);
  p.conveyor.tile_length_m = 1e-3;  // below 4 grain diameters and the generator's minimum
  CHECK(field_of([&] { CuttingRun r(quick_rock(), p); }) == "conveyor.tile_length_m");
  p = conveyor_params(5e-3);
  p.conveyor.behind_m = 1e-3;  // the rock under the cutter would go
  CHECK(field_of([&] { CuttingRun r(quick_rock(), p); }) == "conveyor.behind_m");
  p = conveyor_params(5e-3);
  p.conveyor.ahead_m = 20e-3;  // longer than the block
  CHECK(field_of([&] { CuttingRun r(quick_rock(), p); }) == "conveyor.ahead_m");
  p = conveyor_params(5e-3);
  p.cuttings.height_above_surface_m = -1e-3;
  CHECK(field_of([&] { CuttingRun r(quick_rock(), p); }) == "cuttings.height_above_surface_m");
}

TEST_CASE("join crossings: a weak join shows, a clean one does not", "[steady][stationarity]") {
  // AR(1) forces on a face moving 10 um per sample past joins every 4 mm; near a join
  // (within 1 mm) the forces are lowered by 30 % in one series and not at all in the other.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> e(0.0, 30e3);
  const std::size_t n = 20000;
  std::vector<double> x(n), clean(n), weak(n), joins, none;
  for (double j = 4e-3; j < static_cast<double>(n) * 1e-5; j += 4e-3) joins.push_back(j);
  double a = 0;
  for (std::size_t k = 0; k < n; ++k) {
    a = 0.8 * a + e(rng);
    x[k] = 1e-5 * static_cast<double>(k);
    clean[k] = 500e3 + a;
    bool near = false;
    for (double j : joins) near = near || std::abs(x[k] - j) <= 1e-3;
    weak[k] = clean[k] * (near ? 0.7 : 1.0);
  }
  const JoinCrossing c = join_crossing(x, clean, clean, joins, none, 1e-3);
  const JoinCrossing w = join_crossing(x, weak, weak, joins, none, 1e-3);
  REQUIRE(c.evaluated);
  REQUIRE(w.evaluated);
  CHECK(c.joins == joins.size());
  CHECK(std::abs(c.z_fn) < 3.0);
  CHECK(w.z_fn < -10.0);
  CHECK(w.fn_near.mean / w.fn_away.mean == Approx(0.7).epsilon(0.02));
  // Two crossings are not enough to judge.
  const std::vector<double> two(joins.begin(), joins.begin() + 2);
  CHECK_FALSE(join_crossing(x, weak, weak, two, none, 1e-3).evaluated);
}
