#include "drillsim/dem/step_estimate.hpp"

#include "drillsim/dem/walls.hpp"

namespace drillsim::dem {

double smallest_grain_critical_step(const SimulationParams& n, const SpecimenParams& g) {
  SimulationParams probe = n;
  probe.time_step_s = 0.0;
  Simulation sim(probe);
  const ContactModel& m = n.contact;
  const double r = 0.98 * g.radius_m.min_value();
  sim.add_particle(0.0, 0.0, r, g.density_kg_m3);
  sim.add_particle(2.0 * r, 0.0, r, g.density_kg_m3);
  if (m.bond.enabled) sim.add_bond(0, 1, m.bond.tensile_strength_Pa.mean, m.bond.shear_strength_Pa.mean);
  LineWall w;
  w.py_m = -2.0 * r;
  w.law.modulus_Pa = m.linear.modulus_Pa;
  sim.add_wall(w);
  return sim.critical_time_step();
}

}  // namespace drillsim::dem
