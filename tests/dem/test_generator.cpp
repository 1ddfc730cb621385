// Specimen generator: porosity, jamming, bonds, reproducibility, speed; refused targets.
#include "drillsim/dem/dem.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <string>

using namespace drillsim::dem;

TEST_CASE("generator builds a dense bonded specimen from Table 1 radii", "[generator]") {
  SpecimenParams sp;
  sp.width_m = 0.02;
  sp.height_m = 0.02;
  sp.target_porosity = 0.0;
  sp.seed = 7;
  ContactModel cm;
  cm.bond.enabled = true;
  const auto t0 = std::chrono::steady_clock::now();
  const GeneratedSpecimen g = generate_specimen(sp, cm);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  WARN("generated " << g.specimen.size() << " particles, " << g.bonds << " bonds, coordination " << g.coordination
                    << ", porosity " << g.porosity << ", wall stress " << g.wall_stress_Pa << ", mean overlap " << 100 * g.mean_overlap_ratio << " % R, " << g.steps << " steps, " << wall_s
                    << " s");
  CHECK(g.specimen.size() > 1000u);
  CHECK(g.porosity > 0.12);
  CHECK(g.porosity < 0.22);
  CHECK(g.wall_stress_Pa > 0.2e6);  // installation stress 1 MPa, small against σ_c = 125 MPa
  CHECK(g.wall_stress_Pa < 2e6);
  CHECK(g.mean_overlap_ratio < 1e-3);
  CHECK(g.coordination >= 3.0);
  CHECK(g.bonds > g.specimen.size());
  for (double r : g.specimen.radius) {
    CHECK(r >= 225e-6 * 0.99);  // Table 1 uniform 300 ± 75 µm, scaled < 1 % by the installation
    CHECK(r <= 375e-6 * 1.01);
  }
}

TEST_CASE("generator is reproducible, relaxes under pressure and refuses impossible targets", "[generator]") {
  SpecimenParams sp;
  sp.width_m = 0.008;
  sp.height_m = 0.008;
  sp.seed = 3;
  sp.confining_pressure_Pa = 20.68e6;
  ContactModel cm;
  cm.bond.enabled = true;
  const GeneratedSpecimen a = generate_specimen(sp, cm), b = generate_specimen(sp, cm);
  REQUIRE(a.specimen.size() == b.specimen.size());
  CHECK(a.specimen.x == b.specimen.x);
  CHECK(a.specimen.y == b.specimen.y);
  CHECK(a.bonds == b.bonds);
  // Relaxed under 3000 psi: the stored bonds carry the confinement (compression on average).
  double fn = 0;
  for (const auto& bd : a.specimen.bonds) fn += bd.state.fn_N;
  CHECK(fn > 0);
  sp.target_porosity = 0.05;
  CHECK_THROWS_AS(generate_specimen(sp, cm), ParameterError);
  try {
    generate_specimen(sp, cm);
  } catch (const ParameterError& e) {
    CHECK(std::string(e.what()).find("target_porosity") != std::string::npos);
    CHECK(std::string(e.what()).find("0.05") != std::string::npos);
  }
  sp.target_porosity = 0.28;  // allowed range, but the packing jams far denser
  try {
    generate_specimen(sp, cm);
    FAIL("expected ParameterError");
  } catch (const ParameterError& e) {
    INFO(e.what());
    CHECK(std::string(e.what()).find("jams at porosity") != std::string::npos);
  }
}
