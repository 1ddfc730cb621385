// Drill-string benchmarks (docs/PERFORMANCE.md):
//  1. a 100 × 100 stability map (RPM × WOB) on a ~200-DOF torsional string, per method
//     (full or modal projection, dense eigen-solve or rank-one update), with its error
//     against the full dense map;
//  2. a 10 s HFTO time run per integrator and option at matched accuracy: each integrator's
//     rtol is tightened by decades until the limit-cycle amplitude and frequency are within 1 %
//     of a tight BDF reference of the same model and the linear growth phase within 1 %
//     pointwise (regularised stick: band LU and Schur Newton, the dopri5 -> BDF switch, CVODE
//     options, low-rank damping, Adams, dopri5; event-driven stick: dopri5, BDF, Adams); the
//     table gives the errors, steps, wall time and the machine load.
//  3. the regenerative depth-of-cut model on a 1.2 km string (120 rpm, a 0.05 rad/s kick, 5 s):
//     depth-of-cut and WOB errors against a tight Dormand–Prince reference and the cost, at
//     the default solver settings and at the settings that were the default before (absolute
//     states, BDF up to order 5, angle/rate tolerances 1e-7 rad, 1e-5 rad/s); and the cost of
//     the linear stability at 5 rpm with the cell count of the resolution rule.
//  4. large strings (1 m elements, 1–10 km): the sparse path's string_modes (200 modes), the
//     stability at one point, 0.1 s of the time run, and peak memory, with the dense path
//     side by side on the smallest string.
// Usage: drillstring_bench [map|time|regen|large|all] [--quick]   (--quick: 20 × 20 map, 2 s
// run, large strings up to 5 km)
#include "drillsim/drillstring/metrics.hpp"
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/drillstring/time_domain.hpp"

#include <Eigen/Eigenvalues>

#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

