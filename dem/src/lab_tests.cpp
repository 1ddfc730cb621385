// Laboratory rigs: compression (uniaxial, biaxial) and Brazilian tests (drillsim/dem/lab_tests.hpp).
#include "drillsim/dem/lab_tests.hpp"
#include "drillsim/dem/error.hpp"
#include "drillsim/dem/pressure.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace drillsim::dem {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Axial platen forces (> 0 in compression) and the platen gap.
struct Platens {
  std::size_t bottom, top;
  double force_bottom(const Simulation& s) const { return -s.wall_load(bottom).fy_N; }
  double force_top(const Simulation& s) const { return s.wall_load(top).fy_N; }
  double gap(const Simulation& s) const { return s.wall_geometry(top)[1] - s.wall_geometry(bottom)[1]; }
};

/// Platens touching the particles' lowest and highest points.
Platens add_platens(Simulation& sim, const WallLaw& law) {
  const Particles& p = sim.particles();
  double y0 = std::numeric_limits<double>::infinity(), y1 = -y0;
  for (std::size_t i = 0; i < p.size(); ++i) y0 = std::min(y0, p.y[i] - p.radius[i]), y1 = std::max(y1, p.y[i] + p.radius[i]);
  return {sim.add_wall(LineWall{0.0, y0, 0.0, 1.0, 0.0, 0.0, law}), sim.add_wall(LineWall{0.0, y1, 0.0, -1.0, 0.0, 0.0, law})};
}

/// Stepping with the observer's snapshots and (optionally) a fixed drift-removal schedule.
struct Stepper {
  Simulation& sim;
  const LabObserver& obs;
  bool hold_drift = false;
  long step = 0;
  static constexpr long kDriftEvery = 100;
  bool snapping() const { return obs.snapshot && obs.snapshot_every > 0; }
  void remove_drift() {
    const Particles& p = sim.particles();
    double mv = 0.0, m = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) mv += p.mass[i] * p.vx[i], m += p.mass[i];
    const double vx = mv / m;
    for (std::size_t i = 0; i < p.size(); ++i) sim.set_velocity(i, p.vx[i] - vx, p.vy[i], p.omega[i]);
  }
  // Step n, snapshotting whenever the step count crosses a multiple of snapshot_every; chunks
  // never change the results (the schedule of the drift removal is fixed in steps).
  void advance(long n) {
    while (n > 0) {
      long chunk = n;
      if (snapping()) chunk = std::min(chunk, obs.snapshot_every - step % obs.snapshot_every);
      if (hold_drift) chunk = std::min(chunk, kDriftEvery - step % kDriftEvery);
      sim.step(static_cast<std::size_t>(chunk));
      step += chunk;
      if (hold_drift && step % kDriftEvery == 0) remove_drift();
      n -= chunk;
      if (snapping() && step % obs.snapshot_every == 0) obs.snapshot(sim, step);
    }
  }
  void final_snapshot() const {
    if (snapping() && step % obs.snapshot_every != 0) obs.snapshot(sim, step);
  }
};

void begin(const LabObserver& o, const std::string& phase, double total, const std::string& unit) {
  if (o.begin_phase) o.begin_phase(phase, total, unit);
}
bool progress(const LabObserver& o, double v) { return !o.progress || o.progress(v); }
void end(const LabObserver& o) {
  if (o.end_phase) o.end_phase();
}

void count_breaks(const Simulation& sim, std::size_t& nt, std::size_t& ns) {
  nt = ns = 0;
  for (const auto& b : sim.breaks()) (b.mode == BreakMode::Tension ? nt : ns)++;
}

/// Largest kinetic/elastic ratio over the loaded pre-peak curve (q ≥ 10 % of the peak): at the
/// very start the elastic energy is near zero and the ratio says nothing about inertia.
double pre_peak_kinetic_ratio(const CurveMetrics& m, const std::vector<double>& q, const std::vector<double>& ke) {
  double ke_max = 0.0;
  for (std::size_t k = 0; k <= m.peak_index && k < ke.size(); ++k)
    if (q[k] >= 0.1 * m.peak_q_Pa && std::isfinite(ke[k])) ke_max = std::max(ke_max, ke[k]);
  return ke_max;
}

