// Coupling scenes: torque_curve (T(Ω) at constant WOB and constant ROP with the slope, and the
// E–S diagram next to the analytical Detournay–Defourny law) and bit_compare (bit designs or
// wear states through the same string and operating window). force_map: coupling_force_map.cpp.
#include "coupling_case.hpp"
#include "string_case.hpp"

#include "drillsim/app/run.hpp"
#include "drillsim/coupling/stability_grid.hpp"
#include "drillsim/coupling/operating_point.hpp"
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
#include <map>
#include <mutex>
#include <thread>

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
  out.attr(g, "error_model", errs ? (errs->options().sampled ? "sampled" : "linear") : (mlaw ? "none" : "exact law"));
  if (C.rop.size() > 0) {
    out.write(g + "/rop/tob_se_N_m", C.rTse, "N m", "standard error of TOB at constant ROP (NaN: no errors)");
    out.write(g + "/rop/wob_se_N", C.rWse, "N", "standard error of WOB at constant ROP");
    out.write(g + "/rop/slope_se_N_m_s_rad", C.rSse, "N m s/rad", "standard error of dTOB/dOmega at constant ROP");
  }
  if (C.rop.size() > 0) {
    out.write(g + "/rop/rop_m_h", C.rop, "m/h", "rate of penetration (constant-ROP curves)");
    out.write(g + "/rop/tob_N_m", C.rT, "N m", "torque on bit at constant ROP (rop x rpm)");
    out.write(g + "/rop/wob_N", C.rW, "N", "weight on bit at constant ROP");
    out.write(g + "/rop/slope_N_m_s_rad", C.rS, "N m s/rad", "dTOB/dOmega at constant ROP");
    out.write(g + "/rop/wob_slope_N_s_rad", C.rSW, "N s/rad", "dWOB/dOmega at constant ROP");
  }
  // E–S diagram (Detournay & Defourny 1992): this law and the analytical reference at the same states.
  const CaseTable& t = c.table("torque_curve");
  const Eigen::VectorXd es_rpm = vec(t.list("es_rpm"));
  const Eigen::VectorXd es_d = linspace(t.real("es_doc_min_m"), t.real("es_doc_max_m"), t.integer("es_count"));
  const ds::CuttingFrictionLaw ref(detournay_params(c), "detournay_defourny");
  const double a = bit_radius(c, *law), a_ref = c.table("bit").real("radius_m");
  Eigen::MatrixXd E(es_rpm.size(), es_d.size()), S = E, Er = E, Sr = E;
  long outside = 0;
  for (long i = 0; i < es_rpm.size(); ++i)
    for (long j = 0; j < es_d.size(); ++j) {
      const double Om = es_rpm[i] * kRpm;
      try {
        const ds::BitLoad L = law->evaluate(Om, es_d[j]);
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
  if (const auto* m = dynamic_cast<const cp::MapBitLaw*>(law.get())) {
    const cp::BitDesign& b = m->bit();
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
    out.attr(g + "/bit", "map", m->forces().describe());
    out.summary("torque_curve.bit", b.name);
    out.summary("torque_curve.cutters", b.cutters.size());
    out.summary("torque_curve.coverage", b.coverage());
  }
  long falling = 0;
  for (long i = 0; i < C.S.size(); ++i) falling += C.S(i) < 0 ? 1 : 0;
  out.summary("torque_curve.law", law->name());
  out.summary("torque_curve.points", C.S.size());
  out.summary("torque_curve.slope_min_N_m_s", C.S.size() ? C.S.minCoeff() : 0.0);
  out.summary("torque_curve.slope_max_N_m_s", C.S.size() ? C.S.maxCoeff() : 0.0);
  out.summary("torque_curve.falling_fraction", C.S.size() ? static_cast<double>(falling) / static_cast<double>(C.S.size()) : 0.0);
  out.summary("torque_curve.slope_fd_max_rel_diff", C.fd_max_rel);
  out.summary("torque_curve.es_states_outside_map", outside);
  // The operating point: TOB and slope with their errors, coverage, and how many replicates
  // (or times the cut length) per map point a target slope error needs.
  const auto [rpm0, wob0] = curve_point(c);
  const std::string pg = g + "/point";
  try {
    const cp::OperatingPoint P = at_wob(*law, rpm0 * kRpm, wob0);
    double se = 0, tse = 0, cov = 0;
    if (mlaw) cov = mlaw->evaluate_detail(rpm0 * kRpm, P.doc_m).coverage.tob_outside;
    if (errs) {
      const auto e = errs->at_wob(rpm0 * kRpm, wob0);
      se = e.slope_se;
      tse = e.tob_se_N_m;
      // Which map points carry the slope's variance (linear sensitivities), for planning.
      const cp::PointErrors pe = lin->at_wob(rpm0 * kRpm, wob0);
      const auto& d = dynamic_cast<const cp::ForceMap&>(mlaw->forces()).data();
      std::vector<double> share(pe.slope.ft.size());
      const double var = cp::variance(pe.slope, lin->correlation());
      for (std::size_t k = 0; k < share.size(); ++k) {
        cp::Sensitivity one = pe.slope;
        for (std::size_t q = 0; q < share.size(); ++q)
          if (q != k) one.ft[q] = one.fn[q] = 0.0;
        share[k] = var > 0 ? cp::variance(one, lin->correlation()) / var : 0.0;
      }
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
      const double sign2 = std::abs(P.slope) / 2;  // the slope's sign at 2 SE
      out.summary("torque_curve.planning.replicates_for_sign_at_2se", cp::replicates_for(se, sign2));
      out.attr(pg, "replicates_for_sign_at_2se", cp::replicates_for(se, sign2));
      if (target > 0) {
        out.summary("torque_curve.planning.target_slope_se_N_m_s", target);
        out.summary("torque_curve.planning.replicates_for_target", cp::replicates_for(se, target));
        out.attr(pg, "replicates_for_target", cp::replicates_for(se, target));
      }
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

/// Trapezoidal weights of the grid nodes [rpm · N].
Eigen::MatrixXd area_weights(const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob) {
  auto weights = [](const Eigen::VectorXd& x) {
    Eigen::VectorXd w = Eigen::VectorXd::Zero(x.size());
    for (long k = 0; k + 1 < x.size(); ++k) {
      w[k] += 0.5 * (x[k + 1] - x[k]);
      w[k + 1] += 0.5 * (x[k + 1] - x[k]);
    }
    return w;
  };
  return weights(wob) * weights(rpm).transpose();
}

/// Area of {growth < 0} over the window by the trapezoidal rule on the grid [rpm · N].
double stable_area(const Eigen::MatrixXd& G, const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob) {
  const Eigen::MatrixXd w = area_weights(rpm, wob);
  double A = 0;
  for (long k = 0; k < G.size(); ++k)
    if (G(k) < 0) A += w(k);
  return A;
}

void run_bit_compare(const Case& c, Output& out, RunContext& ctx) {
  const auto bits = bit_entries(c);
  SceneWarnings warn("bit_compare");
  const CaseTable& st = c.table("stability");
  const CaseTable& bc = c.table("bit_compare");
  const Eigen::VectorXd rpm = linspace(st.real("rpm_min"), st.real("rpm_max"), st.integer("rpm_count"));
  const Eigen::VectorXd wob = linspace(st.real("wob_min_N"), st.real("wob_max_N"), st.integer("wob_count"));
  const auto [rpm0, wob0] = common_point(c);
  const std::string g = "/bit_compare";
  out.write(g + "/rpm", rpm, "rev/min", "window speeds");
  out.write(g + "/wob_N", wob, "N", "window WOB values");
  out.attr(g, "common_rpm", rpm0);
  out.attr(g, "common_wob_N", wob0);
  const std::vector<std::string> cols{"slope_at_point_N_m_s", "slope_min_N_m_s", "slope_max_N_m_s", "stable_fraction",
                                      "stable_area_rpm_N", "growth_rate_at_point_1_s", "hfto_amplitude_rpm",
                                      "dominant_frequency_Hz", "stick_fraction", "tob_at_point_N_m", "wall_s",
                                      "slope_se_at_point_N_m_s", "p_unstable_at_point", "expected_stable_area_rpm_N",
                                      "hfto_amplitude_lo_rpm", "hfto_amplitude_hi_rpm"};
  Eigen::MatrixXd table = Eigen::MatrixXd::Constant(static_cast<long>(bits.size()), static_cast<long>(cols.size()), kNaN);
  std::vector<std::string> labels;
  const double window = (rpm[rpm.size() - 1] - rpm[0]) * (wob[wob.size() - 1] - wob[0]);
  // Per bit, kept for the comparison with errors below.
  struct BitResult {
    std::string map_key;
    GrowthMap M;
    std::vector<cp::Sensitivity> sens;  ///< linear slope sensitivities per window point (k = i * n_rpm + j)
    cp::Sensitivity sens_point;
    double slope_point = 0, amp = kNaN, amp_lo = kNaN, amp_hi = kNaN;
    std::vector<double> rho;
    const cp::ForceMapData* data = nullptr;
    std::shared_ptr<cp::MapBitLaw> law;
  };
  std::vector<BitResult> results;
  const Eigen::MatrixXd Wt = area_weights(rpm, wob);
  for (std::size_t k = 0; k < bits.size() && !interrupt_requested(); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const BitEntry& e = bits[k];
    labels.push_back(e.label);
    const auto law = entry_law(c, e);
    auto shifted = std::make_shared<cp::SlopeShiftLaw>(law);
    const ds::DrillStringSystem sys = compare_system(c, shifted);
    std::string note;
    const std::unique_ptr<cp::SlopeErrors> errs = slope_errors(c, *law, &note);
    if (!note.empty()) warn.add(e.label + ": " + note);
    const std::string bg = g + "/bits/" + e.label;
    out.attr(bg, "bit", law->bit().name);
    out.attr(bg, "bit_file", case_relative(c, e.bit_file));
    out.attr(bg, "map", law->forces().describe());
    // Torque slopes over the window.
    Eigen::MatrixXd S(wob.size(), rpm.size());
    for (long i = 0; i < wob.size(); ++i)
      for (long j = 0; j < rpm.size(); ++j) S(i, j) = cp::solve_at_wob(*law, rpm[j] * kRpm, wob[i]).slope;
    out.write(bg + "/torque_slope_N_m_s", S, "N m s/rad", "dTOB/dOmega at constant WOB (wob x rpm)");
    const cp::OperatingPoint P = cp::solve_at_wob(*law, rpm0 * kRpm, wob0);
    // The common point's verdict first (its critical slope seeds the map's).
    ds::StabilityAnalyzer an(sys, stab_opts(c), 5);
    const ds::StabilityPoint Q = an.at(rpm0, wob0);
    const coupling::PointVerdict V0 = coupling::point_verdict(an, *shifted, errs.get(), rpm0, wob0, Q.torque_slope, Q.max_growth_rate);
    // Stability map, p_unstable and the stable area.
    BitResult R;
    R.map_key = case_relative(c, e.map_file.empty() ? c.table("bit_rock").str("map_file") : e.map_file);
    R.M = growth_map(c, law, errs.get(), stab_opts(c), rpm, wob, ctx.threads(), ctx, "bit_compare " + e.label + " map",
                     V0.critical_slope);
    R.law = law;
    const Eigen::MatrixXd& G = R.M.G;
    out.write(bg + "/max_growth_rate_1_s", G, "1/s", "max Re(lambda) (wob x rpm); NaN = not computed");
    out.write(bg + "/p_unstable", R.M.P, "-", "probability that the point is unstable given the force map's errors");
    out.write(bg + "/slope_se_N_m_s", R.M.Se, "N m s/rad", "standard error of the torque slope at constant WOB");
    long stable = 0, computed = 0;
    for (long i = 0; i < G.size(); ++i) {
      computed += std::isfinite(G(i)) ? 1 : 0;
      stable += G(i) < 0 ? 1 : 0;
    }
    const double area = stable_area(G, rpm, wob);
    double area_expected = 0;
    for (long i = 0; i < G.size(); ++i) area_expected += Wt(i) * (1 - R.M.P(i));
    if (errs) {
      const cp::MapLawErrors lin(*law);
      R.rho = lin.correlation();
      R.data = &dynamic_cast<const cp::ForceMap&>(law->forces()).data();
      for (long i = 0; i < wob.size(); ++i)
        for (long j = 0; j < rpm.size(); ++j) R.sens.push_back(lin.at_wob(rpm[j] * kRpm, wob[i]).slope);
      R.sens_point = lin.at_wob(rpm0 * kRpm, wob0).slope;
    }
    R.slope_point = P.slope;
    // Short time runs at the common point: the HFTO amplitude, and with errors also at the
    // slope shifted by ±1.96 SE (the amplitude's range over the slope's 95 % interval).
    struct TimeResult {
      double amp = kNaN, f_dom = kNaN, stick = kNaN;
      std::vector<double> tk, wk;
    };
    auto time_run = [&](double shift, const std::string& what) {
      TimeResult T;
      auto sl = std::make_shared<cp::SlopeShiftLaw>(law);
      sl->set_shift(shift);
      const ds::DrillStringSystem tsys = compare_system(c, sl);
      const CaseTable& tt = c.table("time");
      const ds::TimeRunOptions o = time_run_options(c, tsys);
      const int b = tsys.nodes() - 1;
      Eigen::VectorXd y0 = tsys.steady_state();
      y0[tsys.theta_index(b) + 1] += tt.real("perturbation_rad_s");
      std::vector<double> ts, wb;
      ctx.begin("bit_compare " + e.label + " " + what, o.duration_s, "s simulated");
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
      if (!failure.empty()) throw RunError("bit_compare '" + e.label + "': integrator gave up: " + failure);
      const Eigen::VectorXd Tv = vec(ts), W = vec(wb);
      int i0 = 0;
      const double m0 = tt.real("metrics_start_s") >= 0 ? tt.real("metrics_start_s") : 0.5 * (ts.empty() ? 0.0 : ts.back());
      while (i0 < Tv.size() && Tv[i0] < m0) ++i0;
      T.amp = ds::oscillation_amplitude(W, i0) / kRpm;
      T.f_dom = ds::dominant_frequency(ds::amplitude_spectrum(W.tail(W.size() - i0), o.sample_rate_Hz), 0.0);
      T.stick = ds::stick_fraction(W, 0.01 * rpm0 * kRpm, i0);
      // Keep at most ~20000 samples of the bit speed for the plots.
      const long step = std::max<long>(1, static_cast<long>(Tv.size()) / 20000);
      for (long i = 0; i < Tv.size(); i += step) {
        T.tk.push_back(Tv[i]);
        T.wk.push_back(W[i] / kRpm);
      }
      return T;
    };
    double amp = kNaN, f_dom = kNaN, stick = kNaN;
    if (bc.boolean("time_run") && !interrupt_requested()) {
      const TimeResult T = time_run(0.0, "time run");
      amp = T.amp;
      f_dom = T.f_dom;
      stick = T.stick;
      out.write(bg + "/time/t_s", T.tk, "s", "time (decimated)");
      out.write(bg + "/time/bit_rpm", T.wk, "rev/min", "bit speed at the common point");
      if (errs && bc.boolean("amplitude_interval") && V0.slope_se > 0 && !interrupt_requested()) {
        const double a1 = time_run(-1.959964 * V0.slope_se, "time run at slope - 1.96 SE").amp;
        const double a2 = interrupt_requested() ? kNaN : time_run(1.959964 * V0.slope_se, "time run at slope + 1.96 SE").amp;
        // The range over the three slopes (the amplitude need not be monotone in the slope).
        R.amp_lo = std::min({a1, a2, amp});
        R.amp_hi = std::max({a1, a2, amp});
      }
    }
    R.amp = amp;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double row[] = {P.slope, S.minCoeff(), S.maxCoeff(), computed ? static_cast<double>(stable) / static_cast<double>(computed) : kNaN,
                          area, Q.max_growth_rate, amp, f_dom, stick, P.tob_N_m, wall,
                          V0.slope_se, V0.p_unstable, area_expected, R.amp_lo, R.amp_hi};
    for (std::size_t j = 0; j < cols.size(); ++j) table(static_cast<long>(k), static_cast<long>(j)) = row[j];
    const std::string sk = "bit_compare." + e.label + ".";
    out.summary(sk + "slope_at_point_N_m_s", P.slope);
    out.summary(sk + "slope_se_at_point_N_m_s", V0.slope_se);
    out.summary(sk + "p_unstable_at_point", V0.p_unstable);
    out.summary(sk + "stable_fraction", row[3]);
    out.summary(sk + "stable_area_rpm_kN", area / 1e3);
    out.summary(sk + "expected_stable_area_rpm_kN", area_expected / 1e3);
    out.summary(sk + "growth_rate_at_point_1_s", Q.max_growth_rate);
    out.summary(sk + "hfto_amplitude_rpm", amp);
    out.summary(sk + "hfto_amplitude_lo_rpm", R.amp_lo);
    out.summary(sk + "hfto_amplitude_hi_rpm", R.amp_hi);
    out.summary(sk + "dominant_frequency_Hz", f_dom);
    out.summary(sk + "wall_s", wall);
    results.push_back(std::move(R));
  }
  // The comparison with errors: draws of the map errors (one draw per distinct map file, shared
  // by the bits on that map, independent between maps), each bit's slopes moved linearly by the
  // draw and each window point stable unless its slope shift is at or below the point's
  // critical shift; the stable area, the slope at the common point and their differences per
  // draw give the intervals and P(bit A has the larger stable area).
  const int draws = 4000;
  const std::size_t nb = results.size();
  std::vector<std::vector<double>> area_d(nb), slope_d(nb);
  const auto seed0 = static_cast<std::uint64_t>(c.table("bit_rock").integer("map_error_seed"));
  for (int r = 0; r < draws && nb > 0; ++r) {
    std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> z;  // per map: (z_t, z_n)
    for (const auto& R : results) {
      if (!R.data || z.count(R.map_key)) continue;
      const cp::ForceMapData q = cp::map_realisation(*R.data, cp::fnv1a64(R.map_key) + seed0 * 1000003u + static_cast<std::uint64_t>(r));
      std::vector<double> zt(q.size(), 0.0), zn(q.size(), 0.0);
      for (std::size_t k = 0; k < q.size(); ++k) {
        if (R.data->ft_se_N_m[k] > 0) zt[k] = (q.ft_N_m[k] - R.data->ft_N_m[k]) / R.data->ft_se_N_m[k];
        if (R.data->fn_se_N_m[k] > 0) zn[k] = (q.fn_N_m[k] - R.data->fn_N_m[k]) / R.data->fn_se_N_m[k];
      }
      z[R.map_key] = {std::move(zt), std::move(zn)};
    }
    for (std::size_t b = 0; b < nb; ++b) {
      const auto& R = results[b];
      auto shift = [&](const cp::Sensitivity& a) {
        if (!R.data) return 0.0;
        const auto& [zt, zn] = z.at(R.map_key);
        double x = 0;
        for (std::size_t k = 0; k < zt.size(); ++k) x += a.ft[k] * zt[k] + a.fn[k] * zn[k];
        return x;
      };
      double A = 0;
      for (long k = 0; k < R.M.G.size(); ++k) {
        bool stable;
        if (!R.data) stable = R.M.G(k) < 0;
        else if (std::isnan(R.M.Dstar(k))) stable = R.M.P(k) < 0.5;
        else stable = !(shift(R.sens[static_cast<std::size_t>(k)]) <= R.M.Dstar(k));
        A += stable ? Wt(k) : 0.0;
      }
      area_d[b].push_back(A);
      slope_d[b].push_back(R.slope_point + shift(R.sens_point));
    }
  }
  auto quantile = [](std::vector<double> v, double q) {
    if (v.empty()) return kNaN;
    std::sort(v.begin(), v.end());
    const double x = q * static_cast<double>(v.size() - 1);
    const auto i = static_cast<std::size_t>(x);
    return i + 1 < v.size() ? v[i] + (x - static_cast<double>(i)) * (v[i + 1] - v[i]) : v.back();
  };
  for (std::size_t b = 0; b < nb; ++b) {
    const std::string sk = "bit_compare." + labels[b] + ".";
    out.summary(sk + "stable_area_lo_rpm_kN", quantile(area_d[b], 0.025) / 1e3);
    out.summary(sk + "stable_area_hi_rpm_kN", quantile(area_d[b], 0.975) / 1e3);
  }
  const std::vector<std::string> pcols{"bit_a", "bit_b", "slope_diff_N_m_s", "slope_diff_lo_N_m_s", "slope_diff_hi_N_m_s",
                                       "stable_area_diff_rpm_N", "stable_area_diff_lo_rpm_N", "stable_area_diff_hi_rpm_N",
                                       "p_a_more_stable", "hfto_amplitude_diff_rpm", "hfto_amplitude_diff_lo_rpm",
                                       "hfto_amplitude_diff_hi_rpm"};
  std::vector<std::vector<double>> prow;
  for (std::size_t a = 0; a < nb; ++a)
    for (std::size_t b = a + 1; b < nb; ++b) {
      std::vector<double> ds_, da;
      double more = 0;
      for (int r = 0; r < draws; ++r) {
        ds_.push_back(slope_d[a][r] - slope_d[b][r]);
        da.push_back(area_d[a][r] - area_d[b][r]);
        more += area_d[a][r] > area_d[b][r] ? 1.0 : area_d[a][r] == area_d[b][r] ? 0.5 : 0.0;
      }
      const double pm = more / draws;
      const auto& A = results[a];
      const auto& B = results[b];
      // Amplitude difference: the two bits' intervals combined conservatively (no joint draw).
      const double amp_d = A.amp - B.amp, amp_lo = A.amp_lo - B.amp_hi, amp_hi = A.amp_hi - B.amp_lo;
      prow.push_back({static_cast<double>(a), static_cast<double>(b), A.slope_point - B.slope_point, quantile(ds_, 0.025),
                      quantile(ds_, 0.975), table(static_cast<long>(a), 4) - table(static_cast<long>(b), 4),
                      quantile(da, 0.025), quantile(da, 0.975), pm, amp_d, amp_lo, amp_hi});
      const std::string pk = "bit_compare.pairs." + labels[a] + "_vs_" + labels[b] + ".";
      out.summary(pk + "slope_diff_N_m_s", A.slope_point - B.slope_point);
      out.summary(pk + "slope_diff_lo_N_m_s", quantile(ds_, 0.025));
      out.summary(pk + "slope_diff_hi_N_m_s", quantile(ds_, 0.975));
      out.summary(pk + "stable_area_diff_rpm_kN", (table(static_cast<long>(a), 4) - table(static_cast<long>(b), 4)) / 1e3);
      out.summary(pk + "stable_area_diff_lo_rpm_kN", quantile(da, 0.025) / 1e3);
      out.summary(pk + "stable_area_diff_hi_rpm_kN", quantile(da, 0.975) / 1e3);
      out.summary(pk + "p_more_stable", pm);
      out.summary(pk + "hfto_amplitude_diff_rpm", amp_d);
      out.summary(pk + "hfto_amplitude_diff_lo_rpm", amp_lo);
      out.summary(pk + "hfto_amplitude_diff_hi_rpm", amp_hi);
    }
  Eigen::MatrixXd PT(static_cast<long>(prow.size()), static_cast<long>(pcols.size()));
  for (std::size_t i = 0; i < prow.size(); ++i)
    for (std::size_t j = 0; j < pcols.size(); ++j) PT(static_cast<long>(i), static_cast<long>(j)) = prow[i][j];
  out.write(g + "/pairs", PT, "-",
            "one row per pair of bits (a < b, row indices of /bit_compare/table), columns named by 'pair_columns': "
            "differences a - b with 95 % intervals from draws of the map errors, P(a has the larger stable area)");
  out.write_strings(g + "/pair_columns", pcols, "column names of /bit_compare/pairs");
  out.summary("bit_compare.error_draws", draws);
  warn.write(out);
  out.write(g + "/table", Eigen::MatrixXd(table.topRows(static_cast<long>(labels.size()))), "-",
            "one row per bit, columns named by the 'columns' dataset (units in their names)");
  out.write_strings(g + "/columns", cols, "column names of /bit_compare/table");
  out.write_strings(g + "/labels", labels, "row labels of /bit_compare/table");
  out.summary("bit_compare.bits", labels.size());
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
