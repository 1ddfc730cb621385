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
#include "drillsim/dem/lab_fits.hpp"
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

struct Loading {
  double strain_rate, max_strain, drop, post_peak, sample_strain, platen_friction, platen_modulus, max_ke_ratio;
  double consolidation_tol;
  long consolidation_max_steps;
  double probe_radius = 0.0;
  long redetect = 100;
};

Loading loading(const Case& c, const DemSetup& s, bool biaxial) {
  const CaseTable& t = c.table("loading");
  Loading L{t.real("strain_rate_1_s"), t.real("max_strain"), t.real("stop_drop_fraction"), t.real("post_peak_strain"),
            t.real("sample_strain"),
            t.real("platen_friction"), t.real("platen_modulus_Pa"), t.real("max_kinetic_ratio"),
            t.real("consolidation_tolerance"), t.integer("consolidation_max_steps")};
  if (L.platen_modulus <= 0) L.platen_modulus = s.model.linear.modulus_Pa;
  if (!(L.sample_strain < L.max_strain)) t.fail("sample_strain", "< max_strain = " + format_number(L.max_strain));
  if (biaxial) {
    const CaseTable& b = c.table("biaxial");
    L.probe_radius = b.real("probe_radius_m");
    L.redetect = b.integer("redetect_every_steps");
  }
  if (L.probe_radius <= 0) L.probe_radius = s.specimen.radius_m.mean;
  return L;
}

struct TestResult {
  double sigma3 = 0.0;
  dem::CurveMetrics m;
  double max_ke_ratio = 0.0;  ///< before the peak
  bool consolidated = true;
  long consolidation_steps = 0, steps = 0;
  double particle_steps = 0.0, wall_s = 0.0;
  std::size_t tension = 0, shear = 0;
  std::string stop;
  bool interrupted = false;
  bool peak_reached = false;  ///< the stress fell after its maximum (else the test ended on the rise)
};

/// Axial platen forces (> 0 in compression) and the platen gap.
struct Platens {
  std::size_t bottom, top;
  double force_bottom(const dem::Simulation& s) const { return -s.wall_load(bottom).fy_N; }
  double force_top(const dem::Simulation& s) const { return s.wall_load(top).fy_N; }
  double gap(const dem::Simulation& s) const { return s.wall_geometry(top)[1] - s.wall_geometry(bottom)[1]; }
};

std::string mpa(double p) { return format_number(std::round(p / 1e3) / 1e3) + " MPa"; }

