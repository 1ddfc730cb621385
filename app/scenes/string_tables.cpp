// Case-file tables of the drill-string scenes and their conversion to drillstring/ structs.
#include "string_case.hpp"
#include "coupling_case.hpp"
#include "drillsim/app/described.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/drillstring/yield.hpp"
#include "drillsim/util/text.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace drillsim::app {

namespace {
constexpr double inf = std::numeric_limits<double>::infinity();

/// The string, its sections, the top drive, axial condition and bit.
void register_structure_tables(SchemaRegistry& r) {
  // The fields the drillstring/ structs describe come from their descriptors; the model and
  // solver options (ds::ModelOptions, ds::IntegratorOptions) are still listed here.
  r.add_table({"string", "Drill-string discretisation.", false, 0, 1,
               join_fields({fields_of(ds::StringParams::descriptor()),
                            {choice("matrices", "auto", {"auto", "dense", "sparse"},
                                    "dense n x n matrices (every mode, the reference) or the sparse path for long strings "
                                    "(lumped mass; docs/STRING_NUMERICS.md); auto: sparse above 2000 free torsional DOFs")}})});
  r.add_table({"string.section", "Sections from the top down ([[string.section]], one or more).", true, 1, 50,
               fields_of(ds::Section::descriptor())});
  r.add_table({"top_drive", "Top drive: PI speed controller or prescribed speed.", false, 0, 1,
               fields_of(ds::TopDrive::descriptor())});
  r.add_table({"axial", "Axial boundary condition.", false, 0, 1, fields_of(ds::Axial::descriptor())});
  r.add_table({"bit", "Bit geometry and inertia.", false, 0, 1, fields_of(ds::Bit::descriptor())});
}

/// The bit-rock law.
void register_bit_rock_table(SchemaRegistry& r) {
  r.add_table({"bit_rock", "Bit-rock law (Detournay & Defourny 1992 with optional rate dependence, or a force map + bit design).", false, 0, 1,
               join_fields({{choice("law", "rate_dependent", {"detournay", "rate_dependent", "map"},
                       "detournay: rate-independent; rate_dependent: drilling strength rises with speed; "
                       "map: single-cutter force map summed over a bit design (docs/COUPLING.md)")},
                fields_of(ds::CuttingFrictionParams::descriptor()), {
                choice("stick", "regularised", {"regularised", "event"},
                       "stick at zero speed: regularised friction or event-driven (CVodeRootInit)"),
                // law = "map" (coupling/): the files and how the map is interpolated and extended.
                text("map_file", "", "law = map: force-map file (HDF5 from the force_map scene), relative to the case file"),
                text("bit_file", "", "law = map: bit design (TOML cutter layout), relative to the case file"),
                choice("map_slopes", "finite_difference", {"finite_difference", "monotone"},
                       "law = map: node slopes of the C1 cubic Hermite interpolation"),
                choice("map_speed_low", "error", {"error", "clamp", "linear"},
                       "law = map: below the map's lowest cutting speed (low RPM, inner cutters, stick)"),
                choice("map_speed_high", "error", {"error", "clamp", "linear"}, "law = map: above its highest speed"),
                choice("map_doc_low", "error", {"error", "clamp", "linear", "origin"},
                       "law = map: below its smallest depth of cut (origin: F = 0 at d = 0)"),
                choice("map_doc_high", "error", {"error", "clamp", "linear"}, "law = map: above its largest depth of cut"),
                choice("map_wear", "error", {"error", "clamp", "linear"}, "law = map: outside its wear-flat axis"),
                choice("map_geometry", "check", {"check", "ignore"},
                       "law = map: refuse cutters whose back rake / chamfer differ from the map's (check)"),
                choice("map_errors", "use", {"use", "require", "ignore"},
                       "law = map: carry the map's standard errors to the torque slope and p_unstable (use: a map "
                       "without errors gives a warning; require: refuse it; ignore: nominal verdicts only)"),
                choice("map_error_method", "linear", {"linear", "sampled"},
                       "law = map: slope errors linearised over the map nodes, or sampled from map realisations "
                       "(for errors beyond ~15 % of the slope, docs/COUPLING.md)"),
                integer("map_error_samples", 400, 20, 100000, "law = map, sampled: map realisations"),
                integer("map_error_seed", 1, 0, 1000000000, "law = map, sampled: seed of the realisations"),
                real("map_coverage_warn", "-", 0.05, 0, 1,
                     "law = map: warn when this share of the bit torque comes from cutters outside the map's data")}})});
}

/// Depth-of-cut model and damping.
void register_model_tables(SchemaRegistry& r) {
  r.add_table({"depth_of_cut", "Depth-of-cut model (axial modes).", false, 0, 1,
               {choice("model", "quasi_static", {"quasi_static", "regenerative"},
                       "quasi_static: d = 2 pi V / W; regenerative: Richard-Germay-Detournay delay"),
                integer("cells", 0, 0, 5000,
                        "regenerative: method-of-lines cells over 2 pi/N; 0 = chosen by the resolution rule"),
                real("cells_per_wavelength", "-", 40.0, 4.0, 1000.0,
                     "regenerative: cells per wavelength of max_frequency_Hz over the delay 2 pi/(N W) at the slowest speed"),
                real("max_frequency_Hz", "Hz", 0.0, 0.0, 1e5,
                     "regenerative: highest frequency to resolve (0 = the fastest of the lowest stability.report_modes "
                     "torsional modes, 20 when report_modes = 0)"),
                real("smoothing_m", "m", 1e-6, 0, 1e-3, "smooth max() width in the surface update"),
                real("omega_min_rad_s", "rad/s", 0.5, 0, 100.0, "quasi_static: floor of W in 2 pi V / W", true)}});
  r.add_table({"damping", "Structural and mud damping.", false, 0, 1,
               join_fields({{choice("model", "modal", {"modal", "rayleigh"},
                                    "modal: exact ratios per mode (dense C; on the sparse path exact up to exact_modes); "
                                    "rayleigh: alpha M + beta K (banded)")},
                            fields_of(ds::Damping::descriptor(), {"torsional_ratios", "axial_ratios"}),
                            {integer("exact_modes", 200, 1, 100000,
                                     "sparse path, modal: the lowest modes with exact ratios (and the modes stability uses); "
                                     "higher modes get a stiffness-proportional residual, zeta rising with frequency"),
                             real("rayleigh_f1_Hz", "Hz", 1.0, 0, 1e4, "rayleigh: first matching frequency", true),
                             real("rayleigh_f2_Hz", "Hz", 200.0, 0, 1e5, "rayleigh: second matching frequency", true)},
                            fields_of(ds::Damping::descriptor(), {"torsional_viscous_N_m_s", "axial_viscous_N_s_m2"})})});
}

/// Solver, modes, stability and time-run tables.
void register_analysis_tables(SchemaRegistry& r) {
  r.add_table({"solver", "Time integration.", false, 0, 1,
               {choice("method", "bdf", {"bdf", "adams", "dopri5"},
                       "CVODE BDF (stiff), CVODE Adams, or Boost.odeint Dormand-Prince"),
                choice("linear_solver", "auto", {"auto", "dense", "band", "schur"},
                       "BDF Newton linear solver: dense LU, band LU, or schur (the band system reduced to the "
                       "velocities, the same solution; lumped mass without the regenerative delay); auto: schur where "
                       "it applies, else dense (docs/PERFORMANCE.md)"),
                real("rtol", "-", 1e-6, 1e-14, 1e-1, "relative tolerance"),
                real("atol_angle_rad", "rad", 0.0, 0, 1.0,
                     "absolute tolerance on twist angles (0 = 1e-7; 1e-8 with the regenerative delay)"),
                real("atol_rate_rad_s", "rad/s", 0.0, 0, 10.0,
                     "absolute tolerance on angular rates (0 = 1e-5; 1e-6 with the regenerative delay)"),
                real("atol_disp_m", "m", 0.0, 0, 1.0,
                     "absolute tolerance on displacements (0 = 1e-8; bit and surface cells at most 1e-4 of the per-blade depth)"),
                real("atol_vel_m_s", "m/s", 0.0, 0, 10.0, "absolute tolerance on velocities (0 = 1e-6)"),
                integer("max_order", 0, 0, 12,
                        "largest order (0 = 2 for BDF with the regenerative delay, else BDF 5 / Adams 12)"),
                choice("switch_to", "none", {"none", "bdf", "adams", "dopri5"},
                       "integrator switch: run `method` until the bit speed first falls to switch_bit_speed_fraction "
                       "of the set speed, then this method from that state (e.g. dopri5 in the linear growth, bdf in "
                       "a stiff stick-slip limit cycle; docs/PERFORMANCE.md); none: one method for the whole run"),
                real("switch_bit_speed_fraction", "-", 0.1, 0, 1,
                     "switch_to: the bit speed, as a fraction of the set speed, at which the integrator switches",
                     true, true),
                integer("max_steps", 10000000, 10, 2000000000, "step limit per output interval"),
                real("max_step_s", "s", 0.0, 0, 10.0, "largest step (0 = unlimited)")}});
  r.add_table({"modes", "Modal analysis output.", false, 0, 1,
               {integer("count", 0, 0, 10000,
                        "number of modes written per bar (0: every mode up to 1.2 x the highest unstable frequency "
                        "at the operating point, at least 20)")}});
  r.add_table({"stability", "Linear stability about steady drilling.", false, 0, 1,
               {choice("method", "modal", {"full", "modal"},
                       "full state matrix, or Galerkin projection on the lowest `modes` modes"),
                integer("modes", 60, 2, 10000, "modes per bar kept by the modal method"),
                boolean("low_rank_update", true,
                        "solve each point as a rank-1/2 update of the bit-free string (checked; dense if the check fails)"),
                integer("report_modes", 0, 0, 10000,
                        "torsional modes reported with the Hohl criterion (0: every mode up to and including the highest "
                        "unstable one, by eigenvalue or Hohl, at least 20); the map's Hohl line uses every mode"),
                boolean("map", true, "compute a stability map over rpm x wob"),
                choice("campbell", "auto", {"auto", "on", "off"},
                       "Campbell diagram: each reported mode's frequency and growth rate over the map's speeds at "
                       "axial.wob_N, one eigenvalue solve per speed (auto: on, but off on the sparse path of long "
                       "strings, where a solve takes seconds)"),
                real("rpm_min", "rev/min", 20.0, 0, 1000.0, "map: lowest speed", true),
                real("rpm_max", "rev/min", 200.0, 0, 2000.0, "map: highest speed", true),
                integer("rpm_count", 40, 1, 2000, "map: speeds"),
                real("wob_min_N", "N", 20e3, 0, 2e6, "map: lowest WOB"),
                real("wob_max_N", "N", 200e3, 0, 2e6, "map: highest WOB"),
                integer("wob_count", 20, 1, 2000, "map: WOB values")}});
  r.add_table({"time", "Time-domain run at top_drive.rpm and axial.wob_N.", false, 0, 1,
               {real("duration_s", "s", 5.0, 0, 1e5, "simulated time", true),
                real("sample_rate_Hz", "Hz", 4000.0, 0, 1e7, "output sampling rate", true),
                real("perturbation_rad_s", "rad/s", 0.01, -100, 100, "initial bit speed kick on steady drilling"),
                real("metrics_start_s", "s", -1.0, -1, 1e5,
                     "start of the metrics window (-1: last half of the run)"),
                real("growth_start_s", "s", -1.0, -1, 1e5,
                     "start of the growth-fit window (-1: one demodulation window after t = 0, past the kick transient)"),
                real("growth_window_s", "s", -1.0, -1, 1e5,
                     "end of the growth-fit window (-1: where the envelope reaches 30 % of its peak or 5 % of the bit speed)")}});
}
}  // namespace

