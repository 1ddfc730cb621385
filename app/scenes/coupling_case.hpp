#pragma once
// App side of coupling/: force-map files (HDF5), bit-design files (TOML), the [bit_rock]
// law = "map" options, and the coupling scenes (force_map, torque_curve, bit_compare). The only
// place that knows both the case/file formats and the coupling structs. Bad files are
// InputErrors naming the file (exit code 2).
#include "drillsim/app/case.hpp"
#include "drillsim/coupling/bit_design.hpp"
#include "drillsim/coupling/force_map.hpp"
#include "drillsim/coupling/map_bit_law.hpp"
#include "drillsim/coupling/sweep.hpp"
#include "drillsim/coupling/synthetic.hpp"
#include "drillsim/coupling/uncertainty.hpp"

#include <cmath>
#include <functional>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace drillsim::ds {
class StabilityAnalyzer;
}

namespace drillsim::app {

// ── files ──
/// A path from the case: absolute, or relative to the case file's directory.
std::string case_relative(const Case& c, const std::string& p);

/// Force-map file layout (docs/COUPLING.md): root attributes schema = "drillsim.force_map",
/// schema_version = 1; /axes/speed_m_s, /axes/doc_m (and optionally /axes/wear_m) with unit
/// attributes; /ft_N_m, /fn_N_m, /ft_se_N_m, /fn_se_N_m shaped (speed, doc[, wear]) in N/m;
/// /provenance attributes. Written to PATH.tmp and renamed.
void write_map_file(const std::string& path, const coupling::ForceMapData& m);
/// Throws InputError for a missing file, a file that is not HDF5, the wrong schema, a missing
/// axis or dataset, a wrong unit or shape, or invalid values (naming `what`, e.g. the field).
coupling::ForceMapData read_map_file(const std::string& path, const std::string& what);
/// The analytic point runner's parameters from [force_map.analytic] (coupling/synthetic.hpp).
coupling::SyntheticRateParams analytic_runner_params(const Case& c);

/// Bit design TOML (docs/COUPLING.md): name, radius_m, blades, optional [defaults] for cutter
/// fields, and [[cutter]] items. Throws InputError naming the file and the entry.
coupling::BitDesign read_bit_file(const std::string& path, const std::string& what);

// ── [bit_rock] law = "map" ──
/// Map options from [bit_rock] (slopes and extrapolation per axis end).
coupling::MapOptions map_options(const Case& c, const std::string& label);
/// The map-based bit law from [bit_rock] (map_file, bit_file unless overridden), checked against
/// [bit] (radius, blades) and the map's cutter geometry. Throws InputError.
std::shared_ptr<coupling::MapBitLaw> map_bit_law(const Case& c, const std::string& map_file = {},
                                                 const std::string& bit_file = {});
/// Check that the constant-WOB operating points the scenes of this case will ask for lie inside
/// the map (top_drive.rpm × axial.wob_N, the [stability] window edges), with the drill-string
/// solver's own bracketing as well; throws InputError with the reason and the remedy.
void check_map_window(const Case& c, const coupling::MapBitLaw& law);
/// The slope errors of a map law per [bit_rock] map_errors / map_error_method (nullptr: not a
/// map law, map_errors = "ignore", or a map without errors — then *note says why, and
/// map_errors = "require" is an InputError naming the map file).
std::unique_ptr<coupling::SlopeErrors> slope_errors(const Case& c, const ds::BitRockLaw& law, std::string* note);
/// The decision of slope_errors without building anything: the map law whose errors are to be
/// carried, or nullptr (with *note, or the InputError of map_errors = "require").
const coupling::MapBitLaw* map_law_with_errors(const Case& c, const ds::BitRockLaw& law, std::string* note);

// ── force_map point runners ──
/// A named way to compute one sweep point. make() reads its tables from the case (listed in
/// `tables`, which the force_map scene then accepts), validates them (InputError) and returns a
/// thread-safe, deterministic runner; doc (optional) receives a one-line description for the
/// map's provenance. The `analytic` runner is built in; `dem_cut` plugs in the same way.
struct PointRunnerFactory {
  std::string name, doc;
  std::vector<std::string> tables;
  std::function<coupling::PointRunner(const Case&, std::string* doc)> make;
};
/// Register (or replace) a runner; call before register_coupling_scenes().
void add_point_runner(PointRunnerFactory f);

/// Registers the coupling tables and the scenes force_map, torque_curve, bit_compare.
void register_coupling_scenes();

}  // namespace drillsim::app
