// Scene cosim: inline co-simulation of live cutters (DEM conveyor domains, or the analytic
// stand-in) and the drill string (coupling/cosim.hpp, docs/COUPLING.md §10).
#include "checkpoint_file.hpp"
#include "coupling_case.hpp"
#include "coupling_mpi.hpp"
#include "cosim_mpi.hpp"
#include "dem_cut_setup.hpp"
#include "dem_specimen.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/coupling/cosim.hpp"
#include "drillsim/coupling/sweep.hpp"
#include "drillsim/dem/state_io.hpp"
#include "drillsim/util/text.hpp"
#include "string_case.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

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
                real("perturbation_rad_s", "rad/s", 0.0, -1e3, 1e3, "bit speed kick at t = 0 (as time.perturbation_rad_s)"),
                integer("checkpoint_every_intervals", 0, 0, 1000000000,
                        "write OUT/cosim.checkpoint every N coupling intervals (0: by wall time only); also at the end "
                        "and on Ctrl-C / SIGTERM"),
                real("checkpoint_wall_s", "s", 300.0, 0, 1e6,
                     "write OUT/cosim.checkpoint when this much wall time has passed since the last one (0: off)"),
                choice("restart", "resume", {"resume", "fresh"},
                       "resume: continue from OUT/cosim.checkpoint of an earlier run of this case (a longer duration_s "
                       "extends it); fresh: discard it")}});
}

constexpr const char* kCheckpointKind = "cosim";

using util::hex_float;

/// Exact text of everything that decides the co-simulation's numbers: the scene's tables (the
/// rock file's values read in; doubles exact), the files it reads (map, bit design, specimen),
/// by content. Left out: how long it runs and how it checkpoints (cosim.duration_s,
/// checkpoint_*, restart), where specimens are cached, and what does not change the numbers
/// (dem.threads, DEM snapshots).
std::string cosim_fingerprint(const Case& c) {
  std::string s = "cosim checkpoint fingerprint v1\n";
  auto add = [&](const std::string& name, const CaseTable& t) {
    for (const auto& [k, v] : t.values_) {
      if (name == "cosim" && (k == "duration_s" || k == "checkpoint_every_intervals" || k == "checkpoint_wall_s" || k == "restart"))
        continue;
      if ((name == "rock" && k == "file") || (name == "specimen" && k == "cache_dir") ||
          (name == "dem" && (k == "threads" || k.rfind("snapshot_", 0) == 0)))
        continue;
      std::string val = format_value(v);
      if (const double* d = std::get_if<double>(&v)) val = hex_float(*d);
      s += name + "." + k + "=" + val + "\n";
    }
  };
  for (const std::string& tab : kCosimTables) {
    if (const auto a = c.arrays_.find(tab); a != c.arrays_.end()) {
      for (std::size_t i = 0; i < a->second.size(); ++i) add(tab + "[" + std::to_string(i) + "]", a->second[i]);
    } else if (tab == "rock") {
      add(tab, rock_table(c));
    } else if (c.tables_.count(tab)) {
      add(tab, c.tables_.at(tab));
    }
  }
  const std::string self = std::filesystem::weakly_canonical(c.file()).string();
  for (const std::string& f : c.inputs()) {
    if (f == self) continue;
    std::ifstream in(f, std::ios::binary);
    std::ostringstream os;
    os << in.rdbuf();
    s += "input " + std::filesystem::path(f).filename().string() + " " + coupling::hex64(coupling::fnv1a64(os.str())) + "\n";
  }
  return coupling::hex64(coupling::fnv1a64(s));
}

std::string checkpoint_path(const Case& c) { return c.output_path("cosim.checkpoint"); }

std::string checkpoint_hint(const Case& c) {
  (void)c;
  return "set cosim.restart = \"fresh\" to discard it (--set cosim.restart=fresh), or run into another --out";
}

/// The checkpoint this run continues from (restart = "resume" and one exists), verified.
std::optional<CheckpointFile> existing_checkpoint(const Case& c) {
  if (c.table("cosim").str("restart") != "resume" || c.out_dir().empty()) return std::nullopt;
  return read_checkpoint(checkpoint_path(c), kCheckpointKind, cosim_fingerprint(c), checkpoint_hint(c));
}

