// [bit_rock] law = "map": the map-based bit law from the case, with its consistency checks.
#include "coupling_case.hpp"

#include "drillsim/coupling/operating_point.hpp"
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/util/text.hpp"

#include <cmath>
#include <limits>
#include <cstdio>

namespace drillsim::app {

namespace cp = drillsim::coupling;

namespace {
using util::num;
bool has_table(const Case& c, const std::string& t) { return c.tables_.count(t) > 0; }
}  // namespace

cp::MapOptions map_options(const Case& c, const std::string& label) {
  const CaseTable& t = c.table("bit_rock");
  cp::MapOptions o;
  o.label = label;
  o.slopes = t.str("map_slopes") == "monotone" ? cp::SlopeRule::Monotone : cp::SlopeRule::FiniteDifference;
  o.speed = {cp::extrapolation_from_string(t.str("map_speed_low")), cp::extrapolation_from_string(t.str("map_speed_high"))};
  o.doc = {cp::extrapolation_from_string(t.str("map_doc_low")), cp::extrapolation_from_string(t.str("map_doc_high"))};
  const cp::Extrapolation w = cp::extrapolation_from_string(t.str("map_wear"));
  o.wear = {w, w};
  return o;
}

std::shared_ptr<cp::MapBitLaw> map_bit_law(const Case& c, const std::string& map_file, const std::string& bit_file) {
  const CaseTable& t = c.table("bit_rock");
  const std::string mf = map_file.empty() ? t.str("map_file") : map_file;
  const std::string bf = bit_file.empty() ? t.str("bit_file") : bit_file;
  if (mf.empty()) t.fail("map_file", "the force-map file (HDF5) when law = \"map\"", "no map file given");
  if (bf.empty()) t.fail("bit_file", "the bit design file (TOML) when law = \"map\"", "no bit design given");
  const std::string map_path = case_relative(c, mf), bit_path = case_relative(c, bf);
  c.add_input(map_path);  // a run never writes these (docs/FILE_SAFETY.md)
  c.add_input(bit_path);
  const cp::ForceMapData data =
      read_map_file(map_path, "named by " + (map_file.empty() ? std::string("bit_rock.map_file in ") + c.file() : c.file()));
  const cp::BitDesign bit =
      read_bit_file(bit_path, "named by " + (bit_file.empty() ? std::string("bit_rock.bit_file in ") + c.file() : c.file()));
  // The drill string's [bit] must describe the same bit (blades set the regenerative delay).
  const CaseTable& b = c.table("bit");
  if (b.integer("blades") != bit.blades)
    b.fail("blades", "= " + std::to_string(bit.blades) + ", the blade count of the bit design " + bit_path,
           "the string model's blade count (regenerative delay) must match the bit used by law = \"map\"");
  if (b.given("radius_m") && std::abs(b.real("radius_m") - bit.radius_m) > 0.005 * bit.radius_m)
    b.fail("radius_m", "= " + num(bit.radius_m) + " m (within 0.5 %), the radius of the bit design " + bit_path);
  if (t.str("map_geometry") == "check") {
    const auto mism = cp::geometry_mismatches(bit, data.provenance);
    if (!mism.empty())
      throw InputError(c.file() + ": bit design " + bit_path + " does not match the cutter geometry of the force map " +
                       map_path + ": " + mism.front() + (mism.size() > 1 ? " (and " + std::to_string(mism.size() - 1) + " more)" : "") +
                       "; use a map made for this cutter, or set bit_rock.map_geometry = \"ignore\"");
  }
  try {
    auto forces = std::make_shared<cp::ForceMap>(data, map_options(c, map_path));
    cp::MapLawOptions lo;
    lo.regularisation_rad_s = t.str("stick") == "event" ? 0.0 : t.real("regularisation_rad_s");
    return std::make_shared<cp::MapBitLaw>(forces, bit, lo, "map (" + bit.name + ")");
  } catch (const std::invalid_argument& e) {
    throw InputError(c.file() + ": bit_rock law = \"map\": " + e.what());
  }
}

void check_map_window(const Case& c, const cp::MapBitLaw& law) {
  constexpr double kRpm = 2 * M_PI / 60;
  std::vector<std::pair<double, double>> pts;  // (rpm, wob)
  const bool top = has_table(c, "top_drive") && has_table(c, "axial");
  const bool constant_wob = top && c.table("axial").str("mode") == "constant_wob";
  if (top) pts.emplace_back(c.table("top_drive").real("rpm"), c.table("axial").real("wob_N"));
  if (has_table(c, "stability") && top) {
    const CaseTable& s = c.table("stability");
    const double r0 = s.real("rpm_min"), r1 = s.real("rpm_max");
    const bool map = s.boolean("map");
    const double w0 = map ? s.real("wob_min_N") : c.table("axial").real("wob_N");
    const double w1 = map ? s.real("wob_max_N") : w0;
    // The window's corners and edge midpoints (WOB reach is monotone in speed for rising Fn(v)).
    for (double r : {r0, 0.5 * (r0 + r1), r1})
      for (double w : {w0, 0.5 * (w0 + w1), w1}) pts.emplace_back(r, w);
  }
  for (auto [rpm, wob] : pts) {
    if (!(wob > 0)) continue;
    try {
      (void)cp::solve_at_wob(law, rpm * kRpm, wob);
    } catch (const std::invalid_argument& e) {
      throw InputError(c.file() + ": bit_rock law = \"map\": the operating point " + num(rpm) + " rpm, " + num(wob) +
                       " N is beyond the force map: " + e.what() +
                       " (extend the map, choose an extrapolation, or narrow the window)");
    }
    if (!constant_wob) continue;
    try {
      (void)static_cast<const ds::BitRockLaw&>(law).doc_for_wob(rpm * kRpm, wob);
    } catch (const cp::MapRangeError& e) {
      throw InputError(c.file() + ": bit_rock law = \"map\": at " + num(rpm) + " rpm, " + num(wob) +
                       " N the drill-string model's constant-WOB solver, which brackets the depth of cut by doubling "
                       "from 0.1 mm/rev, leaves the force map's depth range: " + e.what() +
                       "; set bit_rock.map_doc_low = \"origin\" and map_doc_high = \"linear\", or extend the map's depth axis");
    }
  }
}

const cp::MapBitLaw* map_law_with_errors(const Case& c, const ds::BitRockLaw& law, std::string* note) {
  const auto* m = dynamic_cast<const cp::MapBitLaw*>(&law);
  if (!m) return nullptr;  // an analytic law is exact
  const CaseTable& t = c.table("bit_rock");
  const std::string mode = t.str("map_errors");
  if (mode == "ignore") {
    if (note) *note = "bit_rock.map_errors = \"ignore\": p_unstable is the nominal verdict (0 or 1)";
    return nullptr;
  }
  const auto* fm = dynamic_cast<const cp::ForceMap*>(&m->forces());
  if (!fm || !fm->data().has_errors()) {
    const std::string what = "the force map " + (fm ? fm->options().label : std::string("of the bit law")) +
                             " carries no standard errors (error_model '" +
                             (fm && !fm->data().provenance.error_model.empty() ? fm->data().provenance.error_model : "none") + "')";
    if (mode == "require")
      t.fail("map_errors", "\"use\" or \"ignore\" for this map", what + ", but the case requires errors");
    if (note) *note = what + ": the torque slope has no error and p_unstable is the nominal verdict (0 or 1)";
    return nullptr;
  }
  return m;
}

std::unique_ptr<cp::SlopeErrors> slope_errors(const Case& c, const ds::BitRockLaw& law, std::string* note) {
  const cp::MapBitLaw* m = map_law_with_errors(c, law, note);
  if (!m) return nullptr;
  const CaseTable& t = c.table("bit_rock");
  cp::SlopeErrorOptions o;
  o.sampled = t.str("map_error_method") == "sampled";
  o.samples = static_cast<int>(t.integer("map_error_samples"));
  o.seed = static_cast<std::uint64_t>(t.integer("map_error_seed"));
  try {
    return std::make_unique<cp::SlopeErrors>(*m, o);
  } catch (const std::invalid_argument& e) {
    throw InputError(c.file() + ": bit_rock map errors: " + e.what());
  }
}


}  // namespace drillsim::app
