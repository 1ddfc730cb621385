// Engine-level behaviour: mesh walls (segment and vertex contacts, loads, prescribed motion),
// bitwise identical results for 1 and 2 threads, and clear errors on bad input.
#include "drillsim/dem/dem.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <numbers>
#include <string>

using namespace drillsim::dem;

namespace {
constexpr double kR = 300e-6, kRho = 2630.0;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "no ParameterError";
}
}  // namespace

TEST_CASE("mesh wall: vertex normal at a convex corner, two segment contacts in a concave one", "[walls]") {
  SimulationParams sp;
  SECTION("convex corner") {
    Simulation sim(sp);
    MeshWall m;  // a wedge pointing up, apex at the origin
    m.x_m = {-1e-3, 0.0, 1e-3};
    m.y_m = {-1e-3, 0.0, -1e-3};
    const std::size_t w = sim.add_wall(m);
    const double a = 0.3;  // direction of the disk from the apex, between the two face normals
    const double d = kR - 1e-7;
    sim.add_particle(d * std::cos(std::numbers::pi / 2 - a), d * std::sin(std::numbers::pi / 2 - a), kR, kRho, kFixed);
    sim.step();
    const auto& p = sim.particles();
    const double f = std::hypot(p.fx[0], p.fy[0]);
    CHECK(f == Approx(62e9 * 1e-7).epsilon(1e-9));          // kₙδ with the wall's E
    CHECK(p.fx[0] / f == Approx(std::sin(a)).epsilon(1e-9));  // along the vertex normal
    CHECK(p.fy[0] / f == Approx(std::cos(a)).epsilon(1e-9));
    const WallLoad l = sim.wall_load(w);
    CHECK(l.contacts == 1u);
    CHECK(l.fx_N == Approx(-p.fx[0]));
    CHECK(l.fy_N == Approx(-p.fy[0]));
  }
  SECTION("concave corner") {
    Simulation sim(sp);
    MeshWall m;  // a V, vertex at the origin, faces at ±45°
    m.x_m = {-1e-3, 0.0, 1e-3};
    m.y_m = {1e-3, 0.0, 1e-3};
    const std::size_t w = sim.add_wall(m);
    const double d = kR * std::sqrt(2.0) - 1e-7 * std::sqrt(2.0);  // overlap 1e-7 with both faces
    sim.add_particle(0, d, kR, kRho, kFixed);
    sim.step();
    CHECK(sim.wall_load(w).contacts == 2u);
    CHECK(sim.particles().fx[0] == Approx(0.0).margin(1e-9));
    CHECK(sim.particles().fy[0] == Approx(2 * 62e9 * 1e-7 / std::sqrt(2.0)).epsilon(1e-6));
  }
  SECTION("prescribed translation and rotation move the vertices; moment about the pivot") {
    Simulation sim(sp);
    MeshWall m;
    m.x_m = {0.0, 1e-3};
    m.y_m = {0.0, 0.0};
    m.pivot_x_m = 0.0;
    m.pivot_y_m = 0.0;
    m.vx_m_s = 1.0;
    const std::size_t w = sim.add_wall(m);
    sim.add_particle(0.5e-3, kR - 1e-7, kR, kRho, kFixed);
    sim.step();
    const double t = sim.time();
    const auto g = sim.wall_geometry(w);
    CHECK(g[0] == Approx(t * 1.0));
    CHECK(g[2] == Approx(1e-3 + t * 1.0));
    const WallLoad l = sim.wall_load(w);
    CHECK(l.fy_N == Approx(-62e9 * 1e-7).epsilon(1e-6));
    // Force −kₙδ (downward) at x ≈ 0.5 mm − vt: moment about the pivot = (x_c − x_p)·F_y.
    CHECK(l.moment_N_m == Approx((0.5e-3 - t) * l.fy_N).epsilon(1e-3));
    sim.set_wall_motion(w, 0, 0, 1.0);
    sim.step();
    CHECK(sim.wall_geometry(w)[3] > 0.0);  // rotated counter-clockwise
  }
}

namespace {
// parallel_min_particles = 0 forces the parallel (gather) path on this small specimen; the
// serial path scatters into the particle sums, so the comparison covers both.
std::vector<double> run_threads(int threads, bool energy, int rolling_substeps) {
  SpecimenParams sp;
  sp.width_m = 0.01;
  sp.height_m = 0.01;
  sp.seed = 11;
  sp.threads = threads;
  ContactModel cm;
  cm.bond.enabled = true;
  cm.rolling.model = RollingParams::Model::Tergeist;
  cm.damping.normal_ratio = 0.1;
  const GeneratedSpecimen g = generate_specimen(sp, cm);
  SimulationParams p;
  p.contact = cm;
  p.threads = threads;
  p.parallel_min_particles = 0;
  p.track_energy = energy;
  p.rolling_substeps = rolling_substeps;
  Simulation sim(p);
  sim.add_specimen(g.specimen);
  // A cutter-like mesh pushed into the top-left corner breaks bonds; pressure elsewhere.
  MeshWall m;
  m.x_m = {-0.002, 0.002, 0.002};
  m.y_m = {0.0115, 0.0115, 0.0075};
  m.vx_m_s = 2.0;
  m.vy_m_s = -1.0;
  m.law.friction = 0.3;
  const std::size_t w = sim.add_wall(m);
  PressureBoundaryParams pb;
  pb.pressure_Pa = 20.68e6;
  pb.redetect_every = 50;
  pb.dry_walls = {w};
  sim.set_pressure_boundary(pb);
  // 2 µs: the cutter breaks a few hundred bonds (470 single-rate steps, 190 sub-stepped ones).
  while (sim.time() < 2e-6) sim.step(10);
  // Scalars first (the tests below read them by position), then the per-particle and per-pair
  // values.
  std::vector<double> out{static_cast<double>(sim.breaks().size()), sim.wall_load(w).fx_N,
                          energy ? sim.energy().dissipated_viscous : 0.0};
  out.insert(out.end(), sim.particles().x.begin(), sim.particles().x.end());
  out.insert(out.end(), sim.particles().y.begin(), sim.particles().y.end());
  out.insert(out.end(), sim.particles().omega.begin(), sim.particles().omega.end());
  for (const auto& c : sim.contacts()) out.insert(out.end(), {c.fn_N, c.fs_N, c.fx_N, c.fy_N});
  return out;
}
}  // namespace

