// Elastoplastic normal law (seed Eq. 3–4) along a load–unload–reload path, the rolling
// moment–rotation curve, and energy conservation without damping.
#include "drillsim/dem/dem.hpp"

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

using namespace drillsim::dem;

namespace {
constexpr double kR = 300e-6, kRho = 2630.0;

// Seed Eq. (3), transcribed case by case (with Eq. 4 for δ₀).
double eq3(double ke, double kh, double dp, double delta, double dmax) {
  const double d0 = (1.0 - kh / ke) * (dmax - dp);
  if (dmax <= dp) return ke * delta;
  const double a = ke * (delta - d0), b = ke * dp + kh * (delta - dp);
  if (a >= b) return b;
  if (0 <= a && a < b) return a;
  return 0.0;  // a < 0
}
}  // namespace

TEST_CASE("elastoplastic normal force follows Eq. 3-4 on load-unload-reload", "[laws][elastoplastic]") {
  SimulationParams sp;
  sp.contact.elastoplastic.enabled = true;
  sp.contact.elastoplastic.yield_overlap_m = 2e-6;
  sp.contact.elastoplastic.hardening_ratio = 0.3;
  sp.contact.linear.friction = 0.0;
  Simulation sim(sp);
  sim.add_particle(0, 0, kR, kRho, kFixed);
  sim.add_particle(2 * kR + 1e-7, 0, kR, kRho, kFixed);
  const double ke = contact_normal_stiffness(sp.contact.linear.modulus_Pa, kR, kR), kh = 0.3 * ke, dp = 2e-6;
  // Overlap path: load to 6 µm, unload to 0 (past δ₀), reload to 9 µm, unload to 3 µm.
  const std::vector<std::pair<double, double>> legs{{6e-6, -1}, {-1e-7, +1}, {9e-6, -1}, {3e-6, +1}};
  const double v = 0.05;
  double dmax = 0, worst = 0;
  int checked = 0, plastic_pts = 0, unload_pts = 0, zero_pts = 0;
  const auto& p = sim.particles();
  for (auto [target, next_sign] : legs) {
    const double sign = target > 2 * kR - (p.x[1] - p.x[0]) ? 1.0 : -1.0;  // +1 loading
    (void)next_sign;
    sim.set_velocity(1, -sign * v, 0, 0);
    for (int k = 0; k < 100000; ++k) {
      sim.step();
      const double d = std::hypot(p.x[1] - p.x[0], p.y[1] - p.y[0]);
      const double delta = 2 * kR - d;
      if (delta > 0) {
        dmax = std::max(dmax, delta);
        const double f = sim.contacts()[0].fn_N;
        const double ref = eq3(ke, kh, dp, delta, dmax);
        if (ref > 0) worst = std::max(worst, std::abs(f - ref) / std::abs(ref));
        else CHECK(f == 0.0);
        ++checked;
        if (dmax > dp && ref == ke * dp + kh * (delta - dp)) ++plastic_pts;
        else if (dmax > dp && ref > 0) ++unload_pts;
        else if (dmax > dp) ++zero_pts;
      } else {
        dmax = 0;  // history resets when the contact opens
      }
      if ((sign > 0 && delta >= target) || (sign < 0 && delta <= target)) break;
    }
  }
  INFO("points " << checked << " (hardening " << plastic_pts << ", un/reloading " << unload_pts << ", zero " << zero_pts
                 << "), worst relative error " << worst);
  CHECK(worst < 1e-12);
  CHECK(plastic_pts > 10);
  CHECK(unload_pts > 10);
  CHECK(zero_pts > 0);
  // The stateless function against Eq. 3 directly, including δ₀ = (1 − k_h/k_e)(δ_max − δ_p).
  const NormalResult r = elastoplastic_normal(ke, kh, dp, 5e-6, 8e-6);
  CHECK(r.force == Approx(ke * (5e-6 - 0.7 * 6e-6)).epsilon(1e-12));
  CHECK(r.delta_max == 8e-6);
  CHECK(elastoplastic_normal(ke, kh, dp, 1e-6, 1.5e-6).force == ke * 1e-6);
}

