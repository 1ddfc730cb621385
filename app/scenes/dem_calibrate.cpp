// Scene dem_calibrate: fit DEM micro-parameters to a rock's measured properties
// (docs/DEM_CALIBRATION.md, "Calibration").
//
// An evaluation of a parameter point runs `specimens` seeds of the lab rigs the targets need
// (dem::compression_test at σ3 = 0 for UCS, E, ν; dem::brazilian_test for σ_t;
// dem::compression_test at each confining pressure σ3 > 0 for the triaxial peaks σ1 and, with
// the UCS, the Mohr–Coulomb cohesion and friction angle), each on a specimen generated with that
// point's micro-parameters, concurrently on the worker pool (one simulation per worker).
// Achieved value = mean over the seeds, SE = sd/√n; c and φ are fitted per seed over its own
// specimens (dem::fit_mohr_coulomb), then averaged the same way. Misfit
// J = Σ ((achieved − target)/tolerance)². The search: a seeded Latin-hypercube design of
// `doe_points` points plus the start point (all concurrent), then NLopt's derivative-free
// bounded optimiser (BOBYQA, Powell 2009; or COBYLA, Powell 1994) from the best of them, in
// coordinates scaled to [0, 1] over the bounds. It stops when every target lies within its
// tolerance, at max_evaluations, or at NLopt's xtol; not within tolerance at the end = the run
// fails with the best point, the history and the rock file of the best point kept.
//
// Restart: every finished evaluation is appended (fsync'd, checksummed line) to
// OUT/dem_calibrate.evaluations with a fingerprint of everything an evaluation depends on. A
// rerun replays the deterministic search and takes a point already in the file from it instead
// of running it; a file from a different calibration is refused unless restart = "fresh".
#include "dem_case.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/coupling/worker_pool.hpp"
#include "drillsim/dem/lab_fits.hpp"
#include "drillsim/dem/lab_tests.hpp"
#include "drillsim/util/text.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <optional>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>

