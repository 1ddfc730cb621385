// Case-file tables of the DEM scenes and their conversion to dem/ parameter structs.
// Defaults are the seed paper's Table 1 (Danby marble); the "±" of Table 1 is read as the
// half-width of a uniform radius distribution (seed §3.4.2: "a uniform distribution") and as
// one standard deviation (cut at ±3 sd) for the bond strengths and α_f, as the engine does.
#include "dem_case.hpp"
#include "dem_specimen.hpp"
#include "drillsim/app/run.hpp"

#include <cmath>
#include <filesystem>
#include <cstdlib>
#include <limits>
#include <map>
#include <numbers>

namespace drillsim::app {

namespace {
namespace fs = std::filesystem;
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kTable1Radius_m = 300e-6, kTable1RadiusSpread_m = 75e-6;
}  // namespace

FidelityPreset fidelity_preset(const std::string& name) {
  // draft: 2× coarser grains (¼ of the particles per area, 2× the time step): ≈ 16× cheaper per
  // test than standard at the same specimen size, for trends. standard: Table 1 grains, a 1:2
  // specimen 25 × 50 mean diameters. fine: Table 1 grains in a 2× larger specimen (4× the
  // particles) and a smaller Δt factor, the reference for specimen-size effects.
  if (name == "draft") return {name, 2.0, 0.3, 0.012, 0.024};
  if (name == "fine") return {name, 1.0, 0.15, 0.030, 0.060};
  return {"standard", 1.0, 0.2, 0.015, 0.030};
}

void register_dem_tables(SchemaRegistry& r) {
  r.add_table(
      {"rock",
       "Bonded-particle rock (2D disks, 1 m deep). Defaults: seed Table 1 (Danby marble); bond "
       "stiffness, bond radius and damping are not in Table 1 and are the engine defaults.",
       false, 0, 1,
       {text("file", "",
             "rock file (TOML with one [rock] table, e.g. cases/rocks/*.toml or the rock dem_calibrate writes): its "
             "fields are the defaults of this table; fields given here override them; relative to the case file"),
        real("radius_m", "m", kTable1Radius_m, 0, 0.1,
             "mean particle radius R (Table 1: 300 um); if not given, dem.fidelity scales it (draft: x2)", true),
        real("radius_spread_m", "m", kTable1RadiusSpread_m, 0, 0.1,
             "half-width (uniform) or standard deviation (normal) of R (Table 1: 75 um); scaled like radius_m"),
        choice("radius_distribution", "uniform", {"uniform", "normal", "constant"},
               "distribution of R (normal: cut at +-3 sd)"),
        real("density_kg_m3", "kg/m3", 2630.0, 0, 3e4, "grain density rho (Table 1)", true),
        real("contact_modulus_Pa", "Pa", 62e9, 0, 1e13,
             "contact modulus E_c: k_n = E_c t 2 min(R_A,R_B)/(R_A+R_B) (Table 1: E = 62 GPa)", true),
        real("contact_stiffness_ratio", "-", 2.5, 0, 100, "kappa = k_n/k_s (Table 1)", true),
        real("friction", "-", 0.7, 0, 10, "Coulomb friction between particles mu (Table 1)"),
        boolean("elastoplastic", false, "elastoplastic normal contact of seed Eq. 3-4 (slider + hardening spring)"),
        real("yield_overlap_m", "m", 2e-6, 0, 1e-3,
             "yield overlap delta_p (seed: 2e-6 m); strategy D: delta_p at the reference speed", true),
        real("hardening_ratio", "-", 0.5, 0, 1, "hardening stiffness k_h / k_e (elastoplastic)"),
        choice("rolling_model", "tergeist", {"tergeist", "linear", "none"},
               "rolling resistance: tergeist (elastic-perfectly-plastic, k_r = M/alpha_f, seed ref. [27]), "
               "linear (PFC rrlinear, limit mu_r F_n R), none"),
        real("rolling_plastic_moment_N_m", "N m", 33.0, 0, 1e6,
             "plastic rolling moment M per 1 m depth (tergeist; Table 1: 33 N m)", true),
        real("free_rolling_angle_deg", "deg", 0.25, 0, 90,
             "mean initial free-rolling angle alpha_f (tergeist; Table 1: 0.25 deg)", true),
        real("free_rolling_angle_spread_deg", "deg", 0.05, 0, 30,
             "standard deviation of alpha_f, normal cut at +-3 sd (Table 1: 0.05 deg); must be < mean/3"),
        real("rolling_friction", "-", 0.1, 0, 10, "rolling friction mu_r (linear model)"),
        boolean("bond", true, "parallel bonds (Potyondy & Cundall 2004) between touching particles"),
        real("bond_modulus_Pa", "Pa", 62e9, 0, 1e13, "bond modulus E_bar: k_n_bar = E_bar/(R_A+R_B)", true),
        real("bond_stiffness_ratio", "-", 2.5, 0, 100, "kappa_bar = k_n_bar/k_s_bar", true),
        real("bond_radius_multiplier", "-", 1.0, 1e-3, 1.0, "lambda: bond radius = lambda min(R_A,R_B)"),
        real("bond_tensile_strength_Pa", "Pa", 125e6, 0, 1e12, "mean bond tensile strength sigma_c (Table 1: 125 MPa)", true),
        real("bond_tensile_strength_spread_Pa", "Pa", 25e6, 0, 1e12,
             "spread of sigma_c (Table 1: 25 MPa; normal: sd, uniform: half-width)"),
        real("bond_shear_strength_Pa", "Pa", 125e6, 0, 1e12, "mean bond shear strength tau_c (Table 1: 125 MPa)", true),
        real("bond_shear_strength_spread_Pa", "Pa", 25e6, 0, 1e12, "spread of tau_c (Table 1: 25 MPa)"),
        choice("bond_strength_distribution", "normal", {"normal", "uniform", "constant"},
               "distribution of sigma_c and tau_c per bond (normal: cut at +-3 sd)"),
        real("bond_install_gap_ratio", "-", 0.01, 0, 1, "bond pairs whose gap is below this x min(R_A,R_B)"),
        real("damping_ratio", "-", 0.0, 0, 0.999, "viscous contact damping ratio (normal and shear dashpots)"),
        real("local_damping", "-", 0.7, 0, 0.999,
             "local non-viscous damping alpha (0.7: the quasi-static value of Potyondy & Cundall 2004)"),
        choice("rate_model", "none", {"none", "C", "D"},
               "rate dependency (seed 3.4): none; C: sigma_c(v) linear in v; D: delta_p(v) linear in v (needs elastoplastic)"),
        real("rate_reference_speed_m_s", "m/s", 1.0, 0, 1e3, "reference speed v_ref of the rate model", true),
        real("rate_tensile_strength_slope_s_m", "s/m", 0.0, -1e6, 1e6,
             "C: sigma_c(v) = sigma_c [1 + slope (v - v_ref)]"),
        real("rate_yield_overlap_slope_s", "s", 0.0, -1e3, 1e3, "D: delta_p(v) = yield_overlap_m + slope (v - v_ref)"),
        real("rate_speed_m_s", "m/s", -1.0, -1, 1e3,
             "speed at which lab scenes evaluate the rate model (-1: the reference speed; cutting uses its own speed)")}});
  const FidelityPreset st = fidelity_preset("standard");
  r.add_table(
      {"specimen",
       "Generated specimen: seeded dense packing, bonds installed, relaxed; saved to HDF5 and reused "
       "when the same generating parameters are asked for again.",
       false, 0, 1,
       {real("width_m", "m", st.width_m, 0, 10.0,
             "specimen width (if not given: dem.fidelity; draft 12 mm, standard 15 mm, fine 30 mm)", true),
        real("height_m", "m", st.height_m, 0, 10.0,
             "specimen height (if not given: dem.fidelity; draft 24 mm, standard 30 mm, fine 60 mm)", true),
        integer("seed", 1, 0, 2147483647, "random seed of the packing, the bond strengths and alpha_f"),
        real("target_porosity", "-", 0.0, 0, 0.95,
             "0: the jammed packing's porosity; else a target in [0.10, 0.30] within porosity_tolerance"),
        real("porosity_tolerance", "-", 0.02, 0, 1, "allowed |porosity - target_porosity|", true),
        real("install_stress_Pa", "Pa", 1e6, 0, 1e9, "isotropic packing stress at which bonds are installed", true),
        real("confining_pressure_Pa", "Pa", 0.0, 0, 1e9, "pressure on the outer chain while the bonded specimen relaxes"),
        text("file", "",
             "specimen HDF5 file: empty = cache by parameter hash in cache_dir; a path = load it if it exists, "
             "else generate and save it there"),
        text("cache_dir", "",
             "directory of cached specimens: \"\" = $DRILLSIM_SPECIMEN_CACHE when set, else OUT/specimens inside "
             "the run's output directory; a path given here is used as written (relative: to the working directory)"),
        boolean("reuse", true, "reuse a cached specimen with the same generating parameters (false: always generate)")}});
  r.add_table(
      {"dem", "DEM numerics and outputs.", false, 0, 1,
       {choice("fidelity", "standard", {"draft", "standard", "fine"},
               "preset for the fields not given: draft (R x2, f 0.3, 12 x 24 mm), standard (Table 1 R, "
               "f 0.2, 15 x 30 mm), fine (Table 1 R, f 0.15, 30 x 60 mm)"),
        real("time_step_factor", "-", st.time_step_factor, 0, 1,
             "dt = factor x critical step min sqrt(m/k) (if not given: dem.fidelity); above 1 is unstable", true),
        real("time_step_s", "s", 0.0, 0, 1.0,
             "explicit dt (0: use time_step_factor); refused above the critical step"),
        integer("threads", 1, 1, 256,
                "worker threads of one simulation (results are bitwise identical for any count); not given: "
                "dem_cut, dem_ucs and dem_biaxial use the run's --threads, ensembles one simulation per thread"),
        integer("rolling_substeps", 0, 0, 64,
                "sub-steps of the rolling springs per step (multiple time stepping): 0 = automatic (dt from the "
                "contact and bond springs, 2-3 sub-steps for Table 1), 1 = single rate (dt from the rolling springs "
                "too, 2.5x smaller); docs/PERFORMANCE.md"),
        real("skin_ratio", "-", 0.25, 1e-3, 2.0, "Verlet skin / largest radius"),
        integer("snapshot_every_steps", 0, 0, 2000000000,
                "ParaView snapshots (HDF5 + XDMF) every this many steps; 0 = off"),
        boolean("snapshot_bonds", true, "include the bonds as line cells with their state in the snapshots")}});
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

dem::Distribution distribution(const std::string& kind, double mean, double spread) {
  if (kind == "constant" || spread == 0.0) return dem::Distribution::constant(mean);
  if (kind == "normal") return dem::Distribution::normal(mean, spread);
  return dem::Distribution::uniform(mean, spread);
}

struct Where {
  const char* table;
  const char* field;
};

/// Engine field name → case field (see the validate() of each dem/ struct).
const std::map<std::string, Where>& field_map() {
  static const std::map<std::string, Where> m{
      {"contact.modulus_Pa", {"rock", "contact_modulus_Pa"}},
      {"contact.stiffness_ratio", {"rock", "contact_stiffness_ratio"}},
      {"contact.friction", {"rock", "friction"}},
      {"elastoplastic.yield_overlap_m", {"rock", "yield_overlap_m"}},
      {"elastoplastic.hardening_ratio", {"rock", "hardening_ratio"}},
      {"rolling.plastic_moment_N_m", {"rock", "rolling_plastic_moment_N_m"}},
      {"rolling.free_rolling_angle_rad.mean", {"rock", "free_rolling_angle_deg"}},
      {"rolling.free_rolling_angle_rad.spread", {"rock", "free_rolling_angle_spread_deg"}},
      {"rolling.rolling_friction", {"rock", "rolling_friction"}},
      {"damping.normal_ratio", {"rock", "damping_ratio"}},
      {"damping.shear_ratio", {"rock", "damping_ratio"}},
      {"damping.local_alpha", {"rock", "local_damping"}},
      {"bond.modulus_Pa", {"rock", "bond_modulus_Pa"}},
      {"bond.stiffness_ratio", {"rock", "bond_stiffness_ratio"}},
      {"bond.radius_multiplier", {"rock", "bond_radius_multiplier"}},
      {"bond.tensile_strength_Pa.mean", {"rock", "bond_tensile_strength_Pa"}},
      {"bond.tensile_strength_Pa.spread", {"rock", "bond_tensile_strength_spread_Pa"}},
      {"bond.shear_strength_Pa.mean", {"rock", "bond_shear_strength_Pa"}},
      {"bond.shear_strength_Pa.spread", {"rock", "bond_shear_strength_spread_Pa"}},
      {"bond.install_gap_ratio", {"rock", "bond_install_gap_ratio"}},
      {"specimen.radius_m.mean", {"rock", "radius_m"}},
      {"specimen.radius_m.spread", {"rock", "radius_spread_m"}},
      {"specimen.density_kg_m3", {"rock", "density_kg_m3"}},
      {"particle.radius_m", {"rock", "radius_m"}},
      {"specimen.width_m", {"specimen", "width_m"}},
      {"specimen.height_m", {"specimen", "height_m"}},
      {"specimen.target_porosity", {"specimen", "target_porosity"}},
      {"specimen.porosity_tolerance", {"specimen", "porosity_tolerance"}},
      {"specimen.install_stress_Pa", {"specimen", "install_stress_Pa"}},
      {"specimen.confining_pressure_Pa", {"specimen", "confining_pressure_Pa"}},
      {"specimen.threads", {"dem", "threads"}},
      {"threads", {"dem", "threads"}},
      {"time_step_s", {"dem", "time_step_s"}},
      {"time_step_factor", {"dem", "time_step_factor"}},
      {"rolling_substeps", {"dem", "rolling_substeps"}},
      {"skin_ratio", {"dem", "skin_ratio"}},
      {"rate.reference_speed_m_s", {"rock", "rate_reference_speed_m_s"}},
      {"rate.tensile_strength_slope_s_m", {"rock", "rate_tensile_strength_slope_s_m"}},
      {"rate.yield_overlap_ref_m", {"rock", "yield_overlap_m"}},
      {"rate.yield_overlap_slope_s", {"rock", "rate_yield_overlap_slope_s"}},
      {"rate.speed_m_s", {"rock", "rate_speed_m_s"}},
      {"rate.tensile_strength_scale", {"rock", "rate_speed_m_s"}},
  };
  return m;
}

}  // namespace

void throw_input_error(const Case& c, const dem::ParameterError& e) {
  // The error carries its field and range as data: the case key replaces the library's name.
  const auto it = field_map().find(e.field());
  if (it != field_map().end()) c.table(it->second.table).fail(it->second.field, e.allowed_text());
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
    }
  return merged;
}