void register_string_tables(SchemaRegistry& r) {
  register_structure_tables(r);
  register_bit_rock_table(r);
  register_model_tables(r);
  register_analysis_tables(r);
}

ds::StringParams string_params(const Case& c) {
  ds::StringParams p;
  for (const CaseTable& t : c.array("string.section")) {
    ds::Section s;
    fill(t, ds::Section::descriptor(), s);
    if (!(s.id_m < s.od_m)) t.fail("id_m", "< od_m (" + std::to_string(s.od_m) + " m)", "ID >= OD leaves no wall");
    if (const double ne = ds::element_count(s); !(ne <= ds::kMaxNodes))
      t.fail("max_element_m", ">= length_m / " + format_number(ds::kMaxNodes) + " = " +
                                  format_number(s.length_m / ds::kMaxNodes) + " [m]",
             "the section would have " + format_number(ne) + " elements, more than a model can index");
    p.sections.push_back(s);
  }
  fill(c.table("string"), ds::StringParams::descriptor(), p);
  fill(c.table("top_drive"), ds::TopDrive::descriptor(), p.top);
  fill(c.table("axial"), ds::Axial::descriptor(), p.axial);
  fill(c.table("bit"), ds::Bit::descriptor(), p.bit);
  fill(c.table("damping"), ds::Damping::descriptor(), p.damping);
  return p;
}

