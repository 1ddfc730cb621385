// Case-file tables of the DEM scenes and their conversion to dem/ parameter structs, both
// through the structs' descriptors (docs/DESIGN.md §7). Their defaults are the seed paper's
// Table 1 (Danby marble); the "±" of Table 1 is read as the half-width of a uniform radius
// distribution (seed §3.4.2: "a uniform distribution") and as one standard deviation (cut at
// ±3 sd) for the bond strengths and α_f, as the engine does.
#include "dem_case.hpp"
#include "dem_specimen.hpp"
#include "drillsim/app/described.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/dem/step_estimate.hpp"

#include <cmath>
#include <filesystem>
#include <cstdlib>
#include <limits>
#include <algorithm>
#include <map>
#include <numbers>

namespace drillsim::app {

namespace {
namespace fs = std::filesystem;
const params::Descriptor<dem::SpecimenParams>& specimen_desc() { return dem::SpecimenParams::descriptor(); }
double described_default(const params::Descriptor<dem::SpecimenParams>& d, const char* key) { return d.find(key)->def; }
}  // namespace

FidelityPreset fidelity_preset(const std::string& name) {
  // draft: 2× coarser grains (¼ of the particles per area, 2× the time step): ≈ 16× cheaper per
  // test than standard at the same specimen size, for trends. standard: Table 1 grains, a 1:2
  // specimen 25 × 50 mean diameters. fine: Table 1 grains in a 2× larger specimen (4× the
  // particles) and a smaller Δt factor, the reference for specimen-size effects.
  // standard is the described defaults (dem::SimulationParams, dem::SpecimenParams).
  if (name == "draft") return {name, 2.0, 0.3, 0.012, 0.024};
  if (name == "fine") return {name, 1.0, 0.15, 0.030, 0.060};
  return {"standard", 1.0, dem::SimulationParams::descriptor().find("time_step_factor")->def,
          described_default(specimen_desc(), "width_m"), described_default(specimen_desc(), "height_m")};
}

void register_dem_tables(SchemaRegistry& r) {
  // The fields the dem/ structs describe come from their descriptors (key, unit, default,
  // range, doc); only the case layer's own fields are written here.
  r.add_table(
      {"rock",
       "Bonded-particle rock (2D disks, 1 m deep). Defaults: seed Table 1 (Danby marble); bond "
       "stiffness, bond radius and damping are not in Table 1 and are the engine defaults.",
       false, 0, 1,
       join_fields(
           {{text("file", "",
                  "rock file (TOML with one [rock] table, e.g. cases/rocks/*.toml or the rock dem_calibrate writes): its "
                  "fields are the defaults of this table; fields given here override them; relative to the case file")},
            fields_of(specimen_desc(), {"radius_m", "radius_spread_m", "radius_distribution", "density_kg_m3"}),
            fields_of(dem::LinearContactParams::descriptor()), fields_of(dem::ElastoplasticParams::descriptor()),
            fields_of(dem::RollingParams::descriptor()), fields_of(dem::BondParams::descriptor()),
            fields_of(dem::DampingParams::descriptor()), fields_of(dem::CuttingRateModel::descriptor()),
            {real("rate_speed_m_s", "m/s", -1.0, -1, 1e3,
                  "speed at which lab scenes evaluate the rate model (-1: the reference speed; cutting uses its own "
                  "speed)")}})});
  r.add_table(
      {"specimen",
       "Generated specimen: seeded dense packing, bonds installed, relaxed; saved to HDF5 and reused "
       "when the same generating parameters are asked for again.",
       false, 0, 1,
       join_fields(
           {fields_of(specimen_desc(), {"width_m", "height_m", "seed", "target_porosity", "porosity_tolerance",
                                        "install_stress_Pa", "confining_pressure_Pa"}),
            {text("file", "",
                  "specimen HDF5 file: empty = cache by parameter hash in cache_dir; a path = load it if it exists, "
                  "else generate and save it there"),
             text("cache_dir", "",
                  "directory of cached specimens: \"\" = $DRILLSIM_SPECIMEN_CACHE when set, else OUT/specimens inside "
                  "the run's output directory; a path given here is used as written (relative: to the working directory)"),
             boolean("reuse", true, "reuse a cached specimen with the same generating parameters (false: always generate)")}})});
  r.add_table(
      {"dem", "DEM numerics and outputs.", false, 0, 1,
       join_fields({{choice("fidelity", "standard", {"draft", "standard", "fine"},
                            "preset for the fields not given: draft (R x2, f 0.3, 12 x 24 mm), standard (Table 1 R, "
                            "f 0.2, 15 x 30 mm), fine (Table 1 R, f 0.15, 30 x 60 mm)")},
                    fields_of(dem::SimulationParams::descriptor()),
                    {integer("snapshot_every_steps", 0, 0, 2000000000,
                             "ParaView snapshots (HDF5 + XDMF) every this many steps; 0 = off"),
                     boolean("snapshot_bonds", true, "include the bonds as line cells with their state in the snapshots")}})});
  r.add_table(
      {"loading", "Platen loading of the lab tests (dem_ucs, dem_biaxial, dem_brazilian): rigid platens top and bottom under strain control.",
       false, 0, 1,
       {real("strain_rate_1_s", "1/s", 5.0, 0, 1e4,
             "axial strain rate (each platen moves at rate x H0/2); quasi-static check: kinetic/elastic energy", true),
        real("max_strain", "-", 0.02, 0, 0.5, "stop at this axial strain", true),
        real("stop_drop_fraction", "-", 0.3, 0, 1,
             "stop after the peak once the deviatoric stress fell to (1 - this) x peak", true),
        real("post_peak_strain", "-", 0.005, 0, 0.5,
             "stop this far in axial strain past the peak even without the drop (confined specimens keep a "
             "residual strength)", true),
        real("sample_strain", "-", 1e-5, 0, 0.01, "axial strain between output rows", true),
        real("platen_friction", "-", 0.0, 0, 10, "platen-particle friction (0: frictionless platens)"),
        real("platen_modulus_Pa", "Pa", 0.0, 0, 1e13, "platen contact modulus (0: rock.contact_modulus_Pa)"),
        real("max_kinetic_ratio", "-", 0.01, 0, 1,
             "quasi-static criterion: max kinetic/elastic energy before the peak; above it the test is flagged", true),
        real("consolidation_tolerance", "-", 0.01, 0, 0.5,
             "biaxial: platen stress within this fraction of the confining pressure ends the consolidation", true),
        integer("consolidation_max_steps", 400000, 100, 2000000000, "biaxial: step limit of the consolidation")}});
  r.add_table(
      {"biaxial", "Confinement of dem_biaxial: one test per pressure, on the left and right surface chains.", false, 0, 1,
       {real_list("confining_pressures_Pa", "Pa", {0.0, 5e6, 10e6, 20e6}, 0, 1e9, 1, 100,
                  "lateral pressures sigma_3, one test each (0 = unconfined); Mohr-Coulomb fit over >= 2"),
        real("probe_radius_m", "m", 0.0, 0, 0.1, "surface-chain probe radius (0: mean particle radius)"),
        integer("redetect_every_steps", 100, 1, 1000000, "steps between surface-chain detections")}});
  r.add_table(
      {"brazilian", "Disk of dem_brazilian, cut from the generated specimen (give a square specimen).", false, 0, 1,
       {real("diameter_m", "m", 0.0, 0, 10.0,
             "disk diameter D (0: the smaller side of the specimen); the particles lying entirely inside it are kept"),
        real("platen_friction", "-", 0.5, 0, 10,
             "platen-particle friction of the Brazilian test (steel jaws on rock ~0.5; frictionless platens let a "
             "disk of few grains roll and slide between them: docs/DEM_CALIBRATION.md)")}});
}

namespace {

/// Engine checks outside the descriptor tables (a particle, the rate law at a speed, the
/// specimen's thread count) → the case field they come from.
struct Where {
  const char* table;
  const char* field;
};
const std::map<std::string, Where>& undescribed_field_map() {
  static const std::map<std::string, Where> m{
      {"particle.radius_m", {"rock", "radius_m"}},
      {"damping.shear_ratio", {"rock", "damping_ratio"}},
      {"rate.speed_m_s", {"rock", "rate_speed_m_s"}},
      {"rate.tensile_strength_scale", {"rock", "rate_speed_m_s"}},
      {"rate.tensile_strength_slope_s_m", {"rock", "rate_tensile_strength_slope_s_m"}},
      {"rate.yield_overlap_ref_m", {"rock", "yield_overlap_m"}},
      {"specimen.threads", {"dem", "threads"}},
  };
  return m;
}

/// InputError on the case field of a described engine field (returns when d does not describe it).
template <class S>
void fail_if_described(const Case& c, const char* table, const params::Descriptor<S>& d, const dem::ParameterError& e) {
  const params::Field<S>* f = described_field(d, e);
  if (f && c.table(table).values_.count(f->key)) c.table(table).fail(f->key, e.allowed_text());
}

/// A fidelity preset's value for a field the case does not give.
void preset(CaseTable& t, const char* name, double v) {
  if (!t.given(name)) t.values_[name] = v;
}

}  // namespace

void throw_input_error(const Case& c, const dem::ParameterError& e) {
  // The error carries its field and range as data: the case key replaces the library's name.
  fail_if_described(c, "rock", specimen_desc(), e);
  fail_if_described(c, "specimen", specimen_desc(), e);
  fail_if_described(c, "rock", dem::LinearContactParams::descriptor(), e);
  fail_if_described(c, "rock", dem::ElastoplasticParams::descriptor(), e);
  fail_if_described(c, "rock", dem::RollingParams::descriptor(), e);
  fail_if_described(c, "rock", dem::BondParams::descriptor(), e);
  fail_if_described(c, "rock", dem::DampingParams::descriptor(), e);
  fail_if_described(c, "rock", dem::CuttingRateModel::descriptor(), e);
  fail_if_described(c, "dem", dem::SimulationParams::descriptor(), e);
  const auto it = undescribed_field_map().find(e.field());
  if (it != undescribed_field_map().end()) c.table(it->second.table).fail(it->second.field, e.allowed_text());
  throw InputError(c.file() + ": " + e.what());
}

double dem_step_estimate_s(const DemSetup& s) {
  return s.sim.time_step_s > 0 ? s.sim.time_step_s : s.sim.time_step_factor * s.critical_step_s;
}

void check_dem_output(const Case& c, const DemSetup& s, const std::string& scene, double rows, double cols,
                      double steps) {
  const dem::Distribution& r = s.specimen.radius_m;
  const double var = r.kind == dem::Distribution::Kind::Uniform ? r.spread * r.spread / 3.0
                     : r.kind == dem::Distribution::Kind::Normal ? r.spread * r.spread
                                                                 : 0.0;
  const double particles = 0.84 * s.specimen.width_m * s.specimen.height_m / (std::numbers::pi * (r.mean * r.mean + var));
  const double snaps = s.snapshot_every > 0 ? std::floor(steps / static_cast<double>(s.snapshot_every)) + 1 : 0.0;
  const double bytes = rows * cols * 8.0 + snaps * particles * 250.0;
  std::string how = format_number(std::round(rows)) + " series rows x " + format_number(cols) + " columns x 8 bytes";
  if (snaps > 0)
    how += " + " + format_number(snaps) + " snapshots (dem.snapshot_every_steps) x ~" + format_number(std::round(particles)) +
           " particles x 250 bytes";
  check_output_estimate(c, bytes, scene, how);
}

std::string specimen_cache_dir(const Case& c) {
  const std::string given = c.table("specimen").str("cache_dir");
  if (!given.empty()) return given;
  if (const char* env = std::getenv("DRILLSIM_SPECIMEN_CACHE"); env && *env) return env;
  return c.output_path("specimens");
}

CaseTable rock_table(const Case& c) {
  const CaseTable& rk = c.table("rock");
  const std::string f = rk.str("file");
  if (f.empty()) return rk;
  const fs::path base = fs::path(c.file()).parent_path();
  const std::string path = fs::path(f).is_absolute() ? f : (base / f).lexically_normal().string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) rk.fail("file", "an existing rock file (TOML with a [rock] table)", path + " not found");
  c.add_input(path);  // a run never writes it
  // The rock file is read as a case of dem_ucs (the schema checks every key, type and range
  // with the rock file's name and line), then only its [rock] table is taken.
  const Case rc = load_case(path, {"scene=dem_ucs"});
  for (const char* t : {"specimen", "dem", "loading"})
    for (const auto& [k, v] : rc.table(t).values_)
      if (rc.table(t).given(k))
        throw InputError(path + ": [" + std::string(t) + "] " + k + ": a rock file holds only a [rock] table (named by " +
                         c.file() + ")");
  CaseTable merged = rc.table("rock");
  if (merged.given("file"))
    throw InputError(path + ": [rock] file: a rock file cannot name another rock file (named by " + c.file() + ")");
  for (const auto& [k, v] : rk.values_)
    if (rk.given(k) && k != "file") {
      merged.values_[k] = v;
      if (!merged.given(k)) merged.given_.push_back(k);
      merged.source_[k] = c.file();  // a check of this field names the case, not the rock file
      if (std::find(rk.overridden_.begin(), rk.overridden_.end(), k) != rk.overridden_.end())
        merged.overridden_.push_back(k);
    }
  return merged;
}

