// Drill-string scenes: string_modes, string_stability (point, torque curve, map), string_time.
#include "drillsim/app/run.hpp"
#include "drillsim/coupling/stability_grid.hpp"
#include "drillsim/drillstring/metrics.hpp"
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/util/linspace.hpp"
#include "coupling_case.hpp"
#include "string_case.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <complex>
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
constexpr double kMinTimeSamples = 16;  // samples after t = 0 a time run needs (metrics, spectrum)

using util::linspace;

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
  out.write_scalar(g + "/rpm", P.rpm, "rev/min", "bit speed of the point");
  out.write_scalar(g + "/wob_N", P.wob_N, "N", "weight on bit of the point");
}

/// "62.05 Hz (+3.1 1/s), 118.2 Hz (+0.4 1/s)": the modes growing by their eigenvalue, or "none".
std::string unstable_modes_text(const ds::StabilityPoint& P) {
  std::string t;
  for (const ds::ModeStability& m : P.modes)
    if (m.growth_rate > 0) {
      char b[96];
      std::snprintf(b, sizeof b, "%.4g Hz (%+.3g 1/s)", m.eig_frequency_Hz, m.growth_rate);
      t += (t.empty() ? "" : ", ") + std::string(b);
    }
  return t.empty() ? "none" : t;
}

/// Modes written by string_modes with modes.count = 0: every mode up to 1.2 x the highest
/// unstable frequency at the operating point (eigenvalue or Hohl), at least kAutoReportModes.
long auto_mode_count(const Case& c, const ds::DrillStringSystem& sys, double* highest_unstable_Hz) {
  const ds::StabilityOptions so = c.tables_.count("stability") ? stability_options(c) : ds::StabilityOptions{};
  ds::StabilityAnalyzer an(sys, so, 0);
  const ds::StabilityPoint P = an.at(c.table("top_drive").real("rpm"), c.table("axial").real("wob_N"));
  double f_max = 0;
  for (const ds::ModeStability& m : P.modes)
    if (m.growth_rate > 0 || m.hohl_unstable) f_max = std::max(f_max, m.frequency_Hz);
  *highest_unstable_Hz = f_max;
  const Eigen::VectorXd& w = an.torsional_omega();
  long n = 0;
  while (n < w.size() && w[n] / (2 * M_PI) <= 1.2 * f_max) ++n;
  return std::max<long>(n, ds::kAutoReportModes);
}

void run_modes(const Case& c, Output& out, RunContext& ctx) {
  const ds::DrillStringSystem sys = make_system(c);
  double highest_unstable_Hz = std::nan("");
  const long count = c.table("modes").integer("count") > 0 ? c.table("modes").integer("count")
                                                           : auto_mode_count(c, sys, &highest_unstable_Hz);
  const ds::StringFE& fe = sys.fe();
  out.write("/string_modes/z_m", fe.torsion.z_m, "m", "node depth below the top");
  auto bar = [&](const std::string& g, const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M,
                 int first) {
    // Dense (every mode) for small strings, sparse Lanczos for the lowest `count` above.
    const ds::Modes m = ds::string_modes(K, M, first, static_cast<int>(std::min<long>(count, K.rows())));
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
  if (ctx.interrupted()) return;  // between the two dense solves
  const int a0 = sys.params().axial.mode == ds::AxialMode::TopVelocity ? 1 : 0;
  const ds::Modes ma = bar("/string_modes/axial", fe.axial.K, fe.axial.M, a0);
  out.summary("string_modes.torsion_first_Hz", mt.frequency_Hz()[0]);
  out.summary("string_modes.axial_first_Hz", ma.frequency_Hz()[std::min<Eigen::Index>(1 - a0, ma.omega_rad_s.size() - 1)]);
  out.summary("string_modes.nodes", fe.nodes());
  out.summary("string_modes.length_m", fe.total_length_m());
  out.summary("string_modes.written_modes", count);
  if (std::isfinite(highest_unstable_Hz)) out.summary("string_modes.highest_unstable_Hz", highest_unstable_Hz);
}

/// Campbell-type diagram: the eigenvalues of the state matrix (damped frequency and growth
/// rate) over the map's speeds at the operating WOB, one fresh solve per speed. Column k is the
/// k-th oscillatory eigenvalue by frequency (no matching to undamped modes, which can pair two
/// modes with one eigenvalue), up to the same ceiling at every speed: the higher of
/// kCampbellMin_Hz and 1.2 x the fastest eigenvalue unstable at any speed.
constexpr double kCampbellMin_Hz = 100.0;  // the lower HFTO band (50-400 Hz) with its first modes

void write_campbell(Output& out, ds::StabilityAnalyzer& an, const Eigen::VectorXd& rpm, double wob_N,
                    RunContext& ctx) {
  std::vector<Eigen::VectorXcd> ev;
  ctx.begin("string_stability Campbell diagram", static_cast<double>(rpm.size()), "speeds");
  double f_cut = kCampbellMin_Hz;
  for (Eigen::Index j = 0; j < rpm.size(); ++j) {
    if (!ctx.update(static_cast<double>(j))) return;
    ev.push_back(an.at(rpm[j], wob_N).eigenvalues);
    for (const auto& l : ev.back())
      if (l.real() > 0) f_cut = std::max(f_cut, 1.2 * l.imag() / (2 * M_PI));
  }
  ctx.end();
  auto oscillatory = [&](const Eigen::VectorXcd& e) {  // Im > 0 up to the ceiling, ascending
    std::vector<std::complex<double>> v;
    for (const auto& l : e)
      if (l.imag() > 0 && l.imag() / (2 * M_PI) <= f_cut) v.push_back(l);
    std::sort(v.begin(), v.end(), [](const auto& x, const auto& y) { return x.imag() < y.imag(); });
    return v;
  };
  std::size_t m = 0;
  for (const auto& e : ev) m = std::max(m, oscillatory(e).size());
  const auto n = static_cast<Eigen::Index>(ev.size());
  Eigen::MatrixXd F = Eigen::MatrixXd::Constant(n, static_cast<Eigen::Index>(m), std::nan("")), G = F;
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto v = oscillatory(ev[static_cast<std::size_t>(j)]);
    for (std::size_t k = 0; k < v.size(); ++k) {
      F(j, static_cast<Eigen::Index>(k)) = v[k].imag() / (2 * M_PI);
      G(j, static_cast<Eigen::Index>(k)) = v[k].real();
    }
  }
  const std::string g = "/string_stability/campbell";
  out.write(g + "/rpm", rpm, "rev/min", "bit speeds (the map's)");
  out.write_scalar(g + "/wob_N", wob_N, "N", "weight on bit of the diagram (axial.wob_N)");
  out.write(g + "/frequency_Hz", F, "Hz",
            "Im(lambda)/2pi of the oscillatory eigenvalues (speed x eigenvalue, ascending frequency; NaN: none)");
  out.write(g + "/growth_rate_1_s", G, "1/s", "Re(lambda) of those eigenvalues (speed x eigenvalue)");
  out.write_scalar(g + "/frequency_ceiling_Hz", f_cut, "Hz", "highest frequency in the diagram");
}

