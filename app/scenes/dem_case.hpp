#pragma once
#include <algorithm>
// Case tables of the DEM scenes ([rock], [specimen], [dem]) → dem/ parameter structs, shared by
// every DEM scene (the lab tests here, the cutting scene later). The only place that knows both
// the case schema and the engine's structs; engine ParameterErrors become InputErrors that name
// the case file, the case field, its value and the allowed range (exit code 2).
#include "drillsim/app/case.hpp"
#include "drillsim/dem/cutting_control.hpp"
#include "drillsim/dem/dem.hpp"
#include "drillsim/dem/lab_tests.hpp"

#include <string>

namespace drillsim::app {

/// Register [rock], [specimen], [dem] (shared) and [loading], [biaxial] (lab tests).
void register_dem_tables(SchemaRegistry& r);
/// Register the tables and the scenes dem_ucs and dem_biaxial.
void register_dem_scenes();
/// Register the scene dem_calibrate and its tables.
void register_dem_calibrate();

/// The tables every DEM scene reads.
inline const std::vector<std::string> kDemTables{"rock", "specimen", "dem"};

/// What a fidelity preset sets (each only when the case does not give the field itself).
struct FidelityPreset {
  std::string name;
  double radius_scale;      ///< × the Table 1 radius distribution (rock.radius_m, radius_spread_m)
  double time_step_factor;  ///< dem.time_step_factor
  double width_m, height_m; ///< specimen.width_m, specimen.height_m
};
FidelityPreset fidelity_preset(const std::string& name);  ///< draft, standard, fine

/// Everything a DEM scene needs from [rock], [specimen], [dem], validated.
struct DemSetup {
  std::string file;               ///< case file (for messages)
  std::string fidelity;
  dem::ContactModel model;
  dem::SpecimenParams specimen;   ///< generating parameters (threads excluded from the hash)
  dem::SimulationParams sim;      ///< contact = model, seed = specimen.seed
  /// [rock]'s rate model (kind and slopes; yield_overlap_ref_m = the contact's yield_overlap_m).
  dem::CuttingRateModel rate;
  double rate_speed_m_s = 0.0;    ///< speed the lab scenes evaluate the rate model at
  std::string specimen_file;      ///< "" = cache by hash
  std::string cache_dir;           ///< specimen_cache_dir()
  bool reuse = true;
  long snapshot_every = 0;        ///< steps between snapshots; 0 = off
  bool snapshot_bonds = true;
  double critical_step_s = 0.0;   ///< of the smallest particle the radius distribution allows
  bool threads_given = false;     ///< dem.threads in the case (else a single-simulation scene uses --threads)
  /// A single-simulation scene (dem_cut, dem_ucs, dem_biaxial) runs its one simulation on the
  /// run's --threads N when the user gave it and the case does not name dem.threads; without
  /// either it runs on one thread (OpenMP threads spin at every barrier: on a busy machine two
  /// threads were many times slower than one, docs/DEM_CALIBRATION.md). Ensembles run one
  /// simulation per thread.
  void use_run_threads(int run_threads, bool given) {
    if (threads_given || !given || run_threads < 1) return;
    sim.threads = std::min(run_threads, 256);
  }
};

/// Where cached specimens go (docs/FILE_SAFETY.md): specimen.cache_dir when given, else
/// $DRILLSIM_SPECIMEN_CACHE when set, else OUT/specimens in the run's output directory.
std::string specimen_cache_dir(const Case& c);

/// Output estimate of a DEM scene before any work (docs/FILE_SAFETY.md): rows × cols × 8 bytes
/// of series plus, with dem.snapshot_every_steps, one snapshot per that many of `steps` at
/// ~250 bytes per particle (measured: 206 on the tiny UCS case with its XDMF); the particle
/// count from the specimen area at porosity 0.16. InputError past the output limit.
void check_dem_output(const Case& c, const DemSetup& s, const std::string& scene, double rows, double cols,
                      double steps);
/// The time step a DEM run will take at most as small as (time_step_s, or the factor times the
/// critical step of the smallest particle): step counts from it are upper estimates.
double dem_step_estimate_s(const DemSetup& s);

/// The case's [rock] table over the rock file it names (rock.file): the file's fields are the
/// defaults, the case's given fields override them. Without a file, the case's table.
CaseTable rock_table(const Case& c);

/// Platen loading of the lab rigs from [loading] ([biaxial] too when biaxial): platen modulus
/// 0 = the rock's contact modulus, probe radius 0 = the mean particle radius.
dem::PlatenLoading lab_loading(const Case& c, const DemSetup& s, bool biaxial);

/// Disk diameter of the Brazilian test: brazilian.diameter_m, or (0) the smaller side of the
/// specimen box; InputError above that side or below 8 mean radii.
double brazilian_diameter(const Case& c, const DemSetup& s);

/// Read and validate the shared DEM tables: schema-level ranges were checked by load_case; this
/// adds the cross-field checks and the engine's own validation (incl. an explicit Δt against the
/// critical step). Throws InputError.
DemSetup dem_setup(const Case& c);

/// Rethrow an engine ParameterError as the app's InputError, naming the case field the engine
/// field came from (falls back to the engine's message after the file name).
[[noreturn]] void throw_input_error(const Case& c, const dem::ParameterError& e);

/// Rate factors at the lab-scene speed (strategy C scales σ_c, D sets δ_p; none: neutral).
dem::RateFactors lab_rate_factors(const DemSetup& s);

}  // namespace drillsim::app