namespace {
/// Contact model of [rock]: every field from its descriptor.
void read_contact_model(CaseTable& rk, dem::ContactModel& m) {
  fill(rk, dem::LinearContactParams::descriptor(), m.linear);
  fill(rk, dem::ElastoplasticParams::descriptor(), m.elastoplastic);
  fill(rk, dem::RollingParams::descriptor(), m.rolling);
  const double af = rk.real("free_rolling_angle_deg"), afs = rk.real("free_rolling_angle_spread_deg");
  if (m.rolling.model == dem::RollingParams::Model::Tergeist && !(af - 3.0 * afs > 0.0))
    rk.fail("free_rolling_angle_spread_deg", "< free_rolling_angle_deg / 3 = " + format_number(af / 3.0) + " [deg]",
            "alpha_f is normal cut at +-3 sd and every draw must be > 0");
  fill(rk, dem::DampingParams::descriptor(), m.damping);
  fill(rk, dem::BondParams::descriptor(), m.bond);
}

/// Rate dependency (seed §3.4): the model evaluates only the slope of its own strategy.
void read_rate_model(CaseTable& rk, DemSetup& s) {
  using RM = dem::RateModel;
  const dem::ContactModel& m = s.model;
  fill(rk, dem::CuttingRateModel::descriptor(), s.rate);
  s.rate.yield_overlap_ref_m = m.elastoplastic.yield_overlap_m;
  if (s.rate.kind == RM::YieldOverlap && !m.elastoplastic.enabled)
    rk.fail("rate_model", "none or C unless rock.elastoplastic = true",
            "strategy D varies the yield overlap of the elastoplastic contact");
  if (s.rate.kind == RM::BondStrength && s.rate.bond_strength_slope_s_m == 0.0)
    rk.fail("rate_tensile_strength_slope_s_m", "!= 0 [s/m] with rate_model = \"C\"",
            "a zero slope is rate-independent under the name C (or set rate_model = \"none\")");
  if (s.rate.kind == RM::YieldOverlap && s.rate.yield_overlap_slope_s == 0.0)
    rk.fail("rate_yield_overlap_slope_s", "!= 0 [s] with rate_model = \"D\"",
            "a zero slope is rate-independent under the name D (or set rate_model = \"none\")");
  s.rate_speed_m_s = rk.real("rate_speed_m_s") < 0 ? s.rate.reference_speed_m_s : rk.real("rate_speed_m_s");
}

/// Numerics of [dem] (the contact model and the specimen's seed and threads with them).
void read_numerics(const CaseTable& dm, DemSetup& s) {
  dem::SimulationParams& n = s.sim;
  n.contact = s.model;
  fill(dm, dem::SimulationParams::descriptor(), n);
  s.specimen.threads = n.threads;
  s.threads_given = dm.given("threads");
  n.seed = s.specimen.seed;
  n.track_energy = false;  // kinetic and elastic energy are state functions; no dissipation account needed
  s.snapshot_every = dm.integer("snapshot_every_steps");
  s.snapshot_bonds = dm.boolean("snapshot_bonds");
}

/// The engine's checks, and a given time step against the critical step of the smallest grain
/// (dem::smallest_grain_critical_step: the run's own check can then only be less strict).
void validate_dem(const Case& c, const CaseTable& dm, DemSetup& s) {
  try {
    s.model.validate();
    s.specimen.validate("specimen.");
    s.sim.validate();
    s.rate.validate();
    (void)lab_rate_factors(s);
    s.critical_step_s = dem::smallest_grain_critical_step(s.sim, s.specimen);
    if (s.sim.time_step_s > s.critical_step_s)
      dm.fail("time_step_s", "<= the critical time step " + format_number(s.critical_step_s) + " [s]",
              "min sqrt(m/k) of the smallest particle with its stiffest contact, bond and rolling spring; "
              "0 uses time_step_factor");
  } catch (const dem::ParameterError& e) {
    throw_input_error(c, e);
  }
}
}  // namespace

