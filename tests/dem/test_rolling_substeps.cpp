// Rolling sub-steps (multiple time stepping of the Tergeist rolling springs, simulation.hpp):
// the rotational oscillator of a disk held by two rolling springs against its exact
// leapfrog period and the continuous one, energy conservation with elastic and plastic rolling,
// agreement with the single-rate scheme, and the time-step bookkeeping.
#include "drillsim/dem/dem.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

using namespace drillsim::dem;

namespace {
constexpr double kR = 300e-6, kRho = 2630.0;
constexpr double kMt = 33.0, kAlpha = 0.25 * std::numbers::pi / 180.0;

SimulationParams rolling_params(double factor, int substeps, double alpha_f = kAlpha) {
  SimulationParams sp;
  sp.contact.rolling.model = RollingParams::Model::Tergeist;
  sp.contact.rolling.plastic_moment_N_m = kMt;
  sp.contact.rolling.free_rolling_angle_rad = Distribution::constant(alpha_f);
  sp.contact.linear.friction = 0.0;  // no tangential force: the rotation feels the rolling springs only
  sp.time_step_factor = factor;
  sp.rolling_substeps = substeps;
  sp.track_energy = true;
  return sp;
}

// Disk B between two kinematic disks A and C (overlap 0.1 µm each): B's rotation θ feels
// −2 k_r θ, so Θ θ'' = −2 k_r θ with Ω² = 2 k_r/Θ while |M| < M̃.
struct Oscillator {
  Simulation sim;
  double omega0, Omega;
  Oscillator(const SimulationParams& sp, double amplitude_of_alpha) : sim(sp) {
    sim.add_particle(0, 0, kR, kRho, kFixed);
    sim.add_particle(2 * kR - 1e-7, 0, kR, kRho);
    sim.add_particle(4 * kR - 2e-7, 0, kR, kRho, kFixed);
    const double theta_inertia = 0.5 * kRho * std::numbers::pi * kR * kR * kR * kR;
    Omega = std::sqrt(2.0 * kMt / kAlpha / theta_inertia);
    omega0 = amplitude_of_alpha * kAlpha * Omega;
    sim.set_velocity(1, 0, 0, omega0);
  }
  /// Mean period from the downward zero crossings of ω over `cycles` periods.
  double period(int cycles) {
    std::vector<double> down;
    double w_prev = sim.particles().omega[1], t_prev = sim.time();
    while (static_cast<int>(down.size()) < cycles + 1) {
      sim.step();
      const double w = sim.particles().omega[1], t = sim.time();
      if (w_prev > 0.0 && w <= 0.0) down.push_back(t_prev + (t - t_prev) * w_prev / (w_prev - w));
      w_prev = w;
      t_prev = t;
    }
    return (down.back() - down.front()) / cycles;
  }
};
}  // namespace

TEST_CASE("rolling sub-steps: critical steps and sub-step count", "[dem][rolling][substeps]") {
  Oscillator o(rolling_params(0.2, 0), 0.5);
  Simulation& s = o.sim;
  const double slow = s.critical_time_step(), all = s.rolling_critical_time_step();
  // Single free disk: rotation under two contacts' springs counted once (k_r + kₛR² + ...),
  // translation √(m/(E t)); without the rolling spring the limit is the translational one.
  const double m = kRho * std::numbers::pi * kR * kR;
  CHECK(slow == Approx(std::sqrt(m / 62e9)).epsilon(1e-12));
  const double theta_inertia = 0.5 * m * kR * kR;
  CHECK(all == Approx(std::sqrt(theta_inertia / (kMt / kAlpha + 62e9 / 2.5 * kR * kR))).epsilon(1e-12));
  CHECK(s.time_step() == Approx(0.2 * slow).epsilon(1e-12));
  CHECK(s.rolling_substeps() == static_cast<int>(std::ceil(slow / all)));
  CHECK(s.time_step() / s.rolling_substeps() <= 0.2 * all);

  Oscillator single(rolling_params(0.2, 1), 0.5);
  CHECK(single.sim.rolling_substeps() == 1);
  CHECK(single.sim.critical_time_step() == Approx(all).epsilon(1e-12));
  CHECK(single.sim.time_step() == Approx(0.2 * all).epsilon(1e-12));

  // Bad counts: out of range, or a fixed count whose sub-step exceeds the rolling limit.
  SimulationParams bad = rolling_params(0.2, 65);
  CHECK_THROWS_AS(Simulation(bad), ParameterError);
  // α_f = 0.02°: k_r 12× Table 1's, the rolling limit ~6× below the other one.
  Oscillator coarse(rolling_params(1.0, 2, 0.02 * std::numbers::pi / 180.0), 0.5);
  try {
    coarse.sim.step();
    FAIL("a sub-step above the rolling springs' critical step was accepted");
  } catch (const ParameterError& e) {
    CHECK(std::string(e.what()).find("rolling_substeps") != std::string::npos);
  }
}

