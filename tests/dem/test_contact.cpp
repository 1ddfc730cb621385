// Particle contact laws against closed-form results: head-on impact (contact duration and
// restitution from the damping ratio) and sliding on a frictional wall.
#include "drillsim/dem/dem.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

using namespace drillsim::dem;

namespace {
constexpr double kR = 300e-6, kRho = 2630.0, kE = 62e9;

struct Impact {
  double duration_s, restitution;
};

// Two equal disks approach head-on at ±v (Δt = 0.002·critical: the dashpot sees the half-step
// velocity, an O(Δt) error of 0.6 % in e at ζ = 0.7 with this step, 3 % at 0.01·critical);
// contact start/end found by linear interpolation of
// the overlap between steps.
Impact impact(double zeta, double f = 0.002) {
  SimulationParams sp;
  sp.contact.damping.normal_ratio = zeta;
  sp.time_step_factor = f;
  Simulation sim(sp);
  const double v = 0.5, gap = 0.2 * kR;
  sim.add_particle(0.0, 0.0, kR, kRho);
  sim.add_particle(2 * kR + gap, 0.0, kR, kRho);
  sim.set_velocity(0, v, 0, 0);
  sim.set_velocity(1, -v, 0, 0);
  const auto& p = sim.particles();
  auto overlap = [&] { return 2 * kR - (p.x[1] - p.x[0]); };
  double t_in = -1, t_out = -1, prev = overlap(), tprev = 0;
  for (int k = 0; k < 1000000 && t_out < 0; ++k) {
    sim.step();
    const double d = overlap(), t = sim.time();
    if (t_in < 0 && prev <= 0 && d > 0) t_in = tprev + (t - tprev) * (-prev) / (d - prev);
    if (t_in >= 0 && prev > 0 && d <= 0) t_out = tprev + (t - tprev) * prev / (prev - d);
    prev = d;
    tprev = t;
  }
  // Let the pair separate fully before reading the velocities.
  sim.step(10);
  const double vrel = p.vx[1] - p.vx[0];
  return {t_out - t_in, vrel / (2 * v)};
}
}  // namespace

TEST_CASE("two-disk impact: contact duration and restitution from the damping ratio", "[contact][impact]") {
  const double m = kRho * std::numbers::pi * kR * kR * kDepth_m;
  const double meff = 0.5 * m;
  const double kn = contact_normal_stiffness(kE, kR, kR);
  for (double zeta : {0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7}) {
    const Impact r = impact(zeta);
    const double wn = std::sqrt(kn / meff);
    const double t_exact = std::numbers::pi / (wn * std::sqrt(1 - zeta * zeta));  // = π√(m_eff/kₙ) at ζ = 0
    const double e_exact = restitution_from_damping_ratio(zeta);
    INFO("zeta " << zeta << ": duration " << r.duration_s << " vs " << t_exact << ", e " << r.restitution << " vs "
                 << e_exact);
    CHECK(r.duration_s == Approx(t_exact).epsilon(0.01));
    CHECK(r.restitution == Approx(e_exact).epsilon(0.01));
  }
  CHECK(damping_ratio_from_restitution(restitution_from_damping_ratio(0.3)) == Approx(0.3).epsilon(1e-12));
}

namespace {
struct Slide {
  double distance_m, decel_m_s2, t_roll_s, v_roll_m_s;
};
// Disk released on a horizontal wall (μ_w) at its static overlap with speed v0 under gravity.
Slide slide(bool rotation, double mu, double v0) {
  SimulationParams sp;
  sp.gravity_y_m_s2 = -9.81;
  sp.time_step_factor = 0.2;
  Simulation sim(sp);
  LineWall floor;
  floor.law.friction = mu;
  floor.law.damping_normal_ratio = 0.7;  // kills the normal bounce: Fₙ = mg
  sim.add_wall(floor);
  const double m = kRho * std::numbers::pi * kR * kR * kDepth_m;
  const double kn = kE * kDepth_m;
  sim.add_particle(0.0, kR - m * 9.81 / kn, kR, kRho, rotation ? 0 : kFixRotation);
  sim.set_velocity(0, v0, 0, 0);
  const auto& p = sim.particles();
  Slide s{0, 0, -1, 0};
  const double t1 = 0.02 * v0 / (mu * 9.81), t2 = 0.2 * v0 / (mu * 9.81);
  double v1 = 0, v2 = 0;
  bool got1 = false, got2 = false;
  double vprev = v0, tprev = 0, xprev = 0;
  while (sim.time() < 2.0 * v0 / (mu * 9.81)) {
    sim.step();
    const double t = sim.time(), vx = p.vx[0];
    if (!got1 && t >= t1) { v1 = vx + (vx - vprev) / (t - tprev) * (t1 - t); got1 = true; }
    if (!got2 && t >= t2) { v2 = vx + (vx - vprev) / (t - tprev) * (t2 - t); got2 = true; }
    if (rotation && s.t_roll_s < 0) {
      const double slip = vx - (-p.omega[0] * kR), slip_prev = vprev;  // contact-point speed
      (void)slip_prev;
      if (slip <= 0.0) { s.t_roll_s = t; s.v_roll_m_s = vx; break; }
    }
    if (!rotation && vx <= 0.0) {
      s.distance_m = xprev + (p.x[0] - xprev) * vprev / (vprev - vx);
      break;
    }
    vprev = vx;
    tprev = t;
    xprev = p.x[0];
  }
  s.decel_m_s2 = (v1 - v2) / (t2 - t1);
  return s;
}
}  // namespace

TEST_CASE("sliding disk on a frictional wall: deceleration μg and sliding distance", "[contact][friction]") {
  const double mu = 0.5, v0 = 0.05, g = 9.81;
  SECTION("rotation held: pure sliding, distance v0²/(2μg)") {
    const Slide s = slide(false, mu, v0);
    INFO("distance " << s.distance_m << " vs " << v0 * v0 / (2 * mu * g) << ", decel " << s.decel_m_s2);
    CHECK(s.decel_m_s2 == Approx(mu * g).epsilon(0.005));
    CHECK(s.distance_m == Approx(v0 * v0 / (2 * mu * g)).epsilon(0.005));
  }
  SECTION("free rotation: slip ends at t = v0/(3μg) with v = 2v0/3 (disk, Θ = ½mR²)") {
    const Slide s = slide(true, mu, v0);
    INFO("t_roll " << s.t_roll_s << " vs " << v0 / (3 * mu * g) << ", v " << s.v_roll_m_s);
    CHECK(s.decel_m_s2 == Approx(mu * g).epsilon(0.005));
    CHECK(s.t_roll_s == Approx(v0 / (3 * mu * g)).epsilon(0.005));
    CHECK(s.v_roll_m_s == Approx(2 * v0 / 3).epsilon(0.005));
  }
}