/// The stop rules after a sample (post-peak only once the peak lies beyond the first 20
/// samples: seating noise). Returns the reason or "".
std::string stop_reason(const PlatenLoading& L, double q_peak, double e_peak, double e, double q) {
  if (q_peak > 0 && e_peak > 20 * L.sample_strain && e > e_peak && q <= (1.0 - L.stop_drop_fraction) * q_peak)
    return "post-peak drop";
  if (q_peak > 0 && e_peak > 20 * L.sample_strain && e >= e_peak + L.post_peak_strain) return "post-peak strain";
  if (e >= L.max_strain) return "max strain";
  return "";
}

}  // namespace

void PlatenLoading::validate() const {
  require_positive("loading.strain_rate_1_s", strain_rate_1_s);
  require_positive("loading.max_strain", max_strain);
  require_range("loading.stop_drop_fraction", stop_drop_fraction, 0.0, 1.0);
  require_positive("loading.post_peak_strain", post_peak_strain);
  require_positive("loading.sample_strain", sample_strain);
  if (!(sample_strain < max_strain))
    throw ParameterError("loading.sample_strain", sample_strain, "< max_strain");
  require_positive("loading.max_kinetic_ratio", max_kinetic_ratio);
  platen.validate("loading.platen.");
  require_positive("loading.consolidation_tolerance", consolidation_tolerance);
  require_positive("loading.consolidation_max_steps", static_cast<double>(consolidation_max_steps));
  require_positive("loading.probe_radius_m", probe_radius_m);
  require_positive("loading.redetect_every", static_cast<double>(redetect_every));
  require_positive("loading.density_kg_m3", density_kg_m3);
}

