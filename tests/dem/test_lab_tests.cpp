// The lab rigs of dem/lab_tests.hpp on tiny specimens (Table 1 grains, ~150–250 particles):
// platen equilibrium and linearity of an unbreakable specimen, the biaxial servo reaching σ3,
// the stop rules after a peak, interruption through the observer, the Brazilian disk's centre
// stresses against the elastic closed form, and refused parameters.
#include "drillsim/dem/dem.hpp"
#include "drillsim/dem/lab_tests.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <numbers>

using namespace drillsim::dem;

namespace {

ContactModel rock(bool breakable) {
  ContactModel m = cutting_rock_model();
  // Lab practice (the lab scenes' defaults): local damping 0.7, no viscous dashpots.
  m.damping.local_alpha = 0.7;
  m.damping.normal_ratio = m.damping.shear_ratio = 0.0;
  if (!breakable) {
    m.bond.tensile_strength_Pa = Distribution::constant(1e12);
    m.bond.shear_strength_Pa = Distribution::constant(1e12);
  }
  return m;
}

const GeneratedSpecimen& box(double w, double h) {
  static std::map<std::pair<double, double>, GeneratedSpecimen> cache;
  auto it = cache.find({w, h});
  if (it != cache.end()) return it->second;
  SpecimenParams sp;
  sp.width_m = w;
  sp.height_m = h;
  sp.seed = 3;
  return cache.emplace(std::make_pair(w, h), generate_specimen(sp, rock(true))).first->second;
}

PlatenLoading loading(const ContactModel& m) {
  PlatenLoading L;
  L.strain_rate_1_s = 20.0;
  L.max_strain = 0.01;
  L.sample_strain = 2e-5;
  L.platen.modulus_Pa = m.linear.modulus_Pa;
  L.platen.stiffness_ratio = m.linear.stiffness_ratio;
  L.platen.friction = 0.0;
  L.probe_radius_m = 300e-6;
  return L;
}

SimulationParams sim_params(const ContactModel& m) {
  SimulationParams p;
  p.contact = m;
  p.time_step_factor = 0.2;
  return p;
}

}  // namespace

TEST_CASE("compression_test: an unbreakable specimen is loaded in equilibrium and linearly", "[dem][lab]") {
  const ContactModel m = rock(false);
  PlatenLoading L = loading(m);
  L.max_strain = 1.5e-3;
  std::size_t rows = 0;
  LabObserver obs;
  obs.sample = [&](const std::vector<double>& row) {
    CHECK(row.size() == kCompressionColumns.size());
    ++rows;
  };
  const LabResult r = compression_test(sim_params(m), box(5e-3, 10e-3).specimen, L, 0.0, std::nullopt, obs);
  CHECK(r.stop == "max strain");
  CHECK(rows == r.curve.size());
  CHECK(r.broken_tension + r.broken_shear == 0);
  CHECK(r.quasi_static(0.01));
  // Quasi-static: the two platens carry the same force (Newton's third law through the
  // specimen); within 2 % at the end of the loading.
  const auto& last = r.curve.back();
  CHECK(last[7] == Approx(last[8]).epsilon(0.02));
  // Linear elastic: the secant modulus at half the (end) stress equals the tangent over
  // [0.3, 0.7] of it within 5 %, and the Poisson-like ratio lies in (0, 0.5).
  CHECK(r.metrics.valid);
  CHECK(r.metrics.secant_modulus_Pa == Approx(r.metrics.tangent_modulus_Pa).epsilon(0.05));
  CHECK(r.metrics.poisson_ratio > 0.0);
  CHECK(r.metrics.poisson_ratio < 0.5);
}

TEST_CASE("compression_test: a bonded specimen fails and the test stops past its peak", "[dem][lab]") {
  const ContactModel m = rock(true);
  const LabResult r = compression_test(sim_params(m), box(5e-3, 10e-3).specimen, loading(m), 0.0);
  REQUIRE(r.peak_reached);
  const double q_end = r.curve.back()[6], e_end = r.curve.back()[2];
  if (r.stop == "post-peak drop") {
    CHECK(q_end <= 0.7 * r.metrics.peak_q_Pa);
  } else {
    REQUIRE(r.stop == "post-peak strain");
    CHECK(e_end >= r.metrics.peak_strain + 0.005);
  }
  CHECK(r.broken_tension + r.broken_shear > 0);
  CHECK(r.breaks.size() == r.broken_tension + r.broken_shear);
}

TEST_CASE("compression_test: the biaxial servo consolidates the platens to sigma3", "[dem][lab]") {
  const ContactModel m = rock(false);
  PlatenLoading L = loading(m);
  L.max_strain = 3e-4;
  const double s3 = 5e6;
  const LabResult r = compression_test(sim_params(m), box(5e-3, 10e-3).specimen, L, s3);
  REQUIRE(r.consolidated);
  CHECK(r.consolidation_steps > 0);
  // First row of the deviatoric loading: both platen stresses at σ3 within the 1 % tolerance
  // (the row is taken at the step the servo stopped).
  CHECK(r.curve.front()[7] == Approx(s3).epsilon(0.011));
  CHECK(r.curve.front()[8] == Approx(s3).epsilon(0.011));
}