namespace drillsim::app {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = std::numbers::pi / 180.0;

// ── parameters and targets ──────────────────────────────────────────────────────────────────

struct ParamDef {
  const char* name;
  const char* doc;
  double lo, hi;  ///< physical range of the bounds
};
const std::vector<ParamDef>& param_defs() {
  static const std::vector<ParamDef> d{
      {"modulus_Pa", "E_c = E_bar: contact and bond modulus together", 1e6, 1e13},
      {"stiffness_ratio", "kappa = kappa_bar: contact and bond stiffness ratio together", 1e-2, 100},
      {"bond_strength_Pa", "sigma_c = tau_c: both bond strengths (spreads keep their ratio to the mean)", 1e3, 1e12},
      {"bond_tensile_strength_Pa", "sigma_c (its spread keeps its ratio to the mean)", 1e3, 1e12},
      {"bond_shear_strength_Pa", "tau_c (its spread keeps its ratio to the mean)", 1e3, 1e12},
      {"bond_strength_spread_ratio", "spread/mean of sigma_c and tau_c", 0.0, 0.33},
      {"bond_radius_multiplier", "lambda: bond radius / min(R_A, R_B)", 1e-3, 1.0},
      {"rolling_plastic_moment_N_m", "M-tilde: plastic rolling moment (tergeist)", 1e-6, 1e6},
      {"free_rolling_angle_deg", "alpha_f mean (tergeist; its spread keeps its ratio to the mean)", 1e-4, 90.0},
      {"friction", "mu: particle friction", 0.0, 10.0}};
  return d;
}
std::vector<std::string> param_names() {
  std::vector<std::string> v;
  for (const auto& p : param_defs()) v.push_back(p.name);
  return v;
}
const ParamDef& param_def(const std::string& n) {
  for (const auto& p : param_defs())
    if (n == p.name) return p;
  throw std::logic_error("dem_calibrate: unknown parameter " + n);
}

const std::vector<std::string> kTargets{"ucs_Pa",           "youngs_modulus_Pa",  "poisson_ratio",
                                        "tensile_strength_Pa", "ucs_tensile_ratio", "triaxial_peak_Pa",
                                        "cohesion_Pa",      "friction_angle_deg"};
bool mohr_coulomb(const std::string& n) { return n == "cohesion_Pa" || n == "friction_angle_deg"; }

struct Param {
  std::string name;
  double lo, hi, start;
};
struct Target {
  std::string name;
  double value, tolerance;
  double confinement_Pa = 0.0;  ///< triaxial_peak_Pa: σ3 of its biaxial test
  std::size_t conf = 0;         ///< triaxial_peak_Pa: index into Setup::confinements_Pa
};
/// A target's name in tables and headers: the triaxial peaks carry their σ3.
std::string label(const Target& T) {
  return T.name == "triaxial_peak_Pa" ? T.name + "@sigma3=" + format_number(T.confinement_Pa) : T.name;
}

/// A rig of an evaluation, run once per seed.
struct Rig {
  enum class Kind { Ucs, Brazilian, Biaxial } kind;
  std::size_t conf = 0;  ///< Biaxial: index into Setup::confinements_Pa
};

struct Setup {
  DemSetup base;
  dem::PlatenLoading loading;        ///< UCS and Brazilian rigs
  dem::PlatenLoading biaxial_loading;  ///< the confined rigs (with the [biaxial] surface-chain settings)
  std::vector<Param> params;
  std::vector<Target> targets;
  bool need_ucs = false, need_brazilian = false;
  std::vector<double> confinements_Pa;  ///< σ3 > 0 of the biaxial rigs, ascending
  std::vector<Rig> rigs;               ///< what one seed of an evaluation runs
  double diameter_m = 0.0;
  int specimens = 3;
  long max_evaluations = 30, doe_points = 4;
  std::string optimizer;
  double initial_step = 0.25, xtol = 1e-3, sens_step = 0.1;
  bool sensitivities = true;
  bool platen_follows_rock = true;  ///< loading.platen_modulus_Pa = 0
  double brazilian_friction = 0.5;  ///< brazilian.platen_friction
  std::uint64_t doe_seed = 1;
  std::string evaluations_path, rock_path, rock_name;
};

/// Value of parameter `name` in the rock of s.
double param_value(const DemSetup& s, const std::string& n) {
  const dem::ContactModel& m = s.model;
  if (n == "modulus_Pa") return m.linear.modulus_Pa;
  if (n == "stiffness_ratio") return m.linear.stiffness_ratio;
  if (n == "bond_strength_Pa" || n == "bond_tensile_strength_Pa") return m.bond.tensile_strength_Pa.mean;
  if (n == "bond_shear_strength_Pa") return m.bond.shear_strength_Pa.mean;
  if (n == "bond_strength_spread_ratio") return m.bond.tensile_strength_Pa.spread / m.bond.tensile_strength_Pa.mean;
  if (n == "bond_radius_multiplier") return m.bond.radius_multiplier;
  if (n == "rolling_plastic_moment_N_m") return m.rolling.plastic_moment_N_m;
  if (n == "free_rolling_angle_deg") return m.rolling.free_rolling_angle_rad.mean / kDeg;
  if (n == "friction") return m.linear.friction;
  throw std::logic_error("dem_calibrate: unknown parameter " + n);
}

void scale_mean(dem::Distribution& d, double mean) {
  const double ratio = d.mean != 0 ? d.spread / d.mean : 0.0;
  d.mean = mean;
  d.spread = ratio * mean;
}

/// Set parameter `name` in the rock of s (model and sim.contact).
void set_param(DemSetup& s, const std::string& n, double v) {
  dem::ContactModel& m = s.model;
  if (n == "modulus_Pa") m.linear.modulus_Pa = m.bond.modulus_Pa = v;
  else if (n == "stiffness_ratio") m.linear.stiffness_ratio = m.bond.stiffness_ratio = v;
  else if (n == "bond_strength_Pa") scale_mean(m.bond.tensile_strength_Pa, v), scale_mean(m.bond.shear_strength_Pa, v);
  else if (n == "bond_tensile_strength_Pa") scale_mean(m.bond.tensile_strength_Pa, v);
  else if (n == "bond_shear_strength_Pa") scale_mean(m.bond.shear_strength_Pa, v);
  else if (n == "bond_strength_spread_ratio") {
    m.bond.tensile_strength_Pa.spread = v * m.bond.tensile_strength_Pa.mean;
    m.bond.shear_strength_Pa.spread = v * m.bond.shear_strength_Pa.mean;
    for (dem::Distribution* d : {&m.bond.tensile_strength_Pa, &m.bond.shear_strength_Pa})
      if (d->kind == dem::Distribution::Kind::Constant && v > 0) d->kind = dem::Distribution::Kind::Normal;
  } else if (n == "bond_radius_multiplier") m.bond.radius_multiplier = v;
  else if (n == "rolling_plastic_moment_N_m") m.rolling.plastic_moment_N_m = v;
  else if (n == "free_rolling_angle_deg") scale_mean(m.rolling.free_rolling_angle_rad, v * kDeg);
  else if (n == "friction") m.linear.friction = v;
  else throw std::logic_error("dem_calibrate: unknown parameter " + n);
  s.sim.contact = m;
}

/// Rock-table fields a parameter writes (for the rock file).
std::vector<std::pair<std::string, double>> rock_fields(const DemSetup& s) {
  const dem::ContactModel& m = s.model;
  return {{"radius_m", s.specimen.radius_m.mean},
          {"radius_spread_m", s.specimen.radius_m.spread},
          {"contact_modulus_Pa", m.linear.modulus_Pa},
          {"contact_stiffness_ratio", m.linear.stiffness_ratio},
          {"friction", m.linear.friction},
          {"rolling_plastic_moment_N_m", m.rolling.plastic_moment_N_m},
          {"free_rolling_angle_deg", m.rolling.free_rolling_angle_rad.mean / kDeg},
          {"free_rolling_angle_spread_deg", m.rolling.free_rolling_angle_rad.spread / kDeg},
          {"bond_modulus_Pa", m.bond.modulus_Pa},
          {"bond_stiffness_ratio", m.bond.stiffness_ratio},
          {"bond_radius_multiplier", m.bond.radius_multiplier},
          {"bond_tensile_strength_Pa", m.bond.tensile_strength_Pa.mean},
          {"bond_tensile_strength_spread_Pa", m.bond.tensile_strength_Pa.spread},
          {"bond_shear_strength_Pa", m.bond.shear_strength_Pa.mean},
          {"bond_shear_strength_spread_Pa", m.bond.shear_strength_Pa.spread}};
}

std::string hexf(double v) { return util::hex_float(v); }
// The evaluations file's fingerprints and line checksums are FNV-1a from this start value (one
// digit short of the standard offset basis, fixed by the file format: existing files stay valid).
std::uint64_t fnv1a64(const std::string& s) { return util::fnv1a64(s, 1469598103934665603ull); }
using util::hex64;

/// Everything an evaluation's result depends on: the rock (file read in), specimen, dem and
/// loading tables exactly, the rigs' settings and the parameter names.
std::string fingerprint(const Case& c, const Setup& S) {
  std::string s;
  auto put = [&](const std::string& tab, const CaseTable& t) {
    for (const auto& [k, v] : t.values_) {
      if (tab == "rock" && k == "file") continue;
      const double* d = std::get_if<double>(&v);
      s += tab + "." + k + "=" + (d ? hexf(*d) : format_value(v)) + "\n";
    }
  };
  put("rock", rock_table(c));
  for (const char* t : {"specimen", "dem", "loading"}) put(t, c.table(t));
  s += "specimens=" + std::to_string(S.specimens) + "\ndiameter=" + hexf(S.diameter_m) + "\n";
  s += std::string("rigs=") + (S.need_ucs ? "ucs" : "") + (S.need_brazilian ? "+brazilian" : "") + "\n";
  if (!S.confinements_Pa.empty()) {  // absent otherwise: the files of unconfined calibrations keep their fingerprint
    put("biaxial", c.table("biaxial"));
    for (double p : S.confinements_Pa) s += "sigma3=" + hexf(p) + "\n";
  }
  for (const auto& p : S.params) s += "param=" + p.name + "\n";
  return hex64(fnv1a64(s));
}

Setup read_setup(const Case& c) {
  Setup S;
  const CaseTable& t = c.table("calibrate");
  S.base = dem_setup(c);
  S.base.sim.threads = S.base.specimen.threads = 1;  // one simulation per worker
  const CaseTable& dm = c.table("dem");
  if (dm.real("time_step_s") > 0)
    dm.fail("time_step_s", "0 in dem_calibrate (dt from time_step_factor)",
            "the fitted stiffnesses change the critical time step from point to point");
  if (S.base.snapshot_every > 0) dm.fail("snapshot_every_steps", "0 in dem_calibrate", "no snapshots of evaluations");
  S.loading = lab_loading(c, S.base, false);
  S.platen_follows_rock = !(c.table("loading").real("platen_modulus_Pa") > 0);
  S.specimens = static_cast<int>(t.integer("specimens"));
  S.max_evaluations = t.integer("max_evaluations");
  S.doe_points = t.integer("doe_points");
  S.optimizer = t.str("optimizer");
  S.initial_step = t.real("initial_step");
  S.xtol = t.real("xtol");
  S.sensitivities = t.boolean("sensitivities");
  S.sens_step = t.real("sensitivity_step");
  S.doe_seed = static_cast<std::uint64_t>(t.integer("doe_seed"));
  S.rock_name = t.str("rock_name");
  const std::string rf = t.str("rock_file");
  S.rock_path = c.output_path(rf.empty() ? std::string("calibrated_rock.toml") : rf);
  c.check_not_input(S.rock_path, "calibrate.rock_file");
  S.evaluations_path = c.output_path("dem_calibrate.evaluations");
  S.diameter_m = brazilian_diameter(c, S.base);
  S.brazilian_friction = c.table("brazilian").real("platen_friction");

  const auto& targets = c.array("calibrate.target");
  std::set<std::string> seen;
  std::set<double> sigma3;
  for (double p : t.list("confining_pressures_Pa")) {
    if (!(p > 0)) t.fail("confining_pressures_Pa", "> 0 each", "sigma3 = 0 is the UCS test, run for the Mohr-Coulomb targets anyway");
    sigma3.insert(p);
  }
  bool need_mc = false;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const CaseTable& x = targets[k];
    Target T{x.str("name"), x.real("value"), x.real("tolerance"), x.real("confinement_Pa")};
    if (!seen.insert(label(T)).second)
      x.fail("name", "a target not named before", "each target once (triaxial_peak_Pa once per confinement_Pa)");
    if (T.name == "triaxial_peak_Pa") {
      if (!(T.confinement_Pa > 0))
        x.fail("confinement_Pa", "> 0 for triaxial_peak_Pa", "sigma3 of its biaxial test (the unconfined peak is ucs_Pa)");
      if (!(T.value > T.confinement_Pa))
        x.fail("value", "> confinement_Pa = " + format_number(T.confinement_Pa) + " for triaxial_peak_Pa",
               "the peak sigma1 exceeds sigma3");
      sigma3.insert(T.confinement_Pa);
    } else if (T.confinement_Pa != 0) {
      x.fail("confinement_Pa", "0 for " + T.name,
             "only triaxial_peak_Pa has a confinement; cohesion and friction angle are fitted over "
             "calibrate.confining_pressures_Pa");
    }
    if (T.name == "poisson_ratio") {
      if (!(T.value > 0 && T.value < 1)) x.fail("value", "(0, 1) for poisson_ratio", "the 2D Poisson-like ratio");
    } else if (T.name == "ucs_tensile_ratio") {
      if (!(T.value > 1)) x.fail("value", "> 1 for ucs_tensile_ratio", "rocks are stronger in compression");
    } else if (T.name == "friction_angle_deg") {
      if (!(T.value > 0 && T.value < 90)) x.fail("value", "(0, 90) for friction_angle_deg", "the Mohr-Coulomb friction angle");
    } else if (!(T.value > 0)) {
      x.fail("value", "> 0 for " + T.name, "strengths and moduli are positive");
    }
    if (!(T.tolerance < T.value) && T.name != "poisson_ratio")
      x.fail("tolerance", "< value = " + format_number(T.value), "a tolerance as large as the target accepts anything");
    S.need_ucs = S.need_ucs || (T.name != "tensile_strength_Pa" && T.name != "triaxial_peak_Pa");
    S.need_brazilian = S.need_brazilian || T.name == "tensile_strength_Pa" || T.name == "ucs_tensile_ratio";
    need_mc = need_mc || mohr_coulomb(T.name);
    S.targets.push_back(T);
  }
  if (need_mc && sigma3.empty())
    t.fail("confining_pressures_Pa", "at least one sigma3 > 0 with cohesion_Pa or friction_angle_deg",
           "the Mohr-Coulomb fit needs the UCS test and >= 1 confined test");
  S.confinements_Pa.assign(sigma3.begin(), sigma3.end());
  for (Target& T : S.targets)
    if (T.name == "triaxial_peak_Pa")
      T.conf = static_cast<std::size_t>(std::find(S.confinements_Pa.begin(), S.confinements_Pa.end(), T.confinement_Pa) -
                                        S.confinements_Pa.begin());
  if (S.need_ucs) S.rigs.push_back({Rig::Kind::Ucs});
  if (S.need_brazilian) S.rigs.push_back({Rig::Kind::Brazilian});
  for (std::size_t k = 0; k < S.confinements_Pa.size(); ++k) S.rigs.push_back({Rig::Kind::Biaxial, k});
  if (!S.confinements_Pa.empty()) S.biaxial_loading = lab_loading(c, S.base, true);
  const auto& params = c.array("calibrate.parameter");
  seen.clear();
  for (std::size_t k = 0; k < params.size(); ++k) {
    const CaseTable& x = params[k];
    Param P{x.str("name"), x.real("min"), x.real("max"), 0.0};
    const ParamDef& d = param_def(P.name);
    if (!seen.insert(P.name).second) x.fail("name", "a parameter not named before", "each parameter once");
    std::string range("[");  // appended piecewise: g++ 12 warns (-Wrestrict, a false positive) on "[" + ...
    range += format_number(d.lo);
    range += ", " + format_number(d.hi) + "] for " + P.name;
    if (!(P.lo >= d.lo && P.lo <= d.hi)) x.fail("min", range, d.doc);
    if (!(P.hi >= d.lo && P.hi <= d.hi)) x.fail("max", range, d.doc);
    if (!(P.hi > P.lo)) x.fail("max", "> min = " + format_number(P.lo), "empty or inverted bounds");
    const double v = param_value(S.base, P.name);
    P.start = v >= P.lo && v <= P.hi ? v : 0.5 * (P.lo + P.hi);
    S.params.push_back(P);
  }
  if (seen.count("bond_strength_Pa") && (seen.count("bond_tensile_strength_Pa") || seen.count("bond_shear_strength_Pa")))
    params.front().fail("name", "bond_strength_Pa or the separate bond strengths, not both");
  if (S.base.model.rolling.model != dem::RollingParams::Model::Tergeist &&
      (seen.count("rolling_plastic_moment_N_m") || seen.count("free_rolling_angle_deg")))
    c.table("rock").fail("rolling_model", "tergeist when M-tilde or alpha_f is fitted");
  if (!S.base.model.bond.enabled) c.table("rock").fail("bond", "true in dem_calibrate", "an unbonded rock has no strength");
  // Every point of the box must be a valid rock: check the corners' extremes one by one.
  for (const Param& P : S.params)
    for (double v : {P.lo, P.hi}) {
      DemSetup s = S.base;
      set_param(s, P.name, v);
      try {
        s.model.validate();
      } catch (const dem::ParameterError& e) {
        throw InputError(c.file() + ": calibrate.parameter " + P.name + " = " + format_number(v) +
                         " (a bound) gives an invalid rock: " + e.what());
      }
    }
  return S;
}