LabResult compression_test(const SimulationParams& sp, const Specimen& specimen, const PlatenLoading& L, double sigma3,
                           const std::optional<RateFactors>& rate, const LabObserver& obs) {
  L.validate();
  require_non_negative("sigma3_Pa", sigma3);
  LabResult r;
  r.sigma3_Pa = sigma3;
  Simulation sim(sp);
  sim.add_specimen(specimen);
  if (rate) sim.apply_rate(*rate);
  const Particles& p = sim.particles();
  const Platens pl = add_platens(sim, L.platen);
  const double h_initial = pl.gap(sim);
  if (sigma3 > 0) {
    PressureBoundaryParams pb;
    pb.pressure_Pa = sigma3;
    pb.probe_radius_m = L.probe_radius_m;
    pb.redetect_every = static_cast<std::size_t>(L.redetect_every);
    pb.sides = kSideLeft | kSideRight;
    pb.dry_walls = {pl.bottom, pl.top};  // no fluid between platen and specimen
    sim.set_pressure_boundary(pb);
  }
  const double dt = sim.time_step();
  r.time_step_s = dt;
  r.rolling_substeps = sim.rolling_substeps();
  const double vmax = 0.5 * L.strain_rate_1_s * h_initial;  // platen speed of the loading stage
  if (obs.started) obs.started(sim);
  // Frictionless platens leave the horizontal rigid-body motion free, and the chain pressure on
  // the two sides balances only to within a grain (the loaded outlines differ near the platen
  // corners): the resulting drift is removed by zeroing the specimen's horizontal momentum
  // every 100 steps (a ~1e-4 m/s drift at most between corrections).
  Stepper st{sim, obs, sigma3 > 0 && L.platen.friction == 0.0};
  const double depth = kDepth_m;

  // 1. Consolidation under σ3: each platen is servo-controlled towards σ3 with a time constant
  // of ~10 wave transits of the specimen (c = √(E_c/ρ)), capped at the loading speed.
  if (sigma3 > 0) {
    begin(obs, "consolidation", static_cast<double>(L.consolidation_max_steps), "steps");
    const double E = sp.contact.linear.modulus_Pa;
    const double wave = std::sqrt(E / L.density_kg_m3);
    const double gain = wave / (20.0 * E);  // [m/s per Pa]: τ = H/(2 E gain) = 10 H/c
    int ok = 0;
    r.consolidated = false;
    double w = specimen_width(p, L.probe_radius_m);
    for (long it = 0; st.step < L.consolidation_max_steps; ++it) {
      if (it % 10 == 0) w = specimen_width(p, L.probe_radius_m);  // the width changes slowly; detection costs
      const double sb = pl.force_bottom(sim) / (w * depth), stp = pl.force_top(sim) / (w * depth);
      const double vb = std::clamp(gain * (sigma3 - sb), -vmax, vmax), vt = std::clamp(gain * (sigma3 - stp), -vmax, vmax);
      sim.set_wall_motion(pl.bottom, 0.0, vb);
      sim.set_wall_motion(pl.top, 0.0, -vt);
      const double tol = L.consolidation_tolerance * sigma3;
      const bool near = std::abs(sb - sigma3) <= tol && std::abs(stp - sigma3) <= tol;
      const Energy e = sim.energy();
      ok = near && e.kinetic() <= L.max_kinetic_ratio * e.elastic() ? ok + 1 : 0;
      if (ok >= 5) {
        r.consolidated = true;
        break;
      }
      st.advance(100);
      if (!progress(obs, static_cast<double>(st.step))) {
        r.interrupted = true;
        break;
      }
    }
    r.consolidation_steps = st.step;
    end(obs);
  }

  // 2. Deviatoric loading at constant platen speed.
  const double h0 = pl.gap(sim), w0 = specimen_width(p, L.probe_radius_m);
  r.initial_height_m = h0;
  r.initial_width_m = w0;
  const double v = 0.5 * L.strain_rate_1_s * h0;
  sim.set_wall_motion(pl.bottom, 0.0, v);
  sim.set_wall_motion(pl.top, 0.0, -v);
  const long per_sample = std::max(1L, std::lround(L.sample_strain / (L.strain_rate_1_s * dt)));
  std::vector<double> ea, q, el, ke;
  double q_peak = -std::numeric_limits<double>::infinity(), e_peak = 0.0;
  auto sample = [&]() {
    const double h = pl.gap(sim), w = specimen_width(p, L.probe_radius_m);
    const double fb = pl.force_bottom(sim), ft = pl.force_top(sim);
    const double sa = 0.5 * (fb + ft) / (w * depth);
    const double e_a = (h0 - h) / h0, e_l = (w0 - w) / w0, e_v = 1.0 - (w * h) / (w0 * h0);
    count_breaks(sim, r.broken_tension, r.broken_shear);
    const Energy e = sim.energy();
    r.curve.push_back({static_cast<double>(st.step), sim.time(), e_a, e_l, e_v, sa, sa - sigma3, fb / (w * depth),
                       ft / (w * depth), w, h, static_cast<double>(r.broken_tension),
                       static_cast<double>(r.broken_shear), e.kinetic(), e.elastic()});
    if (obs.sample) obs.sample(r.curve.back());
    ea.push_back(e_a);
    q.push_back(sa - sigma3);
    el.push_back(e_l);
    ke.push_back(e.elastic() > 0 ? e.kinetic() / e.elastic() : kNaN);
    if (sa - sigma3 > q_peak) q_peak = sa - sigma3, e_peak = e_a;
    return e_a;
  };
  begin(obs, "loading", L.max_strain, "strain");
  if (!r.interrupted) sample();
  while (!r.interrupted) {
    st.advance(per_sample);
    const double e_a = sample();
    r.stop = stop_reason(L, q_peak, e_peak, e_a, q.back());
    if (!r.stop.empty()) break;
    if (!progress(obs, e_a)) r.interrupted = true;
  }
  if (r.interrupted) r.stop = "interrupted";
  end(obs);
  st.final_snapshot();
  r.steps = st.step;
  r.particle_steps = static_cast<double>(sim.counters().particle_steps);
  r.metrics = curve_metrics(ea, q, el);
  r.peak_reached = r.metrics.valid && r.metrics.peak_index + 1 < q.size() && !r.interrupted;
  r.max_kinetic_ratio = pre_peak_kinetic_ratio(r.metrics, q, ke);
  r.breaks = sim.breaks();
  return r;
}