using namespace drillsim;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The 2000 m HFTO string of cases/hfto_quick.toml (5-in DP, HWDP, 6¾-in collars; PI top drive
// tuned to the pipe impedance; rate-dependent bit at constant WOB), meshed coarser or finer.
ds::StringParams hfto_string(double dp_elem_m, double bha_elem_m) {
  ds::StringParams p;
  p.sections = {{"drill pipe", 1800.0, 0.127, 0.1086, 210e9, 80.8e9, 7850.0, dp_elem_m},
                {"HWDP", 100.0, 0.127, 0.0762, 210e9, 80.8e9, 7850.0, 5.0 * bha_elem_m},
                {"collars", 100.0, 0.1715, 0.0714, 210e9, 80.8e9, 7850.0, bha_elem_m}};
  p.top.mode = ds::TopMode::PI;
  p.top.rpm = 60.0;
  p.top.inertia_kg_m2 = 500.0;
  p.top.kp_N_m_s = 300.0;
  p.top.ki_N_m = 1400.0;
  p.axial.mode = ds::AxialMode::ConstantWob;
  p.axial.wob_N = 100e3;
  p.bit.radius_m = 0.108;
  p.bit.inertia_kg_m2 = 2.0;
  p.damping.torsional_ratios = {0.005};
  p.damping.torsional_viscous_N_m_s = 0.4;
  return p;
}

std::shared_ptr<ds::CuttingFrictionLaw> hfto_law() {
  ds::CuttingFrictionParams b;
  b.radius_m = 0.108;
  b.rate_sensitivity = 0.5;
  b.reference_rpm = 60.0;
  return std::make_shared<ds::CuttingFrictionLaw>(b);
}

void bench_map(bool quick) {
  // ~200 torsional DOFs: 40 m pipe elements, 2 m collar elements.
  const ds::DrillStringSystem sys(hfto_string(40.0, 2.0), hfto_law(), {});
  const int n = quick ? 20 : 100;
  std::vector<double> rpm(n), wob(n);
  for (int i = 0; i < n; ++i) {
    rpm[i] = 20.0 + 180.0 * i / (n - 1);
    wob[i] = 20e3 + 180e3 * i / (n - 1);
  }
  std::printf("## Stability map %d x %d (RPM 20-200 x WOB 20-200 kN), %d torsional DOFs, %d states\n\n",
              n, n, sys.size() / 2, sys.size());
  std::printf("| method | set-up [s] | map [s] | ms/point | dense fallbacks | max |error| of max Re(lambda) [1/s] | stability verdicts differing |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  // cont: along each WOB row, every point after the first continues from its neighbour (next()).
  struct Variant { const char* name; ds::StabilityOptions o; bool cont = false; };
  const std::vector<Variant> variants{
      {"full, dense eigen-solve (reference)", {ds::StabilityMethod::Full, 0, false}},
      {"full, rank-one update", {ds::StabilityMethod::Full, 0, true}},
      {"full, rank-one update + continuation along RPM", {ds::StabilityMethod::Full, 0, true}, true},
      {"modal 80 modes, dense", {ds::StabilityMethod::Modal, 80, false}},
      {"modal 80 modes, rank-one update", {ds::StabilityMethod::Modal, 80, true}},
      {"modal 40 modes, dense", {ds::StabilityMethod::Modal, 40, false}},
      {"modal 40 modes, rank-one update", {ds::StabilityMethod::Modal, 40, true}},
      {"modal 20 modes, rank-one update", {ds::StabilityMethod::Modal, 20, true}}};
  std::vector<double> ref;
  for (const auto& v : variants) {
    const double t0 = now_s();
    ds::StabilityAnalyzer an(sys, v.o, 1);
    const double t1 = now_s();
    std::vector<double> g;
    g.reserve(static_cast<size_t>(n) * n);
    for (double w : wob)
      for (std::size_t j = 0; j < rpm.size(); ++j)
        g.push_back((v.cont && j > 0 ? an.next(rpm[j], w) : an.at(rpm[j], w)).max_growth_rate);
    const double t2 = now_s();
    if (ref.empty()) ref = g;
    double err = 0;
    int verdicts = 0;
    for (size_t i = 0; i < g.size(); ++i) {
      err = std::max(err, std::abs(g[i] - ref[i]));
      verdicts += (g[i] < 0) != (ref[i] < 0);
    }
    char fb[64];
    if (v.cont)
      std::snprintf(fb, sizeof fb, "%ld (continuation failed: %ld)", an.dense_fallbacks(), an.continuation_failures());
    else
      std::snprintf(fb, sizeof fb, "%ld", an.dense_fallbacks());
    std::printf("| %s | %.3f | %.2f | %.3f | %s | %.2e | %d of %d |\n", v.name, t1 - t0, t2 - t1,
                1e3 * (t2 - t1) / (n * n), fb, err, verdicts, n * n);
    std::fflush(stdout);
  }
  std::printf("\n");
}

// CPU time of this thread [s]: on a machine shared with other work the wall time of a run
// grows with the load, its CPU time does not (it is the wall time on an idle core).
double cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double load_average() {
  double l = -1;
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &l) != 1) l = -1;
    std::fclose(f);
  }
  return l;
}

