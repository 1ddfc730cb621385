// Coupling scenes: torque_curve (T(Ω) at constant WOB and constant ROP with the slope, and the
// E–S diagram next to the analytical Detournay–Defourny law) and bit_compare (bit designs or
// wear states through the same string and operating window). force_map: coupling_force_map.cpp.
#include "coupling_case.hpp"
#include "string_case.hpp"

#include "drillsim/app/run.hpp"
#include "drillsim/coupling/stability_grid.hpp"
#include "drillsim/coupling/operating_point.hpp"
#include "drillsim/coupling/window_stats.hpp"
#include "drillsim/drillstring/metrics.hpp"
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/util/linspace.hpp"
#include "drillsim/util/text.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <tuple>

namespace drillsim::app {

void register_force_map(SchemaRegistry& r);       // coupling_force_map.cpp
void register_map_resolution(SchemaRegistry& r);  // coupling_resolution.cpp

namespace cp = drillsim::coupling;

namespace {

constexpr double kRpm = 2 * M_PI / 60;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using util::linspace;
using util::num;

Eigen::VectorXd vec(const std::vector<double>& v) { return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())); }

/// Depth range a law is solved in: the map's for the map law, unbounded for the others.
cp::OperatingPoint at_wob(const ds::BitRockLaw& law, double omega, double wob) {
  if (const auto* m = dynamic_cast<const cp::MapBitLaw*>(&law)) return cp::solve_at_wob(*m, omega, wob);
  return cp::solve_at_wob(law, omega, wob, cp::Range{});
}

double bit_radius(const Case& c, const ds::BitRockLaw& law) {
  if (const auto* m = dynamic_cast<const cp::MapBitLaw*>(&law)) return m->bit().radius_m;
  return c.table("bit").real("radius_m");
}

// ---------------------------------------------------------------------------------------------
// torque_curve

struct Curve {
  Eigen::VectorXd rpm, wob, rop;
  Eigen::MatrixXd T, S, Sfd, D, Tb;       ///< constant WOB: wob × rpm (Tb: Σ r w SE(Ft) at the depth)
  Eigen::MatrixXd Tse, Sse, Dse, Cov;     ///< their errors from the map's (NaN: no errors) and coverage
  Eigen::MatrixXd rT, rW, rS, rSW;        ///< constant ROP: rop × rpm
  Eigen::MatrixXd rTse, rWse, rSse;
  double fd_max_rel = 0;
};

Curve torque_curve(const Case& c, const ds::BitRockLaw& law, const cp::SlopeErrors* errs = nullptr,
                   const cp::MapLawErrors* lin = nullptr) {
  const CaseTable& t = c.table("torque_curve");
  Curve C;
  C.rpm = linspace(t.real("rpm_min"), t.real("rpm_max"), t.integer("rpm_count"));
  C.wob = vec(t.list("wob_N"));
  C.rop = vec(t.list("rop_m_h"));
  const double h_rel = t.real("fd_step_rel");
  const auto* map = dynamic_cast<const cp::MapBitLaw*>(&law);
  const long nw = C.wob.size(), nr = C.rpm.size(), nv = C.rop.size();
  C.T.resize(nw, nr);
  C.S = C.Sfd = C.D = C.Tb = C.T;
  C.Tse = C.Sse = C.Dse = C.Cov = Eigen::MatrixXd::Constant(nw, nr, errs ? 0.0 : kNaN);
  if (map) C.Cov.setZero();
  for (long i = 0; i < nw; ++i)
    for (long j = 0; j < nr; ++j) {
      const double Om = C.rpm[j] * kRpm, W = C.wob[i];
      try {
        const cp::OperatingPoint P = at_wob(law, Om, W);
        const double h = h_rel * Om;
        const double fd = (at_wob(law, Om + h, W).tob_N_m - at_wob(law, Om - h, W).tob_N_m) / (2 * h);
        C.T(i, j) = P.tob_N_m;
        C.S(i, j) = P.slope;
        C.Sfd(i, j) = fd;
        C.D(i, j) = P.doc_m;
        if (map) {
          const cp::BitLoadDetail det = map->evaluate_detail(Om, P.doc_m);
          C.Tb(i, j) = det.tob_se_N_m;
          C.Cov(i, j) = det.coverage.tob_outside;
        } else {
          C.Tb(i, j) = 0.0;
        }
        if (errs) {
          const auto e = errs->at_wob(Om, W);
          C.Tse(i, j) = e.tob_se_N_m;
          C.Sse(i, j) = e.slope_se;
          C.Dse(i, j) = e.doc_se_m;
        }
        const double scale = std::max(std::abs(P.slope), 1e-6 * std::abs(P.tob_N_m) / std::max(Om, 1e-9));
        C.fd_max_rel = std::max(C.fd_max_rel, std::abs(fd - P.slope) / scale);
      } catch (const std::invalid_argument& e) {
        throw InputError(c.file() + ": torque_curve at " + num(C.rpm[j]) + " rpm, WOB " + num(W) + " N: " + e.what());
      }
    }
  C.rT.resize(nv, nr);
  C.rW = C.rS = C.rSW = C.rT;
  C.rTse = C.rWse = C.rSse = Eigen::MatrixXd::Constant(nv, nr, lin ? 0.0 : kNaN);
  for (long i = 0; i < nv; ++i)
    for (long j = 0; j < nr; ++j) {
      try {
        const cp::OperatingPoint P = cp::at_rop(law, C.rpm[j] * kRpm, C.rop[i] / 3600.0);
        C.rT(i, j) = P.tob_N_m;
        C.rW(i, j) = P.wob_N;
        C.rS(i, j) = P.slope;
        C.rSW(i, j) = P.dW_domega;
        if (lin) {
          const cp::PointErrors e = lin->at_rop(C.rpm[j] * kRpm, C.rop[i] / 3600.0);
          C.rTse(i, j) = e.tob_se_N_m;
          C.rWse(i, j) = e.wob_se_N;
          C.rSse(i, j) = e.slope_se;
        }
      } catch (const std::invalid_argument& e) {
        throw InputError(c.file() + ": torque_curve at " + num(C.rpm[j]) + " rpm, ROP " + num(C.rop[i]) + " m/h: " + e.what());
      }
    }
  return C;
}

