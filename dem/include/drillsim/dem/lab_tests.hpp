#pragma once
// Laboratory rigs of the DEM library (docs/DESIGN.md §2, docs/DEM_CALIBRATION.md): a bonded
// specimen between two rigid line-wall platens under strain control.
//
// compression_test: uniaxial (σ3 = 0) or 2D triaxial ("biaxial": σ3 on the left and right
// surface chains by the pressure boundary, after an isotropic consolidation of the platens by a
// servo). Sign convention (rock mechanics): compression and shortening positive; σ_axial =
// mean platen force / (current width × t), q = σ_axial − σ3, ε_axial = (H0 − H)/H0 from the
// platen gap, ε_lateral = (W0 − W)/W0 from the surface-chain width, ε_vol = 1 − WH/(W0H0);
// H0, W0 at the start of the deviatoric loading.
//
// brazilian_test: indirect tensile (Brazilian) test of a disk between flat platens; the
// splitting tensile strength is σ_t = 2 F_peak/(π D t) (ISRM 1978 suggested method; the
// elastic disk under two opposed line loads has σ_xx = 2F/(πDt) tension and σ_yy = −6F/(πDt)
// at its centre, Timoshenko & Goodier, Theory of Elasticity, §41).
//
// The rigs own their Simulation; outputs, progress and snapshots go through the observer, so
// the library stays free of files (the app layer writes what the observer hands it).
#include "drillsim/dem/lab_fits.hpp"
#include "drillsim/dem/laws.hpp"
#include "drillsim/dem/simulation.hpp"
#include "drillsim/dem/specimen.hpp"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace drillsim::dem {

/// Platen loading shared by the rigs. Strains of the Brazilian test are platen approach / D.
struct PlatenLoading {
  double strain_rate_1_s = 5.0;        ///< each platen moves at rate × H0/2
  double max_strain = 0.02;            ///< stop at this axial strain
  double stop_drop_fraction = 0.3;     ///< stop once q fell to (1 − this) × peak after the peak
  double post_peak_strain = 0.005;     ///< stop this far past the peak without the drop
  double sample_strain = 1e-5;         ///< axial strain between samples
  double max_kinetic_ratio = 0.01;     ///< quasi-static criterion (kinetic/elastic before the peak)
  WallLaw platen;                      ///< platen contact law (modulus, κ, friction, damping)
  // Biaxial only:
  double consolidation_tolerance = 0.01;  ///< platen stress within this fraction of σ3 ends it
  long consolidation_max_steps = 400000;
  double probe_radius_m = 0.0;         ///< surface-chain probe radius (> 0)
  long redetect_every = 100;           ///< steps between surface-chain detections
  double density_kg_m3 = 2630.0;       ///< grain density (wave speed of the servo)
  void validate() const;               ///< throws ParameterError
};

/// Progress, samples and snapshots of a rig (every member optional).
struct LabObserver {
  std::function<void(const std::string& phase, double total, const std::string& unit)> begin_phase;
  std::function<bool(double value)> progress;  ///< false: stop the test (interrupted)
  std::function<void()> end_phase;
  std::function<void(const Simulation&)> started;  ///< rig set up, before the first step
  long snapshot_every = 0;                          ///< with snapshot: steps between snapshots
  std::function<void(const Simulation&, long step)> snapshot;
  std::function<void(const std::vector<double>& row)> sample;  ///< one curve row (columns below)
};

/// Columns of a compression curve row.
inline const std::vector<std::string> kCompressionColumns{
    "step", "time_s", "axial_strain", "lateral_strain", "volumetric_strain", "axial_stress_Pa",
    "deviatoric_stress_Pa", "bottom_stress_Pa", "top_stress_Pa", "width_m", "height_m", "broken_tension",
    "broken_shear", "kinetic_J", "elastic_J"};
inline const std::vector<std::string> kCompressionUnits{"-", "s", "-", "-", "-", "Pa", "Pa", "Pa",
                                                        "Pa", "m", "m", "-", "-", "J", "J"};

/// What a rig returns.
struct LabResult {
  double sigma3_Pa = 0.0;
  CurveMetrics metrics;        ///< of q (compression) or of σ_t (Brazilian) against ε_axial
  double max_kinetic_ratio = 0.0;  ///< largest kinetic/elastic on the loaded pre-peak curve
  bool consolidated = true;
  long consolidation_steps = 0, steps = 0;
  double particle_steps = 0.0;
  std::size_t broken_tension = 0, broken_shear = 0;
  std::string stop;            ///< post-peak drop, post-peak strain, max strain, interrupted
  bool interrupted = false;
  bool peak_reached = false;   ///< the stress fell after its maximum
  double time_step_s = 0.0;
  int rolling_substeps = 1;
  double initial_height_m = 0.0, initial_width_m = 0.0;  ///< H0, W0 (Brazilian: D, D)
  std::vector<std::vector<double>> curve;  ///< rows of kCompressionColumns / kBrazilianColumns
  std::vector<BondBreak> breaks;
  bool quasi_static(double max_ratio) const { return max_kinetic_ratio <= max_ratio; }
};

/// Uniaxial (sigma3 = 0) or biaxial compression of `specimen`. rate: applied when given.
/// Throws ParameterError for invalid parameters (before any step).
LabResult compression_test(const SimulationParams& sim_params, const Specimen& specimen, const PlatenLoading& L,
                           double sigma3_Pa, const std::optional<RateFactors>& rate = std::nullopt,
                           const LabObserver& obs = {});

/// Columns of a Brazilian curve row: platen approach δ, ε = δ/D, F = mean platen force (per 1 m
/// depth), σ_t = 2F/(πDt).
inline const std::vector<std::string> kBrazilianColumns{
    "step", "time_s", "displacement_m", "axial_strain", "force_N", "bottom_force_N", "top_force_N",
    "tensile_stress_Pa", "broken_tension", "broken_shear", "kinetic_J", "elastic_J"};
inline const std::vector<std::string> kBrazilianUnits{"-", "s", "m", "-", "N", "N", "N", "Pa", "-", "-", "J", "J"};

/// The disk of diameter_m centred in the specimen's bounding box: the particles lying entirely
/// inside it and inside two flats at ±R cos α (the loaded arcs of 2α, as under the ISRM curved
/// jaws: a disk of few grains touching a flat platen with one grain rolls and slips), their
/// bonds kept (specimen_subset). For 2α ≤ 20° the centre stress stays within 3 % of 2F/(πDt)
/// (Hondros 1959, distributed load). Throws ParameterError if the disk is larger than the box,
/// α is outside [0, 30]° or fewer than 10 particles are kept.
Specimen brazilian_disk(const Specimen& s, double diameter_m, double flat_half_angle_deg = 10.0);

/// Brazilian test of a disk specimen (brazilian_disk): metrics.peak_q_Pa is σ_t, tangent and
/// secant "moduli" are dσ_t/dε; D = the initial platen gap.
LabResult brazilian_test(const SimulationParams& sim_params, const Specimen& disk, const PlatenLoading& L,
                         const std::optional<RateFactors>& rate = std::nullopt, const LabObserver& obs = {});

}  // namespace drillsim::dem