DemSetup dem_setup(const Case& c) {
  const CaseTable rk = rock_table(c);
  const CaseTable& sp = c.table("specimen");
  const CaseTable& dm = c.table("dem");
  DemSetup s;
  s.file = c.file();
  s.fidelity = dm.str("fidelity");
  const FidelityPreset fp = fidelity_preset(s.fidelity);
  auto preset = [](const CaseTable& t, const char* name, double v) { return t.given(name) ? t.real(name) : v; };

  // Contact model.
  dem::ContactModel& m = s.model;
  m.linear.modulus_Pa = rk.real("contact_modulus_Pa");
  m.linear.stiffness_ratio = rk.real("contact_stiffness_ratio");
  m.linear.friction = rk.real("friction");
  m.elastoplastic.enabled = rk.boolean("elastoplastic");
  m.elastoplastic.yield_overlap_m = rk.real("yield_overlap_m");
  m.elastoplastic.hardening_ratio = rk.real("hardening_ratio");
  const std::string roll = rk.str("rolling_model");
  m.rolling.model = roll == "tergeist"  ? dem::RollingParams::Model::Tergeist
                    : roll == "linear" ? dem::RollingParams::Model::Linear
                                       : dem::RollingParams::Model::None;
  m.rolling.plastic_moment_N_m = rk.real("rolling_plastic_moment_N_m");
  const double af = rk.real("free_rolling_angle_deg"), afs = rk.real("free_rolling_angle_spread_deg");
  if (m.rolling.model == dem::RollingParams::Model::Tergeist && !(af - 3.0 * afs > 0.0))
    rk.fail("free_rolling_angle_spread_deg", "< free_rolling_angle_deg / 3 = " + format_number(af / 3.0) + " [deg]",
            "alpha_f is normal cut at +-3 sd and every draw must be > 0");
  m.rolling.free_rolling_angle_rad = afs > 0 ? dem::Distribution::normal(af * kDeg, afs * kDeg)
                                             : dem::Distribution::constant(af * kDeg);
  m.rolling.rolling_friction = rk.real("rolling_friction");
  m.damping.normal_ratio = m.damping.shear_ratio = rk.real("damping_ratio");
  m.damping.local_alpha = rk.real("local_damping");
  m.bond.enabled = rk.boolean("bond");
  m.bond.modulus_Pa = rk.real("bond_modulus_Pa");
  m.bond.stiffness_ratio = rk.real("bond_stiffness_ratio");
  m.bond.radius_multiplier = rk.real("bond_radius_multiplier");
  const std::string bd = rk.str("bond_strength_distribution");
  m.bond.tensile_strength_Pa =
      distribution(bd, rk.real("bond_tensile_strength_Pa"), rk.real("bond_tensile_strength_spread_Pa"));
  m.bond.shear_strength_Pa = distribution(bd, rk.real("bond_shear_strength_Pa"), rk.real("bond_shear_strength_spread_Pa"));
  m.bond.install_gap_ratio = rk.real("bond_install_gap_ratio");

  // Rate dependency (seed §3.4): the slopes of the strategies not chosen are zero.
  s.rate_model = rk.str("rate_model");
  if (s.rate_model == "D" && !m.elastoplastic.enabled)
    rk.fail("rate_model", "none or C unless rock.elastoplastic = true",
            "strategy D varies the yield overlap of the elastoplastic contact");
  if (s.rate_model == "C" && rk.real("rate_tensile_strength_slope_s_m") == 0.0)
    rk.fail("rate_tensile_strength_slope_s_m", "!= 0 [s/m] with rate_model = \"C\"",
            "a zero slope is rate-independent under the name C (or set rate_model = \"none\")");
  if (s.rate_model == "D" && rk.real("rate_yield_overlap_slope_s") == 0.0)
    rk.fail("rate_yield_overlap_slope_s", "!= 0 [s] with rate_model = \"D\"",
            "a zero slope is rate-independent under the name D (or set rate_model = \"none\")");
  s.rate.reference_speed_m_s = rk.real("rate_reference_speed_m_s");
  s.rate.tensile_strength_slope_s_m = s.rate_model == "C" ? rk.real("rate_tensile_strength_slope_s_m") : 0.0;
  s.rate.yield_overlap_ref_m = rk.real("yield_overlap_m");
  s.rate.yield_overlap_slope_s = s.rate_model == "D" ? rk.real("rate_yield_overlap_slope_s") : 0.0;
  s.rate_speed_m_s = rk.real("rate_speed_m_s") < 0 ? s.rate.reference_speed_m_s : rk.real("rate_speed_m_s");

  // Specimen (generating parameters).
  dem::SpecimenParams& g = s.specimen;
  g.width_m = preset(sp, "width_m", fp.width_m);
  g.height_m = preset(sp, "height_m", fp.height_m);
  g.radius_m = distribution(rk.str("radius_distribution"), preset(rk, "radius_m", kTable1Radius_m * fp.radius_scale),
                            preset(rk, "radius_spread_m", kTable1RadiusSpread_m * fp.radius_scale));
  g.density_kg_m3 = rk.real("density_kg_m3");
  g.target_porosity = sp.real("target_porosity");
  g.porosity_tolerance = sp.real("porosity_tolerance");
  g.install_stress_Pa = sp.real("install_stress_Pa");
  g.seed = static_cast<std::uint64_t>(sp.integer("seed"));
  g.confining_pressure_Pa = sp.real("confining_pressure_Pa");
  g.threads = static_cast<int>(dm.integer("threads"));
  s.specimen_file = sp.str("file");
  s.cache_dir = specimen_cache_dir(c);
  s.reuse = sp.boolean("reuse");

  // Numerics.
  dem::SimulationParams& n = s.sim;
  n.contact = m;
  n.time_step_factor = preset(dm, "time_step_factor", fp.time_step_factor);
  n.time_step_s = dm.real("time_step_s");
  n.skin_ratio = dm.real("skin_ratio");
  n.threads = g.threads;
  s.threads_given = dm.given("threads");
  n.rolling_substeps = static_cast<int>(dm.integer("rolling_substeps"));
  n.seed = g.seed;
  n.track_energy = false;  // kinetic and elastic energy are state functions; no dissipation account needed
  s.snapshot_every = dm.integer("snapshot_every_steps");
  s.snapshot_bonds = dm.boolean("snapshot_bonds");

  try {
    m.validate();
    g.validate("specimen.");
    n.validate();
    s.rate.validate();
    (void)dem::rate_factors(s.rate, s.rate_speed_m_s);
    // Critical step of the smallest particle the distribution allows (2 % below it: the
    // generator's stress installation scales radii by < 1 %), bonded, against a platen-like
    // wall: the run's own check can then only be less strict than this one.
    dem::SimulationParams probe = n;
    probe.time_step_s = 0.0;
    dem::Simulation sim(probe);
    const double r = 0.98 * g.radius_m.min_value();
    sim.add_particle(0.0, 0.0, r, g.density_kg_m3);
    sim.add_particle(2.0 * r, 0.0, r, g.density_kg_m3);
    if (m.bond.enabled) sim.add_bond(0, 1, m.bond.tensile_strength_Pa.mean, m.bond.shear_strength_Pa.mean);
    dem::LineWall w;
    w.py_m = -2.0 * r;
    w.law.modulus_Pa = m.linear.modulus_Pa;
    sim.add_wall(w);
    s.critical_step_s = sim.critical_time_step();
    if (n.time_step_s > s.critical_step_s)
      dm.fail("time_step_s", "<= the critical time step " + format_number(s.critical_step_s) + " [s]",
              "min sqrt(m/k) of the smallest particle with its stiffest contact, bond and rolling spring; "
              "0 uses time_step_factor");
  } catch (const dem::ParameterError& e) {
    throw_input_error(c, e);
  }
  check_specimen_source(c, s);
  return s;
}

dem::RateFactors lab_rate_factors(const DemSetup& s) { return dem::rate_factors(s.rate, s.rate_speed_m_s); }

}  // namespace drillsim::app