/// The curve's operating point: torque_curve.point_rpm / point_wob_N, or (-1) top_drive.rpm
/// and axial.wob_N when the case has them, else 60 rpm and the middle constant-WOB curve.
std::pair<double, double> curve_point(const Case& c) {
  const CaseTable& t = c.table("torque_curve");
  const bool string = c.tables_.count("top_drive") && c.tables_.count("axial");
  const auto w = t.list("wob_N");
  const double rpm = t.real("point_rpm") > 0 ? t.real("point_rpm") : string ? c.table("top_drive").real("rpm") : 60.0;
  const double wob = t.real("point_wob_N") > 0 ? t.real("point_wob_N")
                     : string                  ? c.table("axial").real("wob_N")
                                               : w[w.size() / 2];
  return {rpm, wob};
}

void validate_torque_curve(const Case& c) {
  const CaseTable& t = c.table("torque_curve");
  if (t.real("rpm_max") < t.real("rpm_min")) t.fail("rpm_max", ">= rpm_min");
  if (t.real("es_doc_max_m") < t.real("es_doc_min_m")) t.fail("es_doc_max_m", ">= es_doc_min_m");
  try {
    const auto law = bit_law(c);
    (void)torque_curve(c, *law);  // cheap: every window point is checked before any output
    const auto [rpm0, wob0] = curve_point(c);
    try {
      (void)at_wob(*law, rpm0 * kRpm, wob0);
    } catch (const std::invalid_argument& e) {
      throw InputError("torque_curve operating point " + num(rpm0) + " rpm, " + num(wob0) + " N: " + e.what());
    }
  } catch (const std::invalid_argument& e) {
    throw InputError(c.file() + ": " + e.what());
  }
}

void write_curves(Output& out, const std::string& g, const Curve& C) {
  out.write(g + "/rpm", C.rpm, "rev/min", "bit speed");
  out.write(g + "/wob_N", C.wob, "N", "weight on bit (constant-WOB curves)");
  out.write(g + "/tob_N_m", C.T, "N m", "torque on bit at constant WOB (wob x rpm)");
  out.write(g + "/slope_N_m_s_rad", C.S, "N m s/rad", "dTOB/dOmega at constant WOB (implicit-function derivative)");
  out.write(g + "/slope_fd_N_m_s_rad", C.Sfd, "N m s/rad", "central difference of the solved torques (check)");
  out.write(g + "/doc_m", C.D, "m", "depth of cut per revolution carrying the WOB");
  Eigen::MatrixXd rop_m_h = C.D;
  for (long i = 0; i < C.D.rows(); ++i)
    for (long j = 0; j < C.D.cols(); ++j) rop_m_h(i, j) = C.D(i, j) * C.rpm[j] / 60.0 * 3600.0;
  out.write(g + "/rop_m_h", rop_m_h, "m/h", "rate of penetration at constant WOB");
  out.write(g + "/tob_se_N_m", C.Tse, "N m",
            "standard error of TOB at constant WOB from the force map's errors (the depth moves with them; NaN: no errors)");
  out.write(g + "/slope_se_N_m_s_rad", C.Sse, "N m s/rad", "standard error of dTOB/dOmega at constant WOB (NaN: no errors)");
  out.write(g + "/doc_se_m", C.Dse, "m", "standard error of the depth of cut carrying the WOB (NaN: no errors)");
  out.write(g + "/tob_se_fixed_depth_N_m", C.Tb, "N m",
            "sum r w SE(Ft) at the solved depth: the fully correlated bound at a fixed depth, not the error at constant WOB");
  out.write(g + "/coverage_outside_map", C.Cov, "-",
            "share of TOB from cutters outside the force map's data (extrapolated); NaN: not a map law");
  if (C.rop.size() == 0) return;
  out.write(g + "/rop/tob_se_N_m", C.rTse, "N m", "standard error of TOB at constant ROP (NaN: no errors)");
  out.write(g + "/rop/wob_se_N", C.rWse, "N", "standard error of WOB at constant ROP");
  out.write(g + "/rop/slope_se_N_m_s_rad", C.rSse, "N m s/rad", "standard error of dTOB/dOmega at constant ROP");
  out.write(g + "/rop/rop_m_h", C.rop, "m/h", "rate of penetration (constant-ROP curves)");
  out.write(g + "/rop/tob_N_m", C.rT, "N m", "torque on bit at constant ROP (rop x rpm)");
  out.write(g + "/rop/wob_N", C.rW, "N", "weight on bit at constant ROP");
  out.write(g + "/rop/slope_N_m_s_rad", C.rS, "N m s/rad", "dTOB/dOmega at constant ROP");
  out.write(g + "/rop/wob_slope_N_s_rad", C.rSW, "N s/rad", "dWOB/dOmega at constant ROP");
}

/// E–S diagram (Detournay & Defourny 1992): this law and the analytical reference at the same
/// states. Returns the states outside the law's map.
long write_es_diagram(const Case& c, Output& out, const std::string& g, const ds::BitRockLaw& law) {
  const CaseTable& t = c.table("torque_curve");
  const Eigen::VectorXd es_rpm = vec(t.list("es_rpm"));
  const Eigen::VectorXd es_d = linspace(t.real("es_doc_min_m"), t.real("es_doc_max_m"), t.integer("es_count"));
  const ds::CuttingFrictionLaw ref(detournay_params(c), "detournay_defourny");
  const double a = bit_radius(c, law), a_ref = c.table("bit").real("radius_m");
  Eigen::MatrixXd E(es_rpm.size(), es_d.size()), S = E, Er = E, Sr = E;
  long outside = 0;
  for (long i = 0; i < es_rpm.size(); ++i)
    for (long j = 0; j < es_d.size(); ++j) {
      const double Om = es_rpm[i] * kRpm;
      try {
        const ds::BitLoad L = law.evaluate(Om, es_d[j]);
        const cp::EsPoint p = cp::es_point(L.tob_N_m, L.wob_N, a, es_d[j]);
        E(i, j) = p.E_Pa;
        S(i, j) = p.S_Pa;
      } catch (const std::invalid_argument&) {
        E(i, j) = S(i, j) = kNaN;
        ++outside;
      }
      const ds::BitLoad R = ref.evaluate(Om, es_d[j]);
      const cp::EsPoint q = cp::es_point(R.tob_N_m, R.wob_N, a_ref, es_d[j]);
      Er(i, j) = q.E_Pa;
      Sr(i, j) = q.S_Pa;
    }
  out.write(g + "/es/rpm", es_rpm, "rev/min", "bit speeds of the E-S states");
  out.write(g + "/es/doc_m", es_d, "m", "depths of cut per revolution of the E-S states");
  out.write(g + "/es/E_Pa", E, "Pa", "specific energy 2 TOB/(a^2 d) of this law (rpm x doc); NaN = outside the map");
  out.write(g + "/es/S_Pa", S, "Pa", "drilling strength WOB/(a d) of this law");
  out.write(g + "/es/reference_E_Pa", Er, "Pa", "specific energy of the analytical Detournay-Defourny law of [bit_rock]");
  out.write(g + "/es/reference_S_Pa", Sr, "Pa", "drilling strength of the analytical law");
  return outside;
}

