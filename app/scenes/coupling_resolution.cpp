// Scene map_resolution: the speed-vs-accuracy study of force maps (docs/COUPLING.md). Maps of the
// analytic point runner's law at several resolutions (speed × depth nodes) go through the bit
// of [bit_rock].bit_file and the string of the case; each is compared with the exact law
// (the same bit summation with the runner's closed-form forces, i.e. the infinitely fine map):
//  - torque slope dT/dΩ at constant WOB over the [stability] window (max and RMS error,
//    relative to the largest |slope| of the exact law);
//  - stability boundary: per WOB, the speeds where the largest growth rate changes sign
//    (bisection to boundary_tol_rpm), the largest shift against the exact law [rpm];
//  - growth rate on the window grid (max error [1/s]);
//  - cost: points (= DEM runs for a DEM map) and the time to build and use each map.
#include "coupling_case.hpp"
#include "string_case.hpp"

#include "drillsim/app/run.hpp"
#include "drillsim/coupling/stability_grid.hpp"
#include "drillsim/coupling/worker_pool.hpp"
#include "drillsim/coupling/operating_point.hpp"
#include "drillsim/coupling/synthetic.hpp"
#include "drillsim/coupling/window_stats.hpp"
#include "drillsim/drillstring/stability.hpp"

#include <chrono>
#include <cmath>
#include <map>

