// Drill-string scenes: string_modes, string_stability (point, torque curve, map), string_time.
#include "drillsim/app/run.hpp"
#include "drillsim/coupling/stability_grid.hpp"
#include "drillsim/drillstring/metrics.hpp"
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/drillstring/yield.hpp"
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

/// string_stability's problem. The bit law is wrapped so that the p_unstable analysis can shift
/// its torque slope (with shift 0 it is the law itself, bit for bit); the map's errors are
/// carried at constant WOB only.
struct StabilityProblem {
  std::shared_ptr<const ds::BitRockLaw> base;
  std::shared_ptr<coupling::SlopeShiftLaw> shifted;
  std::unique_ptr<ds::DrillStringSystem> sys;
  std::unique_ptr<coupling::SlopeErrors> errs;
  std::string error_model;  ///< "sampled", "linear", "none" (a map without errors) or "exact law"
};

StabilityProblem stability_problem(const Case& c, SceneWarnings& warn) {
  StabilityProblem p;
  p.base = bit_law(c);
  p.shifted = std::make_shared<coupling::SlopeShiftLaw>(p.base);
  p.sys = std::make_unique<ds::DrillStringSystem>(make_system(c, stability_rpm_min(c), p.shifted));
  std::string err_note;
  const bool constant_wob = c.table("axial").str("mode") == "constant_wob";
  const bool map = dynamic_cast<const coupling::MapBitLaw*>(p.base.get()) != nullptr;
  if (constant_wob) p.errs = slope_errors(c, *p.base, &err_note);
  else if (map) err_note = "p_unstable is the nominal verdict: the map's errors are carried at constant WOB only (axial.mode)";
  if (!err_note.empty()) warn.add(err_note);
  p.error_model = p.errs ? (p.errs->options().sampled ? "sampled" : "linear") : (map ? "none" : "exact law");
  return p;
}