namespace {
constexpr int kMaxDelayCells = 5000;  // the schema's bound on depth_of_cut.cells
}

ds::DelayResolution delay_resolution(const Case& c, double rpm_min) {
  const CaseTable& d = c.table("depth_of_cut");
  const long cells = d.integer("cells");
  if (cells > 0 && cells < 4) d.fail("cells", "0 (the resolution rule) or >= 4");
  if (rpm_min < 0) rpm_min = c.table("top_drive").real("rpm");
  double f = d.real("max_frequency_Hz");
  if (!(f > 0)) {
    const long rm = c.tables_.count("stability") ? c.table("stability").integer("report_modes") : 0;
    const int modes = rm > 0 ? static_cast<int>(rm) : ds::kAutoReportModes;
    try {
      f = ds::torsional_mode_frequency_Hz(string_params(c), modes);
    } catch (const std::invalid_argument& e) {
      throw InputError(c.file() + ": " + e.what());
    }
  }
  const double cpw = d.real("cells_per_wavelength");
  const int blades = static_cast<int>(c.table("bit").integer("blades"));
  const int needed = ds::delay_resolution(blades, rpm_min, f, 4, cpw).cells_needed;
  const int use = cells > 0 ? static_cast<int>(cells) : std::min(needed, kMaxDelayCells);
  return ds::delay_resolution(blades, rpm_min, f, use, cpw);
}

