// Drill-string benchmarks (docs/PERFORMANCE.md):
//  1. a 100 × 100 stability map (RPM × WOB) on a ~200-DOF torsional string, per method
//     (full or modal projection, dense eigen-solve or rank-one update), with its error
//     against the full dense map;
//  2. a 10 s HFTO time run per integrator at matched accuracy: each integrator's tolerance is
//     tightened until the bit speed is within 1 % of its oscillation amplitude of a tight
//     BDF reference at every sample; the table gives error, steps and wall time.
// Usage: drillstring_bench [map|time|all] [--quick]   (--quick: 20 × 20 map, 2 s run)
#include "drillsim/drillstring/metrics.hpp"
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/drillstring/time_domain.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

using namespace drillsim;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The 2000 m HFTO string of cases/quickstart.toml (5-in DP, HWDP, 6¾-in collars; PI top drive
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
  struct Variant { const char* name; ds::StabilityOptions o; };
  const std::vector<Variant> variants{
      {"full, dense eigen-solve (reference)", {ds::StabilityMethod::Full, 0, false}},
      {"full, rank-one update", {ds::StabilityMethod::Full, 0, true}},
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
      for (double r : rpm) g.push_back(an.at(r, w).max_growth_rate);
    const double t2 = now_s();
    if (ref.empty()) ref = g;
    double err = 0;
    int verdicts = 0;
    for (size_t i = 0; i < g.size(); ++i) {
      err = std::max(err, std::abs(g[i] - ref[i]));
      verdicts += (g[i] < 0) != (ref[i] < 0);
    }
    std::printf("| %s | %.3f | %.2f | %.3f | %ld | %.2e | %d of %d |\n", v.name, t1 - t0, t2 - t1,
                1e3 * (t2 - t1) / (n * n), an.dense_fallbacks(), err, verdicts, n * n);
    std::fflush(stdout);
  }
  std::printf("\n");
}

struct TimeCase {
  std::string name;
  ds::IntegratorOptions o;
};

void bench_time(bool quick) {
  // The quickstart string (1 m collar elements, 422 states) at its unstable point: the 62 Hz
  // BHA mode grows into an HFTO limit cycle within the run.
  const ds::DrillStringSystem sys(hfto_string(20.0, 1.0), hfto_law(), {});
  ds::TimeRunOptions run;
  run.duration_s = quick ? 2.0 : 10.0;
  run.sample_rate_Hz = 2000.0;
  Eigen::VectorXd y0 = sys.steady_state();
  const int ib = sys.theta_index(sys.nodes() - 1);
  y0[ib + 1] += 0.01;
  auto integrate = [&](const ds::IntegratorOptions& o, std::vector<double>& w, double& wall,
                       ds::IntegratorStats& st) {
    ds::TimeRunOptions r = run;
    r.integrator = o;
    w.clear();
    const double t0 = now_s();
    const auto res = ds::run_time(sys, y0, r, [&](double, const Eigen::VectorXd& y) {
      w.push_back(y[ib + 1]);
      return true;
    });
    wall = now_s() - t0;
    st = res.stats;
  };
  auto atol = [&](double scale) { return ds::state_tolerances(sys, 1e-6 * scale, 1e-4 * scale, 1e-6 * scale, 1e-4 * scale); };
  // Reference: BDF at rtol 1e-10.
  ds::IntegratorOptions ref_o;
  ref_o.rtol = 1e-10;
  ref_o.atol = atol(1e-4);
  std::vector<double> ref;
  double wall_ref = 0;
  ds::IntegratorStats st_ref;
  integrate(ref_o, ref, wall_ref, st_ref);
  double amp = 0;
  for (size_t i = ref.size() / 2; i < ref.size(); ++i) amp = std::max(amp, std::abs(ref[i]));
  std::printf("## HFTO time run: %.0f s simulated, %d states, 62 Hz BHA mode growing into a limit cycle\n\n",
              run.duration_s, sys.size());
  std::printf("Reference: CVODE BDF rtol 1e-10: %.1f s wall, %ld steps; bit-speed amplitude %.2f rad/s.\n"
              "Matched accuracy: max |omega_bit - reference| <= 1 %% of that amplitude at every 0.5 ms sample.\n\n",
              wall_ref, st_ref.steps, amp);
  std::printf("| integrator | rtol | max error / amplitude | steps | RHS evals | Jacobians | wall [s] | real-time factor |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::vector<TimeCase> cases;
  {
    ds::IntegratorOptions o;
    o.method = ds::Method::BDF;
    o.linear_solver = ds::LinearSolver::Band;
    cases.push_back({"CVODE BDF, band Newton", o});
    o.linear_solver = ds::LinearSolver::Dense;
    cases.push_back({"CVODE BDF, dense Newton", o});
    o.method = ds::Method::Adams;
    o.linear_solver = ds::LinearSolver::Auto;
    cases.push_back({"CVODE Adams (fixed point)", o});
    o.method = ds::Method::DoPri5;
    cases.push_back({"odeint Dormand-Prince 5(4)", o});
  }
  for (auto& c : cases) {
    // Tighten rtol by decades until the accuracy target is met (atol scales with it).
    for (double rtol : {1e-4, 1e-5, 1e-6, 1e-7, 1e-8}) {
      c.o.rtol = rtol;
      c.o.atol = atol(rtol / 1e-6);
      std::vector<double> w;
      double wall = 0;
      ds::IntegratorStats st;
      try {
        integrate(c.o, w, wall, st);
      } catch (const std::exception& e) {
        std::printf("| %s | %.0e | failed: %s | | | | | |\n", c.name.c_str(), rtol, e.what());
        continue;
      }
      double err = 0;
      for (size_t i = 0; i < std::min(w.size(), ref.size()); ++i) err = std::max(err, std::abs(w[i] - ref[i]));
      const bool met = err <= 0.01 * amp;
      std::printf("| %s | %.0e | %.2e%s | %ld | %ld | %ld | %.2f | %.2f |\n", c.name.c_str(), rtol, err / amp,
                  met ? " (met)" : "", st.steps, st.rhs_evals, st.jac_evals, wall, run.duration_s / wall);
      std::fflush(stdout);
      if (met) break;
      if (wall > 120.0) { std::printf("| %s | | (stopped: over 120 s per run) | | | | | |\n", c.name.c_str()); break; }
    }
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string what = "all";
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else what = argv[i];
  }
  if (what != "all" && what != "map" && what != "time") {
    std::fprintf(stderr, "usage: drillstring_bench [map|time|all] [--quick]\n");
    return 2;
  }
  if (what == "all" || what == "map") bench_map(quick);
  if (what == "all" || what == "time") bench_time(quick);
  return 0;
}