/// The payload: the master's state, then each cutter's (dem/state_io.hpp blobs).
std::string encode(const cp::CoSimulation::Checkpoint& k) {
  std::ostringstream os;
  dem::StateWriter w(os);
  w.tag("cosim checkpoint");
  w.put(k.master);
  w.put(k.cutters);
  return os.str();
}
cp::CoSimulation::Checkpoint decode(const std::string& payload) {
  std::istringstream is(payload);
  dem::StateReader r(is);
  cp::CoSimulation::Checkpoint k;
  r.tag("cosim checkpoint");
  r.get(k.master);
  r.get(k.cutters);
  return k;
}

/// Intervals a checkpoint holds (its master's count), for the checks before any work.
long checkpoint_intervals(const CheckpointFile& f) {
  long n = -1;
  std::sscanf(f.progress.c_str(), "%ld", &n);
  return n;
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

/// Intervals of the run: duration over the interval as the CoSimulation counts them (h rounded to
/// whole DEM steps later; the checkpoint check uses the requested h, which the rounding moves by
/// less than one step).
void validate_checkpoint(const Case& c) {
  const std::optional<CheckpointFile> f = existing_checkpoint(c);
  if (!f) return;
  const CaseTable& t = c.table("cosim");
  const long n = checkpoint_intervals(*f);
  const double h = t.real("coupling_interval_s");
  const long total = std::max<long>(1, std::lround(t.real("duration_s") / h));
  if (n < 0) throw InputError(checkpoint_path(c) + ": is damaged (progress '" + f->progress + "'): " + checkpoint_hint(c));
  if (n > total)
    t.fail("duration_s", ">= " + format_number(static_cast<double>(n) * h) + " [s]",
           "the checkpoint " + checkpoint_path(c) + " holds " + f->progress + "; a resumed run can only go on, or set "
           "cosim.restart = \"fresh\"");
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
    validate_checkpoint(c);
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
  validate_checkpoint(c);
}

/// The DEM cutter of group g: the case's cut with the group's speed, depth (or force) and wear;
/// its own tile seed so that K cutters do not meet the same fresh rock.
dem::CuttingParams dem_cutter_params(const CutSetup& cs, const cp::LiveGroup& g, std::size_t k, const cp::CutterCommand& cmd) {
  dem::CuttingParams p = cs.params;
  p.sim.threads = 1;  // cutters run one per thread
  p.speed = dem::CuttingSpeed::direct(std::max(cmd.speed_m_s, 1e-6));
  p.control = cmd.force_control ? dem::AxialControl::ConstantForce : dem::AxialControl::ConstantDepth;
  p.depth_of_cut_m = cmd.force_control ? g.share * cmd.depth_end_m : cmd.depth_end_m;
  p.target_force_N_m = cmd.target_fn_N_m;
  p.cut_length_m = 1e3;  // the coupled run decides how far it cuts
  p.fields.enabled = false;
  if (g.wear_m > 0) p.cutter = p.cutter.worn(g.wear_m);
  p.conveyor.tile.seed = p.conveyor.tile.seed + 7919u * static_cast<std::uint64_t>(k);
  return p;
}

/// What the coupled run starts from: the map law's live groups (with a warning for a group
/// standing for cutters of different wear), the start state, its depth per revolution and bit
/// speed, the regularisation and the groups' total WOB weight.
struct CosimStart {
  std::vector<cp::LiveGroup> groups;
  Eigen::VectorXd y0;
  double d0 = 0, w0 = 0, eps = 0, wob_weight = 0;
  bool dem_cutters = false;
};

CosimStart cosim_start(const Case& c, const ds::DrillStringSystem& sys, const cp::MapBitLaw& law, SceneWarnings& warn) {
  CosimStart s;
  s.groups = cp::live_groups(law, live_count(c, law));
  s.y0 = start_state(c, sys);
  s.dem_cutters = c.table("cosim").str("cutter") == "dem";
  s.d0 = start_doc(sys, s.y0);
  s.w0 = sys.node_omega(s.y0.data(), sys.nodes() - 1);
  s.eps = law.options().regularisation_rad_s;
  for (const auto& g : s.groups) s.wob_weight += g.wob_weight_m;
  for (const auto& g : s.groups)
    if (g.mixed_wear)
      warn.add("live cutter at r = " + format_number(g.radius_m) + " m stands for cutters of different wear flats; it cuts with their "
               "torque-weighted mean " + format_number(g.wear_m) + " m");
  return s;
}

InputError restore_error(const Case& c, const std::string& ck_path, const std::exception& e) {
  return InputError(ck_path + ": does not fit this case (" + std::string(e.what()) + "): " + checkpoint_hint(c));
}

/// A checkpoint to continue from: rank 0 decides (verified again: OUT may have changed since
/// the validation) and shares it with the other ranks: 'F' fresh, 'R' + payload, 'A' rank 0
/// stopped.
std::optional<cp::CoSimulation::Checkpoint> agreed_checkpoint(const Case& c, const std::string& ck_path, std::size_t groups,
                                                              const mpi::World& world) {
  std::optional<cp::CoSimulation::Checkpoint> resume;
  std::string shared = "F";
  if (world.rank != 0) {
    mpi::bcast(shared);
    if (shared[0] == 'A') throw RunError("cosim: rank 0 stopped before the set-up");
    if (shared[0] == 'R') resume = decode(shared.substr(1));
    return resume;
  }
  try {
    if (const std::optional<CheckpointFile> f = existing_checkpoint(c)) {
      try {
        resume = decode(f->payload);
      } catch (const dem::StateError& e) {
        throw InputError(ck_path + ": does not read back (" + e.what() + "): " + checkpoint_hint(c));
      }
      if (resume->cutters.size() != groups)
        throw InputError(ck_path + ": holds " + std::to_string(resume->cutters.size()) + " live cutters, the case " +
                         std::to_string(groups) + ": " + checkpoint_hint(c));
      if (world.size > 1) shared = "R" + f->payload;
    } else if (c.table("cosim").str("restart") == "fresh") {
      std::error_code ec;
      std::filesystem::remove(ck_path, ec);  // an older checkpoint must not outlive this run's start
    }
  } catch (...) {
    shared = "A";
    mpi::bcast(shared);
    throw;
  }
  mpi::bcast(shared);
  return resume;
}

/// This rank's cutters at the start kinematics, or as the checkpoint left them (the other
/// ranks' slots stay as they are). A failure on rank 0 throws; on another rank it is returned,
/// to be reported to rank 0.
std::string make_local_cutters(const Case& c, const ds::DrillStringSystem& sys, const CosimStart& st,
                               const std::optional<cp::CoSimulation::Checkpoint>& resume, const std::string& ck_path,
                               const mpi::World& world, std::vector<std::unique_ptr<cp::LiveCutter>>& cutters) {
  auto mine = [&](std::size_t k) { return cosim_rank_of(k, world.size) == world.rank; };
  const auto& groups = st.groups;
  try {
    if (st.dem_cutters) {
      CutSetup cs = dem_cut_setup(c);
      std::optional<ObtainedSpecimen> spec;
      for (std::size_t k = 0; k < groups.size(); ++k) {
        if (!mine(k)) continue;
        cp::CutterCommand cmd;
        cmd.speed_m_s = groups[k].radius_m * std::sqrt(st.w0 * st.w0 + st.eps * st.eps);
        cmd.force_control = !sys.has_axial();
        cmd.depth_end_m = cmd.force_control ? st.d0 : groups[k].share * st.d0;
        cmd.target_fn_N_m = cmd.force_control ? sys.params().axial.wob_N / st.wob_weight : 0.0;
        const dem::CuttingParams p = dem_cutter_params(cs, groups[k], k, cmd);
        if (!resume) {
          if (!spec) spec = obtain_specimen(c, cs.dem);
          cutters[k] = std::make_unique<cp::DemCutter>(dem_cut_make_run(c, spec->specimen, p));
          continue;
        }
        std::istringstream is(resume->cutters[k]);
        try {
          cutters[k] = cp::DemCutter::restore(p, is);
        } catch (const dem::StateError& e) {
          throw restore_error(c, ck_path, e);
        }
      }
    } else {
      auto model = std::make_shared<cp::SyntheticRateLaw>(analytic_runner_params(c));
      for (std::size_t k = 0; k < groups.size(); ++k) {
        if (!mine(k)) continue;
        const cp::LiveGroup& g = groups[k];
        cutters[k] = std::make_unique<cp::AnalyticCutter>(model, g.wear_m, g.share * st.d0);
        if (!resume) continue;
        std::istringstream is(resume->cutters[k]);
        try {
          cutters[k]->load_state(is);
        } catch (const dem::StateError& e) {
          throw restore_error(c, ck_path, e);
        }
      }
    }
  } catch (const std::exception& e) {
    if (world.rank == 0) throw;
    return e.what();
  }
  return "";
}

/// A rank other than 0 runs its cutters for rank 0 until rank 0 releases them; it writes nothing.
void serve_rank(Output& out, const std::vector<cp::LiveGroup>& groups, std::vector<std::unique_ptr<cp::LiveCutter>>& cutters,
                const mpi::World& world, const std::string& setup_error) {
  std::vector<std::pair<std::size_t, std::unique_ptr<cp::LiveCutter>>> own;
  for (std::size_t k = 0; k < groups.size(); ++k)
    if (cosim_rank_of(k, world.size) == world.rank) own.emplace_back(k, std::move(cutters[k]));
  const std::string failed = serve_cutters(own, setup_error);
  out.summary("cosim.rank_cutters", static_cast<long>(own.size()));
  if (!setup_error.empty()) throw RunError("cosim: " + setup_error);
  if (!failed.empty()) throw RunError("cosim: a live cutter of this rank failed: " + failed);
}

/// The co-simulation's options; the coupling interval a whole number of the cutters' DEM steps.
cp::CosimOptions cosim_options(const Case& c, const ds::DrillStringSystem& sys,
                               const std::vector<std::unique_ptr<cp::LiveCutter>>& cutters, double eps, int threads,
                               SceneWarnings& warn) {
  const CaseTable& t = c.table("cosim");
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
  o.threads = std::max(1, threads);
  o.integrator = integrator_options(c, sys);
  return o;
}

/// Checkpoints of the run (not after a failure: the last good one stays); a write that fails
/// is warned about once and the run goes on.
struct Checkpointer {
  std::string path, fingerprint;
  long written = 0;
  double bytes = 0, wall_s = 0;
  Clock::time_point last = Clock::now();
  std::string error;

  void write(const cp::CoSimulation& cs, SceneWarnings& warn) {
    const auto t0 = Clock::now();
    CheckpointFile f;
    f.kind = kCheckpointKind;
    f.fingerprint = fingerprint;
    char prog[160];
    std::snprintf(prog, sizeof prog, "%ld of %ld intervals, t = %.9g s", cs.intervals_done(), cs.intervals_total(), cs.time_s());
    f.progress = prog;
    f.payload = encode(cs.checkpoint());
    const std::string err = write_checkpoint(path, f);
    if (!err.empty()) {
      if (error.empty()) warn.add("checkpoint not written (the run goes on; an earlier checkpoint is kept): " + err);
      error = err;
    } else {
      ++written;
      bytes = static_cast<double>(f.payload.size());
    }
    last = Clock::now();
    wall_s += std::chrono::duration<double>(last - t0).count();
  }
};

/// The intervals to the end (or Ctrl-C, or a failure), each appended to /cosim/series with the
/// cumulative work; checkpoints every N intervals and after checkpoint_wall_s of wall time.
void run_intervals(const Case& c, cp::CoSimulation& cs, SeriesWriter& ser, Checkpointer& ck, SceneWarnings& warn,
                   RunContext& ctx, std::string& failure) {
  const CaseTable& t = c.table("cosim");
  const long ck_every = t.integer("checkpoint_every_intervals");
  const double ck_wall = t.real("checkpoint_wall_s");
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
        if (!ctx.update(cs.time_s())) break;  // the run context marks the run interrupted
        if ((ck_every > 0 && cs.intervals_done() % ck_every == 0) ||
            (ck_wall > 0 && std::chrono::duration<double>(Clock::now() - ck.last).count() >= ck_wall))
          ck.write(cs, warn);
      }
    } catch (const cp::CutterFailure& e) {
      failure = e.what();
    } catch (const ds::IntegrationError& e) {
      failure = std::string("string integrator gave up: ") + e.what();
    }
  }
  append_new();
  ser.flush();
}