void SceneWarnings::add(const std::string& text) {
  runlog::message("drillsim: warning: " + scene_ + ": " + text);
  items_.push_back(text);
}

void SceneWarnings::write(Output& out) const {
  for (const std::string& w : items_) out.warning(scene_, w);
  out.write_strings("/" + scene_ + "/warnings", items_,
                    "warnings about the numbers of this scene (resolution, tolerances, growth fit, stiffness, yield)");
  out.attr_int("/" + scene_, "warnings", static_cast<long>(items_.size()));
  out.summary(scene_ + ".warnings", items_.empty() ? std::string("none") : util::join(items_, "; "));
}

double section_yield_ratio(const ds::DrillStringSystem& sys, double tob_N_m, std::string* where) {
  const ds::YieldRatio y = ds::steady_yield_ratio(sys, tob_N_m);
  if (where && y.section >= 0)
    *where = "string.section[" + std::to_string(y.section) + "] (" + sys.params().sections[static_cast<std::size_t>(y.section)].name + ")";
  return y.ratio;
}

void report_delay_resolution(const Case& c, Output& out, SceneWarnings& warn, const std::string& scene,
                             double rpm_min) {
  const CaseTable& d = c.table("depth_of_cut");
  if (d.str("model") != "regenerative") return;
  const ds::DelayResolution r = delay_resolution(c, rpm_min);
  const std::string g = "/" + scene + "/delay_resolution/", k = scene + ".delay_resolution.";
  out.write_int(g + "cells", r.cells, "method-of-lines cells over one blade interval");
  out.write_int(g + "cells_needed", r.cells_needed, "cells the resolution rule asks for");
  out.write_scalar(g + "delay_s", r.delay_s, "s", "delay between blades at the slowest speed");
  out.write_scalar(g + "frequency_Hz", r.frequency_Hz, "Hz", "highest frequency resolved");
  out.write_scalar(g + "cells_per_wavelength", r.cells_per_wavelength, "-", "cells per wavelength of it");
  out.write_string(g + "under_resolved", r.resolved ? "no" : "yes");
  out.summary(k + "cells", r.cells);
  out.summary(k + "cells_needed", r.cells_needed);
  out.summary(k + "cells_per_wavelength", r.cells_per_wavelength);
  out.summary_bool(k + "under_resolved", !r.resolved);
  if (r.resolved) return;
  std::ostringstream w;
  w << "depth_of_cut.cells = " << r.cells << " gives " << r.cells_per_wavelength
    << " cells per wavelength of " << r.frequency_Hz << " Hz over the " << r.delay_s << " s delay at "
    << (rpm_min < 0 ? c.table("top_drive").real("rpm") : rpm_min) << " rev/min; the rule (cells_per_wavelength = "
    << d.real("cells_per_wavelength") << ") needs " << r.cells_needed
    << (r.cells_needed > kMaxDelayCells ? " (more than the 5000 allowed)" : "")
    << ": the run is under-resolved (growth rates and verdicts may be wrong)";
  warn.add(w.str());
  out.write_string("/" + scene + "/delay_resolution/warning", w.str());
}