void bench_time(bool quick) {
  // The quickstart string (1 m collar elements, 422 states) at its unstable point: the 62 Hz
  // BHA mode grows (Re λ = 3.1 1/s) into an HFTO limit cycle with bit stick-slip.
  auto make = [](bool event, int exact_modes) {
    ds::CuttingFrictionParams b = hfto_law()->params();
    ds::ModelOptions mo;
    if (event) b.regularisation_rad_s = 0.0;  // the set-valued stick: roots and restarts
    mo.event_stick = event;
    if (exact_modes > 0) {
      mo.matrices = ds::MatrixPath::Sparse;
      mo.damping_modes = exact_modes;
    }
    return std::make_unique<ds::DrillStringSystem>(hfto_string(20.0, 1.0), std::make_shared<ds::CuttingFrictionLaw>(b), mo);
  };
  const auto reg = make(false, 0), ev = make(true, 0);
  const ds::DrillStringSystem& sys = *reg;
  ds::TimeRunOptions run;
  run.duration_s = quick ? 2.0 : 10.0;
  run.sample_rate_Hz = 2000.0;
  const int ib = sys.theta_index(sys.nodes() - 1);
  const double w_set = sys.params().top.omega_rad_s();
  struct Result {
    std::vector<double> w;
    double wall = 0, cpu = 0, amp = 0, freq = 0, t_switch = -1;
    ds::IntegratorStats st;
  };
  auto integrate = [&](const ds::DrillStringSystem& s, const ds::IntegratorOptions& o,
                       std::optional<ds::IntegratorOptions> after, double fraction) {
    ds::TimeRunOptions r = run;
    r.integrator = o;
    r.after_switch = after;
    r.switch_bit_speed_fraction = fraction;
    Eigen::VectorXd y0 = s.steady_state();
    y0[ib + 1] += 0.01;
    Result res;
    res.w.reserve(static_cast<std::size_t>(run.duration_s * run.sample_rate_Hz) + 2);
    const double t0 = now_s(), c0 = cpu_s();
    const auto tr = ds::run_time(s, y0, r, [&](double, const Eigen::VectorXd& y) {
      res.w.push_back(y[ib + 1] + w_set);
      return true;
    });
    res.wall = now_s() - t0;
    res.cpu = cpu_s() - c0;
    res.st = tr.stats;
    res.t_switch = tr.switch_time_s;
    // Limit-cycle metrics over the last 40 % of the run.
    const int i0 = static_cast<int>(0.6 * static_cast<double>(res.w.size()));
    const Eigen::VectorXd W = Eigen::Map<const Eigen::VectorXd>(res.w.data(), static_cast<Eigen::Index>(res.w.size()));
    res.amp = ds::oscillation_amplitude(W, i0);
    res.freq = ds::dominant_frequency(ds::amplitude_spectrum(W.tail(W.size() - i0), run.sample_rate_Hz), 1.0);
    return res;
  };
  // Tolerance level τ: rtol = τ and the absolute tolerances of the case defaults ([solver]:
  // 1e-7 rad, 1e-5 rad/s, 1e-8 m, 1e-6 m/s at rtol 1e-6) scaled by τ/1e-6, since in the
  // relative coordinates the states are small and the absolute part governs the error test.
  auto at_tau = [&](ds::IntegratorOptions o, double tau) {
    const double f = tau / 1e-6;
    o.rtol = tau;
    o.atol = ds::state_tolerances(sys, 1e-7 * f, 1e-5 * f, 1e-8 * f, 1e-6 * f);
    return o;
  };
  // References: BDF with the full band LU at τ = 1e-11, one per stick model.
  struct Reference {
    Result r;
    size_t n_lin = 0;
    double amp_lin = 0;
  };
  auto reference = [&](const ds::DrillStringSystem& s) {
    ds::IntegratorOptions o;
    o.linear_solver = ds::LinearSolver::Band;
    Reference R;
    R.r = integrate(s, at_tau(o, 1e-11), std::nullopt, 0.5);
    // Linear phase: until the reference oscillation reaches 10 % of its final amplitude.
    R.n_lin = R.r.w.size();
    for (size_t i = 0; i < R.r.w.size(); ++i)
      if (std::abs(R.r.w[i] - w_set) > 0.1 * R.r.amp) { R.n_lin = i; break; }
    for (size_t i = 0; i < R.n_lin; ++i) R.amp_lin = std::max(R.amp_lin, std::abs(R.r.w[i] - w_set));
    return R;
  };
  const double load0 = load_average();
  const Reference ref = reference(sys), ref_ev = reference(*ev);
  std::printf("## HFTO time run: %.0f s simulated, %d states\n\n", run.duration_s, sys.size());
  std::printf("Tolerance level tau: rtol = tau, absolute tolerances = case defaults x tau/1e-6 (the case default is tau = 1e-6).\n"
              "References: CVODE BDF, band LU, tau = 1e-11. Regularised stick: %.1f s wall, %ld steps; limit cycle (last 40 %%) "
              "amplitude %.4f rad/s, %.4f Hz; linear phase: first %.2f s. Event stick: %.1f s wall, %ld steps; amplitude %.4f rad/s, "
              "%.4f Hz; linear phase %.2f s.\n"
              "Matched accuracy: limit-cycle amplitude and frequency within 1 %% of the reference of the same model, and the "
              "bit speed within 1 %% of its amplitude at every sample of the linear phase.\n\n",
              ref.r.wall, ref.r.st.steps, ref.r.amp, ref.r.freq, static_cast<double>(ref.n_lin) / run.sample_rate_Hz,
              ref_ev.r.wall, ref_ev.r.st.steps, ref_ev.r.amp, ref_ev.r.freq, static_cast<double>(ref_ev.n_lin) / run.sample_rate_Hz);
  std::printf("Real-time factor: simulated time / CPU time of the run (one thread; the wall time on an idle core; the wall\n"
              "time on this shared machine is given too).\n\n");
  std::printf("| stick | integrator | tau | linear-phase error | amplitude error | frequency error | steps | RHS evals | Jacobians | CPU [s] | wall [s] | real-time factor |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  struct Row {
    const char* stick;
    const char* name;
    const ds::DrillStringSystem* s;
    const Reference* ref;
    ds::IntegratorOptions o;
    std::optional<ds::IntegratorOptions> after;
    double fraction = 0.1;
  };
  auto row = [&](const Row& w, double tau) {
    Result r;
    try {
      r = integrate(*w.s, at_tau(w.o, tau), w.after ? std::optional(at_tau(*w.after, tau)) : std::nullopt, w.fraction);
    } catch (const std::exception& e) {
      std::printf("| %s | %s | %.0e | failed: %s | | | | | | | | |\n", w.stick, w.name, tau, e.what());
      return false;
    }
    const Reference& R = *w.ref;
    double e_lin = 0;
    for (size_t i = 0; i < std::min(R.n_lin, r.w.size()); ++i) e_lin = std::max(e_lin, std::abs(r.w[i] - R.r.w[i]));
    e_lin /= std::max(R.amp_lin, 1e-300);
    const double e_amp = std::abs(r.amp / R.r.amp - 1), e_f = std::abs(r.freq / R.r.freq - 1);
    const bool met = e_lin <= 0.01 && e_amp <= 0.01 && e_f <= 0.01;
    char name[200];
    if (r.t_switch > 0) std::snprintf(name, sizeof name, "%s (switch at %.2f s)", w.name, r.t_switch);
    else std::snprintf(name, sizeof name, "%s", w.name);
    std::printf("| %s | %s | %.0e | %.1e | %.1e | %.1e%s | %ld | %ld | %ld | %.2f | %.2f | %.2f |\n", w.stick, name, tau, e_lin,
                e_amp, e_f, met ? " (met)" : "", r.st.steps, r.st.rhs_evals, r.st.jac_evals, r.cpu, r.wall, run.duration_s / r.cpu);
    std::fflush(stdout);
    return met;
  };
  // Each integrator's loosest matched τ (tightened by decades), then single rows at a τ.
  auto loosest = [&](const Row& w, std::vector<double> taus) {
    for (double tau : taus)
      if (row(w, tau)) return tau;
    return 0.0;
  };
  const std::vector<double> taus{1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9};
  ds::IntegratorOptions band, schur, dense, adams, dopri;
  band.linear_solver = ds::LinearSolver::Band;
  schur.linear_solver = ds::LinearSolver::Schur;
  dense.linear_solver = ds::LinearSolver::Dense;
  adams.method = ds::Method::Adams;
  dopri.method = ds::Method::DoPri5;
  const char* R = "regularised";
  const double band_met = loosest({R, "CVODE BDF, band LU Newton", &sys, &ref, band, {}}, taus);
  const double schur_met = loosest({R, "CVODE BDF, Schur Newton (default)", &sys, &ref, schur, {}}, taus);
  // The switch at two thresholds and two levels (at τ = 1e-5 the limit cycle is at the edge
  // of the criterion for BDF: single rows, not the loosest passing one).
  for (double f : {0.1, 0.5})
    for (double tau : {1e-5, 1e-6}) {
      char name[120];
      std::snprintf(name, sizeof name, "dopri5 -> CVODE BDF Schur, switch at %.1f set speed", f);
      row({R, name, &sys, &ref, dopri, schur, f}, tau);
    }
  if (schur_met > 0) {
    // CVODE options and damping forms at the Schur row's tolerance.
    ds::IntegratorOptions o = schur;
    o.max_order = 4;
    row({R, "CVODE BDF Schur, max order 4", &sys, &ref, o, {}}, schur_met);
    o.max_order = 3;
    row({R, "CVODE BDF Schur, max order 3", &sys, &ref, o, {}}, schur_met);
    o.max_order = 0;
    o.stability_limit_detection = true;
    row({R, "CVODE BDF Schur, stability-limit detection", &sys, &ref, o, {}}, schur_met);
    for (int m : {100, 130}) {
      const auto lr = make(false, m);
      char name[120];
      std::snprintf(name, sizeof name, "CVODE BDF Schur, low-rank damping (sparse path, %d exact modes)", m);
      row({R, name, lr.get(), &ref, schur, {}}, schur_met);
    }
  }
  // Dense Newton takes the same steps at ~30× the cost per linear solve: one run at the band's tolerance.
  if (band_met > 0) row({R, "CVODE BDF, dense Newton", &sys, &ref, dense, {}}, band_met);
  loosest({R, "CVODE Adams (fixed point)", &sys, &ref, adams, {}}, taus);
  loosest({R, "odeint Dormand-Prince 5(4)", &sys, &ref, dopri, {}}, taus);
  const char* E = "event";
  const double ev_dp = loosest({E, "odeint Dormand-Prince 5(4)", ev.get(), &ref_ev, dopri, {}}, taus);
  loosest({E, "CVODE BDF, Schur Newton", ev.get(), &ref_ev, schur, {}}, taus);
  loosest({E, "CVODE Adams (fixed point)", ev.get(), &ref_ev, adams, {}}, taus);
  // The model change: event-stick dopri5 against the regularised reference.
  if (ev_dp > 0) row({"event vs regularised reference", "odeint Dormand-Prince 5(4)", ev.get(), &ref, dopri, {}}, ev_dp);
  std::printf("\nLoad average (1 min) at the start: %.2f, at the end: %.2f (2 cores).\n\n", load0, load_average());
  // Wall-time repeats of the main options at τ = 1e-6, interleaved (the load of a shared machine
  // drifts): the least and the median of three.
  std::printf("CPU and wall time of three interleaved repeats at tau = 1e-6 [s]:\n\n| stick | integrator | steps | CPU least | CPU median | wall least | wall median | real-time factor (CPU least) |\n|---|---|---|---|---|---|---|---|\n");
  const std::vector<Row> repeat{{R, "CVODE BDF, band LU Newton (the old default)", &sys, &ref, band, {}},
                                {R, "CVODE BDF, Schur Newton (default)", &sys, &ref, schur, {}},
                                {R, "dopri5 -> CVODE BDF Schur, switch at 0.1 set speed", &sys, &ref, dopri, schur, 0.1},
                                {E, "odeint Dormand-Prince 5(4)", ev.get(), &ref_ev, dopri, {}}};
  std::vector<std::vector<double>> walls(repeat.size()), cpus(repeat.size());
  std::vector<long> steps(repeat.size());
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < repeat.size(); ++i) {
      const Row& w = repeat[i];
      const Result r = integrate(*w.s, at_tau(w.o, 1e-6), w.after ? std::optional(at_tau(*w.after, 1e-6)) : std::nullopt, w.fraction);
      walls[i].push_back(r.wall);
      cpus[i].push_back(r.cpu);
      steps[i] = r.st.steps;
    }
  for (std::size_t i = 0; i < repeat.size(); ++i) {
    std::sort(walls[i].begin(), walls[i].end());
    std::sort(cpus[i].begin(), cpus[i].end());
    std::printf("| %s | %s | %ld | %.2f | %.2f | %.2f | %.2f | %.2f |\n", repeat[i].stick, repeat[i].name, steps[i], cpus[i][0],
                cpus[i][1], walls[i][0], walls[i][1], run.duration_s / cpus[i][0]);
  }
  std::printf("\nLoad average (1 min) after the repeats: %.2f.\n\n", load_average());
}

}  // namespace

