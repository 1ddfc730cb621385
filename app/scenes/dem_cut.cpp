// dem_cut: a single PDC cutter cutting a bonded-particle rock block under hydrostatic pressure
// (seed §3.1 Fig. 6, §3.3, §3.4, §4.2). The physics is dem::CuttingRun (dem/cutting.hpp); this
// file owns the [cut] table, its conversion, the outputs and, for force_map, the point runner.
#include "coupling_case.hpp"
#include "dem_case.hpp"
#include "dem_cut_setup.hpp"
#include "drillsim/app/described.hpp"
#include "dem_snapshots.hpp"
#include "dem_specimen.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/coupling/dem_point.hpp"
#include "drillsim/util/text.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>

namespace drillsim::app {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The scenes cut in the steady-state domain by default, so its cuttings removal is on by default
// here; the library's CuttingsRemovalParams keeps the seed's finite block (off).
std::vector<Field> steady_domain_defaults(std::vector<Field> f) {
  for (Field& x : f)
    if (x.name == "cuttings_removal") {
      x.def.emplace<bool>(true);
      x.doc += "; required with the conveyor; the seed's block is domain = \"finite_block\" with cuttings_removal = false";
    }
  return f;
}

void register_dem_cut_table(SchemaRegistry& r) {
  const dem::CuttingParams d;  // library defaults
  r.add_table(
      {"cut",
       "Single PDC cutter (dem_cut, seed 3.1 Fig. 6): geometry, kinematics, axial control, hydrostatic "
       "pressure, steady window and cutter-frame field grids. The rate model is [rock].rate_model, "
       "evaluated at the cutting speed every step.",
       false, 0, 1,
       join_fields({{real("diameter_m", "m", 16e-3, 1e-3, 0.1, "cutter diameter D (seed 2.2: 16 mm)"),
        real("length_m", "m", 8e-3, 1e-3, 0.1, "cutter body length behind the face (2D section)"),
        real("back_rake_deg", "deg", 20.0, 1.0, 45.0, "back rake angle theta (seed 2.2: 20 deg)"),
        choice("variant", "chamfered", {"sharp", "chamfered", "dull"},
               "sharp (no chamfer), chamfered (chamfer_size_m x chamfer_angle_deg), dull (no chamfer, "
               "horizontal wear flat of wear_flat_m)"),
        real("chamfer_size_m", "m", 0.016 * dem::kInch_m, 0, 0.01,
             "chamfer leg along the cutter axis (chamfered; seed: 0.016 in = 0.406 mm)", true),
        real("chamfer_angle_deg", "deg", 45.0, 10.0, 80.0, "angle between chamfer and face (chamfered)"),
        real("wear_flat_m", "m", 1e-3, 0, 0.05, "wear-flat length (dull)", true),
        real("cutter_friction", "-", d.cutter_law.friction, 0, 10, "cutter-particle Coulomb friction"),
        real("wall_friction", "-", d.wall_law.friction, 0, 10, "friction of the right and bottom walls"),
        real("speed_m_s", "m/s", 0.0, 0, 100, "cutting speed; 0 = 2 pi track_radius_m rpm / 60"),
        real("rpm", "rev/min", 60.0, 0, 1e5, "rotary speed (when speed_m_s = 0)", true),
        real("track_radius_m", "m", 0.1, 0, 10, "radius of the cutter track (when speed_m_s = 0)", true),
        choice("mode", "constant_doc", {"constant_doc", "constant_force"},
               "axial control: constant depth of cut, or constant Fn through the PID servo (seed 4.2)"),
        real("doc_m", "m", 1.5e-3, 0, 0.1, "depth of cut (constant_doc; start depth of constant_force)", true),
        real("force_N_m", "N/m", 0.0, 0, 1e12, "target normal force per unit length (constant_force; > 0 there)"),
        }, fields_of(dem::ServoGains::descriptor()), {
        real("pressure_Pa", "Pa", d.pressure_Pa, 0, 1e9,
             "hydrostatic pressure on the free rock surface (3000 psi = 20.68 MPa)"),
        boolean("clamp_to_walls", false,
                "hold the grains touching the right and bottom walls at rest (a block glued to the rig); needed at zero "
                "pressure, where friction alone does not hold the block"),
        choice("domain", "conveyor", {"conveyor", "finite_block"},
               "conveyor (the default): rock recycled (fresh tiles ahead, slabs deleted behind), so a cut runs at "
               "constant grain count for any length and reaches a steady state (docs/STEADY_CUTTING.md); "
               "finite_block: the seed's block, the cutter travels through it (no steady state)"),
        }, steady_domain_defaults(fields_of(dem::CuttingsRemovalParams::descriptor())),
        fields_of(dem::ConveyorParams::descriptor()), {
        boolean("allow_shallow_cut", false,
                "run a depth of cut below two mean particle diameters (with a resolution warning) instead of refusing it"),
        real("cut_length_m", "m", d.cut_length_m, 0, 10, "cutter travel (0: from duration_s)"),
        real("duration_s", "s", 0.0, 0, 1e3, "cut duration; > 0 overrides cut_length_m with speed x duration"),
        real("start_gap_m", "m", 0.0, 0, 0.1, "gap cutter to rock at the start (0 = mean radius)"),
        integer("sample_every_steps", static_cast<long>(d.sample_every), 1, 100000000,
                "DEM steps per row of the force series (interval means)"),
        }, fields_of(dem::SteadyWindowParams::descriptor()), fields_of(dem::FieldGridParams::descriptor()), {
        integer("min_chip_particles", static_cast<long>(d.min_chip_particles), 2, 1000000,
                "bonded clusters from this size are chips"),
        integer("settle_max_steps", static_cast<long>(d.settle_max_steps), 0, 100000000,
                "damped settling under the new boundaries before the cut"),
        integer("settle_final_steps", static_cast<long>(d.settle_final_steps), 0, 100000000,
                "then undamped settling steps (walls regain friction)"),
        integer("pressure_redetect_every_steps", static_cast<long>(d.pressure_redetect_every), 1, 1000000,
                "steps between surface-chain detections of the pressure boundary")}})});
}

/// Engine field → [cut] field for the parts of the cut whose structs publish no descriptor
/// (validate() prefixes of dem/cutting*.hpp); the described ones map through their tables.
const std::map<std::string, std::string>& cut_field_map() {
  static const std::map<std::string, std::string> m{
      {"cutter.diameter_m", "diameter_m"},
      {"cutter.length_m", "length_m"},
      {"cutter.back_rake_deg", "back_rake_deg"},
      {"cutter.chamfer_size_m", "chamfer_size_m"},
      {"cutter.chamfer_angle_deg", "chamfer_angle_deg"},
      {"cutter.wear_flat_m", "wear_flat_m"},
      {"cutter_law.friction", "cutter_friction"},
      {"wall_law.friction", "wall_friction"},
      {"speed.speed_m_s", "speed_m_s"},
      {"speed.rpm", "rpm"},
      {"speed.track_radius_m", "track_radius_m"},
      {"speed_m_s", "speed_m_s"},
      {"depth_of_cut_m", "doc_m"},
      {"target_force_N_m", "force_N_m"},
      {"pressure_Pa", "pressure_Pa"},
      {"cut_length_m", "cut_length_m"},
      {"start_gap_m", "start_gap_m"},
      {"sample_every", "sample_every_steps"},
      {"min_chip_particles", "min_chip_particles"},
  };
  return m;
}

template <class S>
void fail_if_described(const CaseTable& t, const params::Descriptor<S>& d, const dem::ParameterError& e) {
  if (const params::Field<S>* f = described_field(d, e)) t.fail(f->key, e.allowed_text());
}

[[noreturn]] void throw_cut_error(const Case& c, const dem::ParameterError& e) {
  const CaseTable& t = c.table("cut");
  fail_if_described(t, dem::ServoGains::descriptor(), e);
  fail_if_described(t, dem::SteadyWindowParams::descriptor(), e);
  fail_if_described(t, dem::FieldGridParams::descriptor(), e);
  fail_if_described(t, dem::CuttingsRemovalParams::descriptor(), e);
  fail_if_described(t, dem::ConveyorParams::descriptor(), e);
  const auto it = cut_field_map().find(e.field());
  if (it != cut_field_map().end()) c.table("cut").fail(it->second, e.allowed_text());
  throw_input_error(c, e);  // [rock]/[dem] fields, or the engine's message
}

}  // namespace