/// Per live cutter and interval: speed, forces, their in-interval spread and depth; the
/// groups; returns the first cutter's DEM steps (0 for analytic cutters).
long write_cosim_cutters(Output& out, const cp::CoSimulation& cs, const std::vector<cp::LiveGroup>& groups, bool dem_cutters) {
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
  return dem_steps;
}

/// Where the run's wall time went, and where it started (a resumed run did the intervals
/// before its checkpoint earlier).
struct CosimCost {
  double setup_wall_s = 0, warmup_wall_s = 0, run_wall_s = 0, resumed_t_s = 0;
  long resumed_at = 0;
};

void summarize_cosim(const Case& c, Output& out, const cp::CoSimulation& cs, const cp::CosimOptions& o, long dem_steps,
                     std::size_t live, const CosimCost& cost, const Checkpointer& ck, int ranks) {
  const double sim_s = cs.time_s();
  const double erel = cs.energy_balance_rel_error();
  out.write_scalar("/cosim/coupling_interval_s", o.interval_s, "s", "coupling interval (whole DEM steps)");
  out.write_scalar("/cosim/coupling_interval_requested_s", c.table("cosim").real("coupling_interval_s"), "s",
                   "cosim.coupling_interval_s as given");
  out.write_string("/cosim/scheme", cp::to_string(o.scheme), "hold (order 1) or extrapolate (order 2)");
  out.write_scalar("/cosim/energy/work_string_J", cs.work_string_J(), "J", "work of the applied TOB and WOB on the bit");
  out.write_scalar("/cosim/energy/work_cutters_J", cs.work_cutters_J(), "J", "work of the cutter forces in their domains, scaled");
  out.write_scalar("/cosim/energy/balance_rel_error", erel, "-", "|work_cutters - work_string| / |work_string|");
  out.summary("cosim.intervals", static_cast<long>(cs.records().size()));
  out.summary("cosim.cutters", static_cast<long>(live));
  out.summary("cosim.coupling_interval_s", o.interval_s);
  out.summary("cosim.dem_steps", dem_steps);
  out.summary("cosim.energy_balance_rel_error", erel);
  out.summary("cosim.simulated_s", sim_s);
  out.summary("cosim.wall_s_per_simulated_ms",
              sim_s > cost.resumed_t_s ? cost.run_wall_s / ((sim_s - cost.resumed_t_s) * 1e3) : kNaN);
  out.summary("cosim.scheme", cp::to_string(o.scheme));
  out.summary("cosim.cutter", c.table("cosim").str("cutter"));
  out.summary("cosim.setup_wall_s", cost.setup_wall_s);
  out.summary("cosim.warmup_wall_s", cost.warmup_wall_s);
  out.summary("cosim.work_string_J", cs.work_string_J());
  out.summary("cosim.work_cutters_J", cs.work_cutters_J());
  out.summary("cosim.reversed_intervals", cs.reversed_intervals());
  out.summary("cosim.string_steps", cs.integrator_steps());
  out.summary("cosim.resumed_from_intervals", cost.resumed_at);
  out.summary("cosim.ranks", static_cast<long>(ranks));
  out.summary("cosim.checkpoints_written", ck.written);
  out.summary("cosim.checkpoint_bytes", ck.bytes);
  out.summary("cosim.checkpoint_wall_s", ck.wall_s);
  out.write_string("/cosim/checkpoint/file", ck.path, "the checkpoint this run wrote (docs/COUPLING.md section 10)");
  out.write_scalar("/cosim/checkpoint/resumed_from_intervals", static_cast<double>(cost.resumed_at), "-",
                   "intervals the run took from an earlier run's checkpoint (0: a fresh run)");
  out.write_string("/cosim/checkpoint/fingerprint", ck.fingerprint,
                   "what decides the numbers (tables and inputs, docs/COUPLING.md section 10)");
  if (!cs.records().empty()) {
    out.summary("cosim.tob_mean_N_m", [&] {
      double s = 0;
      long m = 0;
      for (const auto& r : cs.records())
        if (std::isfinite(r.tob_cutters_N_m)) { s += r.tob_cutters_N_m; ++m; }
      return m ? s / static_cast<double>(m) : kNaN;
    }());
  }
}