// The slowest speed string_stability evaluates (the point, and the map's lowest speed).
double stability_rpm_min(const Case& c) {
  const CaseTable& st = c.table("stability");
  const double rpm0 = c.table("top_drive").real("rpm");
  return st.boolean("map") ? std::min(rpm0, st.real("rpm_min")) : rpm0;
}

void run_stability(const Case& c, Output& out, RunContext& ctx) {
  // Interrupts are checked between the dense solves (one solve itself runs to its end; the
  // resource check bounds its size before the run).
  // The bit law is wrapped so that the p_unstable analysis can shift its torque slope (with
  // shift 0 it is the law itself, bit for bit).
  const std::shared_ptr<const ds::BitRockLaw> base = bit_law(c);
  auto shifted = std::make_shared<coupling::SlopeShiftLaw>(base);
  const ds::DrillStringSystem sys = make_system(c, stability_rpm_min(c), shifted);
  SceneWarnings warn("string_stability");
  std::string err_note;
  const bool constant_wob = c.table("axial").str("mode") == "constant_wob";
  std::unique_ptr<coupling::SlopeErrors> errs = constant_wob ? slope_errors(c, *base, &err_note) : nullptr;
  if (!constant_wob && dynamic_cast<const coupling::MapBitLaw*>(base.get()))
    err_note = "p_unstable is the nominal verdict: the map's errors are carried at constant WOB only (axial.mode)";
  if (!err_note.empty()) warn.add(err_note);
  const std::string error_model = errs ? (errs->options().sampled ? "sampled" : "linear")
                                       : (dynamic_cast<const coupling::MapBitLaw*>(base.get()) ? "none" : "exact law");
  report_delay_resolution(c, out, warn, "string_stability", stability_rpm_min(c));
  if (ctx.interrupted()) return warn.write(out);
  const CaseTable& st = c.table("stability");
  ds::StabilityAnalyzer an(sys, stability_options(c), static_cast<int>(st.integer("report_modes")));
  if (ctx.interrupted()) return warn.write(out);
  const double rpm0 = c.table("top_drive").real("rpm"), wob0 = c.table("axial").real("wob_N");
  const ds::StabilityPoint P = an.at(rpm0, wob0);
  write_point(out, "/string_stability/point", P);
  const coupling::PointVerdict V = coupling::point_verdict(an, *shifted, errs.get(), rpm0, wob0, P.torque_slope, P.max_growth_rate);
  {
    const std::string pg = "/string_stability/point";
    out.attr(pg, "error_model", error_model);
    out.attr(pg, "p_unstable", V.p_unstable);  // also as an attribute, for the plots
    out.write_scalar(pg + "/p_unstable", V.p_unstable, "-", "probability that the point is unstable given the force map's errors");
    out.write_scalar(pg + "/slope_se_N_m_s", V.slope_se, "N m s/rad", "standard error of the torque slope at constant WOB");
    out.write_scalar(pg + "/slope_z", V.slope_se > 0 ? P.torque_slope / V.slope_se : std::nan(""), "-",
                     "torque slope over its standard error");
    out.write_scalar(pg + "/critical_slope_N_m_s", V.critical_slope, "N m s/rad",
                     "torque slope at which the point turns unstable (NaN: no single crossing within 5 SE)");
    out.write_scalar(pg + "/tob_se_N_m", V.tob_se, "N m", "standard error of TOB at constant WOB");
    out.write_scalar(pg + "/coverage_outside_map", V.coverage, "-", "share of the bit torque from cutters outside the force map's data");
    out.summary("string_stability.point.p_unstable", V.p_unstable);
    out.summary("string_stability.point.slope_se_N_m_s", V.slope_se);
    out.summary("string_stability.point.slope_z", V.slope_se > 0 ? P.torque_slope / V.slope_se : std::nan(""));
    out.summary("string_stability.point.critical_slope_N_m_s", V.critical_slope);
    out.summary("string_stability.point.tob_se_N_m", V.tob_se);
    out.summary("string_stability.point.coverage_outside_map", V.coverage);
    out.summary("string_stability.error_model", error_model);
    const double cw = c.table("bit_rock").real("map_coverage_warn");
    if (V.coverage > cw)
      warn.add("at the operating point " + format_number(100 * V.coverage) +
               " % of the bit torque comes from cutters outside the force map's data (extrapolated; threshold " +
               format_number(100 * cw) + " %)");
  }
  std::string yield_at;
  const double yr = steady_yield_ratio(sys, P.tob_N_m, &yield_at);
  out.attr("/string_stability/point", "yield_ratio", yr);
  out.summary("string_stability.point.yield_ratio", yr);
  if (yr > 1.0)
    warn.add("at the operating point the steady torque is " + format_number(100 * yr) +
             " % of the torsional yield torque of " + yield_at);
  out.summary("string_stability.point.rpm", rpm0);
  out.summary("string_stability.point.wob_N", P.wob_N);
  out.summary("string_stability.point.tob_N_m", P.tob_N_m);
  out.summary("string_stability.point.torque_slope_N_m_s", P.torque_slope);
  out.summary("string_stability.point.max_growth_rate_1_s", P.max_growth_rate);
  out.summary("string_stability.point.frequency_Hz", P.max_growth_frequency_Hz);
  out.summary_bool("string_stability.point.stable", P.stable);
  out.summary_bool("string_stability.point.hohl_stable", P.hohl_stable);
  out.summary("string_stability.point.reported_modes", P.modes.size());
  out.summary("string_stability.point.unstable_modes", unstable_modes_text(P));
  if (sys.sparse()) {  // shift-invert search: eigenvalues up to this frequency (docs/STRING_NUMERICS.md)
    const double band_Hz = 1.05 * an.sparse_band_rad_s() / (2 * M_PI);
    out.attr("/string_stability/point", "searched_band_Hz", band_Hz);
    out.summary("string_stability.point.searched_band_Hz", band_Hz);
  }
  if (ctx.interrupted()) return warn.write(out);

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
  if (errs) {
    Eigen::MatrixXd Se(T.rows(), T.cols()), Te = Se;
    for (int i = 0; i < wob.size(); ++i)
      for (int j = 0; j < rpm.size(); ++j) {
        const auto a = errs->at_wob(rpm[j] * kRpmToRad, wob[i]);
        Se(i, j) = a.slope_se;
        Te(i, j) = a.tob_se_N_m;
      }
    out.write("/string_stability/torque_curve/slope_se_N_m_s_rad", Se, "N m s/rad",
              "standard error of dTOB/dOmega at constant WOB from the force map's errors");
    out.write("/string_stability/torque_curve/tob_se_N_m", Te, "N m", "standard error of TOB at constant WOB");
  }
  const std::string& campbell = st.str("campbell");
  if ((campbell == "on" || (campbell == "auto" && !sys.sparse())) && !ctx.interrupted())
    write_campbell(out, an, rpm, wob0, ctx);
  if (!st.boolean("map") || ctx.interrupted()) return warn.write(out);

  Eigen::MatrixXd G(wob.size(), rpm.size()), F(G.rows(), G.cols()), H(G.rows(), G.cols()), Y(G.rows(), G.cols());
  G.setConstant(std::nan("")); F = G; H = G; Y = G;
  const long total = static_cast<long>(wob.size() * rpm.size());
  ctx.begin("string_stability map", static_cast<double>(total), "points");
  const auto map_start = std::chrono::steady_clock::now();
  // Rows are independent: workers (each with its own analyzer, a copy of the system) take the
  // next WOB row from a shared counter and walk it in RPM, each point continuing the rank-one
  // roots of its neighbour (StabilityAnalyzer::next; the row's first point is solved afresh);
  // each result lands in its own cell, so the map does not depend on the thread count. The main
  // thread reports progress and watches for Ctrl-C.
  std::atomic<long> done{0}, fallbacks{0}, cont_failures{0};
  coupling::StabilityGridOptions go;
  go.threads = ctx.threads();
  go.continuation = true;
  go.monitor = [&] { return ctx.update(static_cast<double>(done.load())); };  // false on Ctrl-C
  const int nthreads = coupling::stability_grid_workers(rpm.size(), wob.size(), go);
  const ds::StabilityOptions so = stability_options(c);
  const int report = static_cast<int>(st.integer("report_modes"));
  Eigen::MatrixXd Pu = G, Se = G, Cs = G;
  std::atomic<long> evaluations{0}, nonmonotone{0};
  // One slope-shifted law and system per extra worker (the shift is the worker's own state).
  std::vector<std::shared_ptr<coupling::SlopeShiftLaw>> laws{shifted};
  std::vector<std::unique_ptr<ds::DrillStringSystem>> systems;
  for (int w = 1; w < nthreads; ++w) {
    laws.push_back(std::make_shared<coupling::SlopeShiftLaw>(base));
    systems.push_back(std::make_unique<ds::DrillStringSystem>(make_system(c, stability_rpm_min(c), laws.back())));
  }
  // One analyzer per worker: worker 0 reuses the analyzer of the point above.
  std::vector<std::unique_ptr<ds::StabilityAnalyzer>> own(static_cast<std::size_t>(nthreads));
  coupling::stability_grid(rpm, wob, go, [&](int w) -> coupling::StabilityGridWorker {
    ds::StabilityAnalyzer* a = &an;
    if (w > 0) {
      own[static_cast<std::size_t>(w)] =
          std::make_unique<ds::StabilityAnalyzer>(*systems[static_cast<std::size_t>(w - 1)], so, report);
      a = own[static_cast<std::size_t>(w)].get();
    }
    // The worker's row so far: torque slopes, and its analyzer's counters before the row.
    auto slope_row = std::make_shared<std::vector<double>>(static_cast<std::size_t>(rpm.size()));
    auto counted = std::make_shared<std::pair<long, long>>(a->dense_fallbacks(), a->continuation_failures());
    coupling::StabilityGridWorker gw;
    gw.analyzer = a;
    gw.point = [&, a, slope_row](Eigen::Index i, Eigen::Index j, const ds::StabilityPoint& Q) {
      G(i, j) = Q.max_growth_rate;
      F(i, j) = Q.max_growth_frequency_Hz;
      H(i, j) = Q.hohl_max_growth_rate;  // every torsional mode, not only those reported
      Y(i, j) = steady_yield_ratio(a->system(), Q.tob_N_m);
      (*slope_row)[static_cast<std::size_t>(j)] = Q.torque_slope;
    };
    // The verdicts after the row's walk (their solves at shifted slopes would interrupt its
    // continuation). The operating point's critical slope is tried first: where the state
    // matrix depends on the point only through the slope (torsional, constant WOB, no delay)
    // it is the same.
    gw.row_done = [&, a, w, slope_row, counted](Eigen::Index i) {
      for (Eigen::Index j = 0; j < rpm.size(); ++j) {
        const coupling::PointVerdict v = coupling::point_verdict(*a, *laws[static_cast<std::size_t>(w)], errs.get(), rpm[j], wob[i],
                                  (*slope_row)[static_cast<std::size_t>(j)], G(i, j), V.critical_slope);
        Pu(i, j) = v.p_unstable;
        Se(i, j) = v.slope_se;
        Cs(i, j) = v.coverage;
        evaluations += v.evaluations;
        nonmonotone += v.monotone ? 0 : 1;
        ++done;
      }
      fallbacks += a->dense_fallbacks() - counted->first;
      cont_failures += a->continuation_failures() - counted->second;
      *counted = {a->dense_fallbacks(), a->continuation_failures()};
    };
    return gw;
  });
  ctx.update(static_cast<double>(done.load()));
  const double map_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - map_start).count();
  long unstable = 0, yielded = 0;
  for (Eigen::Index i = 0; i < G.rows(); ++i)
    for (Eigen::Index j = 0; j < G.cols(); ++j) {
      unstable += G(i, j) >= 0 ? 1 : 0;
      yielded += Y(i, j) > 1.0 ? 1 : 0;
    }
  ctx.end();
  out.write("/string_stability/map/rpm", rpm, "rev/min", "map speeds");
  out.write("/string_stability/map/wob_N", wob, "N", "map WOB values");
  out.write("/string_stability/map/max_growth_rate_1_s", G, "1/s", "max Re(lambda) (wob x rpm); NaN = not computed");
  out.write("/string_stability/map/frequency_Hz", F, "Hz", "frequency of the most unstable eigenvalue");
  out.write("/string_stability/map/hohl_max_growth_1_s", H, "1/s", "max first-order Hohl growth over every torsional mode");
  out.write("/string_stability/map/yield_ratio", Y, "-",
            "steady string torque over the torsional yield torque, worst section (> 1: above yield)");
  out.write("/string_stability/map/p_unstable", Pu, "-",
            "probability that the point is unstable given the force map's errors (error_model attribute)");
  out.write("/string_stability/map/slope_se_N_m_s", Se, "N m s/rad", "standard error of the torque slope at constant WOB");
  out.write("/string_stability/map/coverage_outside_map", Cs, "-",
            "share of the bit torque from cutters outside the force map's data");
  out.attr("/string_stability/map", "error_model", error_model);
  double p_max = 0, p_sum = 0, cov_max = 0;
  long p_n = 0;
  for (Eigen::Index k = 0; k < Pu.size(); ++k)
    if (std::isfinite(Pu(k))) {
      p_max = std::max(p_max, Pu(k));
      p_sum += Pu(k);
      ++p_n;
      cov_max = std::max(cov_max, Cs(k));
    }
  out.summary("string_stability.map.p_unstable_max", p_max);
  out.summary("string_stability.map.p_unstable_mean", p_n ? p_sum / static_cast<double>(p_n) : 0.0);
  out.write_scalar("/string_stability/map/p_unstable_max", p_max, "-", "largest p_unstable of the map");
  out.write_scalar("/string_stability/map/p_unstable_mean", p_n ? p_sum / static_cast<double>(p_n) : 0.0, "-",
                   "mean p_unstable over the map's points");
  out.summary("string_stability.map.p_evaluations", evaluations.load());
  out.summary("string_stability.map.p_nonmonotone_points", nonmonotone.load());
  out.summary("string_stability.map.coverage_outside_map_max", cov_max);
  if (cov_max > c.table("bit_rock").real("map_coverage_warn"))
    warn.add("up to " + format_number(100 * cov_max) +
             " % of the bit torque comes from cutters outside the force map's data at some map points "
             "(map/coverage_outside_map)");
  const long n_done = done.load();
  out.summary("string_stability.map.points", n_done);
  out.summary("string_stability.map.unstable_fraction", n_done ? static_cast<double>(unstable) / static_cast<double>(n_done) : 0.0);
  out.summary("string_stability.map.seconds_per_point", n_done ? map_wall_s / static_cast<double>(n_done) : 0.0);
  out.summary("string_stability.map.dense_fallbacks", fallbacks.load());
  out.summary("string_stability.map.continuation_failures", cont_failures.load());
  out.summary("string_stability.map.threads", nthreads);
  out.summary("string_stability.map.points_above_yield", yielded);
  if (yielded > 0)
    warn.add(std::to_string(yielded) + " of " + std::to_string(n_done) +
             " map points drill with a steady torque above the torsional yield torque of a section (map/yield_ratio > 1)");
  warn.write(out);
}

