#pragma once
// Specimen generator (docs/DESIGN.md §2): seeded, reproducible dense packing of disks in a rectangle,
// bonds installed between touching particles, relaxed under a confining pressure.
//
// Method (radius expansion with stress installation, as PFC's): N disks are drawn from the
// radius distribution until their area is (1 − n₀)·W·H with n₀ = 0.16 (or the target); they are
// placed at random without overlap at half size inside four frictionless walls, grown to full
// size over growth_steps (frictionless, damped), and then all radii are scaled together until
// the mean wall stress equals install_stress_Pa (a small isotropic stress, so bonds are not
// installed over large overlaps that would break them on release). The porosity is the result
// 1 − ΣπR²/(WH) of that jammed packing; a target_porosity > 0 further than porosity_tolerance
// from it is refused as unreachable. Bonds are installed with the model's gap tolerance, the
// walls removed, and the specimen relaxed under the pressure boundary (confining_pressure_Pa,
// may be 0) until the largest speed falls below relax_speed_m_s.
#include "drillsim/dem/laws.hpp"
#include "drillsim/dem/random.hpp"
#include "drillsim/dem/specimen.hpp"

#include <cstdint>
#include <string>

namespace drillsim::dem {

struct SpecimenParams {
  double width_m = 0.02;   ///< W; > 0
  double height_m = 0.02;  ///< H; > 0
  /// Radius [m]: Table 1 "300 ± 75 µm", uniform (seed §3.4.2: "a uniform distribution").
  Distribution radius_m = Distribution::uniform(300e-6, 75e-6);
  double density_kg_m3 = 2630.0;  ///< ρ (Table 1)
  /// 0 = whatever the jammed packing gives; else n in [0.10, 0.30] (random disk packings jam
  /// near 0.16–0.18; values below 0.10 are impossible without hexagonal order, 0.093).
  double target_porosity = 0.0;
  double porosity_tolerance = 0.02;  ///< |n − target| allowed
  double install_stress_Pa = 1e6;    ///< isotropic wall stress before bonding; > 0
  std::uint64_t seed = 1;
  double confining_pressure_Pa = 0.0;  ///< relaxation pressure on the outer chain; ≥ 0
  int threads = 1;
  std::size_t growth_steps = 4000;      ///< steps of radius growth; ≥ 100
  std::size_t max_relax_steps = 6000;   ///< cap for each settling phase
  double relax_speed_m_s = 5e-3;        ///< settled when the largest speed is below this
  int group = 0;                        ///< group id given to every particle
  void validate(const std::string& prefix = "specimen.") const;
  /// The case-facing table (docs/DESIGN.md §7): the grain fields (radius_m ... density_kg_m3,
  /// the case's [rock]) first, then the specimen's. threads and the growth/relaxation numerics
  /// are not case fields.
  static const params::Descriptor<SpecimenParams>& descriptor();
};

struct GeneratedSpecimen {
  Specimen specimen;              ///< relaxed, bonded (when the model has bonds), at rest
  double porosity = 0.0;          ///< 1 − ΣπR²/(WH) of the packing in the walls
  double coordination = 0.0;      ///< mean contacts per particle before bonding
  double mean_overlap_ratio = 0.0;///< mean overlap/R̄ of touching pairs before bonding
  double wall_stress_Pa = 0.0;    ///< mean wall stress reached before bonding
  std::size_t bonds = 0;          ///< installed
  std::size_t steps = 0;          ///< DEM steps used in total
};

/// Build a specimen with the given contact model (its bond parameters and damping are used
/// for the bonded relaxation; packing is frictionless with local damping 0.7).
/// Throws ParameterError for invalid parameters or an unreachable porosity target.
GeneratedSpecimen generate_specimen(const SpecimenParams& p, const ContactModel& model);

}  // namespace drillsim::dem