TestResult run_test(const Case& c, const DemSetup& s, const ObtainedSpecimen& spec, const Loading& L, double sigma3,
                    const std::string& scene, std::size_t index, std::size_t count, Output& out, RunContext& ctx,
                    SnapshotWriter* snaps) {
  TestResult r;
  r.sigma3 = sigma3;
  const std::string g = "/" + scene + "/test_" + std::to_string(index);
  const auto t0 = Clock::now();
  dem::Simulation sim(s.sim);
  sim.add_specimen(spec.specimen);
  if (s.rate_model != "none") sim.apply_rate(lab_rate_factors(s));
  const dem::Particles& p = sim.particles();
  double y0 = std::numeric_limits<double>::infinity(), y1 = -y0;
  for (std::size_t i = 0; i < p.size(); ++i) y0 = std::min(y0, p.y[i] - p.radius[i]), y1 = std::max(y1, p.y[i] + p.radius[i]);
  dem::WallLaw law;
  law.modulus_Pa = L.platen_modulus;
  law.stiffness_ratio = s.model.linear.stiffness_ratio;
  law.friction = L.platen_friction;
  law.damping_normal_ratio = law.damping_shear_ratio = s.model.damping.normal_ratio;
  Platens pl{sim.add_wall(dem::LineWall{0.0, y0, 0.0, 1.0, 0.0, 0.0, law}),
             sim.add_wall(dem::LineWall{0.0, y1, 0.0, -1.0, 0.0, 0.0, law})};
  if (sigma3 > 0) {
    dem::PressureBoundaryParams pb;
    pb.pressure_Pa = sigma3;
    pb.probe_radius_m = L.probe_radius;
    pb.redetect_every = static_cast<std::size_t>(L.redetect);
    pb.sides = dem::kSideLeft | dem::kSideRight;
    pb.dry_walls = {pl.bottom, pl.top};  // no fluid between platen and specimen
    sim.set_pressure_boundary(pb);
  }
  double dt = 0.0;
  int rolling_substeps = 1;
  try {
    dt = sim.time_step();
    rolling_substeps = sim.rolling_substeps();
  } catch (const dem::ParameterError& e) {
    throw_input_error(c, e);
  }
  const double h_initial = y1 - y0;
  const double vmax = 0.5 * L.strain_rate * h_initial;  // platen speed of the loading stage
  const std::string label = scene + (count > 1 ? " " + std::to_string(index + 1) + "/" + std::to_string(count) : "") +
                            (sigma3 > 0 ? " (sigma3 " + mpa(sigma3) + ")" : "");
  if (snaps) {
    const fs::path h5p(snaps->h5_path());
    std::string stem = h5p.stem().string();
    stem = stem.substr(0, stem.size() - std::string("_snapshots").size());
    snaps->begin_test("test_" + std::to_string(index),
                      (h5p.parent_path() / (stem + "_test_" + std::to_string(index) + ".xmf")).string(), sim);
  }
  // Frictionless platens leave the horizontal rigid-body motion free, and the chain pressure on
  // the two sides balances only to within a grain (the loaded outlines differ near the platen
  // corners): the resulting drift is removed by zeroing the specimen's horizontal momentum
  // every kDriftEvery steps (a ~1e-4 m/s drift at most between corrections). The schedule is
  // fixed in steps, so snapshots and output sampling do not change the results.
  constexpr long kDriftEvery = 100;
  const bool hold_drift = sigma3 > 0 && L.platen_friction == 0.0;
  auto remove_drift = [&]() {
    double mv = 0.0, m = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) mv += p.mass[i] * p.vx[i], m += p.mass[i];
    const double vx = mv / m;
    for (std::size_t i = 0; i < p.size(); ++i) sim.set_velocity(i, p.vx[i] - vx, p.vy[i], p.omega[i]);
  };
  long step = 0;
  auto advance = [&](long n) {
    // Step n, writing a snapshot whenever the step count crosses a multiple of snapshot_every.
    while (n > 0) {
      long chunk = n;
      if (snaps && s.snapshot_every > 0) chunk = std::min(chunk, s.snapshot_every - step % s.snapshot_every);
      if (hold_drift) chunk = std::min(chunk, kDriftEvery - step % kDriftEvery);
      sim.step(static_cast<std::size_t>(chunk));
      step += chunk;
      if (hold_drift && step % kDriftEvery == 0) remove_drift();
      n -= chunk;
      if (snaps && s.snapshot_every > 0 && step % s.snapshot_every == 0) snaps->write(sim, spec.info.porosity, step);
    }
  };
  if (snaps) snaps->write(sim, spec.info.porosity, 0);
  const double depth = dem::kDepth_m;

  // 1. Consolidation under σ3 (biaxial): each platen is servo-controlled towards σ3 with a time
  // constant of ~10 wave transits of the specimen (c = √(E_c/ρ)), capped at the loading speed.
  if (sigma3 > 0) {
    ctx.begin(label + " consolidation", static_cast<double>(L.consolidation_max_steps), "steps");
    const double wave = std::sqrt(s.model.linear.modulus_Pa / s.specimen.density_kg_m3);
    const double gain = wave / (20.0 * s.model.linear.modulus_Pa);  // [m/s per Pa]: τ = H/(2 E gain) = 10 H/c
    int ok = 0;
    r.consolidated = false;
    double w = dem::specimen_width(p, L.probe_radius);
    for (long it = 0; step < L.consolidation_max_steps; ++it) {
      if (it % 10 == 0) w = dem::specimen_width(p, L.probe_radius);  // the width changes slowly; detection costs
      const double sb = pl.force_bottom(sim) / (w * depth), st = pl.force_top(sim) / (w * depth);
      const double vb = std::clamp(gain * (sigma3 - sb), -vmax, vmax), vt = std::clamp(gain * (sigma3 - st), -vmax, vmax);
      sim.set_wall_motion(pl.bottom, 0.0, vb);
      sim.set_wall_motion(pl.top, 0.0, -vt);
      const bool near = std::abs(sb - sigma3) <= L.consolidation_tol * sigma3 && std::abs(st - sigma3) <= L.consolidation_tol * sigma3;
      const dem::Energy e = sim.energy();
      ok = near && e.kinetic() <= L.max_ke_ratio * e.elastic() ? ok + 1 : 0;
      if (ok >= 5) {
        r.consolidated = true;
        break;
      }
      advance(100);
      if (!ctx.update(static_cast<double>(step))) {
        r.interrupted = true;
        break;
      }
    }
    r.consolidation_steps = step;
    ctx.end();
  }

  // 2. Deviatoric loading at constant platen speed.
  const double h0 = pl.gap(sim), w0 = dem::specimen_width(p, L.probe_radius);
  const double v = 0.5 * L.strain_rate * h0;
  sim.set_wall_motion(pl.bottom, 0.0, v);
  sim.set_wall_motion(pl.top, 0.0, -v);
  const long per_sample = std::max(1L, std::lround(L.sample_strain / (L.strain_rate * dt)));
  SeriesWriter ser = out.series(
      g + "/series",
      {"step", "time_s", "axial_strain", "lateral_strain", "volumetric_strain", "axial_stress_Pa",
       "deviatoric_stress_Pa", "bottom_stress_Pa", "top_stress_Pa", "width_m", "height_m", "broken_tension",
       "broken_shear", "kinetic_J", "elastic_J"},
      {"-", "s", "-", "-", "-", "Pa", "Pa", "Pa", "Pa", "m", "m", "-", "-", "J", "J"},
      "deviatoric loading, compression positive; strains from the start of the loading");
  std::vector<double> ea, q, el, ke;
  double q_peak = -std::numeric_limits<double>::infinity(), e_peak = 0.0;
  std::size_t rows = 0;
  auto sample = [&]() {
    const double h = pl.gap(sim), w = dem::specimen_width(p, L.probe_radius);
    const double fb = pl.force_bottom(sim), ft = pl.force_top(sim);
    const double sa = 0.5 * (fb + ft) / (w * depth);
    const double e_a = (h0 - h) / h0, e_l = (w0 - w) / w0, e_v = 1.0 - (w * h) / (w0 * h0);
    std::size_t nt = 0, ns = 0;
    for (const auto& b : sim.breaks()) (b.mode == dem::BreakMode::Tension ? nt : ns)++;
    const dem::Energy e = sim.energy();
    ser.append({static_cast<double>(step), sim.time(), e_a, e_l, e_v, sa, sa - sigma3, fb / (w * depth),
                ft / (w * depth), w, h, static_cast<double>(nt), static_cast<double>(ns), e.kinetic(), e.elastic()});
    ++rows;
    ea.push_back(e_a);
    q.push_back(sa - sigma3);
    el.push_back(e_l);
    ke.push_back(e.elastic() > 0 ? e.kinetic() / e.elastic() : kNaN);
    r.tension = nt;
    r.shear = ns;
    if (sa - sigma3 > q_peak) {
      q_peak = sa - sigma3;
      e_peak = e_a;
    }
    return e_a;
  };
  ctx.begin(label, L.max_strain, "strain");
  double e_a = r.interrupted ? 0.0 : sample();
  while (!r.interrupted) {
    advance(per_sample);
    e_a = sample();
    // Post-peak stop: only once the peak lies beyond the first 20 samples (seating noise).
    if (q_peak > 0 && e_peak > 20 * L.sample_strain && e_a > e_peak && q.back() <= (1.0 - L.drop) * q_peak) {
      r.stop = "post-peak drop";
      break;
    }
    if (q_peak > 0 && e_peak > 20 * L.sample_strain && e_a >= e_peak + L.post_peak) {
      r.stop = "post-peak strain";
      break;
    }
    if (e_a >= L.max_strain) {
      r.stop = "max strain";
      break;
    }
    if (!ctx.update(e_a)) r.interrupted = true;
  }
  if (r.interrupted) r.stop = "interrupted";
  ctx.end();
  ser.flush();
  if (snaps && s.snapshot_every > 0 && step % s.snapshot_every != 0) snaps->write(sim, spec.info.porosity, step);
  r.steps = step;
  r.particle_steps = static_cast<double>(sim.counters().particle_steps);
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  r.m = dem::curve_metrics(ea, q, el);
  r.peak_reached = r.m.valid && r.m.peak_index + 1 < q.size() && !r.interrupted;
  // Quasi-static check over the loaded pre-peak curve (q ≥ 10 % of the peak): at the very start
  // the elastic energy is near zero and the ratio says nothing about inertia.
  double ke_max = 0.0;
  for (std::size_t k = 0; k <= r.m.peak_index && k < ke.size(); ++k)
    if (q[k] >= 0.1 * r.m.peak_q_Pa && std::isfinite(ke[k])) ke_max = std::max(ke_max, ke[k]);
  r.max_ke_ratio = ke_max;

  // Breaks: every bond failure with its time, place, mode and stresses.
  const auto& br = sim.breaks();
  Eigen::MatrixXd B(static_cast<Eigen::Index>(br.size()), 6);
  for (std::size_t k = 0; k < br.size(); ++k)
    B.row(static_cast<Eigen::Index>(k)) << br[k].time_s, br[k].x_m, br[k].y_m,
        br[k].mode == dem::BreakMode::Tension ? 1.0 : 2.0, br[k].sigma_Pa, br[k].tau_Pa;
  out.write(g + "/breaks", B, "s, m, m, -, Pa, Pa",
            "bond breaks: [time_s, x_m, y_m, mode (1 tension, 2 shear), sigma_Pa, tau_Pa]");
  out.attr(g, "confining_pressure_Pa", sigma3);
  out.attr(g, "stop_reason", r.stop);
  out.write_scalar(g + "/results/confining_pressure_Pa", sigma3, "Pa", "sigma3 on the left and right chains");
  out.write_scalar(g + "/results/peak_deviatoric_stress_Pa", r.m.peak_q_Pa, "Pa", "peak of q = sigma1 - sigma3");
  out.write_scalar(g + "/results/peak_axial_stress_Pa", r.m.peak_q_Pa + sigma3, "Pa", "sigma1 at the peak");
  out.write_scalar(g + "/results/peak_strain", r.m.peak_strain, "-", "axial strain at the peak");
  out.write_scalar(g + "/results/youngs_modulus_secant_Pa", r.m.secant_modulus_Pa, "Pa", "E50: secant at 50 % of the peak");
  out.write_scalar(g + "/results/youngs_modulus_tangent_Pa", r.m.tangent_modulus_Pa, "Pa",
                   "least-squares slope of q over pre-peak points with q in [0.3, 0.7] peak");
  out.write_scalar(g + "/results/poisson_ratio", r.m.poisson_ratio, "-", "-d(lateral strain)/d(axial strain), same window");
  out.write_scalar(g + "/results/max_kinetic_ratio", ke_max, "-", "largest kinetic/elastic energy before the peak (q >= 10 % of the peak)");
  out.write_scalar(g + "/results/time_step_s", dt, "s", "time step");
  out.write_scalar(g + "/results/rolling_substeps", static_cast<double>(rolling_substeps), "-",
                   "sub-steps of the rolling springs per time step (1: single rate)");
  out.write_scalar(g + "/results/strain_rate_1_s", L.strain_rate, "1/s", "axial strain rate");
  out.write_scalar(g + "/results/initial_height_m", h0, "m", "platen gap at the start of the loading");
  out.write_scalar(g + "/results/initial_width_m", w0, "m", "chain width at the start of the loading");
  out.write_int(g + "/results/steps", r.steps, "DEM steps of the test (consolidation included)");
  out.write_int(g + "/results/consolidation_steps", r.consolidation_steps, "DEM steps of the consolidation");
  out.write_int(g + "/results/consolidated", r.consolidated ? 1 : 0, "1: platen stress reached sigma3");
  out.write_int(g + "/results/peak_reached", r.peak_reached ? 1 : 0, "1: the stress fell after its maximum");
  out.write_int(g + "/results/broken_tension", static_cast<long>(r.tension), "bonds broken in tension");
  out.write_int(g + "/results/broken_shear", static_cast<long>(r.shear), "bonds broken in shear");
  out.write_int(g + "/results/rows", static_cast<long>(rows), "rows of the series");
  out.write_scalar(g + "/cost/wall_time_s", r.wall_s, "s", "wall time of the test");
  out.write_scalar(g + "/cost/particle_steps", r.particle_steps, "-", "sum of particles over steps");
  out.write_scalar(g + "/cost/particle_steps_per_s", r.particle_steps / std::max(r.wall_s, 1e-9), "1/s", "throughput");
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