std::string CutRateChoice::describe() const {
  using RM = dem::RateModel;
  if (model.kind == RM::BondStrength)
    return "C: sigma_c(v) = sigma_c [1 + " + format_number(model.bond_strength_slope_s_m) + " s/m (v - " +
           format_number(model.reference_speed_m_s) + " m/s)]";
  if (model.kind == RM::YieldOverlap)
    return "D: delta_p(v) = " + format_number(model.yield_overlap_ref_m) + " m + " + format_number(model.yield_overlap_slope_s) +
           " s (v - " + format_number(model.reference_speed_m_s) + " m/s), elastoplastic contact";
  return "none (rate-independent)";
}

CutRateChoice dem_cut_rate_choice(const Case& c, const DemSetup& s, const std::string& requested, const std::string& who) {
  using RM = dem::RateModel;
  CutRateChoice r;
  r.model = s.rate;  // [rock]'s slopes and reference speed, whatever [rock].rate_model says
  if (!requested.empty()) {
    try {
      r.model.kind = dem::parse_rate_model(requested);
    } catch (const dem::ParameterError& e) {
      throw InputError(c.file() + ": " + who + " = \"" + requested + "\" is not a rate model of the DEM cut: allowed " +
                       params::join_names(dem::CuttingRateModel::descriptor().find("rate_model")->names));
    }
  }
  r.name = dem::rate_model_name(r.model.kind);
  if (r.model.kind == RM::BondStrength && r.model.bond_strength_slope_s_m == 0.0)
    throw InputError(c.file() + ": " + who + " = \"C\" with rock.rate_tensile_strength_slope_s_m = 0 would cut "
                     "rate-independent under the name C: set the slope (allowed != 0 [s/m]) or ask for \"none\"");
  if (r.model.kind == RM::YieldOverlap) {
    r.elastoplastic = true;
    if (r.model.yield_overlap_slope_s == 0.0)
      throw InputError(c.file() + ": " + who + " = \"D\" with rock.rate_yield_overlap_slope_s = 0 would cut "
                       "rate-independent under the name D: set the slope (allowed != 0 [s]) or ask for \"none\"");
  }
  return r;
}