TEST_CASE("rolling resistance: elastic slope M~/alpha_f, plateau M~, elastic unloading", "[laws][rolling]") {
  const double Mt = 33.0, af = 0.25 * std::numbers::pi / 180;
  SimulationParams sp;
  sp.contact.rolling.model = RollingParams::Model::Tergeist;
  sp.contact.rolling.plastic_moment_N_m = Mt;
  sp.contact.rolling.free_rolling_angle_rad = Distribution::constant(af);
  sp.contact.linear.friction = 0.0;  // isolate the rolling moment from the tangential spring
  sp.time_step_factor = 0.5;
  Simulation sim(sp);
  sim.add_particle(0, 0, kR, kRho, kFixed);
  sim.add_particle(2 * kR - 1e-7, 0, kR, kRho, kFixed);
  const double kr = Mt / af;
  const double w = 10.0;  // rad/s
  sim.set_velocity(1, 0, 0, w);
  double theta = 0, max_err_elastic = 0;
  std::vector<std::pair<double, double>> curve;
  auto record = [&] {
    const double m = sim.contacts()[0].rolling_moment_N_m;
    curve.emplace_back(theta, m);
  };
  // Load to 2 α_f, reverse to −2 α_f.
  while (theta < 2 * af) {
    sim.step();
    theta += w * sim.time_step();
    record();
    if (theta < 0.99 * af) max_err_elastic = std::max(max_err_elastic, std::abs(curve.back().second + kr * theta) / (kr * theta));
  }
  const double m_plateau = curve.back().second;
  sim.set_velocity(1, 0, 0, -w);
  const double theta_rev = theta;
  double max_err_unload = 0;
  while (theta > -2 * af) {
    sim.step();
    theta -= w * sim.time_step();
    record();
    const double expect = -Mt + kr * (theta_rev - theta);
    if (expect < 0.99 * Mt) max_err_unload = std::max(max_err_unload, std::abs(curve.back().second - expect) / Mt);
  }
  INFO("elastic slope error " << max_err_elastic << ", unloading error " << max_err_unload << ", plateau " << m_plateau);
  CHECK(max_err_elastic < 1e-9);
  CHECK(m_plateau == Approx(-Mt).epsilon(1e-12));
  CHECK(max_err_unload < 1e-9);
  CHECK(curve.back().second == Approx(Mt).epsilon(1e-12));  // plateau on the other side
  // Per-contact α_f from the Table 1 distribution: k_r = M̃/α_f with α_f in 0.25 ± 3·0.05°.
  SimulationParams sd = sp;
  sd.contact.rolling.free_rolling_angle_rad = RollingParams{}.free_rolling_angle_rad;
  Simulation s2(sd);
  s2.add_particle(0, 0, kR, kRho, kFixed);
  s2.add_particle(2 * kR - 1e-7, 0, kR, kRho, kFixed);
  s2.set_velocity(1, 0, 0, w);
  s2.step();
  const double m1 = s2.contacts()[0].rolling_moment_N_m;
  const double kr_drawn = -m1 / (w * s2.time_step());
  CHECK(Mt / kr_drawn > 0.1 * std::numbers::pi / 180);
  CHECK(Mt / kr_drawn < 0.4 * std::numbers::pi / 180);
}

TEST_CASE("rrlinear rolling: limit mu_r * Fn * R_r", "[laws][rolling]") {
  const RollingResult r = elastoplastic_rolling(10.0, 0.5, 0.0, 1.0);
  CHECK(r.plastic);
  CHECK(r.moment == -0.5);
  CHECK(r.plastic_work == Approx(0.5 * 9.5 / 10.0));
}