// Numerical-honesty thresholds of string_time (docs/STRING_NUMERICS.md).
// Bit-speed tolerance (atol + rtol |kick|) as a fraction of the kick above which a predicted
// instability may be damped numerically: on hfto_quick (3.1 1/s at 62 Hz, kick 0.01 rad/s) rate
// tolerances of 0.1 % and 1 % of the kick fit the growth within 0.4 %, 3 % of it shows no
// growth at all (docs/STRING_NUMERICS.md).
constexpr double kLooseRateTolerance = 1e-2;
constexpr double kGrowthMismatch = 0.10;      // |fit − predicted| / predicted that is flagged
constexpr double kStiffSteps = 1e6;           // explicit steps the stability limit forces
constexpr double kDopriStabilityLimit = 3.3;  // |λ h| on the imaginary axis, Dormand–Prince 5(4)

/// Spectral radius of the string's state matrix, from its fastest torsional and axial modes and
/// (regenerative) the upwind transport over the delay cells [1/s].
double spectral_radius(const ds::DrillStringSystem& sys, const ds::StabilityAnalyzer& an) {
  double r = an.torsional_omega().size() ? an.torsional_omega().maxCoeff() : 0.0;
  if (sys.sparse()) {  // only the lowest modes are computed: the Gershgorin bound instead
    r = ds::omega_max_bound_rad_s(sys.torsion_K_free(), sys.torsion_M_free());
    if (sys.has_axial()) r = std::max(r, ds::omega_max_bound_rad_s(sys.fe().axial.K, sys.fe().axial.M));
  } else if (sys.has_axial()) {
    const int a0 = sys.params().axial.mode == ds::AxialMode::TopVelocity ? 1 : 0;
    const int na = sys.nodes() - a0;
    const ds::Modes ma = ds::modal_analysis(sys.fe().axial.K.block(a0, a0, na, na),
                                            sys.fe().axial.M.block(a0, a0, na, na), 0);
    r = std::max(r, ma.omega_rad_s.maxCoeff());
  }
  if (sys.delay_cells() > 0)  // second-order upwind: |λ| ≤ 4 Ω / Δθ, Δθ = 2π/(N M)
    r = std::max(r, 4.0 * sys.operating_point().omega_rad_s * sys.delay_cells() * sys.params().bit.blades / (2 * M_PI));
  return r;
}