namespace {

dem::CutterGeometry geometry_of(const CaseTable& t, const std::string& variant) {
  dem::CutterGeometry g = variant == "sharp" ? dem::CutterGeometry::sharp()
                          : variant == "dull" ? dem::CutterGeometry::dull(t.real("wear_flat_m"))
                                              : dem::CutterGeometry::chamfered();
  g.diameter_m = t.real("diameter_m");
  g.length_m = t.real("length_m");
  g.back_rake_deg = t.real("back_rake_deg");
  if (variant == "chamfered") {
    g.chamfer_size_m = t.real("chamfer_size_m");
    g.chamfer_angle_deg = t.real("chamfer_angle_deg");
  }
  return g;
}

/// [cut]'s steady window, checked against the cut: one that starts or ends after the cut would
/// be empty, a skipped transient as long as the cut would leave none.
void read_steady_window(const CaseTable& t, dem::CuttingParams& p) {
  fill(t, dem::SteadyWindowParams::descriptor(), p.steady);
  if ((p.steady.user_start_m >= 0) != (p.steady.user_end_m >= 0))
    t.fail(p.steady.user_start_m >= 0 ? "steady_end_m" : "steady_start_m", ">= 0 together with the other window end [m]");
  if (p.steady.user() && !(p.steady.user_end_m > p.steady.user_start_m))
    t.fail("steady_end_m", "> steady_start_m = " + format_number(p.steady.user_start_m) + " [m]");
  // The steady window against the cut: one that starts or ends after the cut would be empty.
  if (p.steady.user() && p.steady.user_end_m > p.cut_length_m)
    t.fail("steady_end_m", "<= cut_length_m = " + format_number(p.cut_length_m) + " [m]",
           "the steady window would end after the cut");
  if (!p.steady.user()) {
    const bool by_distance = p.steady.skip_distance_m > 0;
    const double skip = by_distance ? p.steady.skip_distance_m : p.steady.skip_depths * p.depth_of_cut_m;
    if (!(skip < p.cut_length_m))
      t.fail(by_distance ? "steady_skip_m" : "steady_skip_depths",
             "a transient shorter than cut_length_m = " + format_number(p.cut_length_m) + " [m]",
             "the skipped transient (" + format_number(skip) + " m) would leave no steady window");
  }
}

/// The steady-state domain of [cut] (domain = "conveyor"): its zones against the block, before
/// any work (the run checks again on the relaxed block); the specimen made is the block plus
/// the first ribbon.
void read_conveyor(const CaseTable& t, CutSetup& cs) {
  dem::CuttingParams& p = cs.params;
  p.conveyor.enabled = t.str("domain") == "conveyor";
  p.conveyor.tile = cs.dem.specimen;  // same grains, porosity, height and confining pressure
  if (p.conveyor.enabled && !p.cuttings.enabled)
    t.fail("cuttings_removal", "true with domain = \"conveyor\"",
           "without it the crushed rock piles up ahead of the cutter and the grain count grows without bound");
  const double tile_min = 8.0 * cs.dem.specimen.radius_m.mean;
  if (p.conveyor.enabled && !(p.conveyor.tile_length_m >= tile_min))
    t.fail("conveyor_tile_m", ">= 4 mean grain diameters = " + format_number(tile_min) + " [m]",
           "a tile must hold several grains across");
  if (p.conveyor.enabled && !(p.conveyor.tile_length_m <= cs.dem.specimen.width_m))
    t.fail("conveyor_tile_m", "<= the specimen width = " + format_number(cs.dem.specimen.width_m) + " [m]");
  if (p.conveyor.enabled) {
    // The zones against the block, before any work (the run checks again on the relaxed block).
    const double W = cs.dem.specimen.width_m, dd = p.depth_of_cut_m;
    const double margin = std::max(2.0 * dd, 8.0 * cs.dem.specimen.radius_m.mean);
    const double behind = p.conveyor.behind_m > 0 ? p.conveyor.behind_m : std::max(3.0 * dd, 16.0 * cs.dem.specimen.radius_m.mean);
    if (p.conveyor.behind_m > 0 && p.conveyor.behind_m < margin)
      t.fail("conveyor_behind_m", ">= max(2 doc_m, 4 mean grain diameters) = " + format_number(margin) + " [m]",
             "the rock under and just behind the cutter must stay");
    const double ahead = p.conveyor.ahead_m > 0 ? p.conveyor.ahead_m : W + p.conveyor.tile_length_m - behind;
    if (p.conveyor.ahead_m > 0 && p.conveyor.ahead_m > W)
      t.fail("conveyor_ahead_m", "<= the specimen width = " + format_number(W) + " [m]");
    if (ahead < margin + p.conveyor.tile_length_m)
      t.fail(p.conveyor.ahead_m > 0 ? "conveyor_ahead_m" : "conveyor_behind_m",
             p.conveyor.ahead_m > 0 ? ">= conveyor_tile_m + max(2 doc_m, 4 grain diameters) = " +
                                          format_number(margin + p.conveyor.tile_length_m) + " [m]"
                                    : "<= specimen width - conveyor_tile_m - max(2 doc_m, 4 grain diameters) [m]",
             "the rock ahead of the cutter face must hold a tile and the face's margin to the right wall");
  }
  if (p.conveyor.enabled && !(p.conveyor.ribbon_length_m >= 2.0 * p.conveyor.tile_length_m))
    t.fail("conveyor_ribbon_m", ">= 2 conveyor_tile_m = " + format_number(2.0 * p.conveyor.tile_length_m) + " [m]");
  if (p.conveyor.enabled) {
    // Block and first ribbon are generated as one specimen (no generated join within the first
    // ribbon length): [specimen].width_m is the block, the specimen made is a ribbon longer.
    p.conveyor.block_width_m = cs.dem.specimen.width_m;
    cs.dem.specimen.width_m += p.conveyor.ribbon_length_m;
  }
}

CutSetup cut_setup(const Case& c) {
  CutSetup cs;
  cs.dem = dem_setup(c);
  const CaseTable& t = c.table("cut");
  dem::CuttingParams& p = cs.params;
  p.sim = cs.dem.sim;
  cs.variant = t.str("variant");
  p.cutter = geometry_of(t, cs.variant);
  // Cutter and walls as stiff as the grains (no smaller Δt), with the rock's dashpots.
  for (dem::WallLaw* w : {&p.cutter_law, &p.wall_law}) {
    w->modulus_Pa = cs.dem.model.linear.modulus_Pa;
    w->stiffness_ratio = cs.dem.model.linear.stiffness_ratio;
  }
  p.cutter_law.friction = t.real("cutter_friction");
  p.wall_law.friction = t.real("wall_friction");
  p.speed = t.real("speed_m_s") > 0 ? dem::CuttingSpeed::direct(t.real("speed_m_s"))
                                    : dem::CuttingSpeed::from_rpm(t.real("rpm"), t.real("track_radius_m"));
  const bool force = t.str("mode") == "constant_force";
  p.control = force ? dem::AxialControl::ConstantForce : dem::AxialControl::ConstantDepth;
  p.depth_of_cut_m = t.real("doc_m");
  p.target_force_N_m = t.real("force_N_m");
  if (force && !(p.target_force_N_m > 0)) t.fail("force_N_m", "> 0 in mode constant_force [N/m]", "target Fn per unit length");
  fill(t, dem::ServoGains::descriptor(), p.servo);
  p.rate = dem_cut_rate_choice(c, cs.dem, "", "rock.rate_model").model;
  p.pressure_Pa = t.real("pressure_Pa");
  p.pressure_redetect_every = static_cast<std::size_t>(t.integer("pressure_redetect_every_steps"));
  p.allow_shallow_cut = t.boolean("allow_shallow_cut");
  p.clamp_to_walls = t.boolean("clamp_to_walls");
  p.cut_length_m = t.real("cut_length_m");
  if (t.real("duration_s") > 0) p.cut_length_m = p.speed.value() * t.real("duration_s");
  if (!(p.cut_length_m > 0)) t.fail("cut_length_m", "> 0 [m] (or duration_s > 0)", "cutter travel");
  p.start_gap_m = t.real("start_gap_m");
  p.sample_every = static_cast<std::size_t>(t.integer("sample_every_steps"));
  read_steady_window(t, p);
  fill(t, dem::FieldGridParams::descriptor(), p.fields);
  if (!(p.fields.x_max_m > p.fields.x_min_m)) t.fail("field_x_max_m", "> field_x_min_m = " + format_number(p.fields.x_min_m) + " [m]");
  if (!(p.fields.y_max_m > p.fields.y_min_m)) t.fail("field_y_max_m", "> field_y_min_m = " + format_number(p.fields.y_min_m) + " [m]");
  p.min_chip_particles = static_cast<std::size_t>(t.integer("min_chip_particles"));
  p.settle_max_steps = static_cast<std::size_t>(t.integer("settle_max_steps"));
  p.settle_final_steps = static_cast<std::size_t>(t.integer("settle_final_steps"));
  fill(t, dem::CuttingsRemovalParams::descriptor(), p.cuttings);
  fill(t, dem::ConveyorParams::descriptor(), p.conveyor);
  read_conveyor(t, cs);
  // Depth of cut against the block: a cheap check before the specimen exists (the run checks
  // again on the relaxed block).
  if (!(p.depth_of_cut_m < 0.5 * cs.dem.specimen.height_m))
    t.fail("doc_m", "< half the specimen height = " + format_number(0.5 * cs.dem.specimen.height_m) + " [m]");
  const double dmean = 2.0 * cs.dem.specimen.radius_m.mean;
  if (!p.allow_shallow_cut && !force && p.depth_of_cut_m < 2.0 * dmean)
    t.fail("doc_m", ">= two mean particle diameters = " + format_number(2.0 * dmean) + " [m]",
           "the cut would be resolved by fewer than two grains; set cut.allow_shallow_cut = true to run it with a warning");
  try {
    p.validate();
    (void)p.rate.factors(p.speed.value(), cs.dem.model.elastoplastic.yield_overlap_m);
  } catch (const dem::ParameterError& e) {
    throw_cut_error(c, e);
  }
  return cs;
}

}  // namespace

double cut_steps_estimate(const CutSetup& cs) {
  const dem::CuttingParams& p = cs.params;
  return p.cut_length_m / (p.speed.value() * dem_step_estimate_s(cs.dem)) +
         static_cast<double>(p.settle_max_steps + p.settle_final_steps);
}