void write_curve_bit(Output& out, const std::string& g, const cp::MapBitLaw& m) {
  const cp::BitDesign& b = m.bit();
  std::vector<double> r, bl, w, wear, sh;
  for (const cp::Cutter& k : b.cutters) {
    r.push_back(k.radius_m);
    bl.push_back(k.blade);
    w.push_back(k.width_m);
    wear.push_back(k.wear_flat_m);
    sh.push_back(b.share(k));
  }
  out.write(g + "/bit/radius_m", r, "m", "cutter radii");
  out.write(g + "/bit/blade", bl, "-", "cutter blade index");
  out.write(g + "/bit/width_m", w, "m", "engagement widths");
  out.write(g + "/bit/wear_flat_m", wear, "m", "wear-flat lengths");
  out.write(g + "/bit/doc_share", sh, "-", "share of the depth per revolution each cutter removes");
  out.attr(g + "/bit", "name", b.name);
  out.attr(g + "/bit", "map", m.forces().describe());
  out.summary("torque_curve.bit", b.name);
  out.summary("torque_curve.cutters", b.cutters.size());
  out.summary("torque_curve.coverage", b.coverage());
}

/// Planning at the operating point: which map points carry the slope's variance (linear
/// sensitivities) and how many replicates (or times the cut length) per map point a target
/// slope error needs.
void write_curve_planning(const Case& c, Output& out, const std::string& pg, const cp::MapBitLaw& mlaw,
                          const cp::MapLawErrors& lin, double rpm0, double wob0, double slope, double se) {
  const cp::PointErrors pe = lin.at_wob(rpm0 * kRpm, wob0);
  const auto& d = dynamic_cast<const cp::ForceMap&>(mlaw.forces()).data();
  const std::vector<double> share = cp::variance_shares(pe.slope, lin.correlation());
  out.write(pg + "/slope_variance_share", share, "-",
            "share of the slope's variance from each map point (index order of the map, speed-major)");
  std::size_t top = 0;
  for (std::size_t k = 1; k < share.size(); ++k) top = share[k] > share[top] ? k : top;
  const std::size_t nd = d.doc_m.size(), nwr = std::max<std::size_t>(1, d.wear_m.size());
  out.summary("torque_curve.planning.top_point_speed_m_s", d.speed_m_s[top / (nd * nwr)]);
  out.summary("torque_curve.planning.top_point_doc_m", d.doc_m[(top / nwr) % nd]);
  out.summary("torque_curve.planning.top_point_variance_share", share[top]);
  const CaseTable& tc = c.table("torque_curve");
  const double target = tc.real("target_slope_se_N_m_s") > 0 ? tc.real("target_slope_se_N_m_s") : 0.0;
  const double sign2 = std::abs(slope) / 2;  // the slope's sign at 2 SE
  out.summary("torque_curve.planning.replicates_for_sign_at_2se", cp::replicates_for(se, sign2));
  out.attr(pg, "replicates_for_sign_at_2se", cp::replicates_for(se, sign2));
  if (target > 0) {
    out.summary("torque_curve.planning.target_slope_se_N_m_s", target);
    out.summary("torque_curve.planning.replicates_for_target", cp::replicates_for(se, target));
    out.attr(pg, "replicates_for_target", cp::replicates_for(se, target));
  }
}

/// The operating point: TOB and slope with their errors, coverage and the planning numbers.
void write_curve_point(const Case& c, Output& out, const std::string& g, const ds::BitRockLaw& law,
                       const cp::SlopeErrors* errs, const cp::MapLawErrors* lin, const Curve& C, SceneWarnings& warn) {
  const auto* mlaw = dynamic_cast<const cp::MapBitLaw*>(&law);
  const auto [rpm0, wob0] = curve_point(c);
  const std::string pg = g + "/point";
  try {
    const cp::OperatingPoint P = at_wob(law, rpm0 * kRpm, wob0);
    double se = 0, tse = 0, cov = 0;
    if (mlaw) cov = mlaw->evaluate_detail(rpm0 * kRpm, P.doc_m).coverage.tob_outside;
    if (errs) {
      const auto e = errs->at_wob(rpm0 * kRpm, wob0);
      se = e.slope_se;
      tse = e.tob_se_N_m;
      write_curve_planning(c, out, pg, *mlaw, *lin, rpm0, wob0, P.slope, se);
    }
    out.attr(pg, "rpm", rpm0);
    out.attr(pg, "wob_N", wob0);
    out.write_scalar(pg + "/tob_N_m", P.tob_N_m, "N m", "TOB at the operating point (constant WOB)");
    out.write_scalar(pg + "/tob_se_N_m", tse, "N m", "its standard error from the force map's errors");
    out.write_scalar(pg + "/slope_N_m_s", P.slope, "N m s/rad", "dTOB/dOmega at constant WOB at the operating point");
    out.write_scalar(pg + "/slope_se_N_m_s", se, "N m s/rad", "its standard error from the force map's errors");
    out.write_scalar(pg + "/coverage_outside_map", cov, "-", "share of TOB from cutters outside the force map's data");
    out.summary("torque_curve.point_rpm", rpm0);
    out.summary("torque_curve.point_wob_N", wob0);
    out.summary("torque_curve.tob_N_m", P.tob_N_m);
    out.summary("torque_curve.tob_se_N_m", tse);
    out.summary("torque_curve.slope_N_m_s", P.slope);
    out.summary("torque_curve.slope_se_N_m_s", se);
    out.summary("torque_curve.slope_z", se > 0 ? P.slope / se : std::nan(""));
    out.summary("torque_curve.coverage_outside_map", cov);
    double cov_max = 0;
    for (long k = 0; k < C.Cov.size(); ++k)
      if (std::isfinite(C.Cov(k))) cov_max = std::max(cov_max, C.Cov(k));
    out.summary("torque_curve.coverage_outside_map_max", cov_max);
    const double cw = c.table("bit_rock").real("map_coverage_warn");
    if (cov > cw)
      warn.add("at " + num(rpm0) + " rpm / " + num(wob0) + " N " + num(100 * cov) +
               " % of the bit torque comes from cutters outside the force map's data (threshold " + num(100 * cw) + " %)");
  } catch (const std::invalid_argument& e) {
    throw InputError(c.file() + ": torque_curve operating point " + num(rpm0) + " rpm, " + num(wob0) + " N: " + e.what());
  }
}

