// Uses the installed drillsim libraries: the first torsional mode of a uniform pipe clamped at
// the top and free at the bottom against its closed form f1 = sqrt(G/rho) / (4 L), and a DEM
// contact stiffness against kn = E t for equal radii (docs/DESIGN.md §2). Exit 0 when both hold.
#include "drillsim/coupling/force_map.hpp"
#include "drillsim/dem/laws.hpp"
#include "drillsim/drillstring/system.hpp"
#include "drillsim/labtest/analysis.hpp"

#include <cmath>
#include <cstdio>

int main() {
  namespace ds = drillsim::ds;
  ds::StringParams p;
  ds::Section s;
  s.name = "pipe";
  s.length_m = 1000.0;
  s.od_m = 0.127;
  s.id_m = 0.1086;
  s.max_element_m = 1.0;
  p.sections.push_back(s);
  p.top.mode = ds::TopMode::Prescribed;
  p.bit.inertia_kg_m2 = 1e-6;  // a free end
  const double f1 = ds::torsional_mode_frequency_Hz(p, 1);
  const double exact = std::sqrt(s.shear_modulus_Pa / s.density_kg_m3) / (4 * s.length_m);
  const double kn = drillsim::dem::contact_normal_stiffness(62e9, 3e-4, 3e-4);
  std::printf("f1 = %.6f Hz (closed form %.6f Hz), kn = %.4g N/m\n", f1, exact, kn);
  // Lumped mass, 1000 elements: the discretisation error of the first mode is ~1e-6.
  const bool ok = std::fabs(f1 / exact - 1) < 1e-4 && std::fabs(kn / 62e9 - 1) < 1e-12;
  return ok ? 0 : 1;
}