// ── evaluations ─────────────────────────────────────────────────────────────────────────────

/// One rig run of one seed: UCS test (ucs, E50, ν), Brazilian test (σ_t) or biaxial test (σ1
/// at the peak).
struct Run {
  double ucs = kNaN, E = kNaN, nu = kNaN, st = kNaN, s1 = kNaN;
  bool ok = false;         ///< peak reached and quasi-static
  double wall_s = 0.0, particle_steps = 0.0;
};

struct Evaluation {
  std::vector<double> x;   ///< physical parameter values
  std::vector<double> ucs, E, nu, st;  ///< per seed (NaN where the rig did not run)
  std::vector<std::vector<double>> s1;  ///< peak σ1 per confinement (Setup::confinements_Pa), per seed
  long failed_runs = 0;    ///< rigs that did not reach a quasi-static peak
  double wall_s = 0.0, particle_steps = 0.0;
  bool cached = false;     ///< read from the evaluations file
  bool repeat = false;     ///< requested again (taken from the history, not run)
  bool complete = false;   ///< every seed of every rig ran (an interrupted batch leaves some not)
  std::string stage;       ///< start, doe, optimizer, sensitivity
};

struct Stat {
  double mean = kNaN, se = kNaN;
};
Stat stat(const std::vector<double>& v) {
  std::vector<double> f;
  for (double x : v)
    if (std::isfinite(x)) f.push_back(x);
  Stat s;
  if (f.empty()) return s;
  double m = 0;
  for (double x : f) m += x;
  m /= static_cast<double>(f.size());
  double ss = 0;
  for (double x : f) ss += (x - m) * (x - m);
  s.mean = m;
  s.se = f.size() > 1 ? std::sqrt(ss / static_cast<double>(f.size() - 1) / static_cast<double>(f.size())) : kNaN;
  return s;
}