namespace {

std::unique_ptr<dem::CuttingRun> make_cutting_run(const Case& c, const dem::Specimen& rock, const dem::CuttingParams& p) {
  try {
    return std::make_unique<dem::CuttingRun>(rock, p);
  } catch (const dem::ParameterError& e) {
    throw_cut_error(c, e);
  }
}

void write_estimate(Output& out, const std::string& g, const std::string& name, const dem::MeanEstimate& e,
                    const std::string& unit, const std::string& doc) {
  out.write_scalar(g + "/" + name, e.mean, unit, doc + " (window mean)");
  out.write_scalar(g + "/" + name + "_se", e.se, unit,
                   "standard error of " + name + ": max(batch means, integrated autocorrelation time)");
  out.write_scalar(g + "/" + name + "_tau_int", e.tau_int, "samples", "integrated autocorrelation time of " + name);
}

Eigen::MatrixXd grid(const std::vector<double>& v, std::size_t nx, std::size_t ny) {
  Eigen::MatrixXd M(static_cast<Eigen::Index>(ny), static_cast<Eigen::Index>(nx));
  for (std::size_t iy = 0; iy < ny; ++iy)
    for (std::size_t ix = 0; ix < nx; ++ix) M(static_cast<Eigen::Index>(iy), static_cast<Eigen::Index>(ix)) = v[iy * nx + ix];
  return M;
}

/// dem_cut's problem: the specimen, the cut set up and settled on it, and (snapshot_every > 0)
/// the snapshot writer with the first snapshot written.
struct CutProblem {
  ObtainedSpecimen spec;
  std::unique_ptr<dem::CuttingRun> run;
  std::optional<SnapshotWriter> snaps;
  double setup_wall_s = 0;
};

CutProblem cut_problem(const Case& c, const CutSetup& cs, Output& out, RunContext& ctx) {
  ctx.begin("dem_cut: specimen", 0.0, "");
  CutProblem pb{obtain_specimen(c, cs.dem), nullptr, std::nullopt, 0.0};
  ctx.end();
  ctx.begin("dem_cut: set-up and settling", 0.0, "");
  const auto t_setup = Clock::now();
  pb.run = make_cutting_run(c, pb.spec.specimen, cs.params);
  pb.setup_wall_s = std::chrono::duration<double>(Clock::now() - t_setup).count();
  ctx.end();
  if (cs.dem.snapshot_every > 0) {
    const fs::path h5(out.h5_path());
    const std::string stem = h5.stem().string() + "_dem_cut";
    pb.snaps.emplace((h5.parent_path() / (stem + "_snapshots.h5")).string(), cs.dem.snapshot_bonds);
    pb.snaps->add_outline("cutter", pb.run->cutter_wall(), true);  // the profile is a closed mesh (cutter_mesh)
    pb.snaps->begin_test("cut", (h5.parent_path() / (stem + "_cut.xmf")).string(), pb.run->simulation());
    pb.snaps->write(pb.run->simulation(), pb.spec.info.porosity, 0);
  }
  return pb;
}

/// The cut as it went: cost along the travel (is the cost per millimetre constant?), one row
/// per chunk of steps; a Ctrl-C or a domain failure ends it and the outputs cover what was cut.
struct CutProgress {
  std::vector<double> travel, wall, psteps, particles;
  bool interrupted = false;
  std::string domain_failure;
  double cut_wall_s = 0;
};

CutProgress cut(const CutSetup& cs, CutProblem& pb, RunContext& ctx) {
  CutProgress pr;
  const auto t_cut = Clock::now();
  ctx.begin("dem_cut", cs.params.cut_length_m * 1e3, "mm");
  const long snap_every = cs.dem.snapshot_every;
  const std::size_t chunk = snap_every > 0 ? static_cast<std::size_t>(snap_every) : 5000;
  long steps = 0;
  const double psteps0 = static_cast<double>(pb.run->counters().particle_steps);
  try {
    pb.run->run(
        [&](const dem::CuttingRun& r) {
          steps += static_cast<long>(chunk);
          pr.travel.push_back(r.travel_m());
          pr.wall.push_back(std::chrono::duration<double>(Clock::now() - t_cut).count());
          pr.psteps.push_back(static_cast<double>(r.counters().particle_steps) - psteps0);
          pr.particles.push_back(static_cast<double>(r.simulation().size()));
          if (pb.snaps) pb.snaps->write(r.simulation(), pb.spec.info.porosity, steps);
          if (!ctx.update(r.travel_m() * 1e3)) {
            pr.interrupted = true;
            return false;
          }
          return true;
        },
        chunk);
  } catch (const dem::DomainError& e) {
    pr.domain_failure = e.what();  // the outputs keep what was cut; the run is then marked failed
  }
  ctx.end();
  pr.cut_wall_s = std::chrono::duration<double>(Clock::now() - t_cut).count();
  return pr;
}

void write_cut_series(Output& out, const std::string& G, const dem::CuttingSeries& ser) {
  SeriesWriter sw = out.series(
      G + "/series",
      {"time_s", "travel_m", "tip_x_m", "tip_y_m", "depth_m", "speed_m_s", "vy_m_s", "ft_N_m", "fn_N_m",
       "target_N_m", "contacts", "broken_tension", "broken_shear", "particles"},
      {"s", "m", "m", "m", "m", "m/s", "m/s", "N/m", "N/m", "N/m", "-", "-", "-", "-"},
      "per sample (means over sample_every_steps steps): time since the cut start, cutter travel, tip "
      "reference, depth of cut, speeds, Ft (resisting the cut) and Fn (pushing the cutter up) per unit "
      "length, servo target, max cutter contacts, cumulative broken bonds, grains in the domain");
  for (std::size_t k = 0; k < ser.size(); ++k)
    sw.append({ser.time_s[k], ser.travel_m[k], ser.tip_x_m[k], ser.tip_y_m[k], ser.depth_m[k], ser.speed_m_s[k],
               ser.vy_m_s[k], ser.ft_N_m[k], ser.fn_N_m[k], ser.target_N_m[k], static_cast<double>(ser.contacts[k]),
               static_cast<double>(ser.broken_tension[k]), static_cast<double>(ser.broken_shear[k]),
               static_cast<double>(ser.particles[k])});
  sw.flush();
}

/// Steady window statistics (seed §2.2: SE = Ft/(d t), DS = Fn/(d t), t = 1 m).
void write_cut_steady(Output& out, const std::string& G, const dem::CuttingSummary& sum) {
  const std::string st = G + "/steady";
  write_estimate(out, st, "ft_N_m", sum.ft_N_m, "N/m", "tangential force per unit length");
  write_estimate(out, st, "fn_N_m", sum.fn_N_m, "N/m", "normal force per unit length");
  write_estimate(out, st, "aggressiveness", sum.aggressiveness, "-", "Ft/Fn");
  write_estimate(out, st, "specific_energy_Pa", sum.specific_energy_Pa, "Pa", "SE = Ft/(d 1 m)");
  write_estimate(out, st, "drilling_strength_Pa", sum.drilling_strength_Pa, "Pa", "DS = Fn/(d 1 m)");
  write_estimate(out, st, "depth_m", sum.depth_m, "m", "depth of cut");
  out.write_scalar(st + "/speed_m_s", sum.speed_m_s, "m/s", "mean cutting speed in the window");
  out.write_scalar(st + "/window_start_m", sum.window.start_travel_m, "m", "travel at the window start");
  out.write_scalar(st + "/window_end_m", sum.window.end_travel_m, "m", "travel at the window end");
  out.write_int(st + "/window_begin", static_cast<long>(sum.window.begin), "first series row of the window");
  out.write_int(st + "/window_end", static_cast<long>(sum.window.end), "one past the last series row of the window");
  out.write_int(st + "/usable", sum.window.usable ? 1 : 0, "1: at least steady_min_samples rows");
  out.write_int(st + "/settled", sum.window.settled ? 1 : 0, "1: the window halves agree within 2 standard errors");
  out.write_int(st + "/user_window", sum.window.user ? 1 : 0, "1: window given in the case");
  out.write_string(st + "/note", sum.window.note, "window detection note");
}

void write_cut_damage(Output& out, const std::string& G, const dem::CuttingSummary& sum) {
  const std::string dg = G + "/damage";
  out.write_int(dg + "/broken_tension", static_cast<long>(sum.broken_tension), "bonds broken in tension (whole cut)");
  out.write_int(dg + "/broken_shear", static_cast<long>(sum.broken_shear), "bonds broken in shear (whole cut)");
  out.write_int(dg + "/broken_tension_window", static_cast<long>(sum.broken_tension_window), "in the steady window");
  out.write_int(dg + "/broken_shear_window", static_cast<long>(sum.broken_shear_window), "in the steady window");
  out.write_int(dg + "/chips", static_cast<long>(sum.chips.chips), "bonded clusters >= min_chip_particles cut off");
  out.write_int(dg + "/chip_particles", static_cast<long>(sum.chips.chip_particles), "particles in chips");
  out.write_int(dg + "/fragments", static_cast<long>(sum.chips.fragments), "pieces cracked off below the cut layer");
  out.write_int(dg + "/grains", static_cast<long>(sum.chips.grains), "separated clusters below min_chip_particles");
  out.write_int(dg + "/grain_particles", static_cast<long>(sum.chips.grain_particles), "particles in grains");
  std::vector<double> sizes(sum.chips.chip_sizes.begin(), sum.chips.chip_sizes.end());
  out.write(dg + "/chip_sizes", sizes, "-", "particles per chip, descending");
  std::vector<double> hist(sum.chips.size_histogram.begin(), sum.chips.size_histogram.end());
  out.write(dg + "/size_histogram", hist, "-", "separated clusters with size in [2^k, 2^(k+1))");
}

void write_cut_setup(const Case& c, Output& out, const std::string& G, const CutSetup& cs, const dem::CuttingRun& run) {
  const dem::CuttingParams& p = cs.params;
  const std::string sg = G + "/setup";
  out.write_scalar(sg + "/top_surface_m", run.top_surface_m(), "m", "rock top surface y_top");
  out.write_scalar(sg + "/left_surface_m", run.left_surface_m(), "m", "rock left surface");
  out.write_scalar(sg + "/mean_diameter_m", run.mean_diameter_m(), "m", "mean particle diameter");
  out.write_scalar(sg + "/time_step_s", run.simulation().time_step(), "s", "DEM time step");
  out.write_scalar(sg + "/rolling_substeps", static_cast<double>(run.simulation().rolling_substeps()), "-",
                   "sub-steps of the rolling springs per time step (1: single rate)");
  out.write_scalar(sg + "/speed_m_s", p.speed.value(), "m/s", "cutting speed");
  out.write_scalar(sg + "/depth_of_cut_m", p.depth_of_cut_m, "m", "requested (start) depth of cut");
  out.write_scalar(sg + "/pressure_Pa", p.pressure_Pa, "Pa", "hydrostatic pressure");
  out.write_int(sg + "/settle_steps", static_cast<long>(run.settle_steps()), "settling steps before the cut");
  out.write_int(sg + "/clamped_particles", static_cast<long>(run.clamped_particles()),
                "grains held at rest on the right and bottom walls (cut.clamp_to_walls)");
  out.attr(G, "variant", cs.variant);
  out.attr(G, "mode", c.table("cut").str("mode"));
  out.attr(G, "rate_model", dem::rate_model_name(cs.dem.rate.kind));
}

void write_cut_cost(Output& out, const std::string& G, const dem::CuttingSummary& sum, const CutProblem& pb,
                    const CutProgress& pr, double wall) {
  const double psteps = static_cast<double>(sum.cost.particle_steps);
  out.write_scalar(G + "/cost/wall_time_s", wall, "s", "wall time of the scene (specimen included)");
  out.write_scalar(G + "/cost/setup_wall_s", pb.setup_wall_s, "s", "set-up and settling");
  out.write_scalar(G + "/cost/cut_wall_s", pr.cut_wall_s, "s", "the cut");
  out.write_scalar(G + "/cost/steps", static_cast<double>(sum.cost.steps), "-", "DEM steps of the cut");
  out.write_scalar(G + "/cost/particle_steps", psteps, "-", "sum of particles over the cut's steps");
  out.write_scalar(G + "/cost/particle_steps_per_s", psteps / std::max(pr.cut_wall_s, 1e-9), "1/s", "throughput of the cut");
  out.write(G + "/cost/progress_travel_m", pr.travel, "m", "cutter travel at each progress check (every chunk of steps)");
  out.write(G + "/cost/progress_wall_s", pr.wall, "s", "wall time of the cut at that check");
  out.write(G + "/cost/progress_particle_steps", pr.psteps, "-", "particle-steps of the cut at that check");
  out.write(G + "/cost/progress_particles", pr.particles, "-", "grains in the domain at that check");
}

/// The library's warnings, the specimen's provenance, the window's verdict when the library
/// gave none, an interrupt or a failure; written and logged.
std::vector<std::string> write_cut_warnings(Output& out, const std::string& G, const dem::CuttingSummary& sum,
                                            const CutProblem& pb, const CutProgress& pr) {
  std::vector<std::string> warnings = sum.warnings;
  if (!pb.spec.matches_case) warnings.push_back("the specimen file was generated with other parameters than this case's");
  const bool lib_window_warning = std::any_of(warnings.begin(), warnings.end(),
                                              [](const std::string& w) { return w.rfind("steady window", 0) == 0; });
  if (!lib_window_warning && !sum.window.usable)
    warnings.push_back("steady window has fewer than steady_min_samples rows: " + sum.window.note);
  else if (!lib_window_warning && !sum.window.settled)
    warnings.push_back("steady window not settled (halves disagree): " + sum.window.note);
  if (pr.interrupted) warnings.push_back("interrupted: the cut is shorter than cut_length_m");
  if (!pr.domain_failure.empty()) warnings.push_back("failed: " + pr.domain_failure);
  out.write_strings(G + "/warnings", warnings, "resolution and window warnings");
  for (const std::string& w : warnings) out.warning("dem_cut", w);
  out.write_int(G + "/interrupted", pr.interrupted ? 1 : 0, "1: stopped by the user");
  return warnings;
}

void write_cut_specimen(Output& out, const std::string& G, const ObtainedSpecimen& spec) {
  out.write_scalar(G + "/specimen/porosity", spec.info.porosity, "-", "porosity of the packing");
  out.write_int(G + "/specimen/particles", static_cast<long>(spec.specimen.size()), "particles");
  out.write_int(G + "/specimen/bonds", static_cast<long>(spec.specimen.bonds.size()), "parallel bonds");
  out.attr(G + "/specimen", "hash", spec.info.hash);
  out.attr(G + "/specimen", "source", spec.source);
  out.attr(G + "/specimen", "file", spec.path);
}

void summarize_cut(const Case& c, Output& out, const CutSetup& cs, const dem::CuttingSummary& sum, std::size_t rows,
                   const CutProblem& pb, const CutProgress& pr, const std::vector<std::string>& warnings, double wall) {
  const std::string S = "dem_cut.";
  const dem::CuttingParams& p = cs.params;
  const ObtainedSpecimen& spec = pb.spec;
  out.summary(S + "particles", spec.specimen.size());
  out.summary(S + "specimen_source", spec.source);
  out.summary(S + "specimen_file", spec.path);
  out.summary(S + "variant", cs.variant);
  out.summary(S + "mode", c.table("cut").str("mode"));
  out.summary(S + "rate_model", dem::rate_model_name(cs.dem.rate.kind));
  out.summary(S + "speed_m_s", p.speed.value());
  out.summary(S + "doc_m", p.depth_of_cut_m);
  out.summary(S + "pressure_Pa", p.pressure_Pa);
  out.summary(S + "travel_m", sum.travel_m);
  out.summary(S + "rows", rows);
  auto est = [&](const std::string& k, const dem::MeanEstimate& e) {
    out.summary(S + k, e.mean);
    out.summary(S + k + "_se", e.se);
  };
  est("ft_mean_N_m", sum.ft_N_m);
  est("fn_mean_N_m", sum.fn_N_m);
  est("aggressiveness", sum.aggressiveness);
  est("specific_energy_Pa", sum.specific_energy_Pa);
  est("drilling_strength_Pa", sum.drilling_strength_Pa);
  est("depth_mean_m", sum.depth_m);
  out.summary(S + "window_start_m", sum.window.start_travel_m);
  out.summary(S + "window_end_m", sum.window.end_travel_m);
  out.summary(S + "window_samples", sum.window.end - sum.window.begin);
  out.summary_bool(S + "window_usable", sum.window.usable);
  out.summary_bool(S + "window_settled", sum.window.settled);
  out.summary(S + "broken_tension", sum.broken_tension);
  out.summary(S + "broken_shear", sum.broken_shear);
  out.summary(S + "chips", sum.chips.chips);
  out.summary(S + "chip_particles", sum.chips.chip_particles);
  dem_cut_summary_steady_domain(out, S, sum, p);
  const double psteps = static_cast<double>(sum.cost.particle_steps);
  out.summary(S + "wall_time_s", wall);
  out.summary(S + "cut_wall_s", pr.cut_wall_s);
  out.summary(S + "specimen_generation_wall_s", spec.source == "generated" ? spec.info.generation_wall_s : 0.0);
  out.summary(S + "steps", sum.cost.steps);
  out.summary(S + "particle_steps", psteps);
  out.summary(S + "particle_steps_per_s", psteps / std::max(pr.cut_wall_s, 1e-9));
  out.summary(S + "threads", cs.dem.sim.threads);
  out.summary(S + "warnings", warnings.empty() ? std::string("none") : util::join(warnings, "; "));
  out.summary_bool(S + "interrupted", pr.interrupted);
  if (pb.snaps) {
    out.summary(S + "snapshots", pb.snaps->snapshots());
    out.summary(S + "snapshots_h5", fs::path(pb.snaps->h5_path()).filename().string());
  }
}

void run_dem_cut(const Case& c, Output& out, RunContext& ctx) {
  CutSetup cs = cut_setup(c);
  cs.dem.use_run_threads(ctx.threads(), ctx.threads_given());
  cs.params.sim.threads = cs.dem.sim.threads;
  const auto t0 = Clock::now();
  CutProblem pb = cut_problem(c, cs, out, ctx);
  const CutProgress pr = cut(cs, pb, ctx);
  const dem::CuttingSummary sum = pb.run->summary();
  const std::string G = "/dem_cut";
  write_cut_series(out, G, pb.run->series());
  write_cut_steady(out, G, sum);
  dem_cut_write_steady_domain(out, G, sum, pb.run->removals());
  write_cut_damage(out, G, sum);
  // Cutter-frame fields (seed Fig. 8, 13).
  if (cs.params.fields.enabled) dem_cut_write_fields(out, G + "/fields", cs.params.fields, pb.run->fields(), pb.run->profile());
  write_cut_setup(c, out, G, cs, *pb.run);
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  write_cut_cost(out, G, sum, pb, pr, wall);
  const std::vector<std::string> warnings = write_cut_warnings(out, G, sum, pb, pr);
  write_cut_specimen(out, G, pb.spec);
  summarize_cut(c, out, cs, sum, pb.run->series().size(), pb, pr, warnings, wall);
  if (!pr.domain_failure.empty()) throw std::runtime_error(pr.domain_failure);
}

}  // namespace

