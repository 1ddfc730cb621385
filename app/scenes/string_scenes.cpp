// Drill-string scenes: string_modes, string_stability (point, torque curve, map), string_time.
#include "drillsim/app/run.hpp"
#include "drillsim/drillstring/metrics.hpp"
#include "drillsim/drillstring/stability.hpp"
#include "string_case.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <sstream>

namespace drillsim::app {

namespace {
const std::vector<std::string> kCommon{"string", "string.section", "top_drive", "axial", "bit",
                                       "bit_rock", "depth_of_cut", "damping"};
std::vector<std::string> with(std::vector<std::string> extra) {
  std::vector<std::string> t = kCommon;
  t.insert(t.end(), extra.begin(), extra.end());
  return t;
}
constexpr double kRpmToRad = 2.0 * M_PI / 60.0;

Eigen::VectorXd linspace(double a, double b, long n) {
  if (n == 1) return Eigen::VectorXd::Constant(1, a);
  return Eigen::VectorXd::LinSpaced(n, a, b);
}

ds::StabilityOptions stability_options(const Case& c) {
  const CaseTable& s = c.table("stability");
  return {s.str("method") == "full" ? ds::StabilityMethod::Full : ds::StabilityMethod::Modal,
          static_cast<int>(s.integer("modes")), s.boolean("low_rank_update")};
}

void write_point(Output& out, const std::string& g, const ds::StabilityPoint& P) {
  Eigen::MatrixXd ev(P.eigenvalues.size(), 2);
  ev.col(0) = P.eigenvalues.real();
  ev.col(1) = P.eigenvalues.imag();
  out.write(g + "/eigenvalues", ev, "1/s", "eigenvalues of the state matrix, Im >= 0: [Re, Im]");
  const int m = static_cast<int>(P.modes.size());
  Eigen::VectorXd f(m), gr(m), h(m), d(m), a(m);
  for (int k = 0; k < m; ++k) {
    f[k] = P.modes[k].frequency_Hz; gr[k] = P.modes[k].growth_rate; h[k] = P.modes[k].hohl_growth_rate;
    d[k] = P.modes[k].damping_ratio; a[k] = P.modes[k].bit_amplitude;
  }
  out.write(g + "/modes/frequency_Hz", f, "Hz", "undamped torsional mode frequency");
  out.write(g + "/modes/growth_rate_1_s", gr, "1/s", "Re(lambda) of the matched eigenvalue");
  out.write(g + "/modes/hohl_growth_rate_1_s", h, "1/s", "first-order growth (Hohl et al. 2015)");
  out.write(g + "/modes/damping_ratio", d, "-", "modal damping ratio D_i");
  out.write(g + "/modes/bit_amplitude", a, "1/sqrt(kg m2)", "mass-normalised mode shape at the bit");
  out.attr(g, "rpm", P.rpm);
  out.attr(g, "wob_N", P.wob_N);
  out.attr(g, "torque_slope_N_m_s", P.torque_slope);
}

void run_modes(const Case& c, Output& out, RunContext&) {
  const ds::DrillStringSystem sys = make_system(c);
  const long count = c.table("modes").integer("count");
  const ds::StringFE& fe = sys.fe();
  out.write("/string_modes/z_m", fe.torsion.z_m, "m", "node depth below the top");
  auto bar = [&](const std::string& g, const Eigen::MatrixXd& K, const Eigen::MatrixXd& M, int first) {
    const ds::Modes m = ds::modal_analysis(K, M, first);
    const int k = static_cast<int>(std::min<long>(count, m.omega_rad_s.size()));
    out.write(g + "/frequency_Hz", Eigen::VectorXd(m.frequency_Hz().head(k)), "Hz", "natural frequencies");
    out.write(g + "/shapes", Eigen::MatrixXd(m.shapes.leftCols(k)), "1/sqrt(kg)",
              "mass-normalised mode shapes (free nodes x modes)");
    out.write(g + "/bit_amplitude", Eigen::VectorXd(m.bit_amplitude.head(k)), "1/sqrt(kg)",
              "mode shape at the bit node");
    out.write(g + "/z_m", Eigen::VectorXd(fe.torsion.z_m.tail(fe.nodes() - first)), "m", "free-node depths");
    return m;
  };
  const ds::Modes mt = bar("/string_modes/torsion", sys.torsion_K_free(), sys.torsion_M_free(), 0);
  const int a0 = sys.params().axial.mode == ds::AxialMode::TopVelocity ? 1 : 0;
  const ds::Modes ma = bar("/string_modes/axial", fe.axial.K, fe.axial.M, a0);
  out.summary("string_modes.torsion_first_Hz", mt.frequency_Hz()[0]);
  out.summary("string_modes.axial_first_Hz", ma.frequency_Hz()[std::min<Eigen::Index>(1 - a0, ma.omega_rad_s.size() - 1)]);
  out.summary("string_modes.nodes", fe.nodes());
  out.summary("string_modes.length_m", fe.total_length_m());
}

// The slowest speed string_stability evaluates (the point, and the map's lowest speed).
double stability_rpm_min(const Case& c) {
  const CaseTable& st = c.table("stability");
  const double rpm0 = c.table("top_drive").real("rpm");
  return st.boolean("map") ? std::min(rpm0, st.real("rpm_min")) : rpm0;
}

void run_stability(const Case& c, Output& out, RunContext& ctx) {
  const ds::DrillStringSystem sys = make_system(c, stability_rpm_min(c));
  report_delay_resolution(c, out, "string_stability", stability_rpm_min(c));
  const CaseTable& st = c.table("stability");
  ds::StabilityAnalyzer an(sys, stability_options(c), static_cast<int>(st.integer("report_modes")));
  const double rpm0 = c.table("top_drive").real("rpm"), wob0 = c.table("axial").real("wob_N");
  const ds::StabilityPoint P = an.at(rpm0, wob0);
  write_point(out, "/string_stability/point", P);
  out.summary("string_stability.point.rpm", rpm0);
  out.summary("string_stability.point.wob_N", P.wob_N);
  out.summary("string_stability.point.tob_N_m", P.tob_N_m);
  out.summary("string_stability.point.torque_slope_N_m_s", P.torque_slope);
  out.summary("string_stability.point.max_growth_rate_1_s", P.max_growth_rate);
  out.summary("string_stability.point.frequency_Hz", P.max_growth_frequency_Hz);
  out.summary("string_stability.point.stable", P.stable ? "yes" : "no");

  const Eigen::VectorXd rpm = linspace(st.real("rpm_min"), st.real("rpm_max"), st.integer("rpm_count"));
  const Eigen::VectorXd wob = st.boolean("map")
                                  ? linspace(st.real("wob_min_N"), st.real("wob_max_N"), st.integer("wob_count"))
                                  : linspace(wob0, wob0, 1);
  // Torque-vs-RPM at constant WOB: the characteristic whose slope drives HFTO.
  const ds::BitRockLaw& law = sys.law();
  Eigen::MatrixXd T(wob.size(), rpm.size()), S(T.rows(), T.cols()), D(T.rows(), T.cols());
  for (int i = 0; i < wob.size(); ++i)
    for (int j = 0; j < rpm.size(); ++j) {
      const auto a = law.at_wob(rpm[j] * kRpmToRad, wob[i]);
      T(i, j) = a.tob_N_m; S(i, j) = a.dT_domega; D(i, j) = a.doc_m;
    }
  out.write("/string_stability/torque_curve/rpm", rpm, "rev/min", "bit speed");
  out.write("/string_stability/torque_curve/wob_N", wob, "N", "weight on bit");
  out.write("/string_stability/torque_curve/tob_N_m", T, "N m", "torque on bit at constant WOB (wob x rpm)");
  out.write("/string_stability/torque_curve/slope_N_m_s_rad", S, "N m s/rad", "dTOB/dOmega at constant WOB");
  out.write("/string_stability/torque_curve/doc_m", D, "m", "depth of cut per revolution");
  if (!st.boolean("map")) return;

  Eigen::MatrixXd G(wob.size(), rpm.size()), F(G.rows(), G.cols()), H(G.rows(), G.cols());
  G.setConstant(std::nan("")); F = G; H = G;
  const long total = static_cast<long>(wob.size() * rpm.size());
  ctx.begin("string_stability map", static_cast<double>(total), "points");
  const auto map_start = std::chrono::steady_clock::now();
  // Points are independent: workers (each with its own analyzer, a copy of the system) take
  // the next point from a shared counter; each result lands in its own cell, so the map does
  // not depend on the thread count. The main thread reports progress and watches for Ctrl-C.
  const int nthreads = static_cast<int>(std::min<long>(ctx.threads(), total));
  std::atomic<long> next{0}, done{0}, fallbacks{0};
  std::atomic<bool> stop{false};
  const ds::StabilityOptions so = stability_options(c);
  const int report = static_cast<int>(st.integer("report_modes"));
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&](ds::StabilityAnalyzer* a) {
    try {
      std::unique_ptr<ds::StabilityAnalyzer> own;
      if (!a) { own = std::make_unique<ds::StabilityAnalyzer>(sys, so, report); a = own.get(); }
      const long f0 = a->dense_fallbacks();
      for (long k = next++; k < total && !stop; k = next++) {
        const auto i = static_cast<Eigen::Index>(k / rpm.size()), j = static_cast<Eigen::Index>(k % rpm.size());
        const ds::StabilityPoint Q = a->at(rpm[j], wob[i]);
        G(i, j) = Q.max_growth_rate;
        F(i, j) = Q.max_growth_frequency_Hz;
        double h = -std::numeric_limits<double>::infinity();
        for (const auto& m : Q.modes) h = std::max(h, m.hohl_growth_rate);
        H(i, j) = h;
        ++done;
      }
      fallbacks += a->dense_fallbacks() - f0;
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      stop = true;
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < nthreads; ++w) pool.emplace_back(worker, nullptr);
  std::thread first(worker, &an);  // reuses the analyzer of the point above
  while (done < total && !stop) {
    if (!ctx.update(static_cast<double>(done.load()))) stop = true;
    if (next >= total + nthreads) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  first.join();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  ctx.update(static_cast<double>(done.load()));
  const double map_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - map_start).count();
  long unstable = 0;
  for (Eigen::Index i = 0; i < G.rows(); ++i)
    for (Eigen::Index j = 0; j < G.cols(); ++j) unstable += G(i, j) >= 0 ? 1 : 0;
  ctx.end();
  out.write("/string_stability/map/rpm", rpm, "rev/min", "map speeds");
  out.write("/string_stability/map/wob_N", wob, "N", "map WOB values");
  out.write("/string_stability/map/max_growth_rate_1_s", G, "1/s", "max Re(lambda) (wob x rpm); NaN = not computed");
  out.write("/string_stability/map/frequency_Hz", F, "Hz", "frequency of the most unstable eigenvalue");
  out.write("/string_stability/map/hohl_max_growth_1_s", H, "1/s", "max first-order Hohl growth over reported modes");
  const long n_done = done.load();
  out.summary("string_stability.map.points", static_cast<double>(n_done));
  out.summary("string_stability.map.unstable_fraction", n_done ? static_cast<double>(unstable) / static_cast<double>(n_done) : 0.0);
  out.summary("string_stability.map.seconds_per_point", n_done ? map_wall_s / static_cast<double>(n_done) : 0.0);
  out.summary("string_stability.map.dense_fallbacks", static_cast<double>(fallbacks.load()));
  out.summary("string_stability.map.threads", static_cast<double>(nthreads));
}

void run_time(const Case& c, Output& out, RunContext& ctx) {
  const ds::DrillStringSystem sys = make_system(c);
  report_delay_resolution(c, out, "string_time");
  const CaseTable& tt = c.table("time");
  ds::TimeRunOptions o;
  o.duration_s = tt.real("duration_s");
  o.sample_rate_Hz = tt.real("sample_rate_Hz");
  o.integrator = integrator_options(c, sys);
  // Predicted growth rate at this operating point (for the fitted-vs-predicted check).
  ds::StabilityAnalyzer an(sys, stability_options(c), 5);
  const double rpm0 = c.table("top_drive").real("rpm");
  const ds::StabilityPoint P = an.at(rpm0, c.table("axial").real("wob_N"));

  const int b = sys.nodes() - 1;
  Eigen::VectorXd y0 = sys.steady_state();
  y0[sys.theta_index(b) + 1] += tt.real("perturbation_rad_s");
  std::vector<std::string> cols{"t_s", "omega_top_rad_s", "omega_bit_rad_s", "tob_N_m", "wob_N", "doc_m", "top_torque_N_m"};
  std::vector<std::string> units{"s", "rad/s", "rad/s", "N m", "N", "m", "N m"};
  if (sys.has_axial()) { cols.push_back("v_bit_m_s"); units.push_back("m/s"); }
  const bool regen = sys.delay_cells() > 0;
  // doc_m is the depth that loads the bit (≥ 0); the signed N(U − s_M) shows lift-off.
  if (regen) { cols.push_back("doc_signed_m"); units.push_back("m"); }
  SeriesWriter ser = out.series("/string_time/series", cols, units, "sampled time series");
  std::vector<double> ts, wb;
  ctx.begin("string_time", o.duration_s, "s simulated");
  long k = 0;
  ds::TimeRunResult r;
  std::string failure;
  try {
    r = ds::run_time(sys, y0, o, [&](double t, const Eigen::VectorXd& y) {
      const ds::BitLoad L = sys.bit_load(y.data());
      const double wbit = sys.node_omega(y.data(), b);
      std::vector<double> row{t, sys.node_omega(y.data(), 0), wbit, sys.rock_torque(y.data()), L.wob_N,
                              sys.has_axial() ? sys.doc(y.data()) : sys.law().doc_for_wob(wbit, sys.params().axial.wob_N),
                              sys.top_torque(y.data())};
      if (sys.has_axial()) row.push_back(sys.node_axial_velocity(y.data(), b));
      if (regen) row.push_back(sys.doc_signed(y.data()));
      ser.append(row);
      ts.push_back(t);
      wb.push_back(wbit);
      if (++k % 2000 == 0) ser.flush();
      return ctx.update(t);
    });
  } catch (const ds::IntegrationError& e) {
    failure = e.what();
  }
  ctx.end();
  ser.flush();
  // Metrics over what was simulated (also after a failure or Ctrl-C).
  const Eigen::VectorXd T = Eigen::Map<Eigen::VectorXd>(ts.data(), ts.size());
  const Eigen::VectorXd W = Eigen::Map<Eigen::VectorXd>(wb.data(), wb.size());
  const double t_end = ts.empty() ? 0.0 : ts.back();
  const double m0 = tt.real("metrics_start_s") >= 0 ? tt.real("metrics_start_s") : 0.5 * t_end;
  int i0 = 0;
  while (i0 < T.size() && T[i0] < m0) ++i0;
  const Eigen::VectorXd Wm = W.tail(W.size() - i0);
  const ds::Spectrum sp = ds::amplitude_spectrum(Wm, o.sample_rate_Hz);
  const double f_dom = ds::dominant_frequency(sp, 0.0);
  const double amp = ds::oscillation_amplitude(W, i0);
  const double stick = ds::stick_fraction(W, 0.01 * std::max(1e-9, rpm0 * kRpmToRad), i0);
  // Growth: from the start until the oscillation reaches 30 % of its final amplitude (still
  // linear), from the half peak-to-peak in windows of three periods of the predicted mode.
  double t_g = tt.real("growth_window_s");
  if (t_g < 0) {
    t_g = t_end;
    for (int i = 0; i < W.size(); ++i)
      if (std::abs(W[i] - rpm0 * kRpmToRad) > 0.3 * std::max(amp, 1e-12)) { t_g = T[i]; break; }
  }
  const double f_pred = P.max_growth_frequency_Hz > 0 ? P.max_growth_frequency_Hz : f_dom;
  const double sigma = ds::envelope_growth_rate(T, W, 0.0, t_g, rpm0 * kRpmToRad, f_pred > 0 ? 3.0 / f_pred : 0.0);
  out.write("/string_time/spectrum/frequency_Hz", sp.frequency_Hz, "Hz", "spectrum frequencies");
  out.write("/string_time/spectrum/amplitude_rad_s", sp.amplitude, "rad/s", "bit speed amplitude spectrum (metrics window)");
  out.write_scalar("/string_time/metrics/dominant_frequency_Hz", f_dom, "Hz", "largest spectral peak of the bit speed");
  out.write_scalar("/string_time/metrics/amplitude_rad_s", amp, "rad/s", "half peak-to-peak of the bit speed");
  out.write_scalar("/string_time/metrics/stick_fraction", stick, "-", "fraction of time with |omega_bit| < 1 % of set speed");
  out.write_scalar("/string_time/metrics/growth_rate_fit_1_s", sigma, "1/s", "envelope growth fitted over the linear regime");
  out.write_scalar("/string_time/metrics/growth_rate_predicted_1_s", P.max_growth_rate, "1/s", "max Re(lambda) at this point");
  out.write_scalar("/string_time/metrics/metrics_start_s", m0, "s", "start of the metrics window");
  const auto& s = r.stats;
  out.write_string("/string_time/solver/method", s.method);
  for (auto [name, v] : std::vector<std::pair<const char*, long>>{
           {"steps", s.steps}, {"rhs_evals", s.rhs_evals}, {"jac_evals", s.jac_evals},
           {"linear_setups", s.linear_setups}, {"nonlinear_iters", s.nonlinear_iters},
           {"nonlinear_conv_fails", s.nonlinear_conv_fails}, {"error_test_fails", s.error_test_fails},
           {"roots_found", s.roots_found}, {"stick_events", r.stick_events}})
    out.write_int(std::string("/string_time/solver/") + name, v, "integrator statistic");
  out.summary("string_time.dominant_frequency_Hz", f_dom);
  out.summary("string_time.amplitude_rpm", amp / kRpmToRad);
  out.summary("string_time.stick_fraction", stick);
  out.summary("string_time.growth_rate_fit_1_s", sigma);
  out.summary("string_time.growth_rate_predicted_1_s", P.max_growth_rate);
  out.summary("string_time.simulated_s", t_end);
  out.summary("string_time.steps", static_cast<double>(s.steps));
  out.summary("string_time.rhs_evals", static_cast<double>(s.rhs_evals));
  out.summary("string_time.method", s.method);
  out.summary("string_time.dofs", static_cast<double>(sys.size()));
  if (!failure.empty()) throw RunError("string_time: integrator gave up: " + failure);
}

void validate_string(const Case& c) {
  const CaseTable& st = c.table("stability");
  (void)make_system(c, stability_rpm_min(c));
  if (st.real("rpm_max") < st.real("rpm_min")) st.fail("rpm_max", ">= rpm_min");
  if (st.real("wob_max_N") < st.real("wob_min_N")) st.fail("wob_max_N", ">= wob_min_N");
}
}  // namespace

void register_string_scenes() {
  SchemaRegistry& r = registry();
  r.add_scene({"string_modes", "Torsional and axial natural frequencies and mode shapes of the string.",
               with({"modes"})});
  r.add_scene({"string_stability",
               "Linear HFTO stability at the operating point, the torque-vs-RPM curve and a stability map over RPM x WOB.",
               with({"stability"})});
  r.add_scene({"string_time", "Time-domain run (HFTO onset, limit cycle, stick-slip) with its metrics.",
               with({"solver", "time", "stability"})});
  auto val_modes = [](const Case& c) { (void)make_system(c); };
  add_scene({"string_modes", val_modes, run_modes});
  add_scene({"string_stability", validate_string, run_stability});
  add_scene({"string_time", [](const Case& c) {
               validate_string(c);
               (void)integrator_options(c, make_system(c));
             }, run_time});
}

}  // namespace drillsim::app