void run_time(const Case& c, Output& out, RunContext& ctx) {
  const ds::DrillStringSystem sys = make_system(c);
  SceneWarnings warn("string_time");
  report_delay_resolution(c, out, warn, "string_time");
  const CaseTable& tt = c.table("time");
  const ds::TimeRunOptions o = time_run_options(c, sys);
  if (ctx.interrupted()) return;
  // Predicted growth rate at this operating point (for the fitted-vs-predicted check).
  ds::StabilityAnalyzer an(sys, stability_options(c), 5);
  if (ctx.interrupted()) return;
  const double rpm0 = c.table("top_drive").real("rpm");
  const double w_ref = rpm0 * kRpmToRad;
  const ds::StabilityPoint P = an.at(rpm0, c.table("axial").real("wob_N"));
  const bool unstable = P.max_growth_rate > 0;

  const int b = sys.nodes() - 1;
  const double kick = tt.real("perturbation_rad_s");
  // Before the run: can the integrator and the sampling see what is predicted?
  if (unstable) {
    const double tol = o.integrator.atol[static_cast<std::size_t>(sys.theta_index(b) + 1)] + o.integrator.rtol * std::abs(kick);
    if (kick == 0.0)
      warn.add("the operating point is predicted unstable (Re lambda = " + format_number(P.max_growth_rate) +
               " 1/s) but time.perturbation_rad_s = 0: the oscillation grows from round-off only");
    else if (tol > kLooseRateTolerance * std::abs(kick))
      warn.add("tolerances loose relative to the predicted instability (Re lambda = " + format_number(P.max_growth_rate) +
               " 1/s at " + format_number(P.max_growth_frequency_Hz) + " Hz): the bit-speed tolerance atol + rtol |kick| = " +
               format_number(tol) + " rad/s is " + format_number(100 * tol / std::abs(kick)) +
               " % of the kick time.perturbation_rad_s (flagged above " + format_number(100 * kLooseRateTolerance) +
               " %): the integrator may damp the growth numerically; tighten solver.atol_rate_rad_s / rtol");
    if (o.sample_rate_Hz < 2.0 * P.max_growth_frequency_Hz)
      warn.add("time.sample_rate_Hz = " + format_number(o.sample_rate_Hz) + " is below twice the predicted frequency " +
               format_number(P.max_growth_frequency_Hz) + " Hz: the series and its spectrum are aliased");
  }
  std::string yield_at;
  if (const double yr = steady_yield_ratio(sys, P.tob_N_m, &yield_at); yr > 1.0)
    warn.add("steady drilling torque is " + format_number(100 * yr) + " % of the torsional yield torque of " + yield_at +
             " (0.577 yield_strength_Pa J / (od_m / 2))");
  double stab_steps = 0;
  if (o.integrator.method == ds::Method::DoPri5) {
    const double rho = spectral_radius(sys, an);
    stab_steps = o.duration_s * rho / kDopriStabilityLimit;
    if (stab_steps > kStiffSteps)
      warn.add("stiff for an explicit method: the fastest mode of the model (|lambda| = " + format_number(rho) +
               " 1/s) limits dopri5 to steps <= " + format_number(kDopriStabilityLimit / rho) + " s, at least " +
               format_number(std::ceil(stab_steps)) + " steps for this run; solver.method = \"bdf\" is not limited so");
  }
  // Torsional yield during the run: the largest element torque k_e |theta_i+1 − theta_i| over
  // its section's yield torque, per sample.
  const ds::StringFE& fe = sys.fe();
  std::vector<double> elem_k, elem_ty;
  for (int e = 0; e + 1 < sys.nodes(); ++e) {
    elem_k.push_back(-fe.torsion.K.coeff(e, e + 1));
    elem_ty.push_back(sys.params().sections[static_cast<std::size_t>(fe.section_of_element[static_cast<std::size_t>(e)])].torsional_yield_torque_N_m());
  }
  double peak_yield = 0;
  int peak_elem = -1;

  Eigen::VectorXd y0 = sys.steady_state();
  y0[sys.theta_index(b) + 1] += kick;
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
      for (std::size_t e = 0; e < elem_k.size(); ++e) {
        const int i0 = sys.theta_index(static_cast<int>(e)), i1 = sys.theta_index(static_cast<int>(e) + 1);
        const double twist = (i1 >= 0 ? y[i1] : 0.0) - (i0 >= 0 ? y[i0] : 0.0);
        const double ratio = elem_k[e] * std::abs(twist) / elem_ty[e];
        if (ratio > peak_yield) { peak_yield = ratio; peak_elem = static_cast<int>(e); }
      }
      if (++k % 2000 == 0) ser.flush();
      return ctx.update(t);
    });
  } catch (const ds::IntegrationError& e) {
    failure = e.what();
  }
  ctx.end();
  ser.flush();
  // Metrics over what was simulated (also after a failure or Ctrl-C).
  const Eigen::VectorXd T = Eigen::Map<Eigen::VectorXd>(ts.data(), static_cast<Eigen::Index>(ts.size()));
  const Eigen::VectorXd W = Eigen::Map<Eigen::VectorXd>(wb.data(), static_cast<Eigen::Index>(wb.size()));
  const double t_end = ts.empty() ? 0.0 : ts.back();
  const double m0 = tt.real("metrics_start_s") >= 0 ? tt.real("metrics_start_s") : 0.5 * t_end;
  int i0 = 0;
  while (i0 < T.size() && T[i0] < m0) ++i0;
  const Eigen::VectorXd Wm = W.tail(W.size() - i0);
  const ds::Spectrum sp = ds::amplitude_spectrum(Wm, o.sample_rate_Hz);
  const double f_dom = ds::dominant_frequency(sp, 0.0);
  const double amp = ds::oscillation_amplitude(W, i0);
  const double stick = ds::stick_fraction(W, 0.01 * std::max(1e-9, w_ref), i0);
  // Growth (docs/STRING_NUMERICS.md): the envelope at the predicted frequency by complex
  // demodulation over a whole number of periods (2..10, fewer for fast growth so the window
  // stays within ~1/sigma), fitted from one window after the kick (its transient: the stable
  // modes it excites) until the oscillation leaves the linear regime (30 % of the peak
  // envelope or 5 % of the bit speed).
  const double f_fit = P.max_growth_frequency_Hz > 0 ? P.max_growth_frequency_Hz : f_dom;
  double sigma = std::nan(""), g0 = std::nan(""), g1 = std::nan("");
  int periods = 0;
  if (f_fit > 0 && std::isfinite(f_fit)) {
    const double sp_rate = std::abs(P.max_growth_rate) > 0 ? std::abs(P.max_growth_rate) : 1e-9;
    periods = static_cast<int>(std::clamp(std::floor(f_fit / sp_rate), 2.0, 10.0));
    const int window = static_cast<int>(std::lround(periods * o.sample_rate_Hz / f_fit));
    if (window >= 2 && 2 * window <= W.size()) {
      const Eigen::VectorXd env = ds::demodulated_envelope(W, o.sample_rate_Hz, f_fit, w_ref, window);
      g0 = tt.real("growth_start_s") >= 0 ? tt.real("growth_start_s") : window / o.sample_rate_Hz;
      g1 = t_end;
      if (tt.real("growth_window_s") >= 0) {
        g1 = tt.real("growth_window_s");
      } else if (unstable) {
        // The limit-cycle amplitude is known only when the envelope peaked before the end.
        double emax = 0;
        Eigen::Index imax = 0, ilast = 0;
        for (Eigen::Index i = 0; i < env.size(); ++i)
          if (std::isfinite(env[i])) {
            ilast = i;
            if (env[i] > emax) { emax = env[i]; imax = i; }
          }
        const double level = imax < ilast - window ? std::min(0.3 * emax, 0.05 * w_ref) : 0.05 * w_ref;
        for (Eigen::Index i = 0; i < env.size(); ++i)
          if (T[i] > g0 && std::isfinite(env[i]) && env[i] >= level) { g1 = T[i]; break; }
      }
      sigma = ds::log_slope(T, env, g0, g1);
    }
  }
  out.write("/string_time/spectrum/frequency_Hz", sp.frequency_Hz, "Hz", "spectrum frequencies");
  out.write("/string_time/spectrum/amplitude_rad_s", sp.amplitude, "rad/s", "bit speed amplitude spectrum (metrics window)");
  out.write_scalar("/string_time/metrics/dominant_frequency_Hz", f_dom, "Hz", "largest spectral peak of the bit speed");
  out.write_scalar("/string_time/metrics/amplitude_rad_s", amp, "rad/s", "half peak-to-peak of the bit speed");
  out.write_scalar("/string_time/metrics/stick_fraction", stick, "-", "fraction of time with |omega_bit| < 1 % of set speed");
  out.write_scalar("/string_time/metrics/growth_rate_fit_1_s", sigma, "1/s",
                   "slope of the log envelope (demodulated at growth_frequency_Hz) over the growth window");
  out.write_scalar("/string_time/metrics/growth_rate_predicted_1_s", P.max_growth_rate, "1/s", "max Re(lambda) at this point");
  out.write_scalar("/string_time/metrics/growth_frequency_Hz", f_fit, "Hz", "frequency the envelope is demodulated at");
  out.write_int("/string_time/metrics/growth_window_periods", periods, "periods of the demodulation window");
  out.write_scalar("/string_time/metrics/growth_start_s", g0, "s", "start of the growth-fit window");
  out.write_scalar("/string_time/metrics/growth_end_s", g1, "s", "end of the growth-fit window");
  out.write_scalar("/string_time/metrics/metrics_start_s", m0, "s", "start of the metrics window");
  out.write_scalar("/string_time/metrics/peak_yield_ratio", peak_yield, "-",
                   "largest element torque over its section's torsional yield torque during the run");
  const auto& s = r.stats;
  out.write_string("/string_time/solver/method", s.method);
  for (auto [name, v] : std::vector<std::pair<const char*, long>>{
           {"steps", s.steps}, {"rhs_evals", s.rhs_evals}, {"jac_evals", s.jac_evals},
           {"linear_setups", s.linear_setups}, {"nonlinear_iters", s.nonlinear_iters},
           {"nonlinear_conv_fails", s.nonlinear_conv_fails}, {"error_test_fails", s.error_test_fails},
           {"roots_found", s.roots_found}, {"stick_events", r.stick_events}})
    out.write_int(std::string("/string_time/solver/") + name, v, "integrator statistic");
  if (o.after_switch) {
    out.write_scalar("/string_time/solver/switch_time_s", r.switch_time_s, "s",
                     "when solver.switch_to took over (-1: the bit speed never fell to the threshold)");
    out.summary("string_time.switch_time_s", r.switch_time_s);
  }
  // After the run: does what happened match what was predicted?
  if (unstable && t_end > 0 && (!std::isfinite(sigma) || std::abs(sigma - P.max_growth_rate) > kGrowthMismatch * P.max_growth_rate))
    warn.add("fitted and predicted growth disagree: fitted " + format_number(sigma) + " 1/s over [" + format_number(g0) + ", " +
             format_number(g1) + "] s, predicted Re lambda = " + format_number(P.max_growth_rate) + " 1/s at " +
             format_number(P.max_growth_frequency_Hz) + " Hz (flagged beyond " + format_number(100 * kGrowthMismatch) +
             " %): check the solver tolerances, the run length and the growth window");
  if (peak_yield > 1.0 && peak_elem >= 0) {
    const int sec = fe.section_of_element[static_cast<std::size_t>(peak_elem)];
    warn.add("the torque in string.section[" + std::to_string(sec) + "] (" + sys.params().sections[static_cast<std::size_t>(sec)].name +
             ") reaches " + format_number(100 * peak_yield) + " % of its torsional yield torque at " +
             format_number(fe.torsion.z_m[peak_elem]) + " m depth");
  }
  if (o.integrator.method == ds::Method::DoPri5 && s.steps > 100000 && static_cast<double>(s.steps) >= 0.5 * stab_steps * (t_end / o.duration_s))
    warn.add("dopri5 took " + std::to_string(s.steps) + " steps over " + format_number(t_end) +
             " s, at its stability limit: the step was set by the fastest mode, not by accuracy (stiff); use solver.method = \"bdf\"");
  out.summary("string_time.dominant_frequency_Hz", f_dom);
  out.summary("string_time.amplitude_rpm", amp / kRpmToRad);
  out.summary("string_time.stick_fraction", stick);
  out.summary("string_time.growth_rate_fit_1_s", sigma);
  out.summary("string_time.growth_rate_predicted_1_s", P.max_growth_rate);
  out.summary("string_time.growth_window_s", g1 - g0);
  // The bit law at the run's operating point, with the force map's errors where it has them.
  out.summary("string_time.tob_N_m", P.tob_N_m);
  out.summary("string_time.torque_slope_N_m_s", P.torque_slope);
  if (c.table("axial").str("mode") == "constant_wob") {
    std::string note;
    if (const auto errs = slope_errors(c, sys.law(), &note)) {
      const auto a = errs->at_wob(P.rpm * kRpmToRad, P.wob_N);
      out.summary("string_time.tob_se_N_m", a.tob_se_N_m);
      out.summary("string_time.slope_se_N_m_s", a.slope_se);
    }
  }
  out.summary("string_time.peak_yield_ratio", peak_yield);
  out.summary("string_time.simulated_s", t_end);
  out.summary("string_time.steps", s.steps);
  out.summary("string_time.rhs_evals", s.rhs_evals);
  out.summary("string_time.method", s.method);
  out.summary("string_time.dofs", sys.size());
  warn.write(out);
  if (!failure.empty()) throw RunError("string_time: integrator gave up: " + failure);
}