void run_torque_curve(const Case& c, Output& out, RunContext&) {
  const std::shared_ptr<ds::BitRockLaw> law = bit_law(c);
  SceneWarnings warn("torque_curve");
  std::string note;
  const std::unique_ptr<cp::SlopeErrors> errs = slope_errors(c, *law, &note);
  if (!note.empty()) warn.add(note);
  const auto* mlaw = dynamic_cast<const cp::MapBitLaw*>(law.get());
  const std::unique_ptr<cp::MapLawErrors> lin = errs ? std::make_unique<cp::MapLawErrors>(*mlaw) : nullptr;
  const Curve C = torque_curve(c, *law, errs.get(), lin.get());
  const std::string g = "/torque_curve";
  out.attr(g, "law", law->name());
  write_curves(out, g, C);
  out.attr(g, "error_model", errs ? (errs->options().sampled ? "sampled" : "linear") : (mlaw ? "none" : "exact law"));
  const long outside = write_es_diagram(c, out, g, *law);
  if (mlaw) write_curve_bit(out, g, *mlaw);
  long falling = 0;
  for (long i = 0; i < C.S.size(); ++i) falling += C.S(i) < 0 ? 1 : 0;
  out.summary("torque_curve.law", law->name());
  out.summary("torque_curve.points", C.S.size());
  out.summary("torque_curve.slope_min_N_m_s", C.S.size() ? C.S.minCoeff() : 0.0);
  out.summary("torque_curve.slope_max_N_m_s", C.S.size() ? C.S.maxCoeff() : 0.0);
  out.summary("torque_curve.falling_fraction", C.S.size() ? static_cast<double>(falling) / static_cast<double>(C.S.size()) : 0.0);
  out.summary("torque_curve.slope_fd_max_rel_diff", C.fd_max_rel);
  out.summary("torque_curve.es_states_outside_map", outside);
  write_curve_point(c, out, g, *law, errs.get(), lin.get(), C, warn);
  warn.write(out);
}

// ---------------------------------------------------------------------------------------------
// bit_compare

struct BitEntry {
  std::string label, bit_file, map_file;
};

std::vector<BitEntry> bit_entries(const Case& c) {
  std::vector<BitEntry> v;
  for (const CaseTable& t : c.array("bit_compare.bit")) {
    BitEntry e{t.str("label"), t.str("bit_file"), t.str("map_file")};
    if (e.bit_file.empty()) t.fail("bit_file", "a bit design file (TOML)");
    if (e.label.empty()) e.label = std::filesystem::path(e.bit_file).stem().string();
    for (char& ch : e.label)
      if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') ch = '_';
    for (const BitEntry& o : v)
      if (o.label == e.label) t.fail("label", "a label not used by another bit", "labels name the output groups");
    v.push_back(e);
  }
  return v;
}

ds::StabilityOptions stab_opts(const Case& c) {
  const CaseTable& s = c.table("stability");
  return {s.str("method") == "full" ? ds::StabilityMethod::Full : ds::StabilityMethod::Modal,
          static_cast<int>(s.integer("modes")), s.boolean("low_rank_update")};
}

/// (rpm, wob) of the common time-run point.
std::pair<double, double> common_point(const Case& c) {
  const CaseTable& b = c.table("bit_compare");
  return {b.real("rpm") > 0 ? b.real("rpm") : c.table("top_drive").real("rpm"),
          b.real("wob_N") > 0 ? b.real("wob_N") : c.table("axial").real("wob_N")};
}

ds::DrillStringSystem compare_system(const Case& c, std::shared_ptr<const ds::BitRockLaw> law) {
  ds::StringParams p = string_params(c);
  const auto [rpm, wob] = common_point(c);
  p.top.rpm = rpm;
  p.axial.wob_N = wob;
  try {
    return ds::DrillStringSystem(p, std::move(law), model_options(c));
  } catch (const std::invalid_argument& e) {
    throw InputError(c.file() + ": " + e.what());
  }
}

std::shared_ptr<cp::MapBitLaw> entry_law(const Case& c, const BitEntry& e) {
  auto law = map_bit_law(c, e.map_file, e.bit_file);
  check_map_window(c, *law);
  const auto [rpm, wob] = common_point(c);
  try {
    (void)cp::solve_at_wob(*law, rpm * kRpm, wob);
  } catch (const std::invalid_argument& x) {
    throw InputError(c.file() + ": bit_compare bit '" + e.label + "' at the common point: " + x.what());
  }
  return law;
}

void validate_bit_compare(const Case& c) {
  check_string_resources(c, "bit_compare");
  if (c.table("bit_compare").boolean("time_run")) validate_time(c);
  const auto bits = bit_entries(c);
  if (bits.size() < 2) throw InputError(c.file() + ": bit_compare needs two or more [[bit_compare.bit]] entries");
  const CaseTable& st = c.table("stability");
  if (st.real("rpm_max") < st.real("rpm_min")) st.fail("rpm_max", ">= rpm_min");
  if (st.real("wob_max_N") < st.real("wob_min_N")) st.fail("wob_max_N", ">= wob_min_N");
  if (c.table("axial").str("mode") != "constant_wob")
    c.table("axial").fail("mode", "constant_wob for bit_compare", "the window is RPM x WOB");
  for (const BitEntry& e : bits) {
    const ds::DrillStringSystem sys = compare_system(c, entry_law(c, e));
    (void)time_run_options(c, sys);
  }
}