/// Cohesion (or friction angle) of each seed: the Mohr–Coulomb fit over its UCS and its
/// confined peaks (the rigs that reached a peak; fewer than two σ3 give no value).
std::vector<double> mohr_coulomb_per_seed(const Setup& S, const Evaluation& e, bool cohesion) {
  std::vector<double> v;
  for (std::size_t i = 0; i < e.ucs.size(); ++i) {
    std::vector<double> s3, s1;
    if (std::isfinite(e.ucs[i])) s3.push_back(0.0), s1.push_back(e.ucs[i]);
    for (std::size_t k = 0; k < S.confinements_Pa.size() && k < e.s1.size(); ++k)
      if (i < e.s1[k].size() && std::isfinite(e.s1[k][i])) s3.push_back(S.confinements_Pa[k]), s1.push_back(e.s1[k][i]);
    const dem::MohrCoulombFit f = dem::fit_mohr_coulomb(s3, s1);
    v.push_back(f.valid ? (cohesion ? f.cohesion_Pa : f.friction_angle_deg) : kNaN);
  }
  return v;
}

/// Achieved value and SE of a target (the ratio's SE by first-order propagation).
Stat achieved(const Setup& S, const Evaluation& e, const Target& T) {
  const std::string& name = T.name;
  if (name == "triaxial_peak_Pa") return T.conf < e.s1.size() ? stat(e.s1[T.conf]) : Stat{};
  if (mohr_coulomb(name)) return stat(mohr_coulomb_per_seed(S, e, name == "cohesion_Pa"));
  if (name == "ucs_Pa") return stat(e.ucs);
  if (name == "youngs_modulus_Pa") return stat(e.E);
  if (name == "poisson_ratio") return stat(e.nu);
  if (name == "tensile_strength_Pa") return stat(e.st);
  const Stat u = stat(e.ucs), t = stat(e.st);
  Stat r;
  r.mean = u.mean / t.mean;
  r.se = r.mean * std::hypot(u.se / u.mean, t.se / t.mean);
  return r;
}

double misfit(const Setup& S, const Evaluation& e) {
  double j = 0;
  for (const Target& T : S.targets) {
    const double a = achieved(S, e, T).mean;
    if (!std::isfinite(a)) return 1e12;  // no peak: far from any target
    const double z = (a - T.value) / T.tolerance;
    j += z * z;
  }
  return j;
}
bool within(const Setup& S, const Evaluation& e) {
  for (const Target& T : S.targets)
    if (!(std::abs(achieved(S, e, T).mean - T.value) <= T.tolerance)) return false;
  return true;
}

Run run_rig(const Setup& S, const std::vector<double>& x, int seed_index, const Rig& rig) {
  const bool brazilian = rig.kind == Rig::Kind::Brazilian, biaxial = rig.kind == Rig::Kind::Biaxial;
  DemSetup s = S.base;
  for (std::size_t k = 0; k < S.params.size(); ++k) set_param(s, S.params[k].name, x[k]);
  dem::SpecimenParams sp = s.specimen;
  sp.seed = s.specimen.seed + static_cast<std::uint64_t>(seed_index);
  if (brazilian) sp.width_m = sp.height_m = S.diameter_m;  // a square box; the disk fills it
  dem::SimulationParams simp = s.sim;
  simp.seed = sp.seed;
  dem::PlatenLoading L = biaxial ? S.biaxial_loading : S.loading;
  const double sigma3 = biaxial ? S.confinements_Pa[rig.conf] : 0.0;
  if (brazilian) L.platen.friction = S.brazilian_friction;
  if (S.platen_follows_rock) L.platen.modulus_Pa = s.model.linear.modulus_Pa;  // platens as stiff as the grains
  std::optional<dem::RateFactors> rate;
  if (s.rate.kind != dem::RateModel::None) rate = lab_rate_factors(s);
  const auto t0 = Clock::now();
  Run r;
  const dem::Specimen spec = dem::generate_specimen(sp, s.model).specimen;
  const dem::LabResult lr = brazilian ? dem::brazilian_test(simp, dem::brazilian_disk(spec, S.diameter_m), L, rate)
                                      : dem::compression_test(simp, spec, L, sigma3, rate);
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  r.particle_steps = lr.particle_steps;
  r.ok = lr.peak_reached && lr.quasi_static(L.max_kinetic_ratio) && lr.consolidated;
  if (lr.peak_reached) {
    if (brazilian) r.st = lr.metrics.peak_q_Pa;
    else if (biaxial) r.s1 = sigma3 + lr.metrics.peak_q_Pa;
    else r.ucs = lr.metrics.peak_q_Pa, r.E = lr.metrics.secant_modulus_Pa, r.nu = lr.metrics.poisson_ratio;
  }
  return r;
}


// Evaluations file: "# drillsim dem_calibrate evaluations <fingerprint>" then one line per
// evaluation: "E <x...> | <ucs...> | <E...> | <nu...> | <st...> | [<s1 at each σ3...> | ...]
// <failed> <wall_s> <psteps> <fnv1a>"
// with exact hex floats; a torn or corrupted line (killed mid-write) fails its checksum and is
// run again.
constexpr const char* kHeader = "# drillsim dem_calibrate evaluations ";

std::string key_of(const std::vector<double>& x) {
  std::string k;
  for (double v : x) k += hexf(v) + " ";
  return k;
}

std::string line_of(const Evaluation& e) {
  std::string s = std::string("E ") + key_of(e.x);
  std::vector<const std::vector<double>*> cols{&e.ucs, &e.E, &e.nu, &e.st};
  for (const auto& v : e.s1) cols.push_back(&v);
  for (const auto* v : cols) {
    s += "|";
    for (double d : *v) (s += " ") += hexf(d);
    s += " ";
  }
  s += "| " + std::to_string(e.failed_runs) + " " + hexf(e.wall_s) + " " + hexf(e.particle_steps);
  return s + " " + hex64(fnv1a64(s));
}