// ---------------------------------------------------------------------------------------------
// Resource estimates, checked before any matrix is built (docs/FILE_SAFETY.md). The string's
// matrices are dense: K, M of both bars, the modal damping and the modal analyses grow as the
// square of the node count N, the state matrix and its eigenvalue solve (with eigenvectors for
// the rank-one update) as the square of the state size n, their work as n³. Coefficients
// measured with /usr/bin/time on this code (peak resident memory of string_modes,
// string_stability and string_time runs at N = 500 and 1000, docs/FILE_SAFETY.md).
constexpr double kSystemBytesPerNode2 = 110.0;   // system construction and modal analysis
constexpr double kFullBytesPerState2 = 140.0;    // stability.method = full: J and its eigen solve
constexpr double kModalBytesPerState2 = 24.0;    // stability.method = modal: J and projections
constexpr double kSampleBytes = 64.0;            // string_time: per sample kept in memory

// The sparse path (docs/STRING_NUMERICS.md, large strings): memory grows as N·m, m the modes
// kept exactly in the modal damping (damping.exact_modes): Lanczos bases and mode shapes, and
// for string_stability the Woodbury factors of the low-rank damping (complex, 2N × m) and the
// Arnoldi basis (2N × 181 complex). Coefficients from the peak resident memory of
// bench/drillstring_bench large (1–10 km, 1 m elements, m = 200; docs/PERFORMANCE.md), with margin.
constexpr double kSparseBytesPerNodeMode = 160.0;
constexpr double kSparseBytesPerNode = 12000.0;