TEST_CASE("rolling sub-steps: oscillator period is the leapfrog period of the sub-step", "[dem][rolling][substeps]") {
  // Δt = 0.9 × the critical step without rolling is above the single-rate limit of this disk:
  // only the sub-steps keep it stable. With no other moment acting, the rotation is leapfrog at
  // h = Δt/n, whose solution is exactly θ_k = A sin(kφ), cos φ = 1 − (Ωh)²/2, A = hω₀/sin φ
  // (θ₀ = 0, θ₁ = hω₀): the scheme is checked step by step against it.
  SECTION("large step: the exact discrete solution") {
    Oscillator o(rolling_params(0.9, 0), 0.5);
    const int n = o.sim.rolling_substeps();
    const double dt = o.sim.time_step(), h = dt / n;
    REQUIRE(dt > o.sim.rolling_critical_time_step());
    const double phi = std::acos(1.0 - 0.5 * std::pow(o.Omega * h, 2)), A = h * o.omega0 / std::sin(phi);
    double worst = 0;
    for (int m = 1; m <= 400; ++m) {
      o.sim.step();
      worst = std::max(worst, std::abs(o.sim.particles().theta[1] - A * std::sin(m * n * phi)) / A);
    }
    INFO("n = " << n << ", Ωh = " << o.Omega * h << ", worst |θ − A sin(kφ)|/A = " << worst);
    CHECK(worst < 1e-8);
  }
  SECTION("default step: continuous period within 0.5 %") {
    Oscillator o(rolling_params(0.2, 0), 0.5);
    const double T = o.period(20), T_exact = 2 * std::numbers::pi / o.Omega;
    INFO("n = " << o.sim.rolling_substeps() << ", T = " << T << " s against " << T_exact << " s");
    CHECK(T == Approx(T_exact).epsilon(5e-3));
  }
  SECTION("plastic plateau: beyond α_f each spring holds M~, the work goes to the plastic account") {
    Oscillator o(rolling_params(0.05, 0), 3.0);  // amplitude 3 α_f: the springs yield
    o.sim.step();
    const double e0 = o.sim.energy().balance();
    double worst = 0;
    for (int k = 0; k < 40; ++k) {
      o.sim.step(200);
      worst = std::max(worst, std::abs(o.sim.energy().balance() - e0) / e0);
    }
    double mmax = 0;
    for (const auto& r : o.sim.contacts()) mmax = std::max(mmax, std::abs(r.rolling_moment_N_m));
    INFO("worst balance drift " << worst << ", plastic " << o.sim.energy().dissipated_plastic << " J of " << e0);
    CHECK(mmax <= kMt * (1 + 1e-12));
    CHECK(o.sim.energy().dissipated_plastic > 0.5 * e0);
    CHECK(worst < 2e-3);
  }
}