Specimen brazilian_disk(const Specimen& s, double diameter_m, double flat_half_angle_deg) {
  require_positive("brazilian.diameter_m", diameter_m);
  require_range("brazilian.flat_half_angle_deg", flat_half_angle_deg, 0.0, 30.0);
  if (s.size() == 0) throw ParameterError("brazilian.particles", 0.0, ">= 10");
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    x0 = std::min(x0, s.x[i] - s.radius[i]), x1 = std::max(x1, s.x[i] + s.radius[i]);
    y0 = std::min(y0, s.y[i] - s.radius[i]), y1 = std::max(y1, s.y[i] + s.radius[i]);
  }
  const double box = std::min(x1 - x0, y1 - y0);
  if (diameter_m > box)
    throw ParameterError("brazilian.diameter_m", diameter_m, "<= the specimen's smaller side " + std::to_string(box) + " m");
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1), R = 0.5 * diameter_m;
  const double flat = R * std::cos(flat_half_angle_deg * std::numbers::pi / 180.0);
  std::vector<std::uint8_t> drop(s.size(), 0);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    drop[i] = std::hypot(s.x[i] - cx, s.y[i] - cy) + s.radius[i] > R || std::abs(s.y[i] - cy) + s.radius[i] > flat ? 1 : 0;
    kept += drop[i] ? 0 : 1;
  }
  if (kept < 10) throw ParameterError("brazilian.particles", static_cast<double>(kept), ">= 10", "disk too small");
  return specimen_subset(s, drop);
}

LabResult brazilian_test(const SimulationParams& sp, const Specimen& disk, const PlatenLoading& L,
                         const std::optional<RateFactors>& rate, const LabObserver& obs) {
  L.validate();
  LabResult r;
  Simulation sim(sp);
  sim.add_specimen(disk);
  if (rate) sim.apply_rate(*rate);
  const Platens pl = add_platens(sim, L.platen);
  const double D = pl.gap(sim);
  r.initial_height_m = r.initial_width_m = D;
  const double dt = sim.time_step();
  r.time_step_s = dt;
  r.rolling_substeps = sim.rolling_substeps();
  if (obs.started) obs.started(sim);
  Stepper st{sim, obs, false};
  const double v = 0.5 * L.strain_rate_1_s * D;
  sim.set_wall_motion(pl.bottom, 0.0, v);
  sim.set_wall_motion(pl.top, 0.0, -v);
  const long per_sample = std::max(1L, std::lround(L.sample_strain / (L.strain_rate_1_s * dt)));
  const double to_stress = 2.0 / (std::numbers::pi * D * kDepth_m);  // σ_t = 2F/(πDt)
  std::vector<double> ea, s, ke;
  double s_peak = -std::numeric_limits<double>::infinity(), e_peak = 0.0;
  auto sample = [&]() {
    const double d = D - pl.gap(sim), e = d / D;
    const double fb = pl.force_bottom(sim), ft = pl.force_top(sim), F = 0.5 * (fb + ft);
    count_breaks(sim, r.broken_tension, r.broken_shear);
    const Energy en = sim.energy();
    r.curve.push_back({static_cast<double>(st.step), sim.time(), d, e, F, fb, ft, F * to_stress,
                       static_cast<double>(r.broken_tension), static_cast<double>(r.broken_shear), en.kinetic(),
                       en.elastic()});
    if (obs.sample) obs.sample(r.curve.back());
    ea.push_back(e);
    s.push_back(F * to_stress);
    ke.push_back(en.elastic() > 0 ? en.kinetic() / en.elastic() : kNaN);
    if (s.back() > s_peak) s_peak = s.back(), e_peak = e;
    return e;
  };
  begin(obs, "loading", L.max_strain, "strain");
  sample();
  while (true) {
    st.advance(per_sample);
    const double e = sample();
    r.stop = stop_reason(L, s_peak, e_peak, e, s.back());
    if (!r.stop.empty()) break;
    if (!progress(obs, e)) {
      r.interrupted = true;
      r.stop = "interrupted";
      break;
    }
  }
  end(obs);
  st.final_snapshot();
  r.steps = st.step;
  r.particle_steps = static_cast<double>(sim.counters().particle_steps);
  r.metrics = curve_metrics(ea, s, {});
  r.peak_reached = r.metrics.valid && r.metrics.peak_index + 1 < s.size() && !r.interrupted;
  r.max_kinetic_ratio = pre_peak_kinetic_ratio(r.metrics, s, ke);
  r.breaks = sim.breaks();
  return r;
}

}  // namespace drillsim::dem