void run_cosim(const Case& c, Output& out, RunContext& ctx) {
  const auto t_all = Clock::now();
  const ds::DrillStringSystem sys = make_system(c);
  const cp::MapBitLaw& law = map_law_of(c, sys);
  SceneWarnings warn("cosim");
  const CosimStart st = cosim_start(c, sys, law, warn);
  // MPI: live cutter k runs on rank k mod ranks, rank 0 integrates the string and writes
  // everything (cosim_mpi.hpp).
  const mpi::World world = mpi::world();
  Checkpointer ck;
  ck.path = checkpoint_path(c);
  ck.fingerprint = cosim_fingerprint(c);
  std::optional<cp::CoSimulation::Checkpoint> resume = agreed_checkpoint(c, ck.path, st.groups.size(), world);
  // Set-up: rank 0 makes the stand-ins of the other ranks' cutters first, so that any failure
  // releases them all.
  std::vector<std::unique_ptr<cp::LiveCutter>> cutters(st.groups.size());
  if (world.rank == 0)
    for (std::size_t k = 0; k < st.groups.size(); ++k)
      if (cosim_rank_of(k, world.size) != 0) cutters[k] = remote_cutter(cosim_rank_of(k, world.size), k);
  ctx.begin(resume ? "cosim: restoring the checkpoint" : "cosim: set-up", 0.0, "");
  const std::string setup_error = make_local_cutters(c, sys, st, resume, ck.path, world, cutters);
  if (world.rank > 0) {
    ctx.end();
    resume.reset();
    return serve_rank(out, st.groups, cutters, world, setup_error);
  }
  for (auto& x : cutters)
    if (x->remote()) await_remote_setup(*x);
  ctx.end();
  CosimCost cost;
  cost.setup_wall_s = std::chrono::duration<double>(Clock::now() - t_all).count();
  const cp::CosimOptions o = cosim_options(c, sys, cutters, st.eps, ctx.threads(), warn);
  cp::CoSimulation cs(sys, st.groups, std::move(cutters), o, st.y0);
  const std::vector<std::string> cols{"t_s", "omega_top_rad_s", "omega_bit_rad_s", "omega_bit_mean_rad_s", "tob_applied_N_m",
                                      "wob_applied_N", "tob_cutters_N_m", "wob_cutters_N", "doc_m", "top_torque_N_m",
                                      "v_bit_m_s", "work_string_J", "work_cutters_J"};
  const std::vector<std::string> units{"s", "rad/s", "rad/s", "rad/s", "N m", "N", "N m", "N", "m", "N m", "m/s", "J", "J"};
  SeriesWriter ser = out.series("/cosim/series", cols, units,
                                "per coupling interval (values at its end; applied loads and cutter loads are interval means; "
                                "work cumulative)");
  std::string failure;
  const auto t_warm = Clock::now();
  if (resume) {
    try {
      cs.resume(resume->master);
    } catch (const dem::StateError& e) {
      throw restore_error(c, ck.path, e);
    } catch (const std::invalid_argument& e) {
      throw restore_error(c, ck.path, e);
    }
    cost.resumed_at = cs.intervals_done();
    cost.resumed_t_s = cs.time_s();
    resume.reset();  // the cutters hold their states now
  } else {
    ctx.begin("cosim: warm-up", 0.0, "");
    try {
      cs.start(st.dem_cutters ? c.table("cosim").real("warmup_m") : 0.0);
    } catch (const cp::CutterFailure& e) {
      failure = e.what();
    }
    ctx.end();
  }
  ck.last = Clock::now();
  cost.warmup_wall_s = std::chrono::duration<double>(Clock::now() - t_warm).count();
  const auto t_run = Clock::now();
  ctx.begin("cosim", o.duration_s, "s simulated");
  run_intervals(c, cs, ser, ck, warn, ctx, failure);
  ctx.end();
  cost.run_wall_s = std::chrono::duration<double>(Clock::now() - t_run).count();
  if (failure.empty()) ck.write(cs, warn);  // complete or interrupted: the state after the last interval
  const long dem_steps = write_cosim_cutters(out, cs, st.groups, st.dem_cutters);
  summarize_cosim(c, out, cs, o, dem_steps, st.groups.size(), cost, ck, world.size);
  if (cs.reversed_intervals() > 0)
    warn.add(std::to_string(cs.reversed_intervals()) + " intervals with the bit turning backwards: the live cutters cut forward at r|Omega| "
             "and the torque took the sign of Omega (the map law's convention)");
  warn.write(out);
  if (!failure.empty())
    throw RunError("cosim: " + failure + " (the string history up to t = " + format_number(cs.time_s()) + " s is kept)");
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