ds::ModelOptions model_options(const Case& c, double rpm_min) {
  ds::ModelOptions o;
  const CaseTable& d = c.table("depth_of_cut");
  o.doc = d.str("model") == "regenerative" ? ds::DocModel::Regenerative : ds::DocModel::QuasiStatic;
  if (o.doc == ds::DocModel::Regenerative) o.delay_cells = delay_resolution(c, rpm_min).cells;
  o.doc_smoothing_m = d.real("smoothing_m");
  o.omega_min_rad_s = d.real("omega_min_rad_s");
  const CaseTable& dm = c.table("damping");
  o.damping = dm.str("model") == "rayleigh" ? ds::DampingModel::Rayleigh : ds::DampingModel::Modal;
  o.rayleigh_f1_Hz = dm.real("rayleigh_f1_Hz");
  o.rayleigh_f2_Hz = dm.real("rayleigh_f2_Hz");
  if (!(o.rayleigh_f2_Hz > o.rayleigh_f1_Hz)) dm.fail("rayleigh_f2_Hz", "> rayleigh_f1_Hz");
  o.event_stick = c.table("bit_rock").str("stick") == "event";
  o.damping_modes = static_cast<int>(dm.integer("exact_modes"));
  const std::string mp = c.table("string").str("matrices");
  o.matrices = mp == "dense" ? ds::MatrixPath::Dense : mp == "sparse" ? ds::MatrixPath::Sparse : ds::MatrixPath::Auto;
  if (o.matrices == ds::MatrixPath::Sparse && c.table("string").str("mass") != "lumped")
    c.table("string").fail("matrices", "\"dense\" or \"auto\" with mass = \"consistent\"",
                           "the sparse path needs lumped mass");
  return o;
}

std::shared_ptr<ds::BitRockLaw> bit_law(const Case& c) {
  const CaseTable& t = c.table("bit_rock");
  if (t.str("law") == "map") {
    auto law = map_bit_law(c);  // coupling_law.cpp: files, [bit] consistency, map reach
    check_map_window(c, *law);
    return law;
  }
  return std::make_shared<ds::CuttingFrictionLaw>(detournay_params(c), t.str("law"));
}