TEST_CASE("compression_test: the observer's progress stops the test as interrupted", "[dem][lab]") {
  const ContactModel m = rock(true);
  int calls = 0;
  std::string phase;
  LabObserver obs;
  obs.begin_phase = [&](const std::string& p, double, const std::string&) { phase = p; };
  obs.progress = [&](double) { return ++calls < 5; };
  const LabResult r = compression_test(sim_params(m), box(5e-3, 10e-3).specimen, loading(m), 0.0, std::nullopt, obs);
  CHECK(phase == "loading");
  CHECK(r.interrupted);
  CHECK(r.stop == "interrupted");
  CHECK_FALSE(r.peak_reached);
  CHECK(r.curve.size() == 6);  // the first row and one after each of the 5 progress calls
}

TEST_CASE("brazilian_test: centre stresses of an elastic disk follow the closed form", "[dem][lab]") {
  // Timoshenko & Goodier §41: two opposed line loads F on a disk of diameter D give at the
  // centre sigma_xx = 2F/(pi D t) (tension) and sigma_yy = -6F/(pi D t). Measured: the
  // Love-Weber stress of the particles within 0.3 R of the centre (porosity-corrected), at the
  // end of the loading of an unbreakable disk of ~16 grains across.
  const ContactModel m = rock(false);
  const GeneratedSpecimen& g = box(10e-3, 10e-3);
  const Specimen disk = brazilian_disk(g.specimen, 9.5e-3);
  PlatenLoading L = loading(m);
  L.platen.friction = 0.5;  // jaws: a disk of few grains rolls between frictionless platens
  L.max_strain = 1e-3;
  double sxx = 0, syy = 0, F = 0, D = 0;
  LabObserver obs;
  obs.snapshot_every = 1000000000;  // only the final state (snapshot at the end of the test)
  obs.snapshot = [&](const Simulation& sim, long) {
    const Particles& p = sim.particles();
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    for (std::size_t i = 0; i < p.size(); ++i)
      x0 = std::min(x0, p.x[i] - p.radius[i]), x1 = std::max(x1, p.x[i] + p.radius[i]),
      y0 = std::min(y0, p.y[i] - p.radius[i]), y1 = std::max(y1, p.y[i] + p.radius[i]);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    D = y1 - y0;
    const auto st = sim.particle_stress(0.0);
    double vol = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (std::hypot(p.x[i] - cx, p.y[i] - cy) < 0.3 * 0.5 * D) {
        const double v = std::numbers::pi * p.radius[i] * p.radius[i];
        sxx += st[i].xx * v, syy += st[i].yy * v, vol += v;
      }
    const double area = vol / (1.0 - g.porosity);
    sxx /= area, syy /= area;
    F = 0.5 * (-sim.wall_load(0).fy_N + sim.wall_load(1).fy_N);
  };
  const LabResult r = brazilian_test(sim_params(m), disk, L, std::nullopt, obs);
  INFO("stop " << r.stop << " at strain " << r.curve.back()[3]);
  REQUIRE(r.stop == "max strain");
  REQUIRE(F > 0);
  (void)D;
  const double unit = 2.0 * F / (std::numbers::pi * r.initial_height_m * kDepth_m);
  INFO("sigma_xx / (2F/(pi D t)) = " << sxx / unit << ", sigma_yy / (2F/(pi D t)) = " << syy / unit);
  // The compressive centre stress follows the continuum within 15 % (measured: -3.26 against
  // -3 at the centre, the closed form's average over the region is ~-3.1); the tension is
  // there but lower than the continuum's (measured 0.64 of it; the region's average of the
  // closed form is ~0.85): a disk 16 grains across carries part of the splitting load in
  // force chains around the centre.
  CHECK(syy / unit == Approx(-3.0).margin(0.45));
  CHECK(sxx / unit > 0.4);
  CHECK(sxx / unit < 1.0);
  // The rig's sigma_t column is 2F/(pi D t) of the same force.
  CHECK(r.curve.back()[7] == Approx(unit).epsilon(1e-9));
}

TEST_CASE("brazilian_test: a bonded disk fails below the bond tensile strength", "[dem][lab]") {
  // The macroscopic sigma_t of the assembly lies below the mean bond strength (stress
  // concentrates at the grain contacts); the rig stops after the 30 % drop.
  const ContactModel m = rock(true);
  const Specimen disk = brazilian_disk(box(10e-3, 10e-3).specimen, 9.5e-3);
  PlatenLoading L = loading(m);
  L.platen.friction = 0.5;
  const LabResult r = brazilian_test(sim_params(m), disk, L);
  REQUIRE(r.peak_reached);
  CHECK(r.broken_tension + r.broken_shear > 0);
  CHECK(r.breaks.size() == r.broken_tension + r.broken_shear);
  CHECK(r.curve.back()[7] <= 0.7 * r.metrics.peak_q_Pa);
  CHECK(r.metrics.peak_q_Pa > 0);
  CHECK(r.metrics.peak_q_Pa < m.bond.tensile_strength_Pa.mean);
}

TEST_CASE("lab rigs refuse bad parameters", "[dem][lab]") {
  const ContactModel m = rock(true);
  const Specimen& s = box(5e-3, 10e-3).specimen;
  CHECK_THROWS_AS(compression_test(sim_params(m), s, loading(m), -1.0), ParameterError);
  PlatenLoading L = loading(m);
  L.sample_strain = 0.02;  // above max_strain
  CHECK_THROWS_AS(compression_test(sim_params(m), s, L, 0.0), ParameterError);
  CHECK_THROWS_AS(brazilian_disk(s, 6e-3), ParameterError);   // larger than the 5 mm side
  CHECK_THROWS_AS(brazilian_disk(s, 0.8e-3), ParameterError);  // fewer than 10 particles
}