struct StringSize {
  double nodes = 0, states = 0;
};

StringSize string_size(const Case& c, double cells) {
  StringSize z;
  z.nodes = 1;
  for (const CaseTable& t : c.array("string.section")) {
    ds::Section s;
    s.length_m = t.real("length_m");
    s.max_element_m = t.real("max_element_m");
    z.nodes += ds::element_count(s);
  }
  const bool prescribed_top = c.table("top_drive").str("mode") == "prescribed";
  const std::string am = c.table("axial").str("mode");
  const double nt = z.nodes - (prescribed_top ? 1 : 0);
  const double na = am == "constant_wob" ? 0.0 : z.nodes - (am == "top_velocity" ? 1 : 0);
  z.states = 2 * nt + 2 * na + cells;
  return z;
}

/// cells: delay cells of the regenerative model (0: none, or not yet known).
void check_string_resources(const Case& c, const std::string& scene, double cells) {
  (void)string_params(c);  // element counts per section first: they name the field
  const StringSize z = string_size(c, cells);
  const double N2 = z.nodes * z.nodes, n2 = z.states * z.states;
  const bool time = scene == "string_time" || (scene == "bit_compare" && c.table("bit_compare").boolean("time_run"));
  const std::string mp = c.table("string").str("matrices");
  const bool prescribed_top = c.table("top_drive").str("mode") == "prescribed";
  if (c.table("string").str("mass") == "lumped" && scene != "bit_compare" &&
      (mp == "sparse" || (mp == "auto" && z.nodes - (prescribed_top ? 1 : 0) > ds::kDenseModesMaxDofs))) {
    const double m = std::min<double>(static_cast<double>(c.table("damping").integer("exact_modes")), z.nodes);
    double mem = kSparseBytesPerNodeMode * z.nodes * m + kSparseBytesPerNode * z.nodes;
    std::string how = "sparse string matrices: N = " + format_number(z.nodes) + " nodes, " + format_number(m) +
                      " exactly damped modes (damping.exact_modes), ~" + format_number(kSparseBytesPerNodeMode) +
                      " N m + " + format_number(kSparseBytesPerNode) + " N bytes";
    if (scene == "string_stability" && c.table("stability").boolean("map") && resource_limits().threads > 1) {
      mem *= resource_limits().threads;  // one analyzer per map worker
      how += ", per map thread (" + format_number(resource_limits().threads) + " threads)";
    }
    if (scene == "string_modes") {
      const double k = std::min<double>(static_cast<double>(c.table("modes").integer("count")), z.nodes);
      mem += kSparseBytesPerNodeMode * z.nodes * k;
      how += ", + the same per mode written (modes.count)";
    }
    if (time) {
      const CaseTable& tt = c.table("time");
      const double samples = std::floor(tt.real("duration_s") * tt.real("sample_rate_Hz") + 1e-9) + 1;
      const double cols = 7.0 + (c.table("axial").str("mode") != "constant_wob" ? 1 : 0) + (cells > 0 ? 1 : 0);
      mem += kSampleBytes * samples;
      how += "; " + format_number(samples) + " samples in memory";
      if (cells > 0) {  // the delay columns leave the band: CVODE's dense Newton matrix and its LU
        mem += 16.0 * n2;
        how += "; the regenerative delay needs a dense Jacobian, ~16 n^2 bytes for n = " + format_number(z.states) + " states";
      }
      check_output_estimate(c, samples * cols * 8.0, scene,
                            format_number(samples) + " samples (time.duration_s x time.sample_rate_Hz) x " +
                                format_number(cols) + " channels x 8 bytes");
    }
    check_memory_estimate(c, mem, scene, how);
    return;
  }
  double mem = kSystemBytesPerNode2 * N2;
  std::string how = "dense string matrices: N = " + format_number(z.nodes) + " nodes, ~" +
                    format_number(kSystemBytesPerNode2) + " N^2 bytes";
  const bool map = (scene == "string_stability" && c.table("stability").boolean("map")) || scene == "bit_compare";
  if (scene != "string_modes") {
    const bool full = c.table("stability").str("method") == "full";
    double copies = 1;
    if (map) copies = std::max(1, resource_limits().threads);  // one analyzer per map worker
    mem += copies * (full ? kFullBytesPerState2 : kModalBytesPerState2) * n2;
    char w[64];
    std::snprintf(w, sizeof w, "%.1e", 25.0 * z.states * n2);
    how += "; state matrix of n = " + format_number(z.states) + " states and its eigenvalue solve, ~" +
           format_number(full ? kFullBytesPerState2 : kModalBytesPerState2) + " n^2 bytes" +
           (copies > 1 ? " per map thread (" + format_number(copies) + " threads)" : std::string()) +
           (full ? ", ~" + std::string(w) + " floating-point operations (25 n^3)" : std::string());
  }
  if (time) {
    const CaseTable& tt = c.table("time");
    const double samples = std::floor(tt.real("duration_s") * tt.real("sample_rate_Hz") + 1e-9) + 1;
    const double cols = 7.0 + (c.table("axial").str("mode") != "constant_wob" ? 1 : 0) + (cells > 0 ? 1 : 0);
    mem += 16.0 * n2 + kSampleBytes * samples;  // a dense Jacobian and its LU; samples in memory
    how += "; " + format_number(samples) + " samples in memory";
    check_output_estimate(c, samples * cols * 8.0, scene,
                          format_number(samples) + " samples (time.duration_s x time.sample_rate_Hz) x " +
                              format_number(cols) + " channels x 8 bytes");
  }
  check_memory_estimate(c, mem, scene, how);
}

}  // namespace