// The string of tests/drillstring/test_regenerative.cpp: 1100 m of 5-in pipe on 100 m of
// collars, prescribed top speed and block velocity (1.5 mm/rev), soft rock, 10 % axial damping.
ds::StringParams regen_string(int blades, double rpm) {
  ds::StringParams p;
  p.sections = {{"drill pipe", 1100.0, 0.127, 0.1086, 210e9, 80.8e9, 7850.0, 100.0},
                {"collars", 100.0, 0.1715, 0.0714, 210e9, 80.8e9, 7850.0, 10.0}};
  p.top.mode = ds::TopMode::Prescribed;
  p.top.rpm = rpm;
  p.axial.mode = ds::AxialMode::TopVelocity;
  p.axial.top_velocity_m_s = 3e-3 * rpm / 120.0;
  p.bit.radius_m = 0.108;
  p.bit.inertia_kg_m2 = 1.0;
  p.bit.blades = blades;
  p.damping.torsional_ratios = {0.01};
  p.damping.axial_ratios = {0.1};
  return p;
}

void bench_regen(bool quick) {
  ds::CuttingFrictionParams b;
  b.radius_m = 0.108;
  b.specific_energy_Pa = 30e6;
  b.rate_sensitivity = 0.0;
  auto law = std::make_shared<ds::CuttingFrictionLaw>(b);
  const double T = quick ? 2.0 : 5.0;
  std::printf("## Regenerative depth of cut: default settings vs the old ones (%.0f s, 120 rpm, 0.05 rad/s kick)\n\n", T);
  std::printf("| blades | cells | states | settings | depth error [%%] | WOB error [N] | WOB peak-to-peak [N] | steps | Jacobians | wall [s] |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (int blades : {5, 20})
    for (int cells : {100, 400}) {
      ds::ModelOptions mo;
      mo.doc = ds::DocModel::Regenerative;
      mo.delay_cells = cells;
      const ds::DrillStringSystem sys(regen_string(blades, 120.0), law, mo);
      struct Run { std::vector<double> doc, wob; ds::IntegratorStats st; double wall; };
      auto run = [&](const ds::IntegratorOptions& io, bool relative) {
        ds::TimeRunOptions o;
        o.duration_s = T;
        o.sample_rate_Hz = 2000.0;
        o.integrator = io;
        o.origin = relative ? ds::StateOrigin::SteadyState : ds::StateOrigin::Absolute;
        Eigen::VectorXd y0 = sys.steady_state();
        y0[sys.theta_index(sys.nodes() - 1) + 1] += 0.05;
        Run r;
        const double t0 = now_s();
        r.st = ds::run_time(sys, y0, o, [&](double, const Eigen::VectorXd& y) {
                 r.doc.push_back(sys.doc(y.data()));
                 r.wob.push_back(sys.bit_load(y.data()).wob_N);
                 return true;
               }).stats;
        r.wall = now_s() - t0;
        return r;
      };
      ds::IntegratorOptions ref;
      ref.method = ds::Method::DoPri5;
      ref.rtol = 1e-10;
      ref.atol = ds::state_tolerances(sys, 1e-13, 1e-11, 1e-14, 1e-12);
      const Run R = run(ref, true);
      double lo = 1e300, hi = -1e300;
      for (double w : R.wob) { lo = std::min(lo, w); hi = std::max(hi, w); }
      ds::IntegratorOptions old;
      old.atol = ds::state_tolerances(sys, 1e-7, 1e-5, 1e-8, 1e-6);
      old.atol[sys.axial_index(sys.nodes() - 1)] = 1e-8;  // no cap on the bit and the cells then
      for (int c = 0; c < sys.delay_cells(); ++c) old.atol[sys.delay_index(c)] = 1e-8;
      struct V { const char* name; ds::IntegratorOptions io; bool rel; };
      const V vs[] = {{"reference: DoPri5, rtol 1e-10", ref, true},
                      {"old default", old, false},
                      {"default", ds::default_integrator_options(sys), true}};
      const double d0 = sys.operating_point().doc_m;
      for (const V& v : vs) {
        const Run r = &v == &vs[0] ? R : run(v.io, v.rel);
        double ed = 0, ew = 0;
        for (std::size_t i = 0; i < R.doc.size() && i < r.doc.size(); ++i) {
          ed = std::max(ed, std::abs(r.doc[i] - R.doc[i]) / d0);
          ew = std::max(ew, std::abs(r.wob[i] - R.wob[i]));
        }
        std::printf("| %d | %d | %d | %s | %.3g | %.3g | %.3g | %ld | %ld | %.2f |\n", blades, cells, sys.size(),
                    v.name, 100 * ed, ew, hi - lo, r.st.steps, r.st.jac_evals, r.wall);
      }
    }
  // The eigenvalues that limit BDF3-5: lightly damped ones of the discretised delay, fast.
  std::printf("\n## Lightly damped eigenvalues at 120 rpm (state matrix at steady drilling)\n\n");
  std::printf("| blades | cells | eigenvalues above 50 Hz with zeta < 0.2 | lowest zeta | at [Hz] | fastest such [Hz] |\n|---|---|---|---|---|---|\n");
  for (int blades : {5, 20})
    for (int cells : {100, 400}) {
      ds::ModelOptions mo;
      mo.doc = ds::DocModel::Regenerative;
      mo.delay_cells = cells;
      const ds::DrillStringSystem sys(regen_string(blades, 120.0), law, mo);
      ds::StabilityAnalyzer an(sys, {}, 5);
      an.at(120.0, 0.0);
      Eigen::EigenSolver<Eigen::MatrixXd> es(an.state_matrix(), false);
      int count = 0;
      double zmin = 1.0, fz = 0.0, fmax = 0.0;
      for (int k = 0; k < es.eigenvalues().size(); ++k) {
        const std::complex<double> l = es.eigenvalues()[k];
        const double f = std::abs(l) / (2 * M_PI), z = -l.real() / std::abs(l);
        if (l.imag() <= 0 || f < 50.0 || z >= 0.2) continue;
        ++count;
        if (z < zmin) { zmin = z; fz = f; }
        fmax = std::max(fmax, f);
      }
      std::printf("| %d | %d | %d | %.3f | %.0f | %.0f |\n", blades, cells, count, zmin, fz, fmax);
    }
  std::printf("\n## Regenerative stability at low RPM: cell rule (40 cells per wavelength of the 5th torsional mode)\n\n");
  std::printf("| rpm | cells | growth rate [1/s] | eigen-solve [s] |\n|---|---|---|---|\n");
  for (double rpm : {5.0, 10.0}) {
    ds::ModelOptions mo;
    mo.doc = ds::DocModel::Regenerative;
    mo.delay_cells = 4;
    const ds::DrillStringSystem probe(regen_string(5, rpm), law, mo);
    const double f = ds::torsional_mode_frequency_Hz(probe, 5);
    const int rule = ds::delay_resolution(5, rpm, f, 4, 40.0).cells_needed;
    for (int cells : {100, rule, 400, 800}) {
      mo.delay_cells = cells;
      const ds::DrillStringSystem sys(regen_string(5, rpm), law, mo);
      const double t0 = now_s();
      ds::StabilityAnalyzer an(sys, {}, 5);
      const double g = an.at(rpm, 0.0).max_growth_rate;
      std::printf("| %.0f | %d%s | %.4f | %.2f |\n", rpm, cells, cells == rule ? " (rule)" : "", g, now_s() - t0);
    }
  }
  std::printf("\n");
}

// Peak resident memory of the process so far [MB] (sizes run in ascending order, so the peak
// after a size is that size's).
double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

// L m of string, all 1 m elements: L − 200 m of drill pipe on 100 m HWDP and 100 m collars.
ds::StringParams long_string(double L) {
  ds::StringParams p = hfto_string(1.0, 1.0);
  p.sections[0].length_m = L - 200.0;
  p.sections[1].max_element_m = 1.0;
  return p;
}

void bench_large(bool quick) {
  std::printf("## Large strings: 1 m elements, 60 rpm / 100 kN (sparse path unless noted)\n\n");
  std::printf("| string | nodes | states | path | build [s] | modes (200) [s] | f_200 [Hz] | stability point [s] | shifts | max Re λ [1/s] at [Hz] | 0.1 s run [s] | steps | peak RSS [MB] |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<double> lengths{1000.0, 2500.0, 5000.0, 10000.0};
  if (quick) lengths.pop_back();
  auto one = [&](double L, ds::MatrixPath mp) {
    const ds::StringParams p = long_string(L);
    ds::ModelOptions mo;
    mo.matrices = mp;
    double t0 = now_s();
    const ds::DrillStringSystem sys(p, hfto_law(), mo);
    const double t_build = now_s() - t0;
    t0 = now_s();
    const ds::Modes m = ds::string_modes(sys.torsion_K_free(), sys.torsion_M_free(), 0, 200);
    const double t_modes = now_s() - t0;
    t0 = now_s();
    ds::StabilityOptions so;
    so.low_rank_update = false;
    ds::StabilityAnalyzer an(sys, so, 20);
    const ds::StabilityPoint P = an.at(60.0, 100e3);
    const double t_stab = now_s() - t0;
    t0 = now_s();
    ds::TimeRunOptions o;
    o.duration_s = 0.1;
    o.sample_rate_Hz = 4000;
    o.integrator = ds::default_integrator_options(sys);
    Eigen::VectorXd y0 = sys.steady_state();
    y0[sys.theta_index(sys.nodes() - 1) + 1] += 0.01;
    const ds::TimeRunResult r = ds::run_time(sys, y0, o, [](double, const Eigen::VectorXd&) { return true; });
    const double t_time = now_s() - t0;
    std::printf("| %.1f km | %d | %d | %s | %.2f | %.2f | %.1f | %.2f | %ld | %.4f at %.1f | %.2f | %ld | %.0f |\n", L / 1000,
                sys.nodes(), sys.size(), sys.sparse() ? "sparse" : "dense", t_build, t_modes,
                m.frequency_Hz()[std::min<Eigen::Index>(199, m.omega_rad_s.size() - 1)], t_stab, an.sparse_shifts(),
                P.max_growth_rate, P.max_growth_frequency_Hz, t_time, r.stats.steps, peak_rss_mb());
    std::fflush(stdout);
  };
  one(lengths.front(), ds::MatrixPath::Dense);
  for (double L : lengths) one(L, ds::MatrixPath::Sparse);
  std::printf("\n");
}

int main(int argc, char** argv) {
  std::string what = "all";
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else what = argv[i];
  }
  if (what != "all" && what != "map" && what != "time" && what != "regen" && what != "large") {
    std::fprintf(stderr, "usage: drillstring_bench [map|time|regen|large|all] [--quick]\n");
    return 2;
  }
  if (what == "all" || what == "map") bench_map(quick);
  if (what == "all" || what == "time") bench_time(quick);
  if (what == "all" || what == "regen") bench_regen(quick);
  if (what == "all" || what == "large") bench_large(quick);
  return 0;
}