/// Stability map over the [stability] window on the run's threads (one analyzer, slope-shifted
/// law and system per thread), with each point's verdict from the map's errors (errs may be null).
struct GrowthMap {
  Eigen::MatrixXd G, P, Se, Dstar;  ///< growth rate, p_unstable, slope SE, critical slope shift (±inf)
  long evaluations = 0;
};

GrowthMap growth_map(const Case& c, const std::shared_ptr<cp::MapBitLaw>& law, const cp::SlopeErrors* errs,
                     const ds::StabilityOptions& so, const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob, int threads,
                     RunContext& ctx, const std::string& task, double hint) {
  GrowthMap M;
  M.G = Eigen::MatrixXd::Constant(wob.size(), rpm.size(), kNaN);
  M.P = M.Se = M.Dstar = M.G;
  const long total = static_cast<long>(M.G.size());
  std::atomic<long> done{0}, evals{0};
  cp::StabilityGridOptions go;
  go.threads = threads;
  go.tasks = cp::StabilityGridOptions::Tasks::Points;
  go.monitor = [&] { return ctx.update(static_cast<double>(done.load())); };  // false on Ctrl-C
  const int n = cp::stability_grid_workers(rpm.size(), wob.size(), go);
  std::vector<std::shared_ptr<cp::SlopeShiftLaw>> laws;
  std::vector<std::unique_ptr<ds::DrillStringSystem>> systems;
  for (int k = 0; k < n; ++k) {
    laws.push_back(std::make_shared<cp::SlopeShiftLaw>(law));
    systems.push_back(std::make_unique<ds::DrillStringSystem>(compare_system(c, laws.back())));
  }
  ctx.begin(task, static_cast<double>(total), "points");
  std::vector<std::unique_ptr<ds::StabilityAnalyzer>> analyzers(static_cast<std::size_t>(n));
  cp::stability_grid(rpm, wob, go, [&](int w) -> cp::StabilityGridWorker {
    auto& an = analyzers[static_cast<std::size_t>(w)];
    an = std::make_unique<ds::StabilityAnalyzer>(*systems[static_cast<std::size_t>(w)], so, 1);
    cp::StabilityGridWorker gw;
    gw.analyzer = an.get();
    gw.point = [&, an = an.get(), w](Eigen::Index i, Eigen::Index j, const ds::StabilityPoint& Q) {
      M.G(i, j) = Q.max_growth_rate;
      const coupling::PointVerdict v = coupling::point_verdict(*an, *laws[static_cast<std::size_t>(w)], errs, rpm[j], wob[i], Q.torque_slope,
                                Q.max_growth_rate, hint);  // the common point's critical slope first
      M.P(i, j) = v.p_unstable;
      M.Se(i, j) = v.slope_se;
      M.Dstar(i, j) = v.monotone ? v.critical_shift : kNaN;
      evals += v.evaluations;
      ++done;
    };
    return gw;
  });
  ctx.update(static_cast<double>(done.load()));
  ctx.end();
  M.evaluations = evals.load();
  return M;
}

/// The comparison's window: the [stability] grid and the common point of the time runs.
struct CompareWindow {
  Eigen::VectorXd rpm, wob;
  double rpm0 = 0, wob0 = 0;
  Eigen::MatrixXd weights;  ///< trapezoidal area weights of the nodes [rpm N]
};

CompareWindow compare_window(const Case& c) {
  const CaseTable& st = c.table("stability");
  CompareWindow w;
  w.rpm = linspace(st.real("rpm_min"), st.real("rpm_max"), st.integer("rpm_count"));
  w.wob = linspace(st.real("wob_min_N"), st.real("wob_max_N"), st.integer("wob_count"));
  std::tie(w.rpm0, w.wob0) = common_point(c);
  w.weights = cp::area_weights(w.rpm, w.wob);
  return w;
}

/// A short time run at the common point with the bit law's slope shifted: the HFTO amplitude
/// [rpm], dominant frequency and stick fraction over the metrics window, and the bit speed
/// decimated to ~20000 samples for the plots.
struct CompareTimeRun {
  double amp = kNaN, f_dom = kNaN, stick = kNaN;
  std::vector<double> t_s, bit_rpm;
};

CompareTimeRun compare_time_run(const Case& c, const std::shared_ptr<cp::MapBitLaw>& law, double shift,
                                const std::string& label, const std::string& what, RunContext& ctx) {
  auto sl = std::make_shared<cp::SlopeShiftLaw>(law);
  sl->set_shift(shift);
  const ds::DrillStringSystem tsys = compare_system(c, sl);
  const CaseTable& tt = c.table("time");
  const ds::TimeRunOptions o = time_run_options(c, tsys);
  const int b = tsys.nodes() - 1;
  Eigen::VectorXd y0 = tsys.steady_state();
  y0[tsys.theta_index(b) + 1] += tt.real("perturbation_rad_s");
  std::vector<double> ts, wb;
  ctx.begin("bit_compare " + label + " " + what, o.duration_s, "s simulated");
  std::string failure;
  try {
    ds::run_time(tsys, y0, o, [&](double t, const Eigen::VectorXd& y) {
      ts.push_back(t);
      wb.push_back(tsys.node_omega(y.data(), b));
      return ctx.update(t);
    });
  } catch (const ds::IntegrationError& x) {
    failure = x.what();
  }
  ctx.end();
  if (!failure.empty()) throw RunError("bit_compare '" + label + "': integrator gave up: " + failure);
  const Eigen::VectorXd Tv = vec(ts), W = vec(wb);
  const double m0 = tt.real("metrics_start_s") >= 0 ? tt.real("metrics_start_s") : 0.5 * (ts.empty() ? 0.0 : ts.back());
  const ds::SpeedMetrics m = ds::speed_metrics(Tv, W, o.sample_rate_Hz, m0, 0.01 * common_point(c).first * kRpm);
  CompareTimeRun T{m.amplitude_rad_s / kRpm, m.dominant_frequency_Hz, m.stick_fraction, {}, {}};
  const long step = std::max<long>(1, static_cast<long>(Tv.size()) / 20000);
  for (long i = 0; i < Tv.size(); i += step) {
    T.t_s.push_back(Tv[i]);
    T.bit_rpm.push_back(W[i] / kRpm);
  }
  return T;
}