namespace {
// Hexagonal bonded patch of equal disks, every neighbour pair touching (overlap 0.2 µm) so that
// every pair has a rolling spring; random velocities and spins, no damping.
Simulation patch(int substeps, double factor, unsigned seed, double spin_rad_s) {
  SimulationParams sp = rolling_params(factor, substeps);
  sp.contact.linear.friction = 0.7;
  sp.contact.bond.enabled = true;
  Simulation sim(sp);
  Rng rng(seed);
  const double s = 2 * kR - 2e-7;
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) sim.add_particle(s * (i + 0.5 * (j % 2)), std::sqrt(0.75) * s * j, kR, kRho);
  for (std::size_t i = 0; i < sim.size(); ++i)
    sim.set_velocity(i, 0.5 * (rng.uniform() - 0.5), 0.5 * (rng.uniform() - 0.5), spin_rad_s * (rng.uniform() - 0.5));
  for (std::size_t k = 0; k < sim.size(); ++k)
    for (std::size_t l = k + 1; l < sim.size(); ++l) {
      const auto& p = sim.particles();
      if (std::hypot(p.x[l] - p.x[k], p.y[l] - p.y[k]) < 2.1 * kR) sim.add_bond(k, l, 1e15, 1e15);
    }
  return sim;
}

// Worst relative drift of the energy balance over 10 µs (from the first evaluated state).
double balance_drift(Simulation sim) {
  sim.step();
  const double e0 = sim.energy().balance();
  double worst = 0;
  while (sim.time() < 1e-5) {
    sim.step(100);
    worst = std::max(worst, std::abs(sim.energy().balance() - e0) / e0);
  }
  return worst;
}
}  // namespace

TEST_CASE("rolling sub-steps: energy balance with yielding rolling springs and slip, as the single-rate scheme", "[dem][rolling][substeps][energy]") {
  // Fast spins (±20000 rad/s) yield the rolling springs and slip the contacts; the balance error
  // of both schemes is then first order in Δt (the clipping events), measured 6.5e-3 (sub-steps)
  // and 4.0e-3 (single rate) at f = 0.05, where the sub-stepped Δt is ~2.5× the single-rate one:
  // per unit step the sub-stepped scheme is the more accurate, per step it is within 2×.
  Simulation probe = patch(0, 0.05, 3, 4e4);
  REQUIRE(probe.rolling_substeps() > 1);
  const double multi = balance_drift(patch(0, 0.05, 3, 4e4)), single = balance_drift(patch(1, 0.05, 3, 4e4));
  Simulation used = patch(0, 0.05, 3, 4e4);
  while (used.time() < 1e-5) used.step(100);
  INFO("worst relative drift: sub-steps " << multi << ", single rate " << single << "; plastic rolling work "
                                          << used.energy().dissipated_plastic << " J, slip " << used.energy().dissipated_friction
                                          << " J");
  CHECK(used.energy().dissipated_plastic > 0.05 * used.energy().balance());
  CHECK(multi < 1e-2);
  CHECK(multi < 2.0 * single);
  CHECK(used.breaks().empty());
}

TEST_CASE("rolling sub-steps: trajectories converge to the single-rate scheme", "[dem][rolling][substeps]") {
  // Over a short smooth interval (elastic rolling, no slip: spins ±50 rad/s, 0.2 µs) the
  // sub-stepped run and a single-rate run at the sub-step differ by their time-step errors only,
  // which are second order: halving both steps divides the difference by ~4 (measured 4.2).
  auto diff = [](double factor) {
    Simulation a = patch(0, factor, 5, 100.0), b = patch(1, factor, 5, 100.0);
    const double t_end = 2e-7;
    while (a.time() < t_end) a.step();
    b.set_time_step(a.time_step() / a.rolling_substeps());
    while (b.time() < a.time() - 0.5 * b.time_step()) b.step();
    REQUIRE(b.time() == Approx(a.time()).epsilon(1e-9));
    double d = 0, s = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      d += std::pow(a.particles().theta[i] - b.particles().theta[i], 2);
      s += std::pow(b.particles().theta[i], 2);
    }
    return std::sqrt(d / s);
  };
  const double e1 = diff(0.2), e2 = diff(0.1);
  INFO("relative rms spin-angle difference: " << e1 << " (f = 0.2), " << e2 << " (f = 0.1)");
  CHECK(e1 < 2e-2);
  CHECK(e2 < 0.35 * e1);
}