void write_point_verdict(const Case& c, Output& out, const ds::StabilityPoint& P, const coupling::PointVerdict& V,
                         const std::string& error_model, SceneWarnings& warn) {
  const std::string pg = "/string_stability/point";
  const double z = V.slope_se > 0 ? P.torque_slope / V.slope_se : std::nan("");
  out.attr(pg, "error_model", error_model);
  out.attr(pg, "p_unstable", V.p_unstable);  // also as an attribute, for the plots
  out.write_scalar(pg + "/p_unstable", V.p_unstable, "-", "probability that the point is unstable given the force map's errors");
  out.write_scalar(pg + "/slope_se_N_m_s", V.slope_se, "N m s/rad", "standard error of the torque slope at constant WOB");
  out.write_scalar(pg + "/slope_z", z, "-", "torque slope over its standard error");
  out.write_scalar(pg + "/critical_slope_N_m_s", V.critical_slope, "N m s/rad",
                   "torque slope at which the point turns unstable (NaN: no single crossing within 5 SE)");
  out.write_scalar(pg + "/tob_se_N_m", V.tob_se, "N m", "standard error of TOB at constant WOB");
  out.write_scalar(pg + "/coverage_outside_map", V.coverage, "-", "share of the bit torque from cutters outside the force map's data");
  out.summary("string_stability.point.p_unstable", V.p_unstable);
  out.summary("string_stability.point.slope_se_N_m_s", V.slope_se);
  out.summary("string_stability.point.slope_z", z);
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

void write_point_summary(Output& out, const ds::DrillStringSystem& sys, const ds::StabilityAnalyzer& an,
                         const ds::StabilityPoint& P, double rpm0, SceneWarnings& warn) {
  std::string yield_at;
  const double yr = section_yield_ratio(sys, P.tob_N_m, &yield_at);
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
}

/// Torque-vs-RPM at constant WOB: the characteristic whose slope drives HFTO, with the force
/// map's errors where it has them.
void write_torque_curve(Output& out, const ds::BitRockLaw& law, const coupling::SlopeErrors* errs,
                        const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob) {
  const std::string g = "/string_stability/torque_curve/";
  Eigen::MatrixXd T(wob.size(), rpm.size()), S(T.rows(), T.cols()), D(T.rows(), T.cols());
  for (int i = 0; i < wob.size(); ++i)
    for (int j = 0; j < rpm.size(); ++j) {
      const auto a = law.at_wob(rpm[j] * kRpmToRad, wob[i]);
      T(i, j) = a.tob_N_m; S(i, j) = a.dT_domega; D(i, j) = a.doc_m;
    }
  out.write(g + "rpm", rpm, "rev/min", "bit speed");
  out.write(g + "wob_N", wob, "N", "weight on bit");
  out.write(g + "tob_N_m", T, "N m", "torque on bit at constant WOB (wob x rpm)");
  out.write(g + "slope_N_m_s_rad", S, "N m s/rad", "dTOB/dOmega at constant WOB");
  out.write(g + "doc_m", D, "m", "depth of cut per revolution");
  if (!errs) return;
  Eigen::MatrixXd Se(T.rows(), T.cols()), Te = Se;
  for (int i = 0; i < wob.size(); ++i)
    for (int j = 0; j < rpm.size(); ++j) {
      const auto a = errs->at_wob(rpm[j] * kRpmToRad, wob[i]);
      Se(i, j) = a.slope_se;
      Te(i, j) = a.tob_se_N_m;
    }
  out.write(g + "slope_se_N_m_s_rad", Se, "N m s/rad",
            "standard error of dTOB/dOmega at constant WOB from the force map's errors");
  out.write(g + "tob_se_N_m", Te, "N m", "standard error of TOB at constant WOB");
}

/// The RPM x WOB map: growth rate, its frequency, Hohl's first-order growth, the yield ratio and
/// each point's verdict from the force map's errors (NaN: not computed, e.g. after Ctrl-C).
struct StabilityMap {
  Eigen::MatrixXd G, F, H, Y, Pu, Se, Cs;
  long done = 0, fallbacks = 0, cont_failures = 0, evaluations = 0, nonmonotone = 0;
  int threads = 1;
  double wall_s = 0;
};

StabilityMap stability_map(const Case& c, StabilityProblem& p, ds::StabilityAnalyzer& an, const Eigen::VectorXd& rpm,
                           const Eigen::VectorXd& wob, double critical_slope_hint, RunContext& ctx) {
  StabilityMap M;
  M.G = Eigen::MatrixXd::Constant(wob.size(), rpm.size(), std::nan(""));
  M.F = M.H = M.Y = M.Pu = M.Se = M.Cs = M.G;
  ctx.begin("string_stability map", static_cast<double>(M.G.size()), "points");
  const auto map_start = std::chrono::steady_clock::now();
  // Rows are independent: workers (each with its own analyzer, a copy of the system) take the
  // next WOB row and walk it in RPM, each point continuing the rank-one roots of its neighbour
  // (StabilityAnalyzer::next; the row's first point is solved afresh); each result lands in its
  // own cell, so the map does not depend on the thread count. The main thread reports progress
  // and watches for Ctrl-C.
  std::atomic<long> done{0}, fallbacks{0}, cont_failures{0}, evaluations{0}, nonmonotone{0};
  coupling::StabilityGridOptions go;
  go.threads = ctx.threads();
  go.continuation = true;
  go.monitor = [&] { return ctx.update(static_cast<double>(done.load())); };  // false on Ctrl-C
  M.threads = coupling::stability_grid_workers(rpm.size(), wob.size(), go);
  const ds::StabilityOptions so = stability_options(c);
  const int report = static_cast<int>(c.table("stability").integer("report_modes"));
  // One slope-shifted law, system and analyzer per extra worker (the shift is the worker's own
  // state); worker 0 reuses the point's.
  std::vector<std::shared_ptr<coupling::SlopeShiftLaw>> laws{p.shifted};
  std::vector<std::unique_ptr<ds::DrillStringSystem>> systems;
  std::vector<std::unique_ptr<ds::StabilityAnalyzer>> own(static_cast<std::size_t>(M.threads));
  for (int w = 1; w < M.threads; ++w) {
    laws.push_back(std::make_shared<coupling::SlopeShiftLaw>(p.base));
    systems.push_back(std::make_unique<ds::DrillStringSystem>(make_system(c, stability_rpm_min(c), laws.back())));
  }
  coupling::stability_grid(rpm, wob, go, [&](int w) -> coupling::StabilityGridWorker {
    const auto wi = static_cast<std::size_t>(w);
    if (w > 0) own[wi] = std::make_unique<ds::StabilityAnalyzer>(*systems[wi - 1], so, report);
    ds::StabilityAnalyzer* a = w > 0 ? own[wi].get() : &an;
    // The worker's row so far: torque slopes, and its analyzer's counters before the row.
    auto slope_row = std::make_shared<std::vector<double>>(static_cast<std::size_t>(rpm.size()));
    auto counted = std::make_shared<std::pair<long, long>>(a->dense_fallbacks(), a->continuation_failures());
    coupling::StabilityGridWorker gw;
    gw.analyzer = a;
    gw.point = [&, a, slope_row](Eigen::Index i, Eigen::Index j, const ds::StabilityPoint& Q) {
      M.G(i, j) = Q.max_growth_rate;
      M.F(i, j) = Q.max_growth_frequency_Hz;
      M.H(i, j) = Q.hohl_max_growth_rate;  // every torsional mode, not only those reported
      M.Y(i, j) = section_yield_ratio(a->system(), Q.tob_N_m);
      (*slope_row)[static_cast<std::size_t>(j)] = Q.torque_slope;
    };
    // The verdicts after the row's walk (their solves at shifted slopes would interrupt its
    // continuation). The operating point's critical slope is tried first: where the state
    // matrix depends on the point only through the slope (torsional, constant WOB, no delay)
    // it is the same.
    gw.row_done = [&, a, wi, slope_row, counted](Eigen::Index i) {
      for (Eigen::Index j = 0; j < rpm.size(); ++j) {
        const coupling::PointVerdict v = coupling::point_verdict(*a, *laws[wi], p.errs.get(), rpm[j], wob[i],
                                  (*slope_row)[static_cast<std::size_t>(j)], M.G(i, j), critical_slope_hint);
        M.Pu(i, j) = v.p_unstable;
        M.Se(i, j) = v.slope_se;
        M.Cs(i, j) = v.coverage;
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
  M.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - map_start).count();
  ctx.end();
  M.done = done.load();
  M.fallbacks = fallbacks.load();
  M.cont_failures = cont_failures.load();
  M.evaluations = evaluations.load();
  M.nonmonotone = nonmonotone.load();
  return M;
}

void write_stability_map(const Case& c, Output& out, const StabilityMap& M, const Eigen::VectorXd& rpm,
                         const Eigen::VectorXd& wob, const std::string& error_model, SceneWarnings& warn) {
  const std::string g = "/string_stability/map";
  out.write(g + "/rpm", rpm, "rev/min", "map speeds");
  out.write(g + "/wob_N", wob, "N", "map WOB values");
  out.write(g + "/max_growth_rate_1_s", M.G, "1/s", "max Re(lambda) (wob x rpm); NaN = not computed");
  out.write(g + "/frequency_Hz", M.F, "Hz", "frequency of the most unstable eigenvalue");
  out.write(g + "/hohl_max_growth_1_s", M.H, "1/s", "max first-order Hohl growth over every torsional mode");
  out.write(g + "/yield_ratio", M.Y, "-",
            "steady string torque over the torsional yield torque, worst section (> 1: above yield)");
  out.write(g + "/p_unstable", M.Pu, "-",
            "probability that the point is unstable given the force map's errors (error_model attribute)");
  out.write(g + "/slope_se_N_m_s", M.Se, "N m s/rad", "standard error of the torque slope at constant WOB");
  out.write(g + "/coverage_outside_map", M.Cs, "-", "share of the bit torque from cutters outside the force map's data");
  out.attr(g, "error_model", error_model);
  long unstable = 0, yielded = 0, p_n = 0;
  double p_max = 0, p_sum = 0, cov_max = 0;
  for (Eigen::Index k = 0; k < M.G.size(); ++k) {
    unstable += M.G(k) >= 0 ? 1 : 0;
    yielded += M.Y(k) > 1.0 ? 1 : 0;
    if (!std::isfinite(M.Pu(k))) continue;
    p_max = std::max(p_max, M.Pu(k));
    p_sum += M.Pu(k);
    ++p_n;
    cov_max = std::max(cov_max, M.Cs(k));
  }
  const double p_mean = p_n ? p_sum / static_cast<double>(p_n) : 0.0;
  out.summary("string_stability.map.p_unstable_max", p_max);
  out.summary("string_stability.map.p_unstable_mean", p_mean);
  out.write_scalar(g + "/p_unstable_max", p_max, "-", "largest p_unstable of the map");
  out.write_scalar(g + "/p_unstable_mean", p_mean, "-", "mean p_unstable over the map's points");
  out.summary("string_stability.map.p_evaluations", M.evaluations);
  out.summary("string_stability.map.p_nonmonotone_points", M.nonmonotone);
  out.summary("string_stability.map.coverage_outside_map_max", cov_max);
  if (cov_max > c.table("bit_rock").real("map_coverage_warn"))
    warn.add("up to " + format_number(100 * cov_max) +
             " % of the bit torque comes from cutters outside the force map's data at some map points "
             "(map/coverage_outside_map)");
  const double n = static_cast<double>(M.done);
  out.summary("string_stability.map.points", M.done);
  out.summary("string_stability.map.unstable_fraction", M.done ? static_cast<double>(unstable) / n : 0.0);
  out.summary("string_stability.map.seconds_per_point", M.done ? M.wall_s / n : 0.0);
  out.summary("string_stability.map.dense_fallbacks", M.fallbacks);
  out.summary("string_stability.map.continuation_failures", M.cont_failures);
  out.summary("string_stability.map.threads", M.threads);
  out.summary("string_stability.map.points_above_yield", yielded);
  if (yielded > 0)
    warn.add(std::to_string(yielded) + " of " + std::to_string(M.done) +
             " map points drill with a steady torque above the torsional yield torque of a section (map/yield_ratio > 1)");
}

void run_stability(const Case& c, Output& out, RunContext& ctx) {
  // Interrupts are checked between the dense solves (one solve itself runs to its end; the
  // resource check bounds its size before the run).
  SceneWarnings warn("string_stability");
  StabilityProblem p = stability_problem(c, warn);
  const ds::DrillStringSystem& sys = *p.sys;
  report_delay_resolution(c, out, warn, "string_stability", stability_rpm_min(c));
  if (ctx.interrupted()) return warn.write(out);
  const CaseTable& st = c.table("stability");
  ds::StabilityAnalyzer an(sys, stability_options(c), static_cast<int>(st.integer("report_modes")));
  if (ctx.interrupted()) return warn.write(out);
  const double rpm0 = c.table("top_drive").real("rpm"), wob0 = c.table("axial").real("wob_N");
  const ds::StabilityPoint P = an.at(rpm0, wob0);
  write_point(out, "/string_stability/point", P);
  const coupling::PointVerdict V =
      coupling::point_verdict(an, *p.shifted, p.errs.get(), rpm0, wob0, P.torque_slope, P.max_growth_rate);
  write_point_verdict(c, out, P, V, p.error_model, warn);
  write_point_summary(out, sys, an, P, rpm0, warn);
  if (ctx.interrupted()) return warn.write(out);

  const Eigen::VectorXd rpm = linspace(st.real("rpm_min"), st.real("rpm_max"), st.integer("rpm_count"));
  const Eigen::VectorXd wob = st.boolean("map")
                                  ? linspace(st.real("wob_min_N"), st.real("wob_max_N"), st.integer("wob_count"))
                                  : linspace(wob0, wob0, 1);
  write_torque_curve(out, sys.law(), p.errs.get(), rpm, wob);
  const std::string& campbell = st.str("campbell");
  if ((campbell == "on" || (campbell == "auto" && !sys.sparse())) && !ctx.interrupted())
    write_campbell(out, an, rpm, wob0, ctx);
  if (!st.boolean("map") || ctx.interrupted()) return warn.write(out);
  const StabilityMap M = stability_map(c, p, an, rpm, wob, V.critical_slope, ctx);
  write_stability_map(c, out, M, rpm, wob, p.error_model, warn);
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

/// Before string_time's run: can the integrator and the sampling see what is predicted, is the
/// steady torque above yield, is an explicit method limited by stiffness? Returns the explicit
/// steps the stability limit forces (0: not an explicit method).
double warn_before_time_run(const Case& c, const ds::DrillStringSystem& sys, const ds::StabilityAnalyzer& an,
                            const ds::TimeRunOptions& o, const ds::StabilityPoint& P, SceneWarnings& warn) {
  const double kick = c.table("time").real("perturbation_rad_s");
  if (P.max_growth_rate > 0) {
    const int b = sys.nodes() - 1;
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
  if (const double yr = section_yield_ratio(sys, P.tob_N_m, &yield_at); yr > 1.0)
    warn.add("steady drilling torque is " + format_number(100 * yr) + " % of the torsional yield torque of " + yield_at +
             " (0.577 yield_strength_Pa J / (od_m / 2))");
  if (o.integrator.method != ds::Method::DoPri5) return 0.0;
  const double rho = spectral_radius(sys, an);
  const double stab_steps = o.duration_s * rho / kDopriStabilityLimit;
  if (stab_steps > kStiffSteps)
    warn.add("stiff for an explicit method: the fastest mode of the model (|lambda| = " + format_number(rho) +
             " 1/s) limits dopri5 to steps <= " + format_number(kDopriStabilityLimit / rho) + " s, at least " +
             format_number(std::ceil(stab_steps)) + " steps for this run; solver.method = \"bdf\" is not limited so");
  return stab_steps;
}

/// What string_time's integration leaves: the bit speed per sample, the peak element torque
/// over yield, the integrator's result and (on failure) its message.
struct TimeRun {
  std::vector<double> t, omega_bit;
  ds::TorsionalYieldMonitor yield;
  ds::TimeRunResult result;
  std::string failure;
  explicit TimeRun(const ds::DrillStringSystem& sys) : yield(sys) {}
};

/// The run from the steady state with the bit speed kicked, written to /string_time/series as
/// it goes (also up to a failure or Ctrl-C).
void integrate_time_run(const Case& c, const ds::DrillStringSystem& sys, const ds::TimeRunOptions& o, Output& out,
                        RunContext& ctx, TimeRun& run) {
  const int b = sys.nodes() - 1;
  Eigen::VectorXd y0 = sys.steady_state();
  y0[sys.theta_index(b) + 1] += c.table("time").real("perturbation_rad_s");
  std::vector<std::string> cols{"t_s", "omega_top_rad_s", "omega_bit_rad_s", "tob_N_m", "wob_N", "doc_m", "top_torque_N_m"};
  std::vector<std::string> units{"s", "rad/s", "rad/s", "N m", "N", "m", "N m"};
  if (sys.has_axial()) { cols.push_back("v_bit_m_s"); units.push_back("m/s"); }
  const bool regen = sys.delay_cells() > 0;
  // doc_m is the depth that loads the bit (≥ 0); the signed N(U − s_M) shows lift-off.
  if (regen) { cols.push_back("doc_signed_m"); units.push_back("m"); }
  SeriesWriter ser = out.series("/string_time/series", cols, units, "sampled time series");
  ctx.begin("string_time", o.duration_s, "s simulated");
  long k = 0;
  try {
    run.result = ds::run_time(sys, y0, o, [&](double t, const Eigen::VectorXd& y) {
      const ds::BitLoad L = sys.bit_load(y.data());
      const double wbit = sys.node_omega(y.data(), b);
      std::vector<double> row{t, sys.node_omega(y.data(), 0), wbit, sys.rock_torque(y.data()), L.wob_N,
                              sys.has_axial() ? sys.doc(y.data()) : sys.law().doc_for_wob(wbit, sys.params().axial.wob_N),
                              sys.top_torque(y.data())};
      if (sys.has_axial()) row.push_back(sys.node_axial_velocity(y.data(), b));
      if (regen) row.push_back(sys.doc_signed(y.data()));
      ser.append(row);
      run.t.push_back(t);
      run.omega_bit.push_back(wbit);
      run.yield.sample(y);
      if (++k % 2000 == 0) ser.flush();
      return ctx.update(t);
    });
  } catch (const ds::IntegrationError& e) {
    run.failure = e.what();
  }
  ctx.end();
  ser.flush();
}

/// string_time's metrics over what was simulated: the bit speed's spectrum, amplitude and stick
/// fraction over the metrics window, and the growth rate at the predicted frequency.
struct TimeMetrics {
  double t_end = 0, metrics_start = 0, growth_frequency_Hz = 0;
  ds::SpeedMetrics speed;
  ds::GrowthFit growth;
};

TimeMetrics time_metrics(const Case& c, const ds::TimeRunOptions& o, const ds::StabilityPoint& P, const TimeRun& run) {
  const CaseTable& tt = c.table("time");
  const Eigen::VectorXd T = Eigen::Map<const Eigen::VectorXd>(run.t.data(), static_cast<Eigen::Index>(run.t.size()));
  const Eigen::VectorXd W = Eigen::Map<const Eigen::VectorXd>(run.omega_bit.data(), static_cast<Eigen::Index>(run.omega_bit.size()));
  const double w_ref = c.table("top_drive").real("rpm") * kRpmToRad;
  TimeMetrics m;
  m.t_end = run.t.empty() ? 0.0 : run.t.back();
  m.metrics_start = tt.real("metrics_start_s") >= 0 ? tt.real("metrics_start_s") : 0.5 * m.t_end;
  m.speed = ds::speed_metrics(T, W, o.sample_rate_Hz, m.metrics_start, 0.01 * std::max(1e-9, w_ref));
  m.growth_frequency_Hz = P.max_growth_frequency_Hz > 0 ? P.max_growth_frequency_Hz : m.speed.dominant_frequency_Hz;
  ds::GrowthFitOptions go;
  go.start_s = tt.real("growth_start_s");
  go.end_s = tt.real("growth_window_s");
  go.unstable = P.max_growth_rate > 0;
  m.growth = ds::fit_growth_rate(T, W, o.sample_rate_Hz, m.growth_frequency_Hz, P.max_growth_rate, w_ref, go);
  return m;
}

void write_time_metrics(Output& out, const TimeMetrics& m, const ds::StabilityPoint& P, const TimeRun& run,
                        const ds::TimeRunOptions& o) {
  const std::string g = "/string_time/metrics/";
  out.write("/string_time/spectrum/frequency_Hz", m.speed.spectrum.frequency_Hz, "Hz", "spectrum frequencies");
  out.write("/string_time/spectrum/amplitude_rad_s", m.speed.spectrum.amplitude, "rad/s",
            "bit speed amplitude spectrum (metrics window)");
  out.write_scalar(g + "dominant_frequency_Hz", m.speed.dominant_frequency_Hz, "Hz", "largest spectral peak of the bit speed");
  out.write_scalar(g + "amplitude_rad_s", m.speed.amplitude_rad_s, "rad/s", "half peak-to-peak of the bit speed");
  out.write_scalar(g + "stick_fraction", m.speed.stick_fraction, "-", "fraction of time with |omega_bit| < 1 % of set speed");
  out.write_scalar(g + "growth_rate_fit_1_s", m.growth.rate_1_s, "1/s",
                   "slope of the log envelope (demodulated at growth_frequency_Hz) over the growth window");
  out.write_scalar(g + "growth_rate_predicted_1_s", P.max_growth_rate, "1/s", "max Re(lambda) at this point");
  out.write_scalar(g + "growth_frequency_Hz", m.growth_frequency_Hz, "Hz", "frequency the envelope is demodulated at");
  out.write_int(g + "growth_window_periods", m.growth.periods, "periods of the demodulation window");
  out.write_scalar(g + "growth_start_s", m.growth.start_s, "s", "start of the growth-fit window");
  out.write_scalar(g + "growth_end_s", m.growth.end_s, "s", "end of the growth-fit window");
  out.write_scalar(g + "metrics_start_s", m.metrics_start, "s", "start of the metrics window");
  out.write_scalar(g + "peak_yield_ratio", run.yield.peak_ratio(), "-",
                   "largest element torque over its section's torsional yield torque during the run");
  const auto& s = run.result.stats;
  out.write_string("/string_time/solver/method", s.method);
  for (auto [name, v] : std::vector<std::pair<const char*, long>>{
           {"steps", s.steps}, {"rhs_evals", s.rhs_evals}, {"jac_evals", s.jac_evals},
           {"linear_setups", s.linear_setups}, {"nonlinear_iters", s.nonlinear_iters},
           {"nonlinear_conv_fails", s.nonlinear_conv_fails}, {"error_test_fails", s.error_test_fails},
           {"roots_found", s.roots_found}, {"stick_events", run.result.stick_events}})
    out.write_int(std::string("/string_time/solver/") + name, v, "integrator statistic");
  if (o.after_switch) {
    out.write_scalar("/string_time/solver/switch_time_s", run.result.switch_time_s, "s",
                     "when solver.switch_to took over (-1: the bit speed never fell to the threshold)");
    out.summary("string_time.switch_time_s", run.result.switch_time_s);
  }
}

/// After the run: does what happened match what was predicted?
void warn_after_time_run(const ds::DrillStringSystem& sys, const ds::TimeRunOptions& o, const ds::StabilityPoint& P,
                         const TimeRun& run, const TimeMetrics& m, double stab_steps, SceneWarnings& warn) {
  const double sigma = m.growth.rate_1_s;
  if (P.max_growth_rate > 0 && m.t_end > 0 &&
      (!std::isfinite(sigma) || std::abs(sigma - P.max_growth_rate) > kGrowthMismatch * P.max_growth_rate))
    warn.add("fitted and predicted growth disagree: fitted " + format_number(sigma) + " 1/s over [" +
             format_number(m.growth.start_s) + ", " + format_number(m.growth.end_s) + "] s, predicted Re lambda = " +
             format_number(P.max_growth_rate) + " 1/s at " + format_number(P.max_growth_frequency_Hz) +
             " Hz (flagged beyond " + format_number(100 * kGrowthMismatch) +
             " %): check the solver tolerances, the run length and the growth window");
  if (run.yield.peak_ratio() > 1.0 && run.yield.peak_element() >= 0) {
    const int sec = run.yield.peak_section();
    warn.add("the torque in string.section[" + std::to_string(sec) + "] (" + sys.params().sections[static_cast<std::size_t>(sec)].name +
             ") reaches " + format_number(100 * run.yield.peak_ratio()) + " % of its torsional yield torque at " +
             format_number(sys.fe().torsion.z_m[run.yield.peak_element()]) + " m depth");
  }
  const long steps = run.result.stats.steps;
  if (o.integrator.method == ds::Method::DoPri5 && steps > 100000 &&
      static_cast<double>(steps) >= 0.5 * stab_steps * (m.t_end / o.duration_s))
    warn.add("dopri5 took " + std::to_string(steps) + " steps over " + format_number(m.t_end) +
             " s, at its stability limit: the step was set by the fastest mode, not by accuracy (stiff); use solver.method = \"bdf\"");
}

void summarize_time_run(const Case& c, Output& out, const ds::DrillStringSystem& sys, const ds::StabilityPoint& P,
                        const TimeRun& run, const TimeMetrics& m) {
  out.summary("string_time.dominant_frequency_Hz", m.speed.dominant_frequency_Hz);
  out.summary("string_time.amplitude_rpm", m.speed.amplitude_rad_s / kRpmToRad);
  out.summary("string_time.stick_fraction", m.speed.stick_fraction);
  out.summary("string_time.growth_rate_fit_1_s", m.growth.rate_1_s);
  out.summary("string_time.growth_rate_predicted_1_s", P.max_growth_rate);
  out.summary("string_time.growth_window_s", m.growth.end_s - m.growth.start_s);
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
  const auto& s = run.result.stats;
  out.summary("string_time.peak_yield_ratio", run.yield.peak_ratio());
  out.summary("string_time.simulated_s", m.t_end);
  out.summary("string_time.steps", s.steps);
  out.summary("string_time.rhs_evals", s.rhs_evals);
  out.summary("string_time.method", s.method);
  out.summary("string_time.dofs", sys.size());
}

void run_time(const Case& c, Output& out, RunContext& ctx) {
  const ds::DrillStringSystem sys = make_system(c);
  SceneWarnings warn("string_time");
  report_delay_resolution(c, out, warn, "string_time");
  const ds::TimeRunOptions o = time_run_options(c, sys);
  if (ctx.interrupted()) return;
  // Predicted growth rate at this operating point (for the fitted-vs-predicted check).
  ds::StabilityAnalyzer an(sys, stability_options(c), 5);
  if (ctx.interrupted()) return;
  const ds::StabilityPoint P = an.at(c.table("top_drive").real("rpm"), c.table("axial").real("wob_N"));
  const double stab_steps = warn_before_time_run(c, sys, an, o, P, warn);
  TimeRun run(sys);
  integrate_time_run(c, sys, o, out, ctx, run);
  // Metrics over what was simulated (also after a failure or Ctrl-C).
  const TimeMetrics m = time_metrics(c, o, P, run);
  write_time_metrics(out, m, P, run, o);
  warn_after_time_run(sys, o, P, run, m, stab_steps, warn);
  summarize_time_run(c, out, sys, P, run, m);
  warn.write(out);
  if (!run.failure.empty()) throw RunError("string_time: integrator gave up: " + run.failure);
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
