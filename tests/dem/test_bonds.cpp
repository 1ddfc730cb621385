// Parallel bond (Potyondy & Cundall 2004, 2D): a bonded pair breaks at σ_c in tension and at τ_c
// in shear with the mode recorded; the sign of F̄ₙ in σ̄; a bonded cantilever against
// Euler–Bernoulli with the bond's Ē and Ī.
#include "drillsim/dem/dem.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

using namespace drillsim::dem;

namespace {
constexpr double kR = 300e-6, kRho = 2630.0;

SimulationParams bonded_params() {
  SimulationParams sp;
  sp.contact.bond.enabled = true;
  sp.time_step_factor = 0.2;
  return sp;
}

// A fixed, B kinematic (prescribed velocity and spin); returns the break event and the largest
// bond stresses seen while intact.
struct PairRun {
  bool broke = false;
  BondBreak event{};
  double max_sigma = 0, max_tau = 0, time_to_break = 0;
};
PairRun run_pair(double vx, double vy, double omega, double sigma_c, double tau_c, double pre_compression_m = 0.0) {
  Simulation sim(bonded_params());
  sim.add_particle(0, 0, kR, kRho, kFixed);
  sim.add_particle(2 * kR, 0, kR, kRho, kFixed);
  sim.add_bond(0, 1, sigma_c, tau_c);
  PairRun r;
  if (pre_compression_m > 0) {  // push B in first, then hold
    const double v = 1e-3;
    sim.set_velocity(1, -v, 0, 0);
    const double t_end = pre_compression_m / v;
    while (sim.time() + sim.time_step() <= t_end) sim.step();
    sim.set_velocity(1, 0, 0, 0);
    sim.step();
  }
  sim.set_velocity(1, vx, vy, omega);
  const double t0 = sim.time();
  for (int k = 0; k < 2000000 && sim.breaks().empty(); ++k) {
    sim.step();
    const auto b = sim.bonds()[0];
    if (b.intact) {
      r.max_sigma = std::max(r.max_sigma, b.sigma_Pa);
      r.max_tau = std::max(r.max_tau, b.tau_Pa);
    }
  }
  if (!sim.breaks().empty()) {
    r.broke = true;
    r.event = sim.breaks()[0];
    r.time_to_break = r.event.time_s - t0;
  }
  CHECK(sim.intact_bond_count() == (r.broke ? 0u : 1u));
  return r;
}
}  // namespace

TEST_CASE("bonded pair breaks at sigma_c in pure tension", "[bond]") {
  const double sc = 100e6, tc = 1e12;
  const PairRun r = run_pair(1e-3, 0, 0, sc, tc);
  REQUIRE(r.broke);
  CHECK(r.event.mode == BreakMode::Tension);
  CHECK(r.event.sigma_Pa == Approx(sc).epsilon(0.01));
  CHECK(r.max_sigma == Approx(sc).epsilon(0.01));
  CHECK(r.max_sigma < sc);
  // Analytic opening at failure Δu = σ_c/k̄ₙ (Ā cancels), k̄ₙ = Ē/(R_A+R_B).
  const double kbar = 62e9 / (2 * kR);
  CHECK(r.time_to_break * 1e-3 == Approx(sc / kbar).epsilon(0.01));
  CHECK(r.event.x_m == Approx(kR + 0.5 * sc / kbar).epsilon(0.01));  // bond centre
  CHECK(r.event.energy_J > 0);
}

TEST_CASE("bonded pair breaks at tau_c in shear", "[bond]") {
  const double sc = 1e12, tc = 80e6;
  const PairRun r = run_pair(0, 1e-3, 0, sc, tc);
  REQUIRE(r.broke);
  CHECK(r.event.mode == BreakMode::Shear);
  CHECK(r.event.tau_Pa == Approx(tc).epsilon(0.01));
  CHECK(r.max_tau == Approx(tc).epsilon(0.01));
  // Δuₛ = τ_c/k̄ₛ, k̄ₛ = k̄ₙ/κ̄
  const double ksbar = 62e9 / (2 * kR) / 2.5;
  CHECK(r.time_to_break * 1e-3 == Approx(tc / ksbar).epsilon(0.01));
}

TEST_CASE("bond tensile stress takes the sign of the normal force (compression delays bending failure)", "[bond]") {
  const double sc = 100e6, tc = 1e12;
  const double kbar = 62e9 / (2 * kR);
  const BondGeometry g = bond_geometry(BondParams{}, kR, kR);
  // Pure bending: σ̄ = |M̄|R̄_b/Ī with M̄ = k̄ₙĪθ → θ_f = σ_c/(k̄ₙR̄_b).
  const double w = 1.0;  // rad/s
  const PairRun bend = run_pair(0, 0, w, sc, tc);
  REQUIRE(bend.broke);
  CHECK(bend.event.mode == BreakMode::Tension);
  CHECK(bend.time_to_break * w == Approx(sc / (kbar * g.radius_m)).epsilon(0.01));
  // Pre-compressed by u: F̄ₙ = k̄ₙĀu; failure when |M̄|R̄_b/Ī − F̄ₙ/Ā = σ_c, i.e.
  // θ_f = (σ_c + k̄ₙu)/(k̄ₙR̄_b): a magnitude-based σ̄ would fail earlier, at (σ_c − k̄ₙu)/(k̄ₙR̄_b).
  const double u = 0.3 * sc / kbar;
  const PairRun pre = run_pair(0, 0, w, sc, tc, u);
  REQUIRE(pre.broke);
  CHECK(pre.event.mode == BreakMode::Tension);
  CHECK(pre.time_to_break * w == Approx((sc + kbar * u) / (kbar * g.radius_m)).epsilon(0.01));
  // Direct check of the stress function.
  const BondStress s = bond_stress(g, BondState{1000.0, 0.0, 0.0});
  CHECK(s.sigma_Pa == Approx(-1000.0 / g.area_m2));
}

TEST_CASE("bonded cantilever tip deflection matches Euler-Bernoulli with the bond's E and I", "[bond][beam]") {
  SimulationParams sp = bonded_params();
  sp.contact.damping.local_alpha = 0.7;
  Simulation sim(sp);
  const int n = 21;  // particle 0 is the clamp
  for (int k = 0; k < n; ++k) sim.add_particle(2 * kR * k, 0, kR, kRho, k == 0 ? kFixed : 0);
  for (int k = 0; k + 1 < n; ++k) sim.add_bond(k, k + 1, 1e15, 1e15);
  const double P = 0.05;  // N (per metre of depth)
  sim.set_external_load(n - 1, 0, -P, 0);
  for (int k = 0; k < 400; ++k) {
    sim.step(1000);
    if (k > 20 && sim.max_speed() < 1e-9) break;
  }
  const BondGeometry g = bond_geometry(sp.contact.bond, kR, kR);
  const double L = 2 * kR * (n - 1);
  const double EI = sp.contact.bond.modulus_Pa * g.inertia_m4;  // k̄ₙĪ·(2R) = ĒĪ
  const double bending = P * L * L * L / (3 * EI);
  const double shear = (n - 1) * P / g.ks_area_N_m;  // Timoshenko term, 0.08 % here
  const double tip = -sim.particles().y[n - 1];
  INFO("tip " << tip << " m, Euler-Bernoulli " << bending << " m, + shear " << bending + shear);
  // Discrete beam (rotational springs at the joints): midpoint-rule error −1/(4N²) = −0.06 %.
  CHECK(tip == Approx(bending + shear).epsilon(0.01));
  CHECK(sim.breaks().empty());
}