ds::CuttingFrictionParams detournay_params(const Case& c) {
  const CaseTable& t = c.table("bit_rock");
  ds::CuttingFrictionParams b;
  b.radius_m = c.table("bit").real("radius_m");
  fill(t, ds::CuttingFrictionParams::descriptor(), b);
  // law = "map" keeps these as its analytical reference, rate-dependent.
  if (t.str("law") == "detournay") b.rate_sensitivity = 0.0;
  if (t.str("stick") == "event") b.regularisation_rad_s = 0.0;
  return b;
}

ds::DrillStringSystem make_system(const Case& c, double rpm_min, std::shared_ptr<const ds::BitRockLaw> law) {
  try {
    return ds::DrillStringSystem(string_params(c), std::move(law), model_options(c, rpm_min));
  } catch (const std::invalid_argument& e) {
    throw InputError(c.file() + ": " + e.what());
  }
}

ds::DrillStringSystem make_system(const Case& c, double rpm_min) {
  try {
    return ds::DrillStringSystem(string_params(c), bit_law(c), model_options(c, rpm_min));
  } catch (const std::invalid_argument& e) {
    throw InputError(c.file() + ": " + e.what());
  }
}

namespace {
ds::Method method_named(const std::string& m) {
  return m == "bdf" ? ds::Method::BDF : m == "adams" ? ds::Method::Adams : ds::Method::DoPri5;
}
/// solver.max_order for method m (0: its default), checked against the method's range.
int max_order_for(const CaseTable& s, const ds::DrillStringSystem& sys, ds::Method m, const char* which) {
  const int k = static_cast<int>(s.integer("max_order"));
  if (m == ds::Method::BDF && k > 5) s.fail("max_order", std::string("0..5 for ") + which + " = bdf");
  return k == 0 ? ds::default_max_order(sys, m) : k;
}
}  // namespace

ds::IntegratorOptions integrator_options(const Case& c, const ds::DrillStringSystem& sys) {
  const CaseTable& s = c.table("solver");
  ds::IntegratorOptions o;
  o.method = method_named(s.str("method"));
  const std::string l = s.str("linear_solver");
  o.linear_solver = l == "dense"   ? ds::LinearSolver::Dense
                    : l == "band"  ? ds::LinearSolver::Band
                    : l == "schur" ? ds::LinearSolver::Schur
                                   : ds::LinearSolver::Auto;
  if ((o.linear_solver == ds::LinearSolver::Band || o.linear_solver == ds::LinearSolver::Schur) &&
      !sys.velocity_pairs())
    s.fail("linear_solver", "auto or dense for this model",
           "consistent mass and the regenerative delay give a dense Jacobian");
  o.rtol = s.real("rtol");
  const ds::StateTolerances t = ds::default_state_tolerances(sys);
  auto pick = [&](const char* name, double def) { return s.real(name) > 0 ? s.real(name) : def; };
  o.atol = ds::state_tolerances(sys, pick("atol_angle_rad", t.angle_rad), pick("atol_rate_rad_s", t.rate_rad_s),
                                pick("atol_disp_m", t.disp_m), pick("atol_vel_m_s", t.vel_m_s));
  o.max_order = max_order_for(s, sys, o.method, "method");
  o.max_steps = s.integer("max_steps");
  o.max_step = s.real("max_step_s");
  return o;
}

ds::TimeRunOptions time_run_options(const Case& c, const ds::DrillStringSystem& sys) {
  const CaseTable& tt = c.table("time");
  const CaseTable& s = c.table("solver");
  ds::TimeRunOptions o;
  o.duration_s = tt.real("duration_s");
  o.sample_rate_Hz = tt.real("sample_rate_Hz");
  o.integrator = integrator_options(c, sys);
  const std::string to = s.str("switch_to");
  if (to != "none") {
    if (to == s.str("method"))
      s.fail("switch_to", "\"none\" or a method other than solver.method = \"" + s.str("method") + "\"",
             "a switch to the same method would only restart it");
    ds::IntegratorOptions a = o.integrator;
    a.method = method_named(to);
    a.max_order = max_order_for(s, sys, a.method, "switch_to");
    o.after_switch = a;
    o.switch_bit_speed_fraction = s.real("switch_bit_speed_fraction");
  }
  return o;
}

}  // namespace drillsim::app