CutSetup dem_cut_setup(const Case& c) { return cut_setup(c); }
dem::CutterGeometry dem_cut_geometry(const Case& c, const std::string& variant) {
  return geometry_of(c.table("cut"), variant);
}
std::unique_ptr<dem::CuttingRun> dem_cut_make_run(const Case& c, const dem::Specimen& rock, const dem::CuttingParams& p) {
  return make_cutting_run(c, rock, p);
}
void dem_cut_write_fields(Output& out, const std::string& fg, const dem::FieldGridParams& g,
                          const dem::CutterFrameFields& F, const dem::CutterProfile& pr) {
  // Arrays (ny, nx), row iy at y_min + (iy + 1/2) dy.
  const std::size_t nx = g.nx, ny = g.ny;
  out.write(fg + "/normal_force_N", grid(F.normal_force_N(), nx, ny), "N",
            "mean normal force per contact (per m of depth), compression positive; NaN: no contact seen");
  out.write(fg + "/relative_velocity_m_s", grid(F.relative_velocity_m_s(), nx, ny), "m/s",
            "mean contact relative velocity; NaN: no contact seen");
  out.write(fg + "/volumetric_stress_Pa", grid(F.volumetric_stress_Pa(), nx, ny), "Pa",
            "Love-Weber (sxx + syy)/2, compression negative");
  out.write(fg + "/stress_xx_Pa", grid(F.stress_xx_Pa(), nx, ny), "Pa", "Love-Weber sxx");
  out.write(fg + "/stress_yy_Pa", grid(F.stress_yy_Pa(), nx, ny), "Pa", "Love-Weber syy");
  out.write(fg + "/stress_xy_Pa", grid(F.stress_xy_Pa(), nx, ny), "Pa", "Love-Weber sxy (symmetric part)");
  out.write(fg + "/pairs_per_sample", grid(F.pairs_per_sample(), nx, ny), "-", "mean interacting pairs in the cell");
  std::vector<double> xc(nx), yc(ny);
  for (std::size_t i = 0; i < nx; ++i) xc[i] = g.x_min_m + (static_cast<double>(i) + 0.5) * g.dx();
  for (std::size_t i = 0; i < ny; ++i) yc[i] = g.y_min_m + (static_cast<double>(i) + 0.5) * g.dy();
  out.write(fg + "/x_m", xc, "m", "cell centres along x (cutter frame, origin at the tip, x forward)");
  out.write(fg + "/y_m", yc, "m", "cell centres along y (up)");
  out.write_int(fg + "/samples", static_cast<long>(F.samples()), "samples averaged");
  out.write(fg + "/cutter_x_m", pr.x_m, "m", "cutter profile vertices (cutter frame)");
  out.write(fg + "/cutter_y_m", pr.y_m, "m", "cutter profile vertices (cutter frame)");
}