/// One bit of the comparison: its row of /bit_compare/table and its window under errors.
struct CompareBit {
  std::vector<double> row;  ///< the columns of kCompareColumns
  cp::WindowUnderErrors window;
  double amp = kNaN, amp_lo = kNaN, amp_hi = kNaN;
  std::shared_ptr<cp::MapBitLaw> law;  ///< keeps window.data alive
};

const std::vector<std::string> kCompareColumns{
    "slope_at_point_N_m_s", "slope_min_N_m_s", "slope_max_N_m_s", "stable_fraction", "stable_area_rpm_N",
    "growth_rate_at_point_1_s", "hfto_amplitude_rpm", "dominant_frequency_Hz", "stick_fraction", "tob_at_point_N_m",
    "wall_s", "slope_se_at_point_N_m_s", "p_unstable_at_point", "expected_stable_area_rpm_N", "hfto_amplitude_lo_rpm",
    "hfto_amplitude_hi_rpm"};

/// The HFTO amplitude at the common point, and with errors also at the slope shifted by
/// ±1.96 SE (the amplitude's range over the slope's 95 % interval); time series written to bg.
void compare_amplitudes(const Case& c, Output& out, const std::string& bg, const BitEntry& e,
                        const std::shared_ptr<cp::MapBitLaw>& law, bool errors, double slope_se, RunContext& ctx,
                        CompareBit& B, double* f_dom, double* stick) {
  const CaseTable& bc = c.table("bit_compare");
  if (!bc.boolean("time_run") || interrupt_requested()) return;
  const CompareTimeRun T = compare_time_run(c, law, 0.0, e.label, "time run", ctx);
  B.amp = T.amp;
  *f_dom = T.f_dom;
  *stick = T.stick;
  out.write(bg + "/time/t_s", T.t_s, "s", "time (decimated)");
  out.write(bg + "/time/bit_rpm", T.bit_rpm, "rev/min", "bit speed at the common point");
  if (!errors || !bc.boolean("amplitude_interval") || !(slope_se > 0) || interrupt_requested()) return;
  const double a1 = compare_time_run(c, law, -1.959964 * slope_se, e.label, "time run at slope - 1.96 SE", ctx).amp;
  const double a2 = interrupt_requested() ? kNaN
                                          : compare_time_run(c, law, 1.959964 * slope_se, e.label, "time run at slope + 1.96 SE", ctx).amp;
  // The range over the three slopes (the amplitude need not be monotone in the slope).
  B.amp_lo = std::min({a1, a2, B.amp});
  B.amp_hi = std::max({a1, a2, B.amp});
}

/// One bit through the window: torque slopes, the common point's verdict, the stability map with
/// p_unstable and the stable area, the linear slope sensitivities for the comparison under
/// errors, and the time runs.
CompareBit compare_bit(const Case& c, Output& out, RunContext& ctx, const BitEntry& e, const CompareWindow& win,
                       SceneWarnings& warn) {
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::VectorXd &rpm = win.rpm, &wob = win.wob;
  const auto law = entry_law(c, e);
  auto shifted = std::make_shared<cp::SlopeShiftLaw>(law);
  const ds::DrillStringSystem sys = compare_system(c, shifted);
  std::string note;
  const std::unique_ptr<cp::SlopeErrors> errs = slope_errors(c, *law, &note);
  if (!note.empty()) warn.add(e.label + ": " + note);
  const std::string bg = "/bit_compare/bits/" + e.label;
  out.attr(bg, "bit", law->bit().name);
  out.attr(bg, "bit_file", case_relative(c, e.bit_file));
  out.attr(bg, "map", law->forces().describe());
  Eigen::MatrixXd S(wob.size(), rpm.size());
  for (long i = 0; i < wob.size(); ++i)
    for (long j = 0; j < rpm.size(); ++j) S(i, j) = cp::solve_at_wob(*law, rpm[j] * kRpm, wob[i]).slope;
  out.write(bg + "/torque_slope_N_m_s", S, "N m s/rad", "dTOB/dOmega at constant WOB (wob x rpm)");
  const cp::OperatingPoint P = cp::solve_at_wob(*law, win.rpm0 * kRpm, win.wob0);
  // The common point's verdict first (its critical slope seeds the map's).
  ds::StabilityAnalyzer an(sys, stab_opts(c), 5);
  const ds::StabilityPoint Q = an.at(win.rpm0, win.wob0);
  const cp::PointVerdict V0 = cp::point_verdict(an, *shifted, errs.get(), win.rpm0, win.wob0, Q.torque_slope, Q.max_growth_rate);
  const GrowthMap M = growth_map(c, law, errs.get(), stab_opts(c), rpm, wob, ctx.threads(), ctx,
                                 "bit_compare " + e.label + " map", V0.critical_slope);
  out.write(bg + "/max_growth_rate_1_s", M.G, "1/s", "max Re(lambda) (wob x rpm); NaN = not computed");
  out.write(bg + "/p_unstable", M.P, "-", "probability that the point is unstable given the force map's errors");
  out.write(bg + "/slope_se_N_m_s", M.Se, "N m s/rad", "standard error of the torque slope at constant WOB");
  long stable = 0, computed = 0;
  double area_expected = 0;
  for (long i = 0; i < M.G.size(); ++i) {
    computed += std::isfinite(M.G(i)) ? 1 : 0;
    stable += M.G(i) < 0 ? 1 : 0;
    area_expected += win.weights(i) * (1 - M.P(i));
  }
  const double area = cp::stable_area(M.G, rpm, wob);
  CompareBit B;
  cp::WindowUnderErrors& W = B.window;
  W.map_key = case_relative(c, e.map_file.empty() ? c.table("bit_rock").str("map_file") : e.map_file);
  W.growth = M.G;
  W.p_unstable = M.P;
  W.critical_shift = M.Dstar;
  W.point_slope = P.slope;
  if (errs) {
    const cp::MapLawErrors lin(*law);
    W.data = &dynamic_cast<const cp::ForceMap&>(law->forces()).data();
    for (long i = 0; i < wob.size(); ++i)
      for (long j = 0; j < rpm.size(); ++j) W.sensitivities.push_back(lin.at_wob(rpm[j] * kRpm, wob[i]).slope);
    W.point_sensitivity = lin.at_wob(win.rpm0 * kRpm, win.wob0).slope;
  }
  B.law = law;
  double f_dom = kNaN, stick = kNaN;
  compare_amplitudes(c, out, bg, e, law, errs != nullptr, V0.slope_se, ctx, B, &f_dom, &stick);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  B.row = {P.slope, S.minCoeff(), S.maxCoeff(), computed ? static_cast<double>(stable) / static_cast<double>(computed) : kNaN,
           area, Q.max_growth_rate, B.amp, f_dom, stick, P.tob_N_m, wall,
           V0.slope_se, V0.p_unstable, area_expected, B.amp_lo, B.amp_hi};
  const std::string sk = "bit_compare." + e.label + ".";
  out.summary(sk + "slope_at_point_N_m_s", P.slope);
  out.summary(sk + "slope_se_at_point_N_m_s", V0.slope_se);
  out.summary(sk + "p_unstable_at_point", V0.p_unstable);
  out.summary(sk + "stable_fraction", B.row[3]);
  out.summary(sk + "stable_area_rpm_kN", area / 1e3);
  out.summary(sk + "expected_stable_area_rpm_kN", area_expected / 1e3);
  out.summary(sk + "growth_rate_at_point_1_s", Q.max_growth_rate);
  out.summary(sk + "hfto_amplitude_rpm", B.amp);
  out.summary(sk + "hfto_amplitude_lo_rpm", B.amp_lo);
  out.summary(sk + "hfto_amplitude_hi_rpm", B.amp_hi);
  out.summary(sk + "dominant_frequency_Hz", f_dom);
  out.summary(sk + "wall_s", wall);
  return B;
}

