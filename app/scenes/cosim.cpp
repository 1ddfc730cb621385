// Scene cosim: inline co-simulation of live cutters (DEM conveyor domains, or the analytic
// stand-in) and the drill string (coupling/cosim.hpp, docs/COUPLING.md §10).
#include "coupling_case.hpp"
#include "dem_cut_setup.hpp"
#include "dem_specimen.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/coupling/cosim.hpp"
#include "string_case.hpp"

#include <chrono>
#include <cmath>
#include <limits>

namespace drillsim::app {

namespace {
namespace cp = drillsim::coupling;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const std::vector<std::string> kCosimTables{"string", "string.section", "top_drive", "axial", "bit", "bit_rock",
                                            "depth_of_cut", "damping", "solver", "stability", "cosim", "rock", "specimen", "dem",
                                            "cut", "force_map.analytic"};

void register_cosim_table(SchemaRegistry& r) {
  r.add_table({"cosim",
               "Inline co-simulation: K live cutters driven by the string's bit motion, their forces driving the string "
               "(docs/COUPLING.md section 10).",
               false, 0, 1,
               {choice("cutter", "dem", {"dem", "analytic"},
                       "live cutters: DEM conveyor domains ([rock], [specimen], [dem], [cut]) or the analytic stand-in "
                       "([force_map.analytic], the verification of the scheme)"),
                integer("live_cutters", 1, 0, 1000,
                        "K: live cutters, each standing for a set of the bit design's cutter groups (0 = one per group)"),
                real("coupling_interval_s", "s", 1e-4, 0, 1,
                     "coupling interval h; rounded to a whole number of DEM steps (the run says so)", true),
                choice("scheme", "hold", {"hold", "extrapolate"},
                       "bit loads over an interval: held from the last interval (order 1) or extrapolated linearly from "
                       "the last two (order 2)"),
                real("duration_s", "s", 3e-3, 0, 100, "simulated time of the coupled run", true),
                real("warmup_m", "m", 1e-3, 0, 1,
                     "DEM cutter travel at the start kinematics before coupling (engagement, entry transient)"),
                real("perturbation_rad_s", "rad/s", 0.0, -1e3, 1e3, "bit speed kick at t = 0 (as time.perturbation_rad_s)")}});
}

const cp::MapBitLaw& map_law_of(const Case& c, const ds::DrillStringSystem& sys) {
  const auto* law = dynamic_cast<const cp::MapBitLaw*>(&sys.law());
  if (!law)
    c.table("bit_rock").fail("law", "\"map\" for scene cosim",
                             "the live cutters stand for the cutters of bit_rock.bit_file; the map gives the start state");
  return *law;
}

int live_count(const Case& c, const cp::MapBitLaw& law) {
  const CaseTable& t = c.table("cosim");
  const long n = static_cast<long>(law.groups().size());
  const long K = t.integer("live_cutters") == 0 ? n : t.integer("live_cutters");
  if (K > n)
    t.fail("live_cutters", "<= " + std::to_string(n) + " (the cutter groups of bit '" + law.bit().name +
                               "': cutters of equal radius, depth share and wear), or 0 for all");
  return static_cast<int>(K);
}

/// Depth of cut per revolution at the start: from the string's state (axial DOFs) or the bit
/// law's at the operating WOB (constant WOB, where the cutters are force-controlled).
double start_doc(const ds::DrillStringSystem& sys, const Eigen::VectorXd& y0) {
  return sys.has_axial() ? sys.doc(y0.data()) : sys.operating_point().doc_m;
}

Eigen::VectorXd start_state(const Case& c, const ds::DrillStringSystem& sys) {
  Eigen::VectorXd y0 = sys.steady_state();
  y0[sys.theta_index(sys.nodes() - 1) + 1] += c.table("cosim").real("perturbation_rad_s");
  return y0;
}

void validate_cosim(const Case& c) {
  check_string_resources(c, "cosim");
  const ds::DrillStringSystem sys = make_system(c);
  const cp::MapBitLaw& law = map_law_of(c, sys);
  if (sys.options().event_stick)
    c.table("bit_rock").fail("stick", "\"regularised\" for scene cosim", "the inline coupling has no stick events");
  const int K = live_count(c, law);
  (void)integrator_options(c, sys);
  const CaseTable& t = c.table("cosim");
  if (t.real("duration_s") < t.real("coupling_interval_s"))
    t.fail("duration_s", ">= coupling_interval_s = " + format_number(t.real("coupling_interval_s")) + " [s]");
  if (t.str("cutter") == "analytic") {
    try {
      (void)cp::SyntheticRateLaw(analytic_runner_params(c));
    } catch (const std::invalid_argument& e) {
      throw InputError(c.file() + ": [force_map.analytic]: " + e.what());
    }
    return;
  }
  const CutSetup cs = dem_cut_setup(c);
  if (!cs.params.conveyor.enabled)
    c.table("cut").fail("domain", "\"conveyor\" for scene cosim", "the live cutters cut as long as the string runs");
  // The cutters' depths against what the DEM rock resolves (two mean grain diameters).
  const double dres = 4.0 * cs.dem.specimen.radius_m.mean;
  const double d0 = start_doc(sys, start_state(c, sys));
  if (!cs.params.allow_shallow_cut)
    for (const auto& g : cp::live_groups(law, K))
      if (g.share * d0 < dres)
        throw InputError(c.file() + ": cosim: live cutter at r = " + format_number(g.radius_m) + " m of bit '" +
                         law.bit().name + "' cuts " + format_number(g.share * d0) + " m (depth share " +
                         format_number(g.share) + " x " + format_number(d0) +
                         " m per revolution at the start), below what the DEM rock resolves: allowed >= " +
                         format_number(dres) + " m (two mean grain diameters, rock.radius_m); drill deeper (axial), use "
                         "a bit with fewer cutters per track, or set cut.allow_shallow_cut = true");
  const double dt = dem_step_estimate_s(cs.dem);
  const double h = c.table("cosim").real("coupling_interval_s");
  if (h < dt)
    t.fail("coupling_interval_s", ">= one DEM step, " + format_number(dt) + " s", "the coupling interval");
}

/// The DEM cutter of group g: the case's cut with the group's speed, depth (or force) and wear;
/// its own tile seed so that K cutters do not meet the same fresh rock.
std::unique_ptr<cp::LiveCutter> make_dem_cutter(const Case& c, const CutSetup& cs, const dem::Specimen& rock,
                                                const cp::LiveGroup& g, std::size_t k, const cp::CutterCommand& cmd) {
  dem::CuttingParams p = cs.params;
  p.sim.threads = 1;  // cutters run one per thread
  p.speed = dem::CuttingSpeed::direct(std::max(cmd.speed_m_s, 1e-6));
  p.control = cmd.force_control ? dem::AxialControl::ConstantForce : dem::AxialControl::ConstantDepth;
  p.depth_of_cut_m = cmd.force_control ? g.share * cmd.depth_end_m : cmd.depth_end_m;
  p.target_force_N_m = cmd.target_fn_N_m;
  p.cut_length_m = 1e3;  // the coupled run decides how far it cuts
  p.fields.enabled = false;
  if (g.wear_m > 0) {
    dem::CutterGeometry w = dem::CutterGeometry::dull(g.wear_m);
    w.diameter_m = p.cutter.diameter_m;
    w.length_m = p.cutter.length_m;
    w.back_rake_deg = p.cutter.back_rake_deg;
    p.cutter = w;
  }
  p.conveyor.tile.seed = p.conveyor.tile.seed + 7919u * static_cast<std::uint64_t>(k);
  return std::make_unique<cp::DemCutter>(dem_cut_make_run(c, rock, p));
}

void run_cosim(const Case& c, Output& out, RunContext& ctx) {
  const auto t_all = Clock::now();
  const ds::DrillStringSystem sys = make_system(c);
  const cp::MapBitLaw& law = map_law_of(c, sys);
  const CaseTable& t = c.table("cosim");
  const int K = live_count(c, law);
  const std::vector<cp::LiveGroup> groups = cp::live_groups(law, K);
  SceneWarnings warn("cosim");
  const Eigen::VectorXd y0 = start_state(c, sys);
  const bool dem_cutters = t.str("cutter") == "dem";
  const double d0 = start_doc(sys, y0);
  const double w0 = sys.node_omega(y0.data(), sys.nodes() - 1);
  const double eps = law.options().regularisation_rad_s;
  double Wtot = 0;
  for (const auto& g : groups) Wtot += g.wob_weight_m;
  for (const auto& g : groups)
    if (g.mixed_wear)
      warn.add("live cutter at r = " + format_number(g.radius_m) + " m stands for cutters of different wear flats; it cuts with their "
               "torque-weighted mean " + format_number(g.wear_m) + " m");
  // Set-up: the cutters at the start kinematics.
  std::vector<std::unique_ptr<cp::LiveCutter>> cutters;
  ctx.begin("cosim: set-up", 0.0, "");
  if (dem_cutters) {
    CutSetup cs = dem_cut_setup(c);
    const ObtainedSpecimen spec = obtain_specimen(c, cs.dem);
    for (std::size_t k = 0; k < groups.size(); ++k) {
      cp::CutterCommand cmd;
      cmd.speed_m_s = groups[k].radius_m * std::sqrt(w0 * w0 + eps * eps);
      cmd.force_control = !sys.has_axial();
      cmd.depth_end_m = cmd.force_control ? d0 : groups[k].share * d0;
      cmd.target_fn_N_m = cmd.force_control ? sys.params().axial.wob_N / Wtot : 0.0;
      cutters.push_back(make_dem_cutter(c, cs, spec.specimen, groups[k], k, cmd));
    }
  } else {
    auto model = std::make_shared<cp::SyntheticRateLaw>(analytic_runner_params(c));
    for (const auto& g : groups) cutters.push_back(std::make_unique<cp::AnalyticCutter>(model, g.wear_m, g.share * d0));
  }
  ctx.end();
  const double setup_wall = std::chrono::duration<double>(Clock::now() - t_all).count();
  // The coupling interval: a whole number of DEM steps.
  const double h_req = t.real("coupling_interval_s");
  double dt = 0;
  for (const auto& x : cutters) dt = std::max(dt, x->time_step_s());
  const double h = cp::whole_steps(h_req, dt);
  if (std::abs(h - h_req) > 1e-9 * h_req)
    warn.add("cosim.coupling_interval_s = " + format_number(h_req) + " s is not a whole number of DEM steps of " +
             format_number(dt) + " s: rounded to " + format_number(h) + " s (" + format_number(std::round(h / dt)) + " steps)");
  cp::CosimOptions o;
  o.interval_s = h;
  o.duration_s = t.real("duration_s");
  o.scheme = t.str("scheme") == "extrapolate" ? cp::CouplingScheme::Extrapolate : cp::CouplingScheme::Hold;
  o.regularisation_rad_s = eps;
  o.threads = std::max(1, ctx.threads());
  o.integrator = integrator_options(c, sys);
  cp::CoSimulation cs(sys, groups, std::move(cutters), o, y0);

  const std::vector<std::string> cols{"t_s", "omega_top_rad_s", "omega_bit_rad_s", "omega_bit_mean_rad_s", "tob_applied_N_m",
                                      "wob_applied_N", "tob_cutters_N_m", "wob_cutters_N", "doc_m", "top_torque_N_m",
                                      "v_bit_m_s", "work_string_J", "work_cutters_J"};
  const std::vector<std::string> units{"s", "rad/s", "rad/s", "rad/s", "N m", "N", "N m", "N", "m", "N m", "m/s", "J", "J"};
  SeriesWriter ser = out.series("/cosim/series", cols, units,
                                "per coupling interval (values at its end; applied loads and cutter loads are interval means; "
                                "work cumulative)");
  std::string failure;
  bool interrupted = false;
  const auto t_warm = Clock::now();
  ctx.begin("cosim: warm-up", 0.0, "");
  try {
    cs.start(dem_cutters ? t.real("warmup_m") : 0.0);
  } catch (const cp::CutterFailure& e) {
    failure = e.what();
  }
  ctx.end();
  const double warm_wall = std::chrono::duration<double>(Clock::now() - t_warm).count();
  const auto t_run = Clock::now();
  ctx.begin("cosim", o.duration_s, "s simulated");
  double ws = 0, wc = 0;
  std::size_t written = 0;
  auto append_new = [&] {
    for (; written < cs.records().size(); ++written) {
      const cp::IntervalRecord& r = cs.records()[written];
      if (std::isfinite(r.tob_cutters_N_m)) {
        ws += r.work_string_torque_J + r.work_string_axial_J;
        wc += r.work_cutters_torque_J + r.work_cutters_axial_J;
      }
      ser.append({r.t_end_s, r.omega_top_rad_s, r.omega_bit_rad_s, r.omega_bit_mean_rad_s, r.tob_applied_N_m, r.wob_applied_N,
                  r.tob_cutters_N_m, r.wob_cutters_N, r.doc_m, r.top_torque_N_m, r.v_bit_m_s, ws, wc});
    }
  };
  if (failure.empty()) {
    try {
      while (!cs.done()) {
        cs.step();
        append_new();
        if (written % 50 == 0) ser.flush();
        if (!ctx.update(cs.time_s())) {
          interrupted = true;
          break;
        }
      }
    } catch (const cp::CutterFailure& e) {
      failure = e.what();
    } catch (const ds::IntegrationError& e) {
      failure = std::string("string integrator gave up: ") + e.what();
    }
  }
  append_new();
  ser.flush();
  ctx.end();
  const double run_wall = std::chrono::duration<double>(Clock::now() - t_run).count();

  // Per cutter, per interval.
  const std::size_t n = cs.records().size();
  const std::size_t nk = groups.size();
  Eigen::MatrixXd sp(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(nk));
  Eigen::MatrixXd ft = sp, fn = sp, fts = sp, fns = sp, dep = sp;
  sp.setConstant(kNaN);
  ft = fn = fts = fns = dep = sp;
  long dem_steps = 0;
  for (std::size_t k = 0; k < nk; ++k) {
    const auto& R = cs.responses()[k];
    long steps = 0;
    for (std::size_t i = 0; i < R.size() && i < n; ++i) {
      const auto a = static_cast<Eigen::Index>(i), b = static_cast<Eigen::Index>(k);
      sp(a, b) = cs.speeds()[k][i];
      ft(a, b) = R[i].ft_N_m;
      fn(a, b) = R[i].fn_N_m;
      fts(a, b) = R[i].ft_sd_N_m;
      fns(a, b) = R[i].fn_sd_N_m;
      dep(a, b) = R[i].mean_depth_m;
      steps += static_cast<long>(R[i].steps);
    }
    if (k == 0) dem_steps = dem_cutters ? steps : 0;
  }
  const std::string G = "/cosim/cutters/";
  out.write(G + "speed_m_s", sp, "m/s", "tangential speed of each live cutter per interval (intervals x cutters)");
  out.write(G + "ft_N_m", ft, "N/m", "interval-mean tangential force per unit length (intervals x cutters)");
  out.write(G + "fn_N_m", fn, "N/m", "interval-mean normal force per unit length (intervals x cutters)");
  out.write(G + "ft_sd_N_m", fts, "N/m", "in-interval standard deviation of the per-step tangential force");
  out.write(G + "fn_sd_N_m", fns, "N/m", "in-interval standard deviation of the per-step normal force");
  out.write(G + "mean_depth_m", dep, "m", "interval-mean depth of cut of each live cutter");
  std::vector<double> gr, gs, gt, gw, gl;
  for (const auto& g : groups) {
    gr.push_back(g.radius_m);
    gs.push_back(g.share);
    gt.push_back(g.torque_weight_m2);
    gw.push_back(g.wob_weight_m);
    gl.push_back(g.wear_m);
  }
  out.write(G + "radius_m", gr, "m", "representative radius of each live cutter (torque-weighted mean of its set)");
  out.write(G + "doc_share", gs, "-", "depth share s of each live cutter (its depth = s x depth per revolution)");
  out.write(G + "torque_weight_m2", gt, "m^2", "sum r w over the cutters it stands for: TOB = sgn(Omega) sum R_k Ft_k");
  out.write(G + "wob_weight_m", gw, "m", "sum w over the cutters it stands for: WOB = sum W_k Fn_k");
  out.write(G + "wear_flat_m", gl, "m", "wear flat the live cutter cuts with");
  std::vector<std::string> desc;
  for (const auto& x : cs.cutters()) desc.push_back(x->describe());
  out.write_strings(G + "describe", desc, "what each live cutter is");

  const double sim_s = cs.time_s();
  const double erel = cs.energy_balance_rel_error();
  out.write_scalar("/cosim/coupling_interval_s", h, "s", "coupling interval (whole DEM steps)");
  out.write_scalar("/cosim/coupling_interval_requested_s", h_req, "s", "cosim.coupling_interval_s as given");
  out.write_string("/cosim/scheme", cp::to_string(o.scheme), "hold (order 1) or extrapolate (order 2)");
  out.write_scalar("/cosim/energy/work_string_J", cs.work_string_J(), "J", "work of the applied TOB and WOB on the bit");
  out.write_scalar("/cosim/energy/work_cutters_J", cs.work_cutters_J(), "J", "work of the cutter forces in their domains, scaled");
  out.write_scalar("/cosim/energy/balance_rel_error", erel, "-", "|work_cutters - work_string| / |work_string|");
  out.summary("cosim.intervals", static_cast<long>(n));
  out.summary("cosim.cutters", static_cast<long>(nk));
  out.summary("cosim.coupling_interval_s", h);
  out.summary("cosim.dem_steps", dem_steps);
  out.summary("cosim.energy_balance_rel_error", erel);
  out.summary("cosim.simulated_s", sim_s);
  out.summary("cosim.wall_s_per_simulated_ms", sim_s > 0 ? run_wall / (sim_s * 1e3) : kNaN);
  out.summary("cosim.scheme", cp::to_string(o.scheme));
  out.summary("cosim.cutter", t.str("cutter"));
  out.summary("cosim.setup_wall_s", setup_wall);
  out.summary("cosim.warmup_wall_s", warm_wall);
  out.summary("cosim.work_string_J", cs.work_string_J());
  out.summary("cosim.work_cutters_J", cs.work_cutters_J());
  out.summary("cosim.reversed_intervals", cs.reversed_intervals());
  out.summary("cosim.string_steps", cs.integrator_steps());
  if (!cs.records().empty()) {
    out.summary("cosim.tob_mean_N_m", [&] {
      double s = 0;
      long m = 0;
      for (const auto& r : cs.records())
        if (std::isfinite(r.tob_cutters_N_m)) { s += r.tob_cutters_N_m; ++m; }
      return m ? s / static_cast<double>(m) : kNaN;
    }());
  }
  if (cs.reversed_intervals() > 0)
    warn.add(std::to_string(cs.reversed_intervals()) + " intervals with the bit turning backwards: the live cutters cut forward at r|Omega| "
             "and the torque took the sign of Omega (the map law's convention)");
  warn.write(out);
  (void)interrupted;  // the run context marks the run interrupted; everything computed is written
  if (!failure.empty()) throw RunError("cosim: " + failure + " (the string history up to t = " + format_number(sim_s) + " s is kept)");
}

}  // namespace

void register_cosim() {
  SchemaRegistry& r = registry();
  register_cosim_table(r);
  r.add_scene({"cosim",
               "Inline co-simulation: the drill string with K live cutters (DEM conveyor domains or the analytic stand-in) "
               "exchanging bit motion and forces every coupling interval.",
               kCosimTables});
  add_scene({"cosim", validate_cosim, run_cosim});
}

}  // namespace drillsim::app
