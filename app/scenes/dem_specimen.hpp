#pragma once
// Specimen files (HDF5) and the specimen cache of the DEM scenes. A generated specimen is saved
// with its generating parameters (as canonical text and its 64-bit FNV-1a hash), its porosity
// and the code version; a later run asking for the same parameters loads it instead of
// generating again. Save/load is exact (native doubles), so a reused specimen gives the same
// results bit for bit.
//
// Layout: /specimen (attributes: format, drillsim_version, parameters, hash, porosity,
// coordination, mean_overlap_ratio, wall_stress_Pa, bonds_installed, generation_steps,
// generation_wall_s), /specimen/particles/{x, y, radius, theta, density, vx, vy, omega, flags,
// group}, /specimen/bonds/{i, j, sigma_c_Pa, tau_c_Pa, fn_N, fs_N, m_Nm, intact},
// /specimen/contacts/{i, j, fs_N, delta_max_m, moment_N_m}.
#include "dem_case.hpp"

#include <string>

namespace drillsim::app {

struct SpecimenInfo {
  std::string parameters;    ///< canonical text of the generating parameters
  std::string hash;          ///< 16 hex digits of FNV-1a 64 over parameters
  std::string code_version;  ///< drillsim version that generated it
  double porosity = 0.0, coordination = 0.0, mean_overlap_ratio = 0.0, wall_stress_Pa = 0.0;
  double bonds_installed = 0.0, generation_steps = 0.0, generation_wall_s = 0.0;
};

/// Canonical "key = value" text of everything generate_specimen depends on (not threads).
std::string specimen_parameters_text(const dem::SpecimenParams& p, const dem::ContactModel& m);
std::string fnv1a_hex(const std::string& text);

/// Write path atomically (path.tmp<pid>, then rename). Throws std::runtime_error.
void save_specimen(const std::string& path, const dem::Specimen& s, const SpecimenInfo& info);
/// Throws std::runtime_error for a missing or malformed file.
dem::Specimen load_specimen(const std::string& path, SpecimenInfo* info = nullptr);

struct ObtainedSpecimen {
  dem::Specimen specimen;
  SpecimenInfo info;
  std::string source;  ///< generated, cache, file
  std::string path;    ///< the file it was saved to or loaded from
  bool matches_case = true;  ///< the file's parameters are the case's (false only for a named file)
};

/// What obtain_specimen would refuse, checked before any work (also by `drillsim check`): a
/// specimen.file that is a directory, exists but does not load, or cannot be saved; a cache
/// directory that is a file. A loadable specimen.file becomes an input of the run.
void check_specimen_source(const Case& c, const DemSetup& s);

/// The specimen the case asks for: a named file, a cache hit, or a fresh generation (saved).
/// Engine errors during generation (e.g. an unreachable porosity target) become InputErrors.
ObtainedSpecimen obtain_specimen(const Case& c, const DemSetup& s);

}  // namespace drillsim::app