/// The comparison under errors (coupling::window_draws): per bit the stable area's 95 %
/// interval, per pair of bits the differences a - b with 95 % intervals and P(a has the larger
/// stable area); the amplitude difference combines the two bits' intervals conservatively (no
/// joint draw).
void write_compare_pairs(const Case& c, Output& out, const std::vector<std::string>& labels,
                         const std::vector<CompareBit>& bits, const Eigen::MatrixXd& weights) {
  const int draws = 4000;
  const std::size_t nb = bits.size();
  std::vector<cp::WindowUnderErrors> windows;
  for (const CompareBit& B : bits) windows.push_back(B.window);
  const auto seed0 = static_cast<std::uint64_t>(c.table("bit_rock").integer("map_error_seed"));
  const cp::WindowDraws D = cp::window_draws(windows, weights, draws, seed0);
  for (std::size_t b = 0; b < nb; ++b) {
    const std::string sk = "bit_compare." + labels[b] + ".";
    out.summary(sk + "stable_area_lo_rpm_kN", cp::quantile(D.stable_area[b], 0.025) / 1e3);
    out.summary(sk + "stable_area_hi_rpm_kN", cp::quantile(D.stable_area[b], 0.975) / 1e3);
  }
  const std::vector<std::string> pcols{"bit_a", "bit_b", "slope_diff_N_m_s", "slope_diff_lo_N_m_s", "slope_diff_hi_N_m_s",
                                       "stable_area_diff_rpm_N", "stable_area_diff_lo_rpm_N", "stable_area_diff_hi_rpm_N",
                                       "p_a_more_stable", "hfto_amplitude_diff_rpm", "hfto_amplitude_diff_lo_rpm",
                                       "hfto_amplitude_diff_hi_rpm"};
  std::vector<std::vector<double>> prow;
  for (std::size_t a = 0; a < nb; ++a)
    for (std::size_t b = a + 1; b < nb; ++b) {
      std::vector<double> dslope, darea;
      double more = 0;
      for (int r = 0; r < draws; ++r) {
        const double Aa = D.stable_area[a][r], Ab = D.stable_area[b][r];
        dslope.push_back(D.point_slope[a][r] - D.point_slope[b][r]);
        darea.push_back(Aa - Ab);
        more += Aa > Ab ? 1.0 : Aa == Ab ? 0.5 : 0.0;
      }
      const CompareBit &A = bits[a], &B = bits[b];
      const double pm = more / draws, slope_d = A.window.point_slope - B.window.point_slope, area_d = A.row[4] - B.row[4];
      const double amp_d = A.amp - B.amp, amp_lo = A.amp_lo - B.amp_hi, amp_hi = A.amp_hi - B.amp_lo;
      const double s_lo = cp::quantile(dslope, 0.025), s_hi = cp::quantile(dslope, 0.975);
      const double a_lo = cp::quantile(darea, 0.025), a_hi = cp::quantile(darea, 0.975);
      prow.push_back({static_cast<double>(a), static_cast<double>(b), slope_d, s_lo, s_hi, area_d, a_lo, a_hi, pm, amp_d,
                      amp_lo, amp_hi});
      const std::string pk = "bit_compare.pairs." + labels[a] + "_vs_" + labels[b] + ".";
      out.summary(pk + "slope_diff_N_m_s", slope_d);
      out.summary(pk + "slope_diff_lo_N_m_s", s_lo);
      out.summary(pk + "slope_diff_hi_N_m_s", s_hi);
      out.summary(pk + "stable_area_diff_rpm_kN", area_d / 1e3);
      out.summary(pk + "stable_area_diff_lo_rpm_kN", a_lo / 1e3);
      out.summary(pk + "stable_area_diff_hi_rpm_kN", a_hi / 1e3);
      out.summary(pk + "p_more_stable", pm);
      out.summary(pk + "hfto_amplitude_diff_rpm", amp_d);
      out.summary(pk + "hfto_amplitude_diff_lo_rpm", amp_lo);
      out.summary(pk + "hfto_amplitude_diff_hi_rpm", amp_hi);
    }
  Eigen::MatrixXd PT(static_cast<long>(prow.size()), static_cast<long>(pcols.size()));
  for (std::size_t i = 0; i < prow.size(); ++i)
    for (std::size_t j = 0; j < pcols.size(); ++j) PT(static_cast<long>(i), static_cast<long>(j)) = prow[i][j];
  out.write("/bit_compare/pairs", PT, "-",
            "one row per pair of bits (a < b, row indices of /bit_compare/table), columns named by 'pair_columns': "
            "differences a - b with 95 % intervals from draws of the map errors, P(a has the larger stable area)");
  out.write_strings("/bit_compare/pair_columns", pcols, "column names of /bit_compare/pairs");
  out.summary("bit_compare.error_draws", draws);
}