namespace {
// Small hexagonal patch of slightly polydisperse disks with random velocities.
Simulation patch(bool bonded, double mu, std::uint64_t seed, double f = 0.1, double v = 0.05) {
  SimulationParams sp;
  sp.contact.bond.enabled = bonded;
  sp.contact.linear.friction = mu;
  sp.time_step_factor = f;
  Simulation sim(sp);
  Rng rng(seed);
  const int nx = 8, ny = 8;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = 2.02 * kR * (i + 0.5 * (j % 2)), y = std::sqrt(3.0) * 1.01 * kR * j;  // no overlaps
      sim.add_particle(x, y, kR * (1.0 + 0.02 * (rng.uniform() - 0.5)), kRho);
    }
  for (std::size_t i = 0; i < sim.size(); ++i)
    sim.set_velocity(i, v * (rng.uniform() - 0.5), v * (rng.uniform() - 0.5), 2000 * v * (rng.uniform() - 0.5));
  if (!bonded) {  // a closed box of stationary walls (they do no work)
    const double x1 = 2.02 * kR * (nx + 0.5), y1 = std::sqrt(3.0) * 1.01 * kR * (ny - 1);
    for (auto [px, py, nxx, nyy] : {std::array<double, 4>{-1.01 * kR, 0, 1, 0}, {x1, 0, -1, 0}, {0, -1.01 * kR, 0, 1},
                                    {0, y1 + 1.01 * kR, 0, -1}}) {
      LineWall w;
      w.px_m = px;
      w.py_m = py;
      w.nx = nxx;
      w.ny = nyy;
      w.law.friction = mu;
      sim.add_wall(w);
    }
  }
  if (bonded) {
    for (std::size_t k = 0; k < sim.size(); ++k)
      for (std::size_t l = k + 1; l < sim.size(); ++l) {
        const auto& p = sim.particles();
        if (std::hypot(p.x[l] - p.x[k], p.y[l] - p.y[k]) < 2.1 * kR) sim.add_bond(k, l, 1e15, 1e15);
      }
  }
  return sim;
}
}  // namespace

TEST_CASE("energy is conserved without damping and breakage", "[laws][energy]") {
  SECTION("bonded patch (springs in every aspect)") {
    // Δt = 0.05·critical: the error is second order (measured 2.5e-3, 6.4e-4, 1.6e-4 at
    // f = 0.1, 0.05, 0.025).
    Simulation sim = patch(true, 0.7, 3, 0.05);
    sim.step();
    const double e0 = sim.energy().balance();
    double worst = 0;
    for (int k = 0; k < 40; ++k) {
      sim.step(500);
      worst = std::max(worst, std::abs(sim.energy().balance() - e0) / e0);
    }
    INFO("bonded: worst relative drift " << worst << " over 20000 steps; kinetic " << sim.energy().kinetic()
                                         << " J, elastic " << sim.energy().elastic() << " J");
    CHECK(worst < 1e-3);
    CHECK(sim.energy().elastic() > 0.1 * e0);
    CHECK(sim.breaks().empty());
  }
  SECTION("unbonded frictionless gas of colliding disks") {
    Simulation sim = patch(false, 0.0, 5, 0.1, 5.0);
    for (std::size_t i = 0; i < sim.size(); ++i) sim.set_radius(i, 0.8 * kR);  // room to move
    sim.step();
    const double e0 = sim.energy().balance();
    double worst = 0;
    for (int k = 0; k < 40; ++k) {
      sim.step(500);
      worst = std::max(worst, std::abs(sim.energy().balance() - e0) / e0);
    }
    INFO("unbonded: worst relative drift " << worst << ", " << sim.counters().rebuilds << " rebuilds");
    CHECK(sim.counters().rebuilds > 5);
    CHECK(worst < 1e-3);
  }
  SECTION("with friction the balance includes the slip dissipation") {
    Simulation sim = patch(false, 0.5, 7, 0.1, 5.0);
    for (std::size_t i = 0; i < sim.size(); ++i) sim.set_radius(i, 0.8 * kR);
    sim.step();
    const double e0 = sim.energy().balance();
    double worst = 0;
    for (int k = 0; k < 40; ++k) {
      sim.step(500);
      worst = std::max(worst, std::abs(sim.energy().balance() - e0) / e0);
    }
    INFO("frictional: worst relative drift " << worst << ", dissipated " << sim.energy().dissipated_friction);
    CHECK(worst < 1e-2);
  }
}