DemSetup dem_setup(const Case& c) {
  CaseTable rk = rock_table(c), sp = c.table("specimen"), dm = c.table("dem");
  DemSetup s;
  s.file = c.file();
  s.fidelity = dm.str("fidelity");
  const FidelityPreset fp = fidelity_preset(s.fidelity);
  preset(rk, "radius_m", described_default(specimen_desc(), "radius_m") * fp.radius_scale);
  preset(rk, "radius_spread_m", described_default(specimen_desc(), "radius_spread_m") * fp.radius_scale);
  preset(sp, "width_m", fp.width_m);
  preset(sp, "height_m", fp.height_m);
  preset(dm, "time_step_factor", fp.time_step_factor);
  read_contact_model(rk, s.model);
  read_rate_model(rk, s);
  // Specimen (generating parameters): the grains from [rock], the box and packing from [specimen].
  fill(rk, specimen_desc(), s.specimen);
  fill(sp, specimen_desc(), s.specimen);
  s.specimen_file = sp.str("file");
  s.cache_dir = specimen_cache_dir(c);
  s.reuse = sp.boolean("reuse");
  read_numerics(dm, s);
  validate_dem(c, dm, s);
  check_specimen_source(c, s);
  return s;
}

dem::RateFactors lab_rate_factors(const DemSetup& s) {
  return s.rate.factors(s.rate_speed_m_s, s.model.elastoplastic.yield_overlap_m);
}

}  // namespace drillsim::app
