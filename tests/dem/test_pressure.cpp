// Surface-chain detection on known shapes and the hydrostatic pressure boundary: Love–Weber
// stress −pI inside a pressurised bonded specimen, masks (dry wall, sides).
#include "drillsim/dem/dem.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <vector>

using namespace drillsim::dem;

namespace {
struct Cloud {
  std::vector<double> x, y, r;
  void add(double px, double py, double pr) {
    x.push_back(px);
    y.push_back(py);
    r.push_back(pr);
  }
  // nx × ny square lattice of touching unit disks with lower-left centre (x0, y0).
  void square(int nx, int ny, double x0, double y0) {
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) add(x0 + 2.0 * i, y0 + 2.0 * j, 1.0);
  }
};

double signed_area(const Cloud& c, const SurfaceChain& ch) {
  double a = 0;
  for (std::size_t k = 0; k < ch.particles.size(); ++k) {
    const auto i = ch.particles[k], j = ch.particles[(k + 1) % ch.particles.size()];
    a += c.x[i] * c.y[j] - c.x[j] * c.y[i];
  }
  return 0.5 * a;
}

std::set<std::uint32_t> lattice_boundary(int nx, int ny, std::uint32_t first) {
  std::set<std::uint32_t> s;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if (i == 0 || j == 0 || i == nx - 1 || j == ny - 1) s.insert(first + static_cast<std::uint32_t>(j * nx + i));
  return s;
}
}  // namespace

TEST_CASE("surface chain of a rectangular packing is its boundary ring, counter-clockwise", "[pressure][chain]") {
  Cloud c;
  c.square(10, 6, 0, 0);
  const auto chains = detect_surface_chains(c.x, c.y, c.r, {1.0, 8});
  REQUIRE(chains.size() == 1);
  const auto& ch = chains[0].particles;
  CHECK(ch.size() == 28u);  // each boundary particle once
  CHECK(std::set<std::uint32_t>(ch.begin(), ch.end()) == lattice_boundary(10, 6, 0));
  CHECK(signed_area(c, chains[0]) == Approx(18.0 * 10.0));  // centre polygon 18 × 10, CCW
  CHECK(ch[0] == 0u);  // starts at the lowest particle
}

TEST_CASE("surface chain of a circular packing follows the rim", "[pressure][chain]") {
  Cloud c;
  const double Rc = 15.0;
  for (int j = -10; j <= 10; ++j)
    for (int i = -10; i <= 10; ++i) {
      const double x = 2.0 * i + (j % 2 ? 1.0 : 0.0), y = std::sqrt(3.0) * j;
      if (std::hypot(x, y) <= Rc - 1.0) c.add(x, y, 1.0);
    }
  const auto chains = detect_surface_chains(c.x, c.y, c.r, {1.0, 8});
  REQUIRE(chains.size() == 1);
  double rmin = 1e9;
  for (auto i : chains[0].particles) rmin = std::min(rmin, std::hypot(c.x[i], c.y[i]));
  // Every rim particle (within one diameter of the outermost ring) is on the chain.
  std::size_t rim = 0;
  const std::set<std::uint32_t> on(chains[0].particles.begin(), chains[0].particles.end());
  bool all = true;
  for (std::size_t i = 0; i < c.x.size(); ++i)
    if (std::hypot(c.x[i], c.y[i]) > Rc - 2.2) {
      ++rim;
      all = all && on.count(static_cast<std::uint32_t>(i));
    }
  INFO("chain " << chains[0].particles.size() << " particles, innermost at r = " << rmin << ", rim " << rim);
  CHECK(rmin > Rc - 4.0);
  CHECK(all);
  const double area = signed_area(c, chains[0]);
  CHECK(area > std::numbers::pi * (Rc - 3) * (Rc - 3));
  CHECK(area < std::numbers::pi * (Rc - 1) * (Rc - 1));
}

TEST_CASE("a separated fragment gets its own chain, a loose grain none", "[pressure][chain]") {
  Cloud c;
  c.square(10, 6, 0, 0);   // main block, particles 0..59
  c.square(4, 4, 20, 4);   // fragment touching the block's right side (x = 18 → 20)
  c.add(60, 60, 1.0);      // loose grain
  SurfaceChainParams sp{1.0, 8};
  auto chains = detect_surface_chains(c.x, c.y, c.r, sp);
  CHECK(chains.size() == 1u);  // joined: one chain, the grain dropped
  // The fragment separates by 5 radii (> 2 r_p): two chains.
  for (std::size_t i = 60; i < 76; ++i) c.x[i] += 5.0;
  chains = detect_surface_chains(c.x, c.y, c.r, sp);
  REQUIRE(chains.size() == 2u);
  CHECK(std::set<std::uint32_t>(chains[0].particles.begin(), chains[0].particles.end()) == lattice_boundary(10, 6, 0));
  CHECK(std::set<std::uint32_t>(chains[1].particles.begin(), chains[1].particles.end()) == lattice_boundary(4, 4, 60));
  CHECK(chains[1].particles.size() == 12u);
  // A neck of single particles is walked out and back.
  Cloud n;
  n.square(5, 5, 0, 0);
  for (int k = 1; k <= 3; ++k) n.add(8.0 + 2.0 * k, 4.0, 1.0);
  chains = detect_surface_chains(n.x, n.y, n.r, sp);
  REQUIRE(chains.size() == 1u);
  CHECK(std::count(chains[0].particles.begin(), chains[0].particles.end(), 25u) == 2);  // first neck disk twice
  CHECK(std::count(chains[0].particles.begin(), chains[0].particles.end(), 27u) == 1);  // the tip once
}