std::map<std::string, Evaluation> read_evaluations(const std::string& path, const std::string& fp, const Setup& S,
                                                   const std::string& case_file) {
  std::map<std::string, Evaluation> m;
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return m;
  if (line.rfind(kHeader, 0) != 0) throw InputError(path + ": not a dem_calibrate evaluations file (" + case_file + ")");
  if (line.substr(std::string(kHeader).size()) != fp)
    throw InputError(path + ": holds the evaluations of a different calibration (the rock, specimen, dem or loading tables, "
                     "the specimens or the fitted parameters differ from " + case_file +
                     "): set calibrate.restart = \"fresh\" to discard them, or use another output directory");
  while (std::getline(in, line)) {
    const std::size_t cut = line.rfind(' ');
    if (line.rfind("E ", 0) != 0 || cut == std::string::npos || hex64(fnv1a64(line.substr(0, cut))) != line.substr(cut + 1))
      continue;
    std::vector<std::string> parts;
    std::stringstream ss(line.substr(2, cut - 2));
    std::string part;
    while (std::getline(ss, part, '|')) parts.push_back(part);
    if (parts.size() != 6 + S.confinements_Pa.size()) continue;
    auto nums = [](const std::string& t) {
      std::vector<double> v;
      std::istringstream is(t);
      std::string w;
      while (is >> w) v.push_back(std::strtod(w.c_str(), nullptr));
      return v;
    };
    Evaluation e;
    e.x = nums(parts[0]);
    e.ucs = nums(parts[1]), e.E = nums(parts[2]), e.nu = nums(parts[3]), e.st = nums(parts[4]);
    for (std::size_t k = 0; k < S.confinements_Pa.size(); ++k) e.s1.push_back(nums(parts[5 + k]));
    const std::vector<double> tail = nums(parts.back());
    if (e.x.size() != S.params.size() || tail.size() != 3) continue;
    e.failed_runs = static_cast<long>(tail[0]), e.wall_s = tail[1], e.particle_steps = tail[2];
    e.cached = e.complete = true;
    m[key_of(e.x)] = e;
  }
  return m;
}

/// Appends evaluations to the file, each line fsync'd (a kill loses only running evaluations).
class EvalLog {
 public:
  EvalLog(const std::string& path, const std::string& fp, bool fresh) : path_(path) {
    std::error_code ec;
    const bool exists = !fresh && fs::exists(path, ec) && fs::file_size(path, ec) > 0;
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | (fresh ? O_TRUNC : O_APPEND), 0644);
    if (fd_ < 0) throw RunError("cannot write " + path + ": " + std::strerror(errno));
    if (!exists) write(std::string(kHeader) + fp);
  }
  ~EvalLog() {
    if (fd_ >= 0) ::close(fd_);
  }
  EvalLog(const EvalLog&) = delete;
  EvalLog& operator=(const EvalLog&) = delete;
  void append(const Evaluation& e) { write(line_of(e)); }

 private:
  void write(std::string s) {
    s += "\n";
    std::lock_guard<std::mutex> lk(mu_);
    if (::write(fd_, s.data(), s.size()) != static_cast<ssize_t>(s.size()) || ::fsync(fd_) != 0)
      throw RunError("cannot write " + path_ + ": " + std::strerror(errno));
  }
  std::string path_;
  int fd_ = -1;
  std::mutex mu_;
};

/// Evaluates parameter points: cached ones from the file, the others as specimens × rigs tasks
/// on the worker pool. Keeps the history in order of request.
class Evaluator {
 public:
  Evaluator(const Setup& S, std::map<std::string, Evaluation> cache, EvalLog& log, RunContext& ctx)
      : S_(S), cache_(std::move(cache)), log_(log), ctx_(ctx) {}

  /// Evaluate the points (physical values); false when interrupted.
  bool evaluate(const std::vector<std::vector<double>>& xs, const std::string& stage, std::vector<Evaluation>& out) {
    out.assign(xs.size(), Evaluation{});
    std::vector<std::size_t> todo;
    for (std::size_t k = 0; k < xs.size(); ++k) {
      auto it = cache_.find(key_of(xs[k]));
      if (it != cache_.end()) {
        out[k] = it->second;
        out[k].repeat = true;
      } else {
        todo.push_back(k);
      }
    }
    const std::size_t per = static_cast<std::size_t>(S_.specimens) * S_.rigs.size();
    std::vector<Run> runs(todo.size() * per);
    std::vector<int> done_runs(todo.size(), 0);
    std::mutex mu;
    std::size_t finished = 0;
    for (std::size_t k : todo) {
      out[k].x = xs[k];
      for (auto* v : {&out[k].ucs, &out[k].E, &out[k].nu, &out[k].st}) v->assign(static_cast<std::size_t>(S_.specimens), kNaN);
      out[k].s1.assign(S_.confinements_Pa.size(), std::vector<double>(static_cast<std::size_t>(S_.specimens), kNaN));
    }
    ctx_.begin("dem_calibrate " + stage + " (" + std::to_string(todo.size()) + " evaluations x " + std::to_string(per) +
                   " tests)",
               static_cast<double>(runs.size()), "tests");
    coupling::PoolOptions opt;
    opt.threads = std::max(1, ctx_.threads());
    bool stopped = false;
    opt.monitor = [&]() {
      std::size_t f;
      {
        std::lock_guard<std::mutex> lk(mu);
        f = finished;
      }
      if (!ctx_.update(static_cast<double>(f))) stopped = true;
      return !stopped;
    };
    coupling::run_tasks(runs.size(), opt, [&](int) -> coupling::PoolTask {
      return [&](std::size_t i) {
        const std::size_t e = i / per, r = i % per;
        const Rig& rig = S_.rigs[r / static_cast<std::size_t>(S_.specimens)];
        const int seed = static_cast<int>(r % static_cast<std::size_t>(S_.specimens));
        runs[i] = run_rig(S_, xs[todo[e]], seed, rig);
        std::lock_guard<std::mutex> lk(mu);
        ++finished;
        Evaluation& ev = out[todo[e]];
        const Run& u = runs[i];
        const auto si = static_cast<std::size_t>(seed);
        if (rig.kind == Rig::Kind::Brazilian) ev.st[si] = u.st;
        else if (rig.kind == Rig::Kind::Biaxial) ev.s1[rig.conf][si] = u.s1;
        else ev.ucs[si] = u.ucs, ev.E[si] = u.E, ev.nu[si] = u.nu;
        ev.failed_runs += u.ok ? 0 : 1;
        ev.wall_s += u.wall_s, ev.particle_steps += u.particle_steps;
        if (++done_runs[e] == static_cast<int>(per)) {
          ev.stage = stage;
          ev.complete = true;
          log_.append(ev);
          cache_[key_of(ev.x)] = ev;
        }
        return true;
      };
    });
    ctx_.end();
    bool all = true;
    for (auto& ev : out) {
      if (!ev.complete) {
        all = false;
        continue;  // interrupted: neither in the history nor a candidate for the best point
      }
      ev.stage = stage;
      history_.push_back(ev);
    }
    return all && !stopped;
  }
  const std::vector<Evaluation>& history() const { return history_; }