void run_bit_compare(const Case& c, Output& out, RunContext& ctx) {
  const auto bits = bit_entries(c);
  SceneWarnings warn("bit_compare");
  const CompareWindow win = compare_window(c);
  const std::string g = "/bit_compare";
  out.write(g + "/rpm", win.rpm, "rev/min", "window speeds");
  out.write(g + "/wob_N", win.wob, "N", "window WOB values");
  out.attr(g, "common_rpm", win.rpm0);
  out.attr(g, "common_wob_N", win.wob0);
  std::vector<std::string> labels;
  std::vector<CompareBit> results;
  for (std::size_t k = 0; k < bits.size() && !interrupt_requested(); ++k) {
    labels.push_back(bits[k].label);
    results.push_back(compare_bit(c, out, ctx, bits[k], win, warn));
  }
  write_compare_pairs(c, out, labels, results, win.weights);
  warn.write(out);
  Eigen::MatrixXd table(static_cast<long>(results.size()), static_cast<long>(kCompareColumns.size()));
  for (std::size_t k = 0; k < results.size(); ++k)
    for (std::size_t j = 0; j < kCompareColumns.size(); ++j) table(static_cast<long>(k), static_cast<long>(j)) = results[k].row[j];
  out.write(g + "/table", table, "-", "one row per bit, columns named by the 'columns' dataset (units in their names)");
  out.write_strings(g + "/columns", kCompareColumns, "column names of /bit_compare/table");
  out.write_strings(g + "/labels", labels, "row labels of /bit_compare/table");
  out.summary("bit_compare.bits", labels.size());
  const double window = (win.rpm[win.rpm.size() - 1] - win.rpm[0]) * (win.wob[win.wob.size() - 1] - win.wob[0]);
  out.summary("bit_compare.window_area_rpm_kN", window / 1e3);
}

}  // namespace

void register_coupling_scenes() {
  SchemaRegistry& r = registry();
  register_force_map(r);
  register_map_resolution(r);
  r.add_table({"torque_curve", "Torque against RPM at constant WOB (and constant ROP) with the slope dT/dOmega; E-S diagram.",
               false, 0, 1,
               {real("rpm_min", "rev/min", 20.0, 0, 2000, "lowest bit speed", true),
                real("rpm_max", "rev/min", 200.0, 0, 2000, "highest bit speed", true),
                integer("rpm_count", 37, 1, 10000, "speeds"),
                real_list("wob_N", "N", {50e3, 100e3, 150e3}, 0, 2e6, 1, 100, "weights on bit of the constant-WOB curves"),
                real_list("rop_m_h", "m/h", {}, 0, 1000, 0, 100, "rates of penetration of constant-ROP curves (may be empty)"),
                real("fd_step_rel", "-", 1e-5, 0, 0.1, "relative speed step of the finite-difference slope check", true),
                real_list("es_rpm", "rev/min", {60.0, 120.0}, 0, 2000, 1, 100, "bit speeds of the E-S diagram"),
                real("es_doc_min_m", "m", 1e-3, 0, 1, "E-S diagram: smallest depth of cut per revolution", true),
                real("es_doc_max_m", "m", 20e-3, 0, 1, "E-S diagram: largest depth of cut per revolution", true),
                integer("es_count", 20, 1, 10000, "E-S diagram: depths"),
                real("point_rpm", "rev/min", -1.0, -1, 2000, "operating point of the errors and planning (-1: top_drive.rpm, or 60)"),
                real("point_wob_N", "N", -1.0, -1, 2e6, "operating point WOB (-1: axial.wob_N, or the middle wob_N curve)"),
                real("target_slope_se_N_m_s", "N m s/rad", 0.0, 0, 1e9,
                     "planning: slope error wanted at the operating point (0: only the sign-at-2-SE target)")}});
  r.add_scene({"torque_curve",
               "Torque-vs-RPM curves of the [bit_rock] law (e.g. a force map + bit design) with their slope, and its E-S diagram.",
               {"bit", "bit_rock", "torque_curve"}});
  add_scene({"torque_curve", validate_torque_curve, run_torque_curve});

  r.add_table({"bit_compare", "Bit designs (or wear states) through the same string and operating window.", false, 0, 1,
               {real("rpm", "rev/min", -1.0, -1, 2000, "common point of the time runs (-1: top_drive.rpm)"),
                real("wob_N", "N", -1.0, -1, 2e6, "common point of the time runs (-1: axial.wob_N)"),
                boolean("time_run", true, "run [time].duration_s at the common point per bit (HFTO amplitude)"),
                boolean("amplitude_interval", true,
                        "with map errors: two more time runs per bit at the slope -/+ 1.96 SE (the amplitude's 95 % interval)")}});
  r.add_table({"bit_compare.bit", "One bit ([[bit_compare.bit]], two or more): its design and force map.", true, 1, 20,
               {text("label", "", "name in the outputs (\"\": the bit file's stem)"),
                text("bit_file", "", "bit design (TOML), relative to the case file"),
                text("map_file", "", "force map (HDF5); \"\" = bit_rock.map_file")}});
  r.add_scene({"bit_compare",
               "Side-by-side bits: torque slopes, stable area of the RPM x WOB map, HFTO amplitude of a short time run.",
               {"string", "string.section", "top_drive", "axial", "bit", "bit_rock", "depth_of_cut", "damping", "stability",
                "solver", "time", "bit_compare", "bit_compare.bit"}});
  add_scene({"bit_compare", validate_bit_compare, run_bit_compare});
}

}  // namespace drillsim::app
