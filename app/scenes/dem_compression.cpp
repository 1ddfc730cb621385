// DEM lab tests: dem_ucs (uniaxial compression) and dem_biaxial (2D triaxial: rigid platens
// under strain control, lateral confinement by the pressure boundary on the left and right
// surface chains, one test per confining pressure, Mohr–Coulomb fit over them).
//
// Sign convention of the outputs (rock mechanics): compressive stress and shortening positive.
// σ_axial = mean platen force / (current width × t); q = σ_axial − σ3; ε_axial = (H0 − H)/H0
// from the platen gap; ε_lateral = (W0 − W)/W0 from the surface-chain width (negative when the
// specimen widens); ε_vol = 1 − WH/(W0H0) (area strain, negative = dilation). H0, W0 are taken
// at the start of the deviatoric loading (after the consolidation under σ3).
#include "dem_case.hpp"
#include "drillsim/dem/lab_tests.hpp"
#include "dem_snapshots.hpp"
#include "dem_specimen.hpp"
#include "drillsim/app/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <optional>

namespace drillsim::app {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

dem::PlatenLoading lab_loading(const Case& c, const DemSetup& s, bool biaxial) {
  const CaseTable& t = c.table("loading");
  dem::PlatenLoading L;
  L.strain_rate_1_s = t.real("strain_rate_1_s");
  L.max_strain = t.real("max_strain");
  L.stop_drop_fraction = t.real("stop_drop_fraction");
  L.post_peak_strain = t.real("post_peak_strain");
  L.sample_strain = t.real("sample_strain");
  L.max_kinetic_ratio = t.real("max_kinetic_ratio");
  L.consolidation_tolerance = t.real("consolidation_tolerance");
  L.consolidation_max_steps = t.integer("consolidation_max_steps");
  L.platen.modulus_Pa = t.real("platen_modulus_Pa") > 0 ? t.real("platen_modulus_Pa") : s.model.linear.modulus_Pa;
  L.platen.stiffness_ratio = s.model.linear.stiffness_ratio;
  L.platen.friction = t.real("platen_friction");
  L.platen.damping_normal_ratio = L.platen.damping_shear_ratio = s.model.damping.normal_ratio;
  L.density_kg_m3 = s.specimen.density_kg_m3;
  if (!(L.sample_strain < L.max_strain)) t.fail("sample_strain", "< max_strain = " + format_number(L.max_strain));
  if (biaxial) {
    const CaseTable& b = c.table("biaxial");
    L.probe_radius_m = b.real("probe_radius_m");
    L.redetect_every = b.integer("redetect_every_steps");
  }
  if (L.probe_radius_m <= 0) L.probe_radius_m = s.specimen.radius_m.mean;
  return L;
}

namespace {

struct TestResult {
  dem::LabResult lab;
  double wall_s = 0.0;
};

std::string mpa(double p) { return format_number(std::round(p / 1e3) / 1e3) + " MPa"; }

/// Observer of a rig test: progress through ctx, rows into the series, snapshots.
dem::LabObserver observer(const DemSetup& s, const ObtainedSpecimen& spec, const std::string& label, const std::string& test,
                          RunContext& ctx, SnapshotWriter* snaps, SeriesWriter& ser, std::size_t& rows) {
  dem::LabObserver o;
  o.begin_phase = [&ctx, label](const std::string& phase, double total, const std::string& unit) {
    ctx.begin(phase == "consolidation" ? label + " consolidation" : label, total, unit);
  };
  o.progress = [&ctx](double v) { return ctx.update(v); };
  o.end_phase = [&ctx]() { ctx.end(); };
  o.sample = [&ser, &rows](const std::vector<double>& row) {
    ser.append(row);
    ++rows;
  };
  if (snaps) {
    const double porosity = spec.info.porosity;
    o.started = [snaps, test, porosity](const dem::Simulation& sim) {
      const fs::path h5p(snaps->h5_path());
      std::string stem = h5p.stem().string();
      stem = stem.substr(0, stem.size() - std::string("_snapshots").size());
      snaps->begin_test(test, (h5p.parent_path() / (stem + "_" + test + ".xmf")).string(), sim);
      snaps->write(sim, porosity, 0);
    };
    o.snapshot_every = s.snapshot_every;
    o.snapshot = [snaps, porosity](const dem::Simulation& sim, long step) { snaps->write(sim, porosity, step); };
  }
  return o;
}

/// Bond breaks and the common scalars of one rig test under group g.
void write_lab_common(Output& out, const std::string& g, const dem::LabResult& r, double wall_s, std::size_t rows,
                      double strain_rate) {
  const auto& br = r.breaks;
  Eigen::MatrixXd B(static_cast<Eigen::Index>(br.size()), 6);
  for (std::size_t k = 0; k < br.size(); ++k)
    B.row(static_cast<Eigen::Index>(k)) << br[k].time_s, br[k].x_m, br[k].y_m,
        br[k].mode == dem::BreakMode::Tension ? 1.0 : 2.0, br[k].sigma_Pa, br[k].tau_Pa;
  out.write(g + "/breaks", B, "s, m, m, -, Pa, Pa",
            "bond breaks: [time_s, x_m, y_m, mode (1 tension, 2 shear), sigma_Pa, tau_Pa]");
  out.attr(g, "stop_reason", r.stop);
  out.write_scalar(g + "/results/max_kinetic_ratio", r.max_kinetic_ratio, "-",
                   "largest kinetic/elastic energy before the peak (q >= 10 % of the peak)");
  out.write_scalar(g + "/results/time_step_s", r.time_step_s, "s", "time step");
  out.write_scalar(g + "/results/rolling_substeps", static_cast<double>(r.rolling_substeps), "-",
                   "sub-steps of the rolling springs per time step (1: single rate)");
  out.write_scalar(g + "/results/strain_rate_1_s", strain_rate, "1/s", "axial strain rate");
  out.write_int(g + "/results/steps", r.steps, "DEM steps of the test (consolidation included)");
  out.write_int(g + "/results/peak_reached", r.peak_reached ? 1 : 0, "1: the stress fell after its maximum");
  out.write_int(g + "/results/broken_tension", static_cast<long>(r.broken_tension), "bonds broken in tension");
  out.write_int(g + "/results/broken_shear", static_cast<long>(r.broken_shear), "bonds broken in shear");
  out.write_int(g + "/results/rows", static_cast<long>(rows), "rows of the series");
  out.write_scalar(g + "/cost/wall_time_s", wall_s, "s", "wall time of the test");
  out.write_scalar(g + "/cost/particle_steps", r.particle_steps, "-", "sum of particles over steps");
  out.write_scalar(g + "/cost/particle_steps_per_s", r.particle_steps / std::max(wall_s, 1e-9), "1/s", "throughput");
}

TestResult run_test(const Case& c, const DemSetup& s, const ObtainedSpecimen& spec, const dem::PlatenLoading& L,
                    double sigma3, const std::string& scene, std::size_t index, std::size_t count, Output& out,
                    RunContext& ctx, SnapshotWriter* snaps) {
  TestResult r;
  const std::string test = "test_" + std::to_string(index), g = "/" + scene + "/" + test;
  const auto t0 = Clock::now();
  const std::string label = scene + (count > 1 ? std::string(" ") + std::to_string(index + 1) + "/" + std::to_string(count) : "") +
                            (sigma3 > 0 ? " (sigma3 " + mpa(sigma3) + ")" : "");
  SeriesWriter ser = out.series(g + "/series", dem::kCompressionColumns, dem::kCompressionUnits,
                                "deviatoric loading, compression positive; strains from the start of the loading");
  std::size_t rows = 0;
  const dem::LabObserver obs = observer(s, spec, label, test, ctx, snaps, ser, rows);
  std::optional<dem::RateFactors> rate;
  if (s.rate.kind != dem::RateModel::None) rate = lab_rate_factors(s);
  try {
    r.lab = dem::compression_test(s.sim, spec.specimen, L, sigma3, rate, obs);
  } catch (const dem::ParameterError& e) {
    throw_input_error(c, e);
  }
  ser.flush();
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const dem::LabResult& l = r.lab;
  const dem::CurveMetrics& m = l.metrics;
  write_lab_common(out, g, l, r.wall_s, rows, L.strain_rate_1_s);
  out.attr(g, "confining_pressure_Pa", sigma3);
  out.write_scalar(g + "/results/confining_pressure_Pa", sigma3, "Pa", "sigma3 on the left and right chains");
  out.write_scalar(g + "/results/peak_deviatoric_stress_Pa", m.peak_q_Pa, "Pa", "peak of q = sigma1 - sigma3");
  out.write_scalar(g + "/results/peak_axial_stress_Pa", m.peak_q_Pa + sigma3, "Pa", "sigma1 at the peak");
  out.write_scalar(g + "/results/peak_strain", m.peak_strain, "-", "axial strain at the peak");
  out.write_scalar(g + "/results/youngs_modulus_secant_Pa", m.secant_modulus_Pa, "Pa", "E50: secant at 50 % of the peak");
  out.write_scalar(g + "/results/youngs_modulus_tangent_Pa", m.tangent_modulus_Pa, "Pa",
                   "least-squares slope of q over pre-peak points with q in [0.3, 0.7] peak");
  out.write_scalar(g + "/results/poisson_ratio", m.poisson_ratio, "-", "-d(lateral strain)/d(axial strain), same window");
  out.write_scalar(g + "/results/initial_height_m", l.initial_height_m, "m", "platen gap at the start of the loading");
  out.write_scalar(g + "/results/initial_width_m", l.initial_width_m, "m", "chain width at the start of the loading");
  out.write_int(g + "/results/consolidation_steps", l.consolidation_steps, "DEM steps of the consolidation");
  out.write_int(g + "/results/consolidated", l.consolidated ? 1 : 0, "1: platen stress reached sigma3");
  return r;
}

void write_specimen_info(Output& out, const std::string& scene, const ObtainedSpecimen& o, const DemSetup& s) {
  const std::string g = "/" + scene + "/specimen";
  out.write_scalar(g + "/porosity", o.info.porosity, "-", "1 - sum(pi R^2)/(W H) of the packing");
  out.write_scalar(g + "/coordination", o.info.coordination, "-", "mean contacts per particle before bonding");
  out.write_int(g + "/particles", static_cast<long>(o.specimen.size()), "particles");
  out.write_int(g + "/bonds", static_cast<long>(o.specimen.bonds.size()), "parallel bonds");
  out.write_scalar(g + "/width_m", s.specimen.width_m, "m", "generation box width");
  out.write_scalar(g + "/height_m", s.specimen.height_m, "m", "generation box height");
  out.write_scalar(g + "/mean_radius_m", s.specimen.radius_m.mean, "m", "mean radius of the distribution");
  out.write_string(g + "/parameters", o.info.parameters, "generating parameters (canonical text; hashed)");
  out.attr(g, "hash", o.info.hash);
  out.attr(g, "source", o.source);
  out.attr(g, "file", o.path);
  out.attr(g, "generated_by", o.info.code_version);
  out.write_scalar("/" + scene + "/cost/specimen_generation_wall_s", o.info.generation_wall_s, "s",
                   "wall time of the generation (when it was generated)");
}

/// The lab scene's specimen (generated, cached or loaded), its description and the scene's
/// attributes written.
ObtainedSpecimen lab_specimen(const Case& c, const DemSetup& s, const std::string& scene, Output& out, RunContext& ctx) {
  ctx.begin(scene + ": specimen", 0.0, "");
  ObtainedSpecimen spec = obtain_specimen(c, s);
  ctx.end();
  write_specimen_info(out, scene, spec, s);
  out.attr("/" + scene, "threads", static_cast<double>(s.sim.threads));
  out.attr("/" + scene, "fidelity", s.fidelity);
  out.attr("/" + scene, "rate_model", dem::rate_model_name(s.rate.kind));
  return spec;
}

/// OUT/<name>_<scene>_snapshots.h5 beside the run's HDF5 file.
std::string snapshot_path(const Output& out, const std::string& scene) {
  const fs::path h5(out.h5_path());
  return (h5.parent_path() / (h5.stem().string() + "_" + scene + "_snapshots.h5")).string();
}

/// Summary lines every lab scene writes about its setup: grain size, fidelity, where the
/// specimen came from (with a warning when its file does not match the case), strain rate.
void put_setup_summary(Output& out, const std::string& scene, const ObtainedSpecimen& spec, const DemSetup& s,
                       const dem::PlatenLoading& L) {
  const std::string S = scene + ".";
  out.summary(S + "mean_radius_m", s.specimen.radius_m.mean);
  out.summary(S + "fidelity", s.fidelity);
  out.summary(S + "specimen_source", spec.source);
  out.summary(S + "specimen_file", spec.path);
  if (!spec.matches_case) {
    const std::string w = "the specimen file was generated with other parameters than this case's";
    out.summary(S + "warning", w);
    out.warning(scene, w);
  }
  out.summary(S + "strain_rate_1_s", L.strain_rate_1_s);
}

/// Threads and the snapshot files of a lab scene.
void put_threads_summary(Output& out, const std::string& S, const DemSetup& s, const SnapshotWriter* snaps) {
  out.summary(S + "threads", s.sim.threads);
  if (snaps) {
    out.summary(S + "snapshots", snaps->snapshots());
    out.summary(S + "snapshots_h5", fs::path(snaps->h5_path()).filename().string());
    if (!snaps->xmf_paths().empty()) out.summary(S + "snapshots_xmf", fs::path(snaps->xmf_paths().front()).filename().string());
  }
}

void put_test_summary(Output& out, const std::string& k, const TestResult& r, double max_ke) {
  out.summary(k + ".confining_pressure_Pa", r.lab.sigma3_Pa);
  out.summary(k + ".peak_deviatoric_stress_Pa", r.lab.metrics.peak_q_Pa);
  out.summary(k + ".peak_axial_stress_Pa", r.lab.metrics.peak_q_Pa + r.lab.sigma3_Pa);
  out.summary(k + ".peak_strain", r.lab.metrics.peak_strain);
  out.summary(k + ".youngs_modulus_secant_Pa", r.lab.metrics.secant_modulus_Pa);
  out.summary(k + ".youngs_modulus_tangent_Pa", r.lab.metrics.tangent_modulus_Pa);
  out.summary(k + ".poisson_ratio", r.lab.metrics.poisson_ratio);
  out.summary(k + ".max_kinetic_ratio", r.lab.max_kinetic_ratio);
  out.summary_bool(k + ".quasi_static", r.lab.max_kinetic_ratio <= max_ke);
  out.summary(k + ".broken_tension", r.lab.broken_tension);
  out.summary(k + ".broken_shear", r.lab.broken_shear);
  out.summary(k + ".stop_reason", r.lab.stop);
  out.summary_bool(k + ".peak_reached", r.lab.peak_reached);
  out.summary(k + ".wall_time_s", r.wall_s);
}

/// dem_ucs: the single test's curve metrics and stop.
void summarize_ucs(Output& out, const std::string& S, const TestResult& u, const dem::PlatenLoading& L) {
  out.summary(S + "ucs_Pa", u.lab.metrics.peak_q_Pa);
  out.summary(S + "peak_strain", u.lab.metrics.peak_strain);
  out.summary(S + "youngs_modulus_secant_Pa", u.lab.metrics.secant_modulus_Pa);
  out.summary(S + "youngs_modulus_tangent_Pa", u.lab.metrics.tangent_modulus_Pa);
  out.summary(S + "poisson_ratio", u.lab.metrics.poisson_ratio);
  out.summary(S + "max_kinetic_ratio", u.lab.max_kinetic_ratio);
  out.summary_bool(S + "quasi_static", u.lab.max_kinetic_ratio <= L.max_kinetic_ratio);
  out.summary(S + "broken_tension", u.lab.broken_tension);
  out.summary(S + "broken_shear", u.lab.broken_shear);
  out.summary(S + "stop_reason", u.lab.stop);
  out.summary_bool(S + "peak_reached", u.lab.peak_reached);
}

/// dem_biaxial: headline numbers from the least confined test (the UCS when σ3 = 0 is in the
/// list), then each test's.
void summarize_confined(Output& out, const std::string& S, const std::vector<TestResult>& tests, const dem::PlatenLoading& L) {
  const auto lo = std::min_element(tests.begin(), tests.end(),
                                   [](const TestResult& a, const TestResult& b) { return a.lab.sigma3_Pa < b.lab.sigma3_Pa; });
  if (lo->lab.sigma3_Pa == 0.0) out.summary(S + "ucs_Pa", lo->lab.metrics.peak_q_Pa);
  out.summary(S + "youngs_modulus_secant_Pa", lo->lab.metrics.secant_modulus_Pa);
  out.summary(S + "youngs_modulus_tangent_Pa", lo->lab.metrics.tangent_modulus_Pa);
  out.summary(S + "poisson_ratio", lo->lab.metrics.poisson_ratio);
  double ke = 0.0;
  for (const auto& t : tests) ke = std::max(ke, t.lab.max_kinetic_ratio);
  out.summary(S + "max_kinetic_ratio", ke);
  out.summary_bool(S + "quasi_static", ke <= L.max_kinetic_ratio);
  for (std::size_t k = 0; k < tests.size(); ++k) put_test_summary(out, S + "test_" + std::to_string(k), tests[k], L.max_kinetic_ratio);
}

/// dem_biaxial: the Mohr-Coulomb line through the peaks of the tests that reached theirs
/// (dem::fit_mohr_coulomb).
void write_mohr_coulomb(Output& out, const std::string& S, const std::vector<TestResult>& tests) {
  std::vector<double> s3, s1;
  for (const auto& t : tests)
    if (t.lab.peak_reached) s3.push_back(t.lab.sigma3_Pa), s1.push_back(t.lab.metrics.peak_q_Pa + t.lab.sigma3_Pa);
  const dem::MohrCoulombFit f = dem::fit_mohr_coulomb(s3, s1);
  const std::string m = "/dem_biaxial/mohr_coulomb/";
  out.write(m + "sigma3_Pa", s3, "Pa", "confining pressure of each test that reached its peak");
  out.write(m + "sigma1_peak_Pa", s1, "Pa", "peak axial stress of each test that reached its peak");
  out.write_scalar(m + "intercept_Pa", f.valid ? f.intercept_Pa : kNaN, "Pa", "a in sigma1 = a + b sigma3 (the fitted UCS)");
  out.write_scalar(m + "slope", f.valid ? f.slope : kNaN, "-", "b = (1 + sin phi)/(1 - sin phi)");
  out.write_scalar(m + "cohesion_Pa", f.valid ? f.cohesion_Pa : kNaN, "Pa", "c = a / (2 sqrt(b))");
  out.write_scalar(m + "friction_angle_deg", f.valid ? f.friction_angle_deg : kNaN, "deg", "phi = asin((b - 1)/(b + 1))");
  out.write_scalar(m + "residual_rms_Pa", f.valid ? f.residual_rms_Pa : kNaN, "Pa", "RMS of the sigma1 residuals");
  out.write_int(m + "points", static_cast<long>(s3.size()), "tests in the fit");
  if (f.valid) {
    out.summary(S + "cohesion_Pa", f.cohesion_Pa);
    out.summary(S + "friction_angle_deg", f.friction_angle_deg);
    out.summary(S + "mohr_coulomb_intercept_Pa", f.intercept_Pa);
    out.summary(S + "mohr_coulomb_residual_rms_Pa", f.residual_rms_Pa);
  } else {
    out.summary(S + "mohr_coulomb", s3.size() < 2 ? "needs >= 2 tests that reached their peak" : "no friction (slope <= 1)");
  }
}

void run_compression(const Case& c, Output& out, RunContext& ctx, const std::string& scene, std::vector<double> pressures) {
  DemSetup s = dem_setup(c);
  s.use_run_threads(ctx.threads(), ctx.threads_given());
  const dem::PlatenLoading L = lab_loading(c, s, scene == "dem_biaxial");
  const auto t0 = Clock::now();
  const ObtainedSpecimen spec = lab_specimen(c, s, scene, out, ctx);
  std::optional<SnapshotWriter> snaps;
  if (s.snapshot_every > 0) snaps.emplace(snapshot_path(out, scene), s.snapshot_bonds);
  std::vector<TestResult> tests;
  for (std::size_t k = 0; k < pressures.size(); ++k) {
    tests.push_back(run_test(c, s, spec, L, pressures[k], scene, k, pressures.size(), out, ctx, snaps ? &*snaps : nullptr));
    out.flush();
    if (tests.back().lab.interrupted) break;
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::string S = scene + ".";
  out.summary(S + "particles", spec.specimen.size());
  out.summary(S + "bonds", spec.specimen.bonds.size());
  out.summary(S + "porosity", spec.info.porosity);
  out.summary(S + "specimen_width_m", s.specimen.width_m);
  out.summary(S + "specimen_height_m", s.specimen.height_m);
  put_setup_summary(out, scene, spec, s, L);
  if (!tests.empty() && scene == "dem_ucs") summarize_ucs(out, S, tests.front(), L);
  if (!tests.empty() && scene != "dem_ucs") summarize_confined(out, S, tests, L);
  if (scene == "dem_biaxial") write_mohr_coulomb(out, S, tests);
  double psteps = 0, steps = 0, test_wall = 0;
  for (const auto& t : tests) psteps += t.lab.particle_steps, steps += static_cast<double>(t.lab.steps), test_wall += t.wall_s;
  out.summary(S + "tests", tests.size());
  out.summary(S + "steps", steps);
  out.summary(S + "particle_steps", psteps);
  out.summary(S + "wall_time_s", wall);
  out.summary(S + "specimen_generation_wall_s", spec.source == "generated" ? spec.info.generation_wall_s : 0.0);
  out.summary(S + "particle_steps_per_s", psteps / std::max(test_wall, 1e-9));
  put_threads_summary(out, S, s, snaps ? &*snaps : nullptr);
}

}  // namespace

double brazilian_diameter(const Case& c, const DemSetup& s) {
  const CaseTable& b = c.table("brazilian");
  const double d = b.real("diameter_m"), side = std::min(s.specimen.width_m, s.specimen.height_m);
  if (d > side)
    b.fail("diameter_m", "<= min(specimen.width_m, specimen.height_m) = " + format_number(side) + " [m]",
           "the disk is cut from the generated specimen");
  if (d > 0 && d < 8.0 * s.specimen.radius_m.mean)
    b.fail("diameter_m", ">= 8 mean particle radii = " + format_number(8.0 * s.specimen.radius_m.mean) + " [m] (or 0)",
           "fewer grains across do not make a disk");
  return d > 0 ? d : side;
}

namespace {

void run_brazilian(const Case& c, Output& out, RunContext& ctx) {
  const std::string scene = "dem_brazilian", S = scene + ".", g = "/" + scene + "/test_0";
  DemSetup s = dem_setup(c);
  s.use_run_threads(ctx.threads(), ctx.threads_given());
  dem::PlatenLoading L = lab_loading(c, s, false);
  L.platen.friction = c.table("brazilian").real("platen_friction");
  const double diameter = brazilian_diameter(c, s);
  const auto t0 = Clock::now();
  const ObtainedSpecimen spec = lab_specimen(c, s, scene, out, ctx);
  dem::Specimen disk;
  try {
    disk = dem::brazilian_disk(spec.specimen, diameter);
  } catch (const dem::ParameterError& e) {
    c.table("brazilian").fail("diameter_m", "a disk of >= 10 whole particles inside the generated specimen", e.what());
  }
  std::optional<SnapshotWriter> snaps;
  if (s.snapshot_every > 0) snaps.emplace(snapshot_path(out, scene), s.snapshot_bonds);
  SeriesWriter ser = out.series(g + "/series", dem::kBrazilianColumns, dem::kBrazilianUnits,
                                "diametral loading of the disk: platen approach, mean platen force per 1 m depth, "
                                "sigma_t = 2F/(pi D t)");
  std::size_t rows = 0;
  const dem::LabObserver obs = observer(s, spec, scene, "test_0", ctx, snaps ? &*snaps : nullptr, ser, rows);
  std::optional<dem::RateFactors> rate;
  if (s.rate.kind != dem::RateModel::None) rate = lab_rate_factors(s);
  const auto t1 = Clock::now();
  dem::LabResult r;
  try {
    r = dem::brazilian_test(s.sim, disk, L, rate, obs);
  } catch (const dem::ParameterError& e) {
    throw_input_error(c, e);
  }
  ser.flush();
  const double test_wall = std::chrono::duration<double>(Clock::now() - t1).count();
  const dem::CurveMetrics& m = r.metrics;
  const double D = r.initial_height_m, f_peak = m.peak_q_Pa * std::numbers::pi * D * dem::kDepth_m / 2.0;
  write_lab_common(out, g, r, test_wall, rows, L.strain_rate_1_s);
  out.write_scalar(g + "/results/tensile_strength_Pa", m.peak_q_Pa, "Pa", "sigma_t = 2 F_peak/(pi D t), t = 1 m");
  out.write_scalar(g + "/results/peak_force_N", f_peak, "N", "peak mean platen force per 1 m depth");
  out.write_scalar(g + "/results/peak_strain", m.peak_strain, "-", "platen approach / D at the peak");
  out.write_scalar(g + "/results/diameter_m", D, "m", "D: the platen gap at the start (the disk's height)");
  out.write_scalar(g + "/results/stiffness_Pa", m.tangent_modulus_Pa, "Pa",
                   "least-squares slope of sigma_t over the platen strain, pre-peak, sigma_t in [0.3, 0.7] peak");
  out.write_int(g + "/results/particles", static_cast<long>(disk.size()), "particles of the disk");
  out.write_int(g + "/results/bonds", static_cast<long>(disk.bonds.size()), "bonds of the disk");
  out.flush();
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  out.summary(S + "particles", disk.size());
  out.summary(S + "bonds", disk.bonds.size());
  out.summary(S + "specimen_particles", spec.specimen.size());
  out.summary(S + "porosity", spec.info.porosity);
  out.summary(S + "diameter_m", D);
  put_setup_summary(out, scene, spec, s, L);
  out.summary(S + "tensile_strength_Pa", m.peak_q_Pa);
  out.summary(S + "peak_force_N", f_peak);
  out.summary(S + "peak_strain", m.peak_strain);
  out.summary(S + "max_kinetic_ratio", r.max_kinetic_ratio);
  out.summary_bool(S + "quasi_static", r.quasi_static(L.max_kinetic_ratio));
  out.summary(S + "broken_tension", r.broken_tension);
  out.summary(S + "broken_shear", r.broken_shear);
  out.summary(S + "stop_reason", r.stop);
  out.summary_bool(S + "peak_reached", r.peak_reached);
  out.summary(S + "steps", static_cast<double>(r.steps));
  out.summary(S + "particle_steps", r.particle_steps);
  out.summary(S + "wall_time_s", wall);
  out.summary(S + "specimen_generation_wall_s", spec.source == "generated" ? spec.info.generation_wall_s : 0.0);
  out.summary(S + "particle_steps_per_s", r.particle_steps / std::max(test_wall, 1e-9));
  put_threads_summary(out, S, s, snaps ? &*snaps : nullptr);
}

void validate_brazilian(const Case& c) {
  const DemSetup s = dem_setup(c);
  const dem::PlatenLoading L = lab_loading(c, s, false);
  (void)brazilian_diameter(c, s);
  const double steps = L.max_strain / (L.strain_rate_1_s * dem_step_estimate_s(s));
  check_dem_output(c, s, "dem_brazilian", L.max_strain / L.sample_strain + 1, 12.0, steps);
}

void validate_compression(const Case& c, bool biaxial) {
  const DemSetup s = dem_setup(c);
  const dem::PlatenLoading L = lab_loading(c, s, biaxial);
  const double tests = biaxial ? static_cast<double>(c.table("biaxial").list("confining_pressures_Pa").size()) : 1.0;
  const double steps = L.max_strain / (L.strain_rate_1_s * dem_step_estimate_s(s));  // to max_strain at most
  check_dem_output(c, s, biaxial ? "dem_biaxial" : "dem_ucs", tests * (L.max_strain / L.sample_strain + 1), 15.0,
                   tests * steps);
}

}  // namespace

void register_dem_scenes() {
  SchemaRegistry& r = registry();
  register_dem_tables(r);
  std::vector<std::string> t = kDemTables;
  t.push_back("loading");
  r.add_scene({"dem_ucs",
               "DEM uniaxial compression of a bonded specimen between rigid platens: stress-strain, UCS, "
               "Young's modulus, Poisson ratio, broken bonds.",
               t});
  std::vector<std::string> tb = t;
  tb.push_back("biaxial");
  r.add_scene({"dem_biaxial",
               "DEM 2D triaxial (biaxial) tests: platens under strain control, lateral pressure on the surface "
               "chains, one test per confining pressure, Mohr-Coulomb fit.",
               tb});
  std::vector<std::string> tz = t;
  tz.push_back("brazilian");
  r.add_scene({"dem_brazilian",
               "DEM Brazilian (indirect tensile) test: a disk cut from the generated specimen, loaded "
               "diametrically between rigid platens; splitting tensile strength sigma_t = 2F/(pi D t).",
               tz});
  add_scene({"dem_brazilian", [](const Case& c) { validate_brazilian(c); },
             [](const Case& c, Output& out, RunContext& ctx) { run_brazilian(c, out, ctx); }});
  add_scene({"dem_ucs", [](const Case& c) { validate_compression(c, false); },
             [](const Case& c, Output& out, RunContext& ctx) { run_compression(c, out, ctx, "dem_ucs", {0.0}); }});
  add_scene({"dem_biaxial", [](const Case& c) { validate_compression(c, true); },
             [](const Case& c, Output& out, RunContext& ctx) {
               run_compression(c, out, ctx, "dem_biaxial", c.table("biaxial").list("confining_pressures_Pa"));
             }});
}

}  // namespace drillsim::app