namespace {
void write_stationarity(Output& out, const std::string& G, const dem::CuttingSummary& sum) {
  const dem::Stationarity& st = sum.stationarity;
  const std::string g = G + "/stationarity";
  auto drift = [&](const std::string& n, const dem::DriftEstimate& d) {
    out.write_scalar(g + "/drift_" + n + "_N_m_per_m", d.slope_per_m, "N/m per m",
                     "least-squares slope of " + n + " against travel over the steady window (batch means)");
    out.write_scalar(g + "/drift_" + n + "_se_N_m_per_m", d.se_per_m, "N/m per m", "standard error of that slope");
    out.write_scalar(g + "/drift_" + n + "_z", d.z, "-", "slope / SE");
    out.write_scalar(g + "/drift_" + n + "_relative", d.relative_change, "-", "slope x window length / mean");
  };
  drift("fn", st.fn);
  drift("ft", st.ft);
  out.write_scalar(g + "/correlation_length_m", st.correlation_length_m, "m",
                   "travel between effectively independent samples: 2 tau_int x sample spacing (max of Ft, Fn)");
  out.write_int(g + "/stationary", st.stationary ? 1 : 0, "1: |drift z| <= 2 for Fn and Ft");
  out.write_int(g + "/evaluated", st.evaluated ? 1 : 0, "1: enough samples to judge");
  std::vector<double> a, b, fn, fnse, ft, ftse;
  for (std::size_t k = 0; k < st.stretch_fn.size(); ++k) {
    a.push_back(st.stretch_start_m[k]);
    b.push_back(st.stretch_end_m[k]);
    fn.push_back(st.stretch_fn[k].mean);
    fnse.push_back(st.stretch_fn[k].se);
    ft.push_back(st.stretch_ft[k].mean);
    ftse.push_back(st.stretch_ft[k].se);
  }
  out.write(g + "/stretch_start_m", a, "m", "consecutive stretches of the steady window: start travel");
  out.write(g + "/stretch_end_m", b, "m", "stretch end travel");
  out.write(g + "/stretch_fn_N_m", fn, "N/m", "mean Fn per stretch");
  out.write(g + "/stretch_fn_se_N_m", fnse, "N/m", "its standard error");
  out.write(g + "/stretch_ft_N_m", ft, "N/m", "mean Ft per stretch");
  out.write(g + "/stretch_ft_se_N_m", ftse, "N/m", "its standard error");
}

void write_cuttings(Output& out, const std::string& G, const dem::CuttingSummary& sum,
                    const std::vector<dem::RemovalEvent>& ev) {
  const dem::DomainStats& d = sum.domain;
  const std::string c = G + "/cuttings";
  out.write_int(c + "/removed_particles", static_cast<long>(d.removed_particles), "grains removed as cuttings");
  out.write_int(c + "/removed_clusters", static_cast<long>(d.removed_clusters), "separated clusters removed");
  out.write_scalar(c + "/removed_mass_kg", d.removed_mass_kg, "kg", "mass removed as cuttings (per 1 m depth)");
  std::vector<double> hist(d.fragment_histogram.begin(), d.fragment_histogram.end());
  out.write(c + "/fragment_histogram", hist, "-", "removed clusters with size in [2^k, 2^(k+1)) grains");
  std::vector<double> et, ex, en, ec, em, er;
  for (const auto& e : ev) {
    et.push_back(e.time_s);
    ex.push_back(e.travel_m);
    en.push_back(static_cast<double>(e.particles));
    ec.push_back(static_cast<double>(e.clusters));
    em.push_back(e.mass_kg);
    er.push_back(e.recycled ? 1.0 : 0.0);
  }
  out.write(c + "/event_time_s", et, "s", "removal events: time since the cut start");
  out.write(c + "/event_travel_m", ex, "m", "removal events: cutter travel");
  out.write(c + "/event_particles", en, "-", "grains removed in the event");
  out.write(c + "/event_clusters", ec, "-", "clusters removed in the event");
  out.write(c + "/event_mass_kg", em, "kg", "mass removed in the event");
  out.write(c + "/event_recycled", er, "-", "1: intact slab deleted behind the cutter (conveyor), 0: cuttings");
}

void write_domain(Output& out, const std::string& G, const dem::CuttingSummary& sum) {
  const dem::DomainStats& d = sum.domain;
  const std::string m = G + "/domain";
  out.write_int(m + "/recycled_tiles", static_cast<long>(d.recycled_tiles), "fresh tiles added ahead of the cutter");
  out.write_int(m + "/particles_start", static_cast<long>(d.particles_start), "grains at the start of the cut");
  out.write_int(m + "/particles_end", static_cast<long>(d.particles_end), "grains at the end");
  out.write_int(m + "/particles_max", static_cast<long>(d.particles_max), "most grains at a check");
  out.write_int(m + "/added_particles", static_cast<long>(d.added_particles), "grains added in tiles");
  out.write_int(m + "/deleted_particles", static_cast<long>(d.deleted_particles), "grains deleted in slabs behind");
  out.write_int(m + "/join_bonds", static_cast<long>(d.join_bonds), "bonds installed across tile joins");
  out.write_scalar(m + "/mass_start_kg", d.mass_start_kg, "kg", "grain mass at the start (per 1 m depth)");
  out.write_scalar(m + "/mass_end_kg", d.mass_end_kg, "kg", "grain mass at the end");
  out.write_scalar(m + "/added_mass_kg", d.added_mass_kg, "kg", "mass added in tiles");
  out.write_scalar(m + "/deleted_mass_kg", d.deleted_mass_kg, "kg", "mass deleted in slabs");
  out.write_scalar(m + "/mass_balance_kg", d.mass_start_kg + d.added_mass_kg - d.mass_end_kg - d.removed_mass_kg - d.deleted_mass_kg,
                   "kg", "start + added - end - cuttings - deleted (0 up to rounding)");
  out.write(m + "/tile_join_x_m", d.tile_join_x_m, "m", "x of each tile join when placed (world)");
  out.write_scalar(m + "/tile_top_offset_m", d.tile_top_offset_m, "m", "mean ribbon top minus block top");
  std::vector<double> jg(d.join_generated.begin(), d.join_generated.end());
  out.write(m + "/join_generated", jg, "-", "per tile join: 1 generated (block or ribbon to a new ribbon), 0 inside a ribbon");
  out.write_int(m + "/ribbons", static_cast<long>(d.ribbons), "ribbons of fresh rock generated");
  out.write_int(m + "/ribbon_bonds", static_cast<long>(d.ribbon_bonds), "ribbon bonds restored across tile-to-tile joins");
  out.write_scalar(m + "/bulk_bonds_per_m", d.bulk_bonds_per_m, "1/m", "intact bonds crossing a vertical line in the block, per m");
  out.write_scalar(m + "/join_bonds_per_m", d.join_bonds_per_m, "1/m", "bonds across generated joins, per m of join");
  auto joins = [&](const std::string& kind, const dem::JoinCrossing& jc) {
    const std::string jp = m + "/joins_" + kind;
    out.write_int(jp + "/joins", static_cast<long>(jc.joins), "crossings used (>= 4 samples each)");
    out.write_scalar(jp + "/half_width_m", jc.half_width_m, "m", "face within this of a join counts as near");
    out.write_scalar(jp + "/fn_near_N_m", jc.fn_near.mean, "N/m", "mean over the crossings of Fn with the face near a join");
    out.write_scalar(jp + "/fn_near_se_N_m", jc.fn_near.se, "N/m", "its standard error");
    out.write_scalar(jp + "/fn_away_N_m", jc.fn_away.mean, "N/m", "mean Fn elsewhere in the window");
    out.write_scalar(jp + "/fn_away_se_N_m", jc.fn_away.se, "N/m", "its standard error");
    out.write_scalar(jp + "/ft_near_N_m", jc.ft_near.mean, "N/m", "mean Ft with the face near a join");
    out.write_scalar(jp + "/ft_near_se_N_m", jc.ft_near.se, "N/m", "its standard error");
    out.write_scalar(jp + "/ft_away_N_m", jc.ft_away.mean, "N/m", "mean Ft elsewhere in the window");
    out.write_scalar(jp + "/ft_away_se_N_m", jc.ft_away.se, "N/m", "its standard error");
    out.write_scalar(jp + "/z_fn", jc.z_fn, "-", "(near - away) / combined SE, Fn");
    out.write_scalar(jp + "/z_ft", jc.z_ft, "-", "(near - away) / combined SE, Ft");
    out.write_int(jp + "/evaluated", jc.evaluated ? 1 : 0, "1: >= 16 samples near and away");
  };
  joins("ribbon", sum.joins_ribbon);
  joins("generated", sum.joins_generated);
}
}  // namespace