 private:
  const Setup& S_;
  std::map<std::string, Evaluation> cache_;
  EvalLog& log_;
  RunContext& ctx_;
  std::vector<Evaluation> history_;
};

/// Seeded Latin-hypercube design in [0, 1]^d (n points; cell centres, permuted per dimension).
std::vector<std::vector<double>> latin_hypercube(std::size_t n, std::size_t d, std::uint64_t seed) {
  std::vector<std::vector<double>> u(n, std::vector<double>(d));
  std::uint64_t st = seed * 0x9E3779B97F4A7C15ull + 1;
  auto next = [&]() {  // splitmix64: a fixed, platform-independent sequence
    std::uint64_t z = (st += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  for (std::size_t j = 0; j < d; ++j) {
    std::vector<std::size_t> perm(n);
    for (std::size_t i = 0; i < n; ++i) perm[i] = i;
    for (std::size_t i = n; i > 1; --i) std::swap(perm[i - 1], perm[next() % i]);
    for (std::size_t i = 0; i < n; ++i) u[i][j] = (static_cast<double>(perm[i]) + 0.5) / static_cast<double>(n);
  }
  return u;
}

std::vector<double> to_physical(const Setup& S, const std::vector<double>& u) {
  std::vector<double> x(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) x[k] = S.params[k].lo + std::clamp(u[k], 0.0, 1.0) * (S.params[k].hi - S.params[k].lo);
  return x;
}
std::vector<double> to_unit(const Setup& S, const std::vector<double>& x) {
  std::vector<double> u(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) u[k] = (x[k] - S.params[k].lo) / (S.params[k].hi - S.params[k].lo);
  return u;
}

std::string json_num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
std::string json_str(const std::string& s) { return "\"" + s + "\""; }  // names are identifiers

/// The rock file: a [rock] table of the calibrated rock (every field the calibration touched
/// and the grain size it was fitted at; the other fields as the case read them).
void write_rock_file(const Setup& S, const Case& c, const std::vector<double>& x, const Evaluation& best,
                     const std::string& verdict) {
  DemSetup s = S.base;
  for (std::size_t k = 0; k < S.params.size(); ++k) set_param(s, S.params[k].name, x[k]);
  const CaseTable rk = rock_table(c);
  std::map<std::string, std::string> vals;
  for (const auto& [k, v] : rk.values_)
    if (k != "file") vals[k] = format_value(v);
  for (const auto& [k, v] : rock_fields(s)) vals[k] = format_number(v);
  std::ostringstream o;
  o << "# " << (S.rock_name.empty() ? std::string("calibrated rock") : S.rock_name) << "\n";
  o << "# Written by drillsim dem_calibrate from " << c.file() << " (" << verdict << ").\n";
  o << "# Fitted at mean grain radius " << format_number(s.specimen.radius_m.mean) << " m, specimen "
    << format_number(s.specimen.width_m) << " x " << format_number(s.specimen.height_m) << " m, " << S.specimens
    << " seeds per evaluation. Achieved (mean +- SE over the seeds):\n";
  for (const Target& T : S.targets) {
    const Stat a = achieved(S, best, T);
    o << "#   " << label(T) << " = " << format_number(a.mean) << " +- " << format_number(a.se) << " (target "
      << format_number(T.value) << " +- " << format_number(T.tolerance) << ")\n";
  }
  o << "# Use it in a case: [rock] file = \"<this file>\" (fields given in the case override it).\n[rock]\n";
  for (const auto& [k, v] : vals) o << k << " = " << v << "\n";
  const std::string tmp = S.rock_path + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream f(tmp);
    f << o.str();
    f.flush();
    if (!f) throw RunError("cannot write " + tmp);
  }
  std::error_code ec;
  fs::rename(tmp, S.rock_path, ec);
  if (ec) throw RunError("cannot write " + S.rock_path + ": " + ec.message());
}

void run_calibrate(const Case& c, Output& out, RunContext& ctx) {
  const Setup S = read_setup(c);
  const std::string fp = fingerprint(c, S);
  const bool fresh = c.table("calibrate").str("restart") == "fresh";
  const auto t0 = Clock::now();
  std::map<std::string, Evaluation> cache;
  if (!fresh) cache = read_evaluations(S.evaluations_path, fp, S, c.file());
  const std::size_t cached_at_start = cache.size();
  EvalLog log(S.evaluations_path, fp, fresh);
  Evaluator ev(S, std::move(cache), log, ctx);
  const std::size_t d = S.params.size();
  bool interrupted = false;
  long used = 0;
  std::vector<double> best_x;
  Evaluation best;
  double best_j = std::numeric_limits<double>::infinity();
  auto consider = [&](const Evaluation& e) {
    if (!e.complete) return;
    const double j = misfit(S, e);
    if (j < best_j) best_j = j, best = e, best_x = e.x;
  };

  // 1. The start point and the design of experiments, all at once.
  std::vector<std::vector<double>> pts;
  std::vector<double> x0;
  for (const Param& P : S.params) x0.push_back(P.start);
  pts.push_back(x0);
  for (const auto& u : latin_hypercube(static_cast<std::size_t>(S.doe_points), d, S.doe_seed)) pts.push_back(to_physical(S, u));
  if (static_cast<long>(pts.size()) > S.max_evaluations) pts.resize(static_cast<std::size_t>(S.max_evaluations));
  std::vector<Evaluation> res;
  interrupted = !ev.evaluate(pts, "design", res);
  used += static_cast<long>(res.size());
  for (const auto& e : res) consider(e);
  bool converged = !interrupted && within(S, best);
  std::string opt_result = converged ? "targets met in the design" : "not run";

  // 2. NLopt from the best point, in unit coordinates.
  if (!interrupted && !converged && used < S.max_evaluations) {
    nlopt::opt opt(S.optimizer == "cobyla" ? nlopt::LN_COBYLA : nlopt::LN_BOBYQA, static_cast<unsigned>(d));
    opt.set_lower_bounds(std::vector<double>(d, 0.0));
    opt.set_upper_bounds(std::vector<double>(d, 1.0));
    opt.set_initial_step(S.initial_step);
    opt.set_xtol_rel(S.xtol);
    opt.set_maxeval(static_cast<int>(S.max_evaluations - used));
    struct Ctx {
      Evaluator* ev;
      const Setup* S;
      std::function<void(const Evaluation&)> consider;
      bool interrupted = false, met = false;
      long used = 0;
      nlopt::opt* opt;
    } oc{&ev, &S, consider, false, false, 0, &opt};
    opt.set_min_objective(
        [](unsigned, const double* u, double*, void* data) -> double {
          Ctx& k = *static_cast<Ctx*>(data);
          std::vector<double> uu(u, u + k.S->params.size());
          std::vector<Evaluation> r;
          if (!k.ev->evaluate({to_physical(*k.S, uu)}, "optimizer", r)) {
            k.interrupted = true;
            k.opt->force_stop();
            return 1e12;
          }
          ++k.used;
          k.consider(r.front());
          const double j = misfit(*k.S, r.front());
          if (within(*k.S, r.front())) {
            k.met = true;
            k.opt->force_stop();
          }
          return j;
        },
        &oc);
    std::vector<double> u = to_unit(S, best_x);
    double jmin = 0;
    try {
      const nlopt::result rr = opt.optimize(u, jmin);
      opt_result = rr == nlopt::XTOL_REACHED ? "xtol reached" : rr == nlopt::MAXEVAL_REACHED ? "max_evaluations reached"
                                                                                          : "stopped (" + std::to_string(rr) + ")";
    } catch (const nlopt::forced_stop&) {
      opt_result = oc.met ? "targets met" : "interrupted";
    } catch (const std::runtime_error& e) {
      opt_result = std::string("NLopt: ") + e.what();
    }
    if (oc.met) opt_result = "targets met";
    used += oc.used;
    interrupted = oc.interrupted;
    converged = within(S, best);
  }

  // 3. Sensitivities at the best point: central differences ± sensitivity_step of each range.
  std::vector<std::vector<double>> dT(S.targets.size(), std::vector<double>(d, kNaN)),
      dT_se(S.targets.size(), std::vector<double>(d, kNaN)), el(S.targets.size(), std::vector<double>(d, kNaN));
  if (!interrupted && S.sensitivities && !best_x.empty()) {
    std::vector<std::vector<double>> sp;
    std::vector<double> h(d);
    for (std::size_t k = 0; k < d; ++k) {
      std::vector<double> u = to_unit(S, best_x), lo = u, hi = u;
      lo[k] = std::max(0.0, u[k] - S.sens_step), hi[k] = std::min(1.0, u[k] + S.sens_step);
      sp.push_back(to_physical(S, lo));
      sp.push_back(to_physical(S, hi));
    }
    std::vector<Evaluation> r;
    if (ev.evaluate(sp, "sensitivity", r)) {
      for (std::size_t k = 0; k < d; ++k) {
        const double dx = r[2 * k + 1].x[k] - r[2 * k].x[k];
        for (std::size_t t = 0; t < S.targets.size(); ++t) {
          const Stat a = achieved(S, r[2 * k], S.targets[t]), b = achieved(S, r[2 * k + 1], S.targets[t]),
                     m = achieved(S, best, S.targets[t]);
          dT[t][k] = (b.mean - a.mean) / dx;
          dT_se[t][k] = std::hypot(a.se, b.se) / std::abs(dx);
          el[t][k] = dT[t][k] * best_x[k] / m.mean;  // d ln T / d ln p
        }
      }
    } else {
      interrupted = true;
    }
  }

  // Outputs: history, achieved vs target, sensitivities, the rock file.
  const auto& H = ev.history();
  const std::string g = "/dem_calibrate";
  Eigen::MatrixXd X(static_cast<Eigen::Index>(H.size()), static_cast<Eigen::Index>(d)),
      A(static_cast<Eigen::Index>(H.size()), static_cast<Eigen::Index>(2 * S.targets.size() + 2));
  std::string stages;
  for (std::size_t i = 0; i < H.size(); ++i) {
    for (std::size_t k = 0; k < d; ++k) X(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = H[i].x[k];
    for (std::size_t t = 0; t < S.targets.size(); ++t) {
      const Stat a = achieved(S, H[i], S.targets[t]);
      A(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(2 * t)) = a.mean;
      A(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(2 * t + 1)) = a.se;
    }
    A(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(2 * S.targets.size())) = misfit(S, H[i]);
    A(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(2 * S.targets.size() + 1)) = static_cast<double>(H[i].failed_runs);
    stages += (i ? "," : "") + H[i].stage;
  }
  std::string pnames, tnames;
  for (const auto& P : S.params) pnames += (pnames.empty() ? "" : ", ") + P.name;
  for (const auto& T : S.targets) tnames += (tnames.empty() ? "" : ", ") + label(T) + ", " + label(T) + "_se";
  out.write(g + "/history/parameters", X, "SI", "evaluated points in order of request; columns: " + pnames);
  out.write(g + "/history/achieved", A, "SI",
            "per evaluation: " + tnames + ", misfit J = sum ((achieved - target)/tolerance)^2, failed rigs (no quasi-static peak)");
  out.write_string(g + "/history/stages", stages, "stage of each evaluation: design, optimizer, sensitivity");
  if (!best_x.empty()) {
    out.write(g + "/best/parameters", best_x, "SI", "best point; columns: " + pnames);
    Eigen::MatrixXd DT(static_cast<Eigen::Index>(S.targets.size()), static_cast<Eigen::Index>(d)), DS = DT, EL = DT;
    for (std::size_t t = 0; t < S.targets.size(); ++t)
      for (std::size_t k = 0; k < d; ++k)
        DT(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(k)) = dT[t][k],
                                        DS(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(k)) = dT_se[t][k],
                                        EL(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(k)) = el[t][k];
    out.write(g + "/sensitivity/derivative", DT, "target unit / parameter unit",
              "d target / d parameter at the best point (rows: targets, columns: parameters); NaN = not run");
    out.write(g + "/sensitivity/derivative_se", DS, "target unit / parameter unit", "SE of the derivative (seed scatter)");
    out.write(g + "/sensitivity/elasticity", EL, "-", "d ln target / d ln parameter at the best point");
  }
  const std::string verdict = std::string(interrupted ? "interrupted; best point so far: " : "") +
                              (converged ? "every target within its tolerance" : "NOT every target within its tolerance");
  if (!best_x.empty()) write_rock_file(S, c, best_x, best, verdict);

  const std::string P = "dem_calibrate.";
  std::string tj = "[";
  for (std::size_t t = 0; t < S.targets.size(); ++t) {
    const Target& T = S.targets[t];
    const Stat a = best_x.empty() ? Stat{} : achieved(S, best, T);
    tj += std::string(t ? ", " : "") + "{\"name\": " + json_str(T.name) +
          (T.name == "triaxial_peak_Pa" ? ", \"confinement_Pa\": " + json_num(T.confinement_Pa) : std::string()) +
          ", \"target\": " + json_num(T.value) +
          ", \"tolerance\": " + json_num(T.tolerance) + ", \"achieved\": " + json_num(a.mean) + ", \"se\": " +
          json_num(a.se) + ", \"within_tolerance\": " + (std::abs(a.mean - T.value) <= T.tolerance ? "true" : "false") + "}";
  }
  out.summary_json(P + "targets", tj + "]");
  std::string pj = "[";
  for (std::size_t k = 0; k < d; ++k) {
    const Param& Q = S.params[k];
    pj += std::string(k ? ", " : "") + "{\"name\": " + json_str(Q.name) + ", \"min\": " + json_num(Q.lo) +
          ", \"max\": " + json_num(Q.hi) + ", \"start\": " + json_num(Q.start) +
          ", \"best\": " + json_num(best_x.empty() ? kNaN : best_x[k]) + ", \"elasticity\": {";
    for (std::size_t t = 0; t < S.targets.size(); ++t)
      pj += std::string(t ? ", " : "") + json_str(label(S.targets[t])) + ": " + json_num(el[t][k]);
    pj += "}}";
  }
  out.summary_json(P + "parameters", pj + "]");
  out.summary(P + "evaluations", static_cast<long>(H.size()));  // requests, repeats and sensitivities included
  out.summary(P + "evaluations_run", static_cast<long>(std::count_if(H.begin(), H.end(), [](const Evaluation& e) {
                return !e.cached && !e.repeat;
              })));
  out.summary(P + "evaluations_from_file", static_cast<long>(std::count_if(H.begin(), H.end(), [](const Evaluation& e) { return e.cached; })));
  out.summary(P + "evaluations_in_file_at_start", static_cast<long>(cached_at_start));
  out.summary(P + "specimens_per_evaluation", S.specimens);
  out.summary(P + "optimizer", S.optimizer);
  out.summary(P + "optimizer_result", opt_result);
  out.summary(P + "misfit", best_j);
  out.summary_bool(P + "converged", converged);
  out.summary(P + "evaluations_file", fs::path(S.evaluations_path).filename().string());
  out.summary(P + "rock_file", best_x.empty() ? std::string() : S.rock_path);
  double psteps = 0;
  for (const auto& e : H) psteps += e.cached || e.repeat ? 0.0 : e.particle_steps;
  out.summary(P + "particle_steps", psteps);
  out.summary(P + "wall_time_s", std::chrono::duration<double>(Clock::now() - t0).count());
  out.summary(P + "threads", ctx.threads());
  if (!interrupted && !converged)
    throw RunError("dem_calibrate did not bring every target within its tolerance (" + opt_result + "; " +
                   std::to_string(used) + " evaluations); the best point is in " + S.rock_path + ", the history in " +
                   S.evaluations_path + " and the output file");
}

void validate_calibrate(const Case& c) {
  const Setup S = read_setup(c);
  if (c.table("calibrate").str("restart") != "fresh") (void)read_evaluations(S.evaluations_path, fingerprint(c, S), S, c.file());
  const double steps = S.loading.max_strain / (S.loading.strain_rate_1_s * dem_step_estimate_s(S.base));
  check_dem_output(c, S.base, "dem_calibrate", static_cast<double>(S.max_evaluations) * 8.0,
                   static_cast<double>(2 * S.targets.size() + 2 + S.params.size()), steps);
}

}  // namespace

void register_dem_calibrate() {
  SchemaRegistry& r = registry();
  r.add_table(
      {"calibrate", "Calibration of dem_calibrate: search, specimens per evaluation, outputs (docs/DEM_CALIBRATION.md).",
       false, 0, 1,
       {integer("specimens", 3, 3, 100, "seeds per evaluation (specimen.seed, +1, ...); each runs every rig the targets need"),
        integer("max_evaluations", 30, 1, 100000, "evaluations of the design and the optimiser together (sensitivities extra)"),
        integer("doe_points", 4, 0, 10000, "Latin-hypercube design points run (concurrently) with the start point"),
        integer("doe_seed", 1, 0, 2147483647, "seed of the design"),
        choice("optimizer", "bobyqa", {"bobyqa", "cobyla"}, "NLopt derivative-free bounded optimiser (LN_BOBYQA, LN_COBYLA)"),
        real("initial_step", "-", 0.25, 0, 1, "optimiser's first step, as a fraction of each parameter's range", true),
        real("xtol", "-", 1e-3, 0, 1, "stop when a step changes the scaled parameters by less than this", true),
        boolean("sensitivities", true, "central differences of every target by every parameter at the best point (2 per parameter)"),
        real("sensitivity_step", "-", 0.1, 0, 0.5, "half-step of the differences, fraction of each range", true),
        choice("restart", "resume", {"resume", "fresh"},
               "resume: take the evaluations in OUT/dem_calibrate.evaluations from earlier runs; fresh: discard them"),
        text("rock_file", "", "rock file written with the best point (\"\": OUT/calibrated_rock.toml)"),
        text("rock_name", "", "name written into the rock file's header"),
        real_list("confining_pressures_Pa", "Pa", {}, 0, 1e9, 0, 20,
                  "sigma3 > 0 of the confined (biaxial) tests behind cohesion_Pa and friction_angle_deg (fitted "
                  "with the UCS test over every confined test, triaxial_peak_Pa's included)")}});
  r.add_table({"calibrate.target", "A target of dem_calibrate (mean over the specimens).", true, 1, 10,
               {choice("name", "ucs_Pa", kTargets,
                       "ucs_Pa, youngs_modulus_Pa (E50 secant), poisson_ratio, tensile_strength_Pa (Brazilian), "
                       "ucs_tensile_ratio, triaxial_peak_Pa (peak sigma1 at confinement_Pa), cohesion_Pa and "
                       "friction_angle_deg (Mohr-Coulomb over the UCS and calibrate.confining_pressures_Pa)"),
                real("value", "SI", 1.0, -1e15, 1e15, "target value (unit of the name)"),
                real("tolerance", "SI", 1.0, 0, 1e15, "accepted |achieved - value|; the misfit's scale", true),
                real("confinement_Pa", "Pa", 0.0, 0, 1e9, "triaxial_peak_Pa only: sigma3 of its biaxial test")}});
  r.add_table({"calibrate.parameter", "A micro-parameter fitted by dem_calibrate, with bounds.", true, 1, 10,
               {choice("name", "bond_strength_Pa", param_names(),
                       "modulus_Pa (E_c = E_bar), stiffness_ratio (kappa = kappa_bar), bond_strength_Pa (sigma_c = "
                       "tau_c), bond_tensile_strength_Pa, bond_shear_strength_Pa, bond_strength_spread_ratio, "
                       "bond_radius_multiplier (lambda), rolling_plastic_moment_N_m (M), free_rolling_angle_deg "
                       "(alpha_f), friction"),
                real("min", "SI", 0.0, -1e15, 1e15, "lower bound (unit of the name)"),
                real("max", "SI", 1.0, -1e15, 1e15, "upper bound; start: the rock's value if inside, else the midpoint")}});
  std::vector<std::string> t = kDemTables;
  for (const char* x : {"loading", "biaxial", "brazilian", "calibrate", "calibrate.target", "calibrate.parameter"}) t.push_back(x);
  r.add_scene({"dem_calibrate",
               "Fit DEM micro-parameters to target rock properties (UCS, E, nu, Brazilian sigma_t, their ratio, "
               "triaxial peaks, Mohr-Coulomb cohesion and friction angle): "
               "design of experiments then NLopt BOBYQA/COBYLA, >= 3 specimens per evaluation on the worker pool, "
               "restartable; writes a rock file.",
               t});
  add_scene({"dem_calibrate", [](const Case& c) { validate_calibrate(c); },
             [](const Case& c, Output& out, RunContext& ctx) { run_calibrate(c, out, ctx); }});
}

}  // namespace drillsim::app