/// check_string_resources without, then (regenerative model) with the delay cells the run
/// will use (finding them needs the torsional modes, an N^3 solve the first check bounds).
void check_string_resources(const Case& c, const std::string& scene) {
  check_string_resources(c, scene, 0.0);
  if (c.table("depth_of_cut").str("model") != "regenerative") return;
  const double rpm_min = scene == "string_stability" ? stability_rpm_min(c) : -1;
  check_string_resources(c, scene, delay_resolution(c, rpm_min).cells);
}

/// The time run's windows against the run itself: enough samples, metrics and growth windows
/// inside [0, duration_s].
void validate_time(const Case& c) {
  const CaseTable& tt = c.table("time");
  const double T = tt.real("duration_s"), fs = tt.real("sample_rate_Hz");
  const double samples = std::floor(T * fs + 1e-9);
  if (samples < kMinTimeSamples)
    tt.fail("sample_rate_Hz", ">= " + format_number(kMinTimeSamples) + " / duration_s = " +
                                  format_number(kMinTimeSamples / T) + " [Hz]",
            "the run would have " + format_number(samples) + " samples after t = 0; the metrics need at least " +
                format_number(kMinTimeSamples));
  const double m0 = tt.real("metrics_start_s");
  if (m0 >= 0 && !(m0 + kMinTimeSamples / fs <= T))
    tt.fail("metrics_start_s", "-1 or <= duration_s - " + format_number(kMinTimeSamples) + " samples = " +
                                   format_number(T - kMinTimeSamples / fs) + " [s]",
            "the metrics window would start after the run ends (or hold too few samples)");
  const double g1 = tt.real("growth_window_s");
  if (g1 >= 0 && !(g1 > 0 && g1 <= T))
    tt.fail("growth_window_s", "-1 or in (0, duration_s = " + format_number(T) + "] [s]",
            "end of the growth-fit window");
  const double g0 = tt.real("growth_start_s");
  if (g0 >= 0 && !(g0 < (g1 >= 0 ? g1 : T)))
    tt.fail("growth_start_s", "-1 or < " + std::string(g1 >= 0 ? "growth_window_s" : "duration_s") + " = " +
                                  format_number(g1 >= 0 ? g1 : T) + " [s]",
            "start of the growth-fit window");
}

namespace {

void validate_string(const Case& c) {
  const CaseTable& st = c.table("stability");
  const ds::DrillStringSystem sys = make_system(c, stability_rpm_min(c));
  // map_errors = "require" refuses a map without errors here, before any work.
  (void)map_law_with_errors(c, sys.law(), nullptr);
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
  auto val_modes = [](const Case& c) {
    check_string_resources(c, "string_modes");
    (void)make_system(c);
  };
  add_scene({"string_modes", val_modes, run_modes});
  add_scene({"string_stability", [](const Case& c) {
               check_string_resources(c, "string_stability");
               validate_string(c);
             }, run_stability});
  add_scene({"string_time", [](const Case& c) {
               check_string_resources(c, "string_time");
               validate_time(c);
               validate_string(c);
               (void)time_run_options(c, make_system(c));
             }, run_time});
}

}  // namespace drillsim::app
