// The critical step of a specimen's smallest grain (dem/step_estimate.hpp): a 2D grain of
// radius r has m ∝ r², contact and bond springs independent of r (kₙ ≤ E t, k̄ₙĀ ≤ Ē λ t) and
// rotational inertia and springs ∝ r², so every √(m/k) ∝ r: halving the radii halves the step;
// a bond only stiffens the pair; the wider distribution's smaller grains set the step.
#include "drillsim/dem/dem.hpp"
#include "drillsim/dem/step_estimate.hpp"

#include <catch2/catch.hpp>

using namespace drillsim::dem;

TEST_CASE("smallest-grain critical step: proportional to the grain size, lowered by bonds", "[step]") {
  SimulationParams n;
  n.contact = cutting_rock_model();
  SpecimenParams g;
  g.radius_m = Distribution::uniform(300e-6, 75e-6);
  const double dt = smallest_grain_critical_step(n, g);
  REQUIRE(dt > 0.0);
  SpecimenParams half = g;
  half.radius_m = Distribution::uniform(150e-6, 37.5e-6);
  CHECK(smallest_grain_critical_step(n, half) == Approx(0.5 * dt).epsilon(1e-9));
  // The smallest grain of a wider distribution (150 um instead of 225 um): 2/3 of the step.
  SpecimenParams wide = g;
  wide.radius_m = Distribution::uniform(300e-6, 150e-6);
  CHECK(smallest_grain_critical_step(n, wide) == Approx(dt * 150.0 / 225.0).epsilon(1e-9));
  SimulationParams unbonded = n;
  unbonded.contact.bond.enabled = false;
  CHECK(smallest_grain_critical_step(unbonded, g) >= dt);
  // A given time step does not enter it.
  SimulationParams given = n;
  given.time_step_s = 1.0;
  CHECK(smallest_grain_critical_step(given, g) == dt);
}