void dem_cut_write_steady_domain(Output& out, const std::string& G, const dem::CuttingSummary& sum,
                                 const std::vector<dem::RemovalEvent>& ev) {
  write_stationarity(out, G, sum);
  write_cuttings(out, G, sum, ev);
  write_domain(out, G, sum);
}

void dem_cut_summary_steady_domain(Output& out, const std::string& S, const dem::CuttingSummary& sum,
                                   const dem::CuttingParams& p) {
  const dem::Stationarity& st = sum.stationarity;
  out.summary(S + "domain_mode", p.conveyor.enabled ? "conveyor" : "finite_block");
  out.summary(S + "stationarity.drift_fn_z", st.fn.z);
  out.summary(S + "stationarity.drift_ft_z", st.ft.z);
  out.summary(S + "stationarity.drift_fn_relative", st.fn.relative_change);
  out.summary(S + "stationarity.drift_ft_relative", st.ft.relative_change);
  out.summary(S + "stationarity.correlation_length_m", st.correlation_length_m);
  out.summary_bool(S + "stationarity.stationary", st.stationary);
  out.summary_bool(S + "stationarity.evaluated", st.evaluated);
  const dem::DomainStats& d = sum.domain;
  out.summary(S + "cuttings.removed_particles", d.removed_particles);
  out.summary(S + "cuttings.removed_mass_kg", d.removed_mass_kg);
  out.summary(S + "cuttings.removed_clusters", d.removed_clusters);
  out.summary(S + "domain.recycled_tiles", d.recycled_tiles);
  out.summary(S + "domain.particles_start", d.particles_start);
  out.summary(S + "domain.particles_end", d.particles_end);
  out.summary(S + "domain.particles_max", d.particles_max);
  if (sum.joins_ribbon.evaluated) {
    out.summary(S + "domain.join_ribbon_z_fn", sum.joins_ribbon.z_fn);
    out.summary(S + "domain.join_ribbon_z_ft", sum.joins_ribbon.z_ft);
  }
  if (sum.joins_generated.evaluated) {
    out.summary(S + "domain.join_generated_z_fn", sum.joins_generated.z_fn);
    out.summary(S + "domain.join_generated_z_ft", sum.joins_generated.z_ft);
  }
  out.summary(S + "domain.mass_balance_kg",
              d.mass_start_kg + d.added_mass_kg - d.mass_end_kg - d.removed_mass_kg - d.deleted_mass_kg);
}