void put_test_summary(Output& out, const std::string& k, const TestResult& r, double max_ke) {
  out.summary(k + ".confining_pressure_Pa", r.sigma3);
  out.summary(k + ".peak_deviatoric_stress_Pa", r.m.peak_q_Pa);
  out.summary(k + ".peak_axial_stress_Pa", r.m.peak_q_Pa + r.sigma3);
  out.summary(k + ".peak_strain", r.m.peak_strain);
  out.summary(k + ".youngs_modulus_secant_Pa", r.m.secant_modulus_Pa);
  out.summary(k + ".youngs_modulus_tangent_Pa", r.m.tangent_modulus_Pa);
  out.summary(k + ".poisson_ratio", r.m.poisson_ratio);
  out.summary(k + ".max_kinetic_ratio", r.max_ke_ratio);
  out.summary_bool(k + ".quasi_static", r.max_ke_ratio <= max_ke);
  out.summary(k + ".broken_tension", r.tension);
  out.summary(k + ".broken_shear", r.shear);
  out.summary(k + ".stop_reason", r.stop);
  out.summary_bool(k + ".peak_reached", r.peak_reached);
  out.summary(k + ".wall_time_s", r.wall_s);
}

void run_compression(const Case& c, Output& out, RunContext& ctx, const std::string& scene, std::vector<double> pressures) {
  DemSetup s = dem_setup(c);
  s.use_run_threads(ctx.threads(), ctx.threads_given());
  const Loading L = loading(c, s, scene == "dem_biaxial");
  const auto t0 = Clock::now();
  ctx.begin(scene + ": specimen", 0.0, "");
  const ObtainedSpecimen spec = obtain_specimen(c, s);
  ctx.end();
  write_specimen_info(out, scene, spec, s);
  out.attr("/" + scene, "threads", static_cast<double>(s.sim.threads));
  out.attr("/" + scene, "fidelity", s.fidelity);
  out.attr("/" + scene, "rate_model", s.rate_model);
  std::optional<SnapshotWriter> snaps;
  if (s.snapshot_every > 0) {
    const fs::path h5(out.h5_path());
    snaps.emplace((h5.parent_path() / (h5.stem().string() + "_" + scene + "_snapshots.h5")).string(), s.snapshot_bonds);
  }
  std::vector<TestResult> tests;
  for (std::size_t k = 0; k < pressures.size(); ++k) {
    tests.push_back(run_test(c, s, spec, L, pressures[k], scene, k, pressures.size(), out, ctx, snaps ? &*snaps : nullptr));
    out.flush();
    if (tests.back().interrupted) break;
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  double psteps = 0, steps = 0;
  for (const auto& t : tests) psteps += t.particle_steps, steps += static_cast<double>(t.steps);
  const std::string S = scene + ".";
  out.summary(S + "particles", spec.specimen.size());
  out.summary(S + "bonds", spec.specimen.bonds.size());
  out.summary(S + "porosity", spec.info.porosity);
  out.summary(S + "specimen_width_m", s.specimen.width_m);
  out.summary(S + "specimen_height_m", s.specimen.height_m);
  out.summary(S + "mean_radius_m", s.specimen.radius_m.mean);
  out.summary(S + "fidelity", s.fidelity);
  out.summary(S + "specimen_source", spec.source);
  out.summary(S + "specimen_file", spec.path);
  if (!spec.matches_case) {
    const std::string w = "the specimen file was generated with other parameters than this case's";
    out.summary(S + "warning", w);
    out.warning(scene, w);
  }
  out.summary(S + "strain_rate_1_s", L.strain_rate);
  if (!tests.empty()) {
    const TestResult& u = tests.front();
    if (scene == "dem_ucs") {
      out.summary(S + "ucs_Pa", u.m.peak_q_Pa);
      out.summary(S + "peak_strain", u.m.peak_strain);
      out.summary(S + "youngs_modulus_secant_Pa", u.m.secant_modulus_Pa);
      out.summary(S + "youngs_modulus_tangent_Pa", u.m.tangent_modulus_Pa);
      out.summary(S + "poisson_ratio", u.m.poisson_ratio);
      out.summary(S + "max_kinetic_ratio", u.max_ke_ratio);
      out.summary_bool(S + "quasi_static", u.max_ke_ratio <= L.max_ke_ratio);
      out.summary(S + "broken_tension", u.tension);
      out.summary(S + "broken_shear", u.shear);
      out.summary(S + "stop_reason", u.stop);
      out.summary_bool(S + "peak_reached", u.peak_reached);
    } else {
      // Headline numbers from the least confined test (the UCS when σ3 = 0 is in the list).
      const auto lo = std::min_element(tests.begin(), tests.end(),
                                       [](const TestResult& a, const TestResult& b) { return a.sigma3 < b.sigma3; });
      if (lo->sigma3 == 0.0) out.summary(S + "ucs_Pa", lo->m.peak_q_Pa);
      out.summary(S + "youngs_modulus_secant_Pa", lo->m.secant_modulus_Pa);
      out.summary(S + "youngs_modulus_tangent_Pa", lo->m.tangent_modulus_Pa);
      out.summary(S + "poisson_ratio", lo->m.poisson_ratio);
      double ke = 0.0;
      for (const auto& t : tests) ke = std::max(ke, t.max_ke_ratio);
      out.summary(S + "max_kinetic_ratio", ke);
      out.summary_bool(S + "quasi_static", ke <= L.max_ke_ratio);
      for (std::size_t k = 0; k < tests.size(); ++k) put_test_summary(out, S + "test_" + std::to_string(k), tests[k], L.max_ke_ratio);
    }
  }
  if (scene == "dem_biaxial") {
    std::vector<double> s3, s1;
    for (const auto& t : tests)
      if (t.peak_reached) s3.push_back(t.sigma3), s1.push_back(t.m.peak_q_Pa + t.sigma3);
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
  out.summary(S + "tests", tests.size());
  out.summary(S + "steps", steps);
  out.summary(S + "particle_steps", psteps);
  out.summary(S + "wall_time_s", wall);
  out.summary(S + "specimen_generation_wall_s", spec.source == "generated" ? spec.info.generation_wall_s : 0.0);
  double test_wall = 0;
  for (const auto& t : tests) test_wall += t.wall_s;
  out.summary(S + "particle_steps_per_s", psteps / std::max(test_wall, 1e-9));
  out.summary(S + "threads", s.sim.threads);
  if (snaps) {
    out.summary(S + "snapshots", snaps->snapshots());
    out.summary(S + "snapshots_h5", fs::path(snaps->h5_path()).filename().string());
    if (!snaps->xmf_paths().empty()) out.summary(S + "snapshots_xmf", fs::path(snaps->xmf_paths().front()).filename().string());
  }
}

void validate_compression(const Case& c, bool biaxial) {
  const DemSetup s = dem_setup(c);
  const Loading L = loading(c, s, biaxial);
  const double tests = biaxial ? static_cast<double>(c.table("biaxial").list("confining_pressures_Pa").size()) : 1.0;
  const double steps = L.max_strain / (L.strain_rate * dem_step_estimate_s(s));  // to max_strain at most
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
  add_scene({"dem_ucs", [](const Case& c) { validate_compression(c, false); },
             [](const Case& c, Output& out, RunContext& ctx) { run_compression(c, out, ctx, "dem_ucs", {0.0}); }});
  add_scene({"dem_biaxial", [](const Case& c) { validate_compression(c, true); },
             [](const Case& c, Output& out, RunContext& ctx) {
               run_compression(c, out, ctx, "dem_biaxial", c.table("biaxial").list("confining_pressures_Pa"));
             }});
}

}  // namespace drillsim::app