namespace drillsim::app {

namespace cp = drillsim::coupling;

namespace {

constexpr double kRpm = 2 * M_PI / 60;

std::vector<double> axis(double a, double b, long n, bool geometric) {
  std::vector<double> x(static_cast<std::size_t>(n));
  for (long i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) / static_cast<double>(n - 1);
    x[static_cast<std::size_t>(i)] = geometric ? a * std::pow(b / a, u) : a + (b - a) * u;
  }
  return x;
}

cp::SyntheticRateParams runner_params(const Case& c) {
  cp::SyntheticRateParams p = analytic_runner_params(c);
  p.noise_rel = 0.0;  // no noise: the study measures interpolation error alone
  p.point_cost_s = 0.0;
  return p;
}

/// Sign changes of the growth rate along RPM at one WOB, bisected.
std::vector<double> boundary(ds::StabilityAnalyzer& an, const Eigen::VectorXd& rpm, double wob, double tol) {
  std::vector<double> out;
  double g0 = an.at(rpm[0], wob).max_growth_rate;
  for (long j = 1; j < rpm.size(); ++j) {
    const double g1 = an.at(rpm[j], wob).max_growth_rate;
    if ((g0 < 0) != (g1 < 0)) {
      double a = rpm[j - 1], b = rpm[j], ga = g0;
      while (b - a > tol) {
        const double m = 0.5 * (a + b), gm = an.at(m, wob).max_growth_rate;
        if ((gm < 0) == (ga < 0)) {
          a = m;
          ga = gm;
        } else {
          b = m;
        }
      }
      out.push_back(0.5 * (a + b));
    }
    g0 = g1;
  }
  return out;
}

struct LawResult {
  Eigen::MatrixXd slope, growth;              ///< wob × rpm
  std::vector<std::vector<double>> crossings;  ///< per boundary WOB
  double wall_s = 0;
};

LawResult analyse(const Case& c, std::shared_ptr<cp::MapBitLaw> law, const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob,
                  const Eigen::VectorXd& bwob, double tol, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  LawResult R;
  R.slope.resize(wob.size(), rpm.size());
  R.growth.resize(wob.size(), rpm.size());
  for (long i = 0; i < wob.size(); ++i)
    for (long j = 0; j < rpm.size(); ++j) R.slope(i, j) = cp::solve_at_wob(*law, rpm[j] * kRpm, wob[i]).slope;
  const ds::DrillStringSystem sys(string_params(c), law, model_options(c));
  const CaseTable& st = c.table("stability");
  const ds::StabilityOptions so{st.str("method") == "full" ? ds::StabilityMethod::Full : ds::StabilityMethod::Modal,
                                static_cast<int>(st.integer("modes")), st.boolean("low_rank_update")};
  R.crossings.resize(static_cast<std::size_t>(bwob.size()));
  // The growth-rate rows (one per window WOB), then the boundaries (one per boundary WOB), each
  // worker with its own analyzer.
  std::vector<std::unique_ptr<ds::StabilityAnalyzer>> analyzers(static_cast<std::size_t>(std::max(1, threads)));
  auto analyzer = [&](int w) {
    auto& an = analyzers[static_cast<std::size_t>(w)];
    if (!an) an = std::make_unique<ds::StabilityAnalyzer>(sys, so, 1);
    return an.get();
  };
  cp::StabilityGridOptions go;
  go.threads = threads;
  go.proceed = [] { return !interrupt_requested(); };
  cp::stability_grid(rpm, wob, go, [&](int w) {
    cp::StabilityGridWorker gw;
    gw.analyzer = analyzer(w);
    gw.point = [&](Eigen::Index i, Eigen::Index j, const ds::StabilityPoint& q) { R.growth(i, j) = q.max_growth_rate; };
    return gw;
  });
  cp::PoolOptions po;
  po.threads = std::max(1, threads);
  cp::run_tasks(static_cast<std::size_t>(bwob.size()), po, [&](int w) -> cp::PoolTask {
    ds::StabilityAnalyzer* an = analyzer(w);
    return [&, an](std::size_t b) {
      if (interrupt_requested()) return false;
      R.crossings[b] = boundary(*an, rpm, bwob[static_cast<Eigen::Index>(b)], tol);
      return true;
    };
  });
  R.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

/// The bit of [bit_rock].bit_file (the study makes its own maps; map_file is not used).
cp::BitDesign study_bit(const Case& c) {
  const CaseTable& br = c.table("bit_rock");
  if (br.str("bit_file").empty()) br.fail("bit_file", "the bit design file (TOML) of the study");
  cp::BitDesign b = read_bit_file(case_relative(c, br.str("bit_file")), "named by bit_rock.bit_file in " + c.file());
  if (c.table("bit").integer("blades") != b.blades)
    c.table("bit").fail("blades", "= " + std::to_string(b.blades) + ", the blade count of the bit design");
  return b;
}

void validate_resolution(const Case& c) {
  check_string_resources(c, "map_resolution");
  const CaseTable& t = c.table("map_resolution");
  if (t.list("speed_counts").size() != t.list("doc_counts").size())
    t.fail("doc_counts", "as many entries as speed_counts", "one map per (speed_counts[k], doc_counts[k])");
  for (const char* k : {"speed_counts", "doc_counts"})
    for (double n : t.list(k))
      if (n != std::floor(n)) t.fail(k, "whole numbers >= 2");
  if (!(t.real("speed_max_m_s") > t.real("speed_min_m_s"))) t.fail("speed_max_m_s", "> speed_min_m_s");
  if (!(t.real("doc_max_m") > t.real("doc_min_m"))) t.fail("doc_max_m", "> doc_min_m");
  try {
    (void)cp::SyntheticRateLaw(runner_params(c));
  } catch (const std::invalid_argument& e) {
    throw InputError(c.file() + ": [force_map.analytic]: " + e.what());
  }
  (void)study_bit(c);
}

/// The study: the exact law through the bit, the [stability] window, the boundary WOB values.
struct Study {
  cp::SyntheticRateLaw exact;
  cp::BitDesign bit;
  cp::MapLawOptions lo;
  Eigen::VectorXd rpm, wob, bwob;
  double tol = 0;
  int threads = 1;
};

Study study(const Case& c, int threads) {
  const CaseTable& t = c.table("map_resolution");
  const CaseTable& st = c.table("stability");
  Study s{cp::SyntheticRateLaw(runner_params(c)), study_bit(c), {}, {}, {}, {}, t.real("boundary_tol_rpm"), threads};
  s.lo.regularisation_rad_s = c.table("bit_rock").str("stick") == "event" ? 0.0 : c.table("bit_rock").real("regularisation_rad_s");
  s.rpm = Eigen::VectorXd::LinSpaced(st.integer("rpm_count"), st.real("rpm_min"), st.real("rpm_max"));
  s.wob = Eigen::VectorXd::LinSpaced(st.integer("wob_count"), st.real("wob_min_N"), st.real("wob_max_N"));
  s.bwob = Eigen::VectorXd::LinSpaced(t.integer("boundary_wob_count"), st.real("wob_min_N"), st.real("wob_max_N"));
  return s;
}

const std::vector<std::string> kResolutionColumns{
    "speed_nodes", "doc_nodes", "points", "slope_max_rel_err", "slope_rms_rel_err", "boundary_max_err_rpm",
    "boundary_mean_err_rpm", "growth_max_err_1_s", "growth_max_rel_err", "build_s", "analysis_s"};

/// One map resolution (speed x depth nodes) against the exact law: its row of the table (NaN
/// errors, and the reason in *failure, when the map cannot carry the window, e.g. WOB(d) not
/// monotone).
std::vector<double> resolution_row(const Case& c, const Study& s, const LawResult& ref, long n_speed, long n_doc,
                                   std::string* failure) {
  const CaseTable& t = c.table("map_resolution");
  const auto t0 = std::chrono::steady_clock::now();
  cp::SweepAxes ax;
  ax.speed_m_s = axis(t.real("speed_min_m_s"), t.real("speed_max_m_s"), n_speed, false);
  ax.doc_m = axis(t.real("doc_min_m"), t.real("doc_max_m"), n_doc, t.str("doc_spacing") == "geometric");
  ax.wear_m = t.list("wear_m");
  std::map<std::size_t, cp::PointResult> res;
  for (const auto& p : cp::sweep_points(ax)) res[p.index] = s.exact.run(p);
  const auto map = std::make_shared<cp::ForceMap>(cp::assemble_map(ax, res, {}), map_options(c, "resolution map"));
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double points = static_cast<double>(res.size());
  LawResult R;
  try {
    R = analyse(c, std::make_shared<cp::MapBitLaw>(map, s.bit, s.lo, "map"), s.rpm, s.wob, s.bwob, s.tol, s.threads);
  } catch (const std::invalid_argument& e) {
    *failure = std::to_string(n_speed) + " x " + std::to_string(n_doc) + ": " + e.what();
    std::vector<double> row(kResolutionColumns.size(), NAN);
    row[0] = static_cast<double>(n_speed), row[1] = static_cast<double>(n_doc), row[2] = points;
    return row;
  }
  const double smax = ref.slope.cwiseAbs().maxCoeff();
  const Eigen::MatrixXd de = R.slope - ref.slope;
  const cp::BoundaryError be = cp::boundary_error(R.crossings, ref.crossings);
  return {static_cast<double>(n_speed), static_cast<double>(n_doc), points, de.cwiseAbs().maxCoeff() / smax,
          std::sqrt(de.squaredNorm() / static_cast<double>(de.size())) / smax, be.max_rpm, be.mean_rpm,
          (R.growth - ref.growth).cwiseAbs().maxCoeff(),
          (R.growth - ref.growth).cwiseAbs().maxCoeff() / ref.growth.cwiseAbs().maxCoeff(), build_s, R.wall_s};
}

void write_resolution(Output& out, const Study& s, const LawResult& ref, const Eigen::MatrixXd& table,
                      const std::vector<std::string>& failures) {
  const std::string g = "/map_resolution";
  out.write(g + "/table", table, "-", "one row per map resolution; columns in 'columns'");
  out.write_strings(g + "/columns", kResolutionColumns, "column names of /map_resolution/table (units in the names)");
  out.write(g + "/rpm", s.rpm, "rev/min", "window speeds");
  out.write(g + "/wob_N", s.wob, "N", "window WOB values");
  out.write(g + "/boundary_wob_N", s.bwob, "N", "WOB values of the boundary search");
  out.write(g + "/exact/slope_N_m_s", ref.slope, "N m s/rad", "torque slope of the exact law (wob x rpm)");
  out.write(g + "/exact/max_growth_rate_1_s", ref.growth, "1/s", "growth rate of the exact law (wob x rpm)");
  std::vector<double> bc;
  for (const auto& v : ref.crossings) bc.push_back(v.empty() ? std::nan("") : v.front());
  out.write(g + "/exact/boundary_rpm", bc, "rev/min", "first sign change of the growth rate per boundary WOB (NaN: none)");
  out.attr(g, "law", s.exact.describe());
  out.summary("map_resolution.maps", table.rows());
  out.summary("map_resolution.maps_failed", failures.size());
  if (!failures.empty()) {
    out.write_strings(g + "/failures", failures, "maps that could not carry the window, with the reason");
    out.summary("map_resolution.first_failure", failures.front());
  }
  out.summary("map_resolution.exact_slope_max_N_m_s", ref.slope.cwiseAbs().maxCoeff());
  for (long k = 0; k < table.rows(); ++k) {
    const std::string key = "map_resolution.map_" + std::to_string(static_cast<long>(table(k, 0))) + "x" +
                            std::to_string(static_cast<long>(table(k, 1))) + ".";
    out.summary(key + "slope_max_rel_err", table(k, 3));
    out.summary(key + "boundary_max_err_rpm", table(k, 5));
    out.summary(key + "growth_max_err_1_s", table(k, 7));
    out.summary(key + "growth_max_rel_err", table(k, 8));
  }
}

void run_resolution(const Case& c, Output& out, RunContext& ctx) {
  const CaseTable& t = c.table("map_resolution");
  const Study s = study(c, ctx.threads());
  const auto ns = t.list("speed_counts"), nd = t.list("doc_counts");
  ctx.begin("map_resolution", static_cast<double>(ns.size() + 1), "laws");
  const LawResult ref =
      analyse(c, std::make_shared<cp::MapBitLaw>(std::make_shared<cp::SyntheticRateLaw>(s.exact), s.bit, s.lo, "exact"),
              s.rpm, s.wob, s.bwob, s.tol, s.threads);
  ctx.update(1);
  Eigen::MatrixXd table(static_cast<long>(ns.size()), static_cast<long>(kResolutionColumns.size()));
  long done_rows = 0;
  std::vector<std::string> failures;
  for (std::size_t k = 0; k < ns.size() && !interrupt_requested(); ++k) {
    std::string failure;
    const std::vector<double> row = resolution_row(c, s, ref, static_cast<long>(ns[k]), static_cast<long>(nd[k]), &failure);
    if (!failure.empty()) failures.push_back(failure);
    for (std::size_t j = 0; j < row.size(); ++j) table(static_cast<long>(k), static_cast<long>(j)) = row[j];
    ++done_rows;
    ctx.update(static_cast<double>(k + 2));
  }
  ctx.end();
  write_resolution(out, s, ref, Eigen::MatrixXd(table.topRows(done_rows)), failures);
}

}  // namespace

void register_map_resolution(SchemaRegistry& r) {
  r.add_table({"map_resolution", "Force-map resolution study against the exact law of [force_map.analytic].", false, 0, 1,
               {real_list("speed_counts", "-", {3, 5, 9, 17}, 2, 1000, 1, 20, "speed nodes of each map"),
                real_list("doc_counts", "-", {3, 5, 9, 17}, 2, 1000, 1, 20, "depth nodes of each map (pairs with speed_counts)"),
                real("speed_min_m_s", "m/s", 0.0, 0, 100, "lowest map speed"),
                real("speed_max_m_s", "m/s", 3.0, 0, 100, "highest map speed", true),
                real("doc_min_m", "m", 0.1e-3, 0, 1, "smallest map depth of cut", true),
                real("doc_max_m", "m", 8e-3, 0, 1, "largest map depth of cut", true),
                choice("doc_spacing", "geometric", {"geometric", "uniform"}, "spacing of the depth nodes"),
                real_list("wear_m", "m", {0.0}, 0, 0.05, 1, 100, "wear-flat nodes (one value: no wear axis)"),
                integer("boundary_wob_count", 5, 1, 1000, "WOB values at which the stability boundary is searched"),
                real("boundary_tol_rpm", "rev/min", 1e-3, 0, 100, "bisection tolerance of the boundary speeds", true)}});
  std::vector<std::string> tables{"string", "string.section", "top_drive", "axial", "bit", "bit_rock", "depth_of_cut",
                                  "damping", "stability", "force_map.analytic", "map_resolution"};
  r.add_scene({"map_resolution",
               "Speed vs accuracy of force maps: torque-slope and stability-boundary error against the exact law, per resolution.",
               tables});
  add_scene({"map_resolution", validate_resolution, run_resolution});
}

}  // namespace drillsim::app