TEST_CASE("results are bitwise identical with 1 and 2 threads", "[threads]") {
  // Rolling sub-steps (automatic: 3 here) with the energy account, single rate without it.
  const bool energy = GENERATE(true, false);
  const int substeps = energy ? 0 : 1;
  INFO("energy account " << energy << ", rolling_substeps " << substeps);
  const auto a = run_threads(1, energy, substeps), b = run_threads(2, energy, substeps);
  REQUIRE(a.size() == b.size());
  INFO("breaks " << a[0] << ", wall force " << a[1]);
  CHECK(a[0] > 0);  // the run breaks bonds
  bool same = true;
  for (std::size_t k = 0; k < a.size(); ++k) same = same && a[k] == b[k];  // exact, not approximate
  CHECK(same);
}

TEST_CASE("bad input raises ParameterError naming the field, value and range", "[errors]") {
  SimulationParams sp;
  Simulation sim(sp);
  std::string m = message_of([&] { sim.add_particle(0, 0, -1e-3, kRho); });
  CHECK(m.find("radius_m") != std::string::npos);
  CHECK(m.find("-0.001") != std::string::npos);
  CHECK(m.find("> 0") != std::string::npos);

  sim.add_particle(0, 0, kR, kRho);
  const double crit = sim.critical_time_step();
  // One free disk, linear model: min(√(m/kₙ), √(Θ/(kₛR²))) = √(m/(E_c t)) since Θ/(kₛR²) = 1.25 m/kₙ.
  CHECK(crit == Approx(std::sqrt(kRho * std::numbers::pi * kR * kR / 62e9)).epsilon(1e-12));
  m = message_of([&] { sim.set_time_step(2 * crit); });
  CHECK(m.find("time_step_s") != std::string::npos);
  CHECK(m.find("critical") != std::string::npos);
  CHECK(m.find(std::to_string(crit)) != std::string::npos);  // names the limit
  SimulationParams big = sp;
  big.time_step_s = 1.0;
  Simulation s2(big);
  s2.add_particle(0, 0, kR, kRho);
  CHECK_THROWS_AS(s2.step(), ParameterError);

  SimulationParams zero = sp;
  zero.contact.linear.modulus_Pa = 0.0;
  m = message_of([&] { Simulation s(zero); });
  CHECK(m.find("contact.modulus_Pa") != std::string::npos);

  SimulationParams neg = sp;
  neg.contact.bond.enabled = true;
  neg.contact.bond.tensile_strength_Pa = Distribution::normal(-125e6, 25e6);
  m = message_of([&] { Simulation s(neg); });
  CHECK(m.find("bond.tensile_strength_Pa") != std::string::npos);
  neg.contact.bond.tensile_strength_Pa = Distribution::normal(125e6, 50e6);  // mean − 3 sd < 0
  m = message_of([&] { Simulation s(neg); });
  CHECK(m.find("tensile_strength_Pa.spread") != std::string::npos);

  SimulationParams wb = sp;
  wb.contact.bond.enabled = true;
  Simulation s3(wb);
  s3.add_particle(0, 0, kR, kRho);
  s3.add_particle(2 * kR, 0, kR, kRho);
  CHECK_THROWS_AS(s3.add_bond(0, 1, -1e6, 1e6), ParameterError);
  CHECK_THROWS_AS(s3.add_bond(0, 0, 1e6, 1e6), ParameterError);

  SimulationParams bad_damp = sp;
  bad_damp.contact.damping.normal_ratio = 1.5;
  m = message_of([&] { Simulation s(bad_damp); });
  CHECK(m.find("damping.normal_ratio") != std::string::npos);

  LineWall lw;
  lw.law.modulus_Pa = 0;
  CHECK_THROWS_AS(sim.add_wall(lw), ParameterError);

  RateDependency rd;
  rd.tensile_strength_slope_s_m = -1.0;
  CHECK(rate_factors(rd, 1.5).tensile_strength_scale == Approx(0.5));
  m = message_of([&] { rate_factors(rd, 3.0); });
  CHECK(m.find("rate.speed_m_s") != std::string::npos);
  rd.tensile_strength_slope_s_m = 0.0;
  rd.yield_overlap_slope_s = 1e-6;
  CHECK(rate_factors(rd, 2.0).yield_overlap_m == Approx(3e-6));

  SpecimenParams gp;
  gp.target_porosity = 0.05;
  m = message_of([&] { generate_specimen(gp, ContactModel{}); });
  CHECK(m.find("target_porosity") != std::string::npos);
}