void register_dem_cut() {
  SchemaRegistry& r = registry();
  register_dem_cut_table(r);
  std::vector<std::string> t = kDemTables;
  t.push_back("cut");
  r.add_scene({"dem_cut",
               "DEM single PDC cutter cutting a bonded-particle rock block under hydrostatic pressure (seed 3.1): "
               "Ft/Fn per unit length, steady-window means with standard errors, SE, DS, chips, cutter-frame fields.",
               t});
  add_scene({"dem_cut", [](const Case& c) {
               const CutSetup cs = cut_setup(c);
               const double steps = cut_steps_estimate(cs);
               check_dem_output(c, cs.dem, "dem_cut", steps / static_cast<double>(cs.params.sample_every) + 1, 14.0,
                                steps);
             },
             [](const Case& c, Output& out, RunContext& ctx) { run_dem_cut(c, out, ctx); }});
}


/// force_map point runner "dem_cut": coupling::dem_point_runner with the case's [cut] as the
/// base cut and its relaxed specimen, loaded or generated on the first point and shared
/// read-only.
coupling::PointRunner make_dem_cut_point_runner(const Case& c, std::string* doc) {
  CutSetup cs = cut_setup(c);
  // The map's rate model is force_map.rate_model, decided like every cut's (refused when it
  // cannot run as named) and recorded as it ran.
  const CutRateChoice rate = dem_cut_rate_choice(c, cs.dem, c.table("force_map").str("rate_model"), "force_map.rate_model");
  if (rate.elastoplastic) cs.params.sim.contact.elastoplastic.enabled = true;
  cs.params.rate = rate.model;
  if (doc)
    *doc = "DEM single cutter (dem_cut): constant-DOC cut of " + format_number(cs.params.cut_length_m) +
           " m, variant " + cs.variant + ", back rake " + format_number(cs.params.cutter.back_rake_deg) +
           " deg, pressure " + format_number(cs.params.pressure_Pa) + " Pa; rate model " + rate.describe();
  return coupling::dem_point_runner(cs.params, [c, dem = cs.dem] { return obtain_specimen(c, dem).specimen; });
}

}  // namespace drillsim::app