namespace {
constexpr double kR = 300e-6, kRho = 2630.0;

// Bonded hexagonal block of nx × ny equal disks.
Simulation bonded_block(int nx, int ny, double alpha, int threads = 1) {
  SimulationParams sp;
  sp.contact.bond.enabled = true;
  sp.contact.bond.tensile_strength_Pa = Distribution::constant(1e12);
  sp.contact.bond.shear_strength_Pa = Distribution::constant(1e12);
  sp.contact.damping.local_alpha = alpha;
  sp.threads = threads;
  Simulation sim(sp);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) sim.add_particle(2 * kR * (i + 0.5 * (j % 2)), std::sqrt(3.0) * kR * j, kR, kRho);
  sim.install_bonds();
  return sim;
}
}  // namespace

TEST_CASE("pressurised bonded specimen: Love-Weber stress is -pI inside", "[pressure][stress]") {
  const int nx = 24, ny = 24;
  Simulation sim = bonded_block(nx, ny, 0.7);
  REQUIRE(sim.bond_count() > 3u * nx * ny - 4u * (nx + ny));
  const double p = 20.68e6;  // 3000 psi
  PressureBoundaryParams pb;
  pb.pressure_Pa = p;
  pb.redetect_every = 200;
  sim.set_pressure_boundary(pb);
  for (int k = 0; k < 40; ++k) {
    sim.step(500);
    if (k > 4 && sim.max_speed() < 1e-6) break;
  }
  double sx = 0, sy = 0;
  for (std::size_t i = 0; i < sim.size(); ++i) {
    sx += sim.pressure_fx()[i];
    sy += sim.pressure_fy()[i];
  }
  const double W = 2 * kR * nx, H = std::sqrt(3.0) * kR * (ny - 1) + 2 * kR;
  CHECK(std::abs(sx) < 1e-9 * p * W);  // a closed chain: no net force
  CHECK(std::abs(sy) < 1e-9 * p * W);
  // Inner box of exactly 12 × 12 lattice cells (2R × √3R each): the Love–Weber average over a
  // box holds as many particle centres as cells fit, so the box is aligned with the cells.
  const double dyc = std::sqrt(3.0) * kR;
  const Box inner{2 * kR * 5.75, 2 * kR * 17.75, dyc * 5.5, dyc * 17.5};
  const Stress2 s = sim.region_stress(inner);
  INFO("sigma_xx " << s.xx << ", sigma_yy " << s.yy << ", sigma_xy " << s.xy << " Pa, max speed " << sim.max_speed());
  CHECK(s.xx == Approx(-p).epsilon(0.05));
  CHECK(s.yy == Approx(-p).epsilon(0.05));
  CHECK(std::abs(s.xy) < 0.02 * p);
  CHECK(std::abs(s.xy - s.yx) < 0.02 * p);
  // Whole specimen: in equilibrium Σ f⊗l = Σ_external f⊗x = −p·A_env·I exactly, A_env the area
  // inside the loaded envelope (between the centre polygon area and the block's outline).
  const Box all{-2 * kR, W + 2 * kR, -2 * kR, H + 2 * kR};
  const Stress2 t = sim.region_stress(all);
  const double a_box = (W + 4 * kR) * (H + 4 * kR);
  INFO("whole: " << t.xx * a_box << " " << t.yy * a_box << " " << t.xy * a_box << " vs -p·W·H " << -p * W * H);
  CHECK(t.xx == Approx(t.yy).epsilon(1e-3));
  CHECK(std::abs(t.xy) < 1e-3 * p);
  CHECK(-t.xx * a_box == Approx(p * W * H).epsilon(0.03));
  CHECK(sim.intact_bond_count() == sim.bond_count());
}

TEST_CASE("pressure masks: only chosen sides, and none where particles touch a dry wall", "[pressure][mask]") {
  const int nx = 12, ny = 8;
  const double p = 1e6;
  SECTION("left side only: net force p·H to the right") {
    Simulation sim = bonded_block(nx, ny, 0.0);
    PressureBoundaryParams pb;
    pb.pressure_Pa = p;
    pb.sides = kSideLeft;
    sim.set_pressure_boundary(pb);
    sim.step();
    double sx = 0, sy = 0;
    for (std::size_t i = 0; i < sim.size(); ++i) {
      sx += sim.pressure_fx()[i];
      sy += sim.pressure_fy()[i];
    }
    // Left outline: rows alternate by R, so the loaded envelope is between H and H + tilt terms.
    const double H = std::sqrt(3.0) * kR * (ny - 1) + 2 * kR;
    INFO("net x force " << sx << " vs p·H " << p * H);
    CHECK(sx == Approx(p * H).epsilon(0.1));
    CHECK(std::abs(sy) < 0.2 * p * H);
  }
  SECTION("dry wall under the specimen: no pressure on the particles touching it") {
    Simulation sim = bonded_block(nx, ny, 0.0);
    LineWall floor;
    floor.py_m = -kR + 1e-8;  // bottom row slightly pressed into the floor
    const std::size_t w = sim.add_wall(floor);
    PressureBoundaryParams pb;
    pb.pressure_Pa = p;
    pb.dry_walls = {w};
    sim.set_pressure_boundary(pb);
    sim.step();
    double fy_bottom = 0, sy = 0;
    for (int i = 0; i < nx; ++i) fy_bottom += std::abs(sim.pressure_fy()[static_cast<std::size_t>(i)]);
    for (std::size_t i = 0; i < sim.size(); ++i) sy += sim.pressure_fy()[i];
    CHECK(fy_bottom == 0.0);
    CHECK(sy < -0.8 * p * 2 * kR * nx);  // the top is still loaded: net push down onto the wall
  }
}
