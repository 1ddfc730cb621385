// dem_cut_series: a set of single-cutter cuts on one relaxed specimen over rotary speed (× axial
// force level × cutter variant × rate model), the seed's figure set (§4: Fig. 8, 9, 12–17).
// Each cut is dem_cut's (dem::CuttingRun); the points run concurrently, one per worker thread,
// and each point's result depends only on its parameters (not on the worker count or order).
// Per group (rate model, variant, force level) a weighted least-squares line through the window
// means against rpm gives each trend with its standard error, so "Fn rises with rpm" is a
// statement with an error bar (seed §4.1–4.3).
#include "dem_cut_setup.hpp"
#include "dem_specimen.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/coupling/worker_pool.hpp"
#include "drillsim/dem/lab_fits.hpp"
#include "drillsim/util/text.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>

namespace drillsim::app {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void register_series_table(SchemaRegistry& r) {
  r.add_table(
      {"cut_series",
       "Set of dem_cut runs on one specimen (seed 4, Fig. 8, 9, 12-17): the product of the rate models, "
       "cutter variants, axial force levels and rotary speeds below, each cut otherwise as [cut]; trends "
       "against rpm fitted per group with standard errors.",
       false, 0, 1,
       {real_list("rpm", "rev/min", {30.0, 60.0, 90.0}, 1e-3, 1e5, 1, 100,
                  "rotary speeds (cutting speed 2 pi [cut].track_radius_m rpm / 60)"),
        real_list("force_N_m", "N/m", {}, 1.0, 1e12, 0, 20,
                  "axial force levels per unit length: each runs in constant_force mode; empty: [cut].mode as "
                  "written"),
        text("variants", "", "comma list of cutter variants (sharp, chamfered, dull); empty: [cut].variant"),
        text("rate_models", "", "comma list of rate models (none, C, D; D turns the elastoplastic contact on for its cuts, "
             "seed 3.4.2); empty: [rock].rate_model"),
        text("figure", "", "label of the figure the series reproduces (plot titles)"),
        integer("replicates", 1, 1, 100,
                "specimens per point (seeds specimen.seed, +1, ...): each point's mean and error come from "
                "the replicate spread as well as the window errors"),
        real("trend_sigma", "-", 2.0, 0.5, 10.0,
             "a slope counts as a trend when |slope| exceeds this many standard errors")}});
}

std::vector<std::string> split_list(const CaseTable& t, const std::string& key, const std::vector<std::string>& allowed,
                                    const std::string& fallback);

struct SeriesLists {
  std::vector<std::string> rate_models, variants;
};

/// Cross-field checks of [cut_series] against [cut] (before anything runs), and its lists
/// (empty: the [rock] rate model and the [cut] variant).
SeriesLists check_series(const Case& c, const CutSetup& cs) {
  const CaseTable& ct = c.table("cut");
  if (ct.real("speed_m_s") > 0)
    ct.fail("speed_m_s", "0 with scene dem_cut_series (the series sets the speed from cut_series.rpm)");
  const CaseTable& t = c.table("cut_series");
  if (t.integer("replicates") > 1 && !c.table("specimen").str("file").empty())
    t.fail("replicates", "1 with a named specimen.file (replicates generate one specimen per seed)");
  return {split_list(t, "rate_models", dem::CuttingRateModel::descriptor().find("rate_model")->names,
                     dem::rate_model_name(cs.dem.rate.kind)),
          split_list(t, "variants", {"sharp", "chamfered", "dull"}, cs.variant)};
}

std::vector<std::string> split_list(const CaseTable& t, const std::string& key, const std::vector<std::string>& allowed,
                                    const std::string& fallback) {
  std::vector<std::string> out;
  std::stringstream ss(t.str(key));
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty()) continue;
    if (std::find(allowed.begin(), allowed.end(), item) == allowed.end()) {
      t.fail(key, "a comma list of: " + util::join(allowed, ", "), "'" + item + "' is not one of them");
    }
    if (std::find(out.begin(), out.end(), item) != out.end()) t.fail(key, "each entry once", "'" + item + "' repeats");
    out.push_back(item);
  }
  if (out.empty()) out.push_back(fallback);
  return out;
}

struct Point {
  std::string rate_model, variant;
  double rpm = 0, force_N_m = 0;  ///< force 0: constant DOC
  std::size_t group = 0, replicate = 0, cell = 0;  ///< cell: (group, rpm) index
  dem::CuttingParams params;
  // results
  bool done = false, failed = false;
  std::string note;
  dem::CuttingSummary sum;
  dem::CuttingSeries series;
  dem::CutterFrameFields fields;
  dem::CutterProfile profile;
  double wall_s = 0;
};

struct Group {
  std::string rate_model, variant;
  double force_N_m = 0;
  std::vector<std::size_t> points;
};

/// Every point of the series and its groups, built and checked before any work (the
/// validation builds them too, so `drillsim check` refuses what the run would).
struct Plan {
  std::vector<Point> pts;
  std::vector<Group> groups;
  std::size_t ncell = 0, nrep = 1;
};

Plan plan_series(const Case& c, const CutSetup& cs) {
  const CaseTable& t = c.table("cut_series");
  const CaseTable& ct = c.table("cut");
  const SeriesLists lists = check_series(c, cs);
  std::vector<double> forces = t.list("force_N_m");
  const bool base_force = cs.params.control == dem::AxialControl::ConstantForce;
  if (forces.empty()) forces.push_back(base_force ? cs.params.target_force_N_m : 0.0);
  const std::vector<double>& rpms = t.list("rpm");

  // Points: rpm innermost; one group per (rate model, variant, force).
  const std::size_t nrep = static_cast<std::size_t>(t.integer("replicates"));
  std::vector<Point> pts;
  std::vector<Group> groups;
  std::size_t ncell = 0;
  for (const auto& rm : lists.rate_models) {
    // One decision for every cutting scene (dem_cut_rate_choice): slopes from [rock], D with
    // the elastoplastic contact, a zero slope refused.
    const CutRateChoice rate = dem_cut_rate_choice(c, cs.dem, rm, "cut_series.rate_models");
    for (const auto& v : lists.variants) {
      const dem::CutterGeometry geometry = dem_cut_geometry(c, v);
      for (double f : forces) {
        Group g{rm, v, f, {}};
        for (std::size_t ir = 0; ir < rpms.size(); ++ir) {
          Point p;
          p.cell = ncell + ir;
          p.rate_model = rm;
          p.variant = v;
          p.rpm = rpms[ir];
          p.force_N_m = f;
          p.group = groups.size();
          p.params = cs.params;
          p.params.cutter = geometry;
          p.params.speed = dem::CuttingSpeed::from_rpm(p.rpm, ct.real("track_radius_m"));
          if (f > 0) {
            p.params.control = dem::AxialControl::ConstantForce;
            p.params.target_force_N_m = f;
          } else {
            p.params.control = dem::AxialControl::ConstantDepth;
          }
          p.params.rate = rate.model;
          if (rate.elastoplastic) p.params.sim.contact.elastoplastic.enabled = true;
          try {
            p.params.validate();
            (void)p.params.rate.factors(p.params.speed.value(), cs.dem.model.elastoplastic.yield_overlap_m);
          } catch (const dem::ParameterError& e) {
            t.fail("rpm", "speeds the rate model accepts", e.what());
          }
          for (std::size_t rep = 0; rep < nrep; ++rep) {  // the same cut in each specimen
            p.replicate = rep;
            p.params.conveyor.tile.seed = cs.dem.specimen.seed + rep;  // fresh rock of that specimen's seed
            g.points.push_back(pts.size());
            pts.push_back(p);
          }
        }
        ncell += rpms.size();
        groups.push_back(std::move(g));
      }
    }
  }

  // Output: each point's force series (6 columns) and, with snapshots on, its snapshots.
  double rows = 0, steps = 0;
  for (const Point& p : pts) {
    CutSetup one = cs;
    one.params = p.params;
    const double n = cut_steps_estimate(one);
    steps += n;
    rows += n / static_cast<double>(p.params.sample_every) + 1;
  }
  check_dem_output(c, cs.dem, "dem_cut_series", rows, 6.0, steps);
  Plan plan;
  plan.pts = std::move(pts);
  plan.groups = std::move(groups);
  plan.ncell = ncell;
  plan.nrep = nrep;
  return plan;
}

/// One specimen per replicate (seeds specimen.seed, +1, ...).
std::vector<ObtainedSpecimen> series_specimens(const Case& c, const CutSetup& cs, std::size_t nrep, RunContext& ctx) {
  ctx.begin("dem_cut_series: specimens", static_cast<double>(nrep), "");
  std::vector<ObtainedSpecimen> specs;
  for (std::size_t rep = 0; rep < nrep; ++rep) {
    DemSetup ds = cs.dem;
    ds.specimen.seed = cs.dem.specimen.seed + rep;
    ds.sim.seed = ds.specimen.seed;
    specs.push_back(obtain_specimen(c, ds));
    (void)ctx.update(static_cast<double>(rep + 1));
  }
  ctx.end();
  return specs;
}

struct SeriesCost {
  int workers = 1;
  double wall_s = 0;
  bool interrupted = false;
  std::string first_error;
};

/// The cuts: workers take the next point; results land in the point's own slot. Stops early
/// only for user interrupts; a refused point is reported with the others.
SeriesCost run_series_points(const CutSetup& cs, std::vector<Point>& pts, const std::vector<ObtainedSpecimen>& specs,
                             RunContext& ctx) {
  SeriesCost cost;
  const int dem_threads = std::max(1, cs.dem.sim.threads);
  cost.workers = std::max(1, std::min<int>(static_cast<int>(pts.size()), ctx.threads() / dem_threads));
  std::atomic<std::size_t> finished{0};
  std::atomic<bool> stop{false};  // Ctrl-C: the running cuts stop at their next chunk
  std::mutex err_mu;
  const auto t_run = Clock::now();
  ctx.begin("dem_cut_series (" + std::to_string(cost.workers) + " workers)", static_cast<double>(pts.size()), "cuts");
  coupling::PoolOptions po;
  po.threads = cost.workers;
  po.monitor_interval_ms = 200;
  po.monitor = [&] {
    if (!ctx.update(static_cast<double>(finished.load()))) stop.store(true);
    return !stop.load();
  };
  coupling::run_tasks(pts.size(), po, [&](int) -> coupling::PoolTask {
    return [&](std::size_t k) {
      Point& p = pts[k];
      const auto t0 = Clock::now();
      try {
        dem::CuttingRun run(specs[p.replicate].specimen, p.params);
        run.run([&](const dem::CuttingRun&) { return !stop.load(); }, 5000);
        p.sum = run.summary();
        p.series = run.series();
        p.fields = run.fields();
        p.profile = run.profile();
        p.done = !stop.load();
      } catch (const std::exception& e) {  // refused (ParameterError) or the domain grew (DomainError)
        p.failed = true;
        p.note = e.what();
        std::lock_guard<std::mutex> lk(err_mu);
        if (cost.first_error.empty()) cost.first_error = e.what();
      }
      p.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
      finished.fetch_add(1);
      return true;
    };
  });
  ctx.end();
  cost.wall_s = std::chrono::duration<double>(Clock::now() - t_run).count();
  cost.interrupted = stop.load();
  return cost;
}

const std::string kSeriesGroup = "/dem_cut_series";

/// The points table: one row per cut with its steady-window means and errors.
void write_series_points(Output& out, const std::vector<Point>& pts) {
  SeriesWriter pw = out.series(
      kSeriesGroup + "/points",
      {"group", "rpm", "replicate", "speed_m_s", "target_force_N_m", "depth_m", "depth_se_m", "ft_N_m", "ft_se_N_m", "fn_N_m",
       "fn_se_N_m", "aggressiveness", "aggressiveness_se", "specific_energy_Pa", "specific_energy_se_Pa",
       "drilling_strength_Pa", "drilling_strength_se_Pa", "window_samples", "usable", "settled", "broken_tension",
       "broken_shear", "chips", "done", "wall_s", "drift_fn_z", "drift_ft_z", "stationary", "correlation_length_m",
       "removed_particles", "recycled_tiles"},
      {"-", "rev/min", "-", "m/s", "N/m", "m", "m", "N/m", "N/m", "N/m", "N/m", "-", "-", "Pa", "Pa", "Pa", "Pa", "-", "-",
       "-", "-", "-", "-", "-", "s", "-", "-", "-", "m", "-", "-"},
      "one row per cut: steady-window means and standard errors (target_force 0: constant depth of cut); "
      "usable/settled/done 1 or 0; drift z of Fn and Ft over the window and the stationarity verdict (1: both "
      "abs z <= 2), force correlation length, cuttings removed and tiles recycled (steady-state domain)");
  std::vector<std::string> pvar, prm, pnote;
  for (const Point& p : pts) {
    const auto& s = p.sum;
    const bool ok = p.done && !p.failed;
    auto m = [&](const dem::MeanEstimate& e) { return ok ? e.mean : kNaN; };
    auto se = [&](const dem::MeanEstimate& e) { return ok ? e.se : kNaN; };
    pw.append({static_cast<double>(p.group), p.rpm, static_cast<double>(p.replicate), p.params.speed.value(), p.force_N_m, m(s.depth_m), se(s.depth_m),
               m(s.ft_N_m), se(s.ft_N_m), m(s.fn_N_m), se(s.fn_N_m), m(s.aggressiveness), se(s.aggressiveness),
               m(s.specific_energy_Pa), se(s.specific_energy_Pa), m(s.drilling_strength_Pa),
               se(s.drilling_strength_Pa), static_cast<double>(s.window.end - s.window.begin),
               s.window.usable ? 1.0 : 0.0, s.window.settled ? 1.0 : 0.0, static_cast<double>(s.broken_tension),
               static_cast<double>(s.broken_shear), static_cast<double>(s.chips.chips), ok ? 1.0 : 0.0, p.wall_s,
               ok ? s.stationarity.fn.z : kNaN, ok ? s.stationarity.ft.z : kNaN,
               ok && s.stationarity.evaluated ? (s.stationarity.stationary ? 1.0 : 0.0) : kNaN,
               ok ? s.stationarity.correlation_length_m : kNaN, static_cast<double>(s.domain.removed_particles),
               static_cast<double>(s.domain.recycled_tiles)});
    pvar.push_back(p.variant);
    prm.push_back(p.rate_model);
    std::string note = p.note;
    for (const auto& w : s.warnings) note += (note.empty() ? "" : "; ") + w;
    if (!note.empty()) out.warning("dem_cut_series", "point " + std::to_string(pnote.size()) + ": " + note);
    pnote.push_back(note);
  }
  pw.flush();
  out.write_strings(kSeriesGroup + "/point_variant", pvar, "cutter variant per row of points");
  out.write_strings(kSeriesGroup + "/point_rate_model", prm, "rate model per row of points");
  out.write_strings(kSeriesGroup + "/point_notes", pnote, "warnings and refusals per row of points");
}

/// Per point: its force series and (when on) its cutter-frame fields.
void write_series_point_data(Output& out, const std::vector<Point>& pts) {
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const Point& p = pts[k];
    if (p.failed) continue;
    char name[48];
    std::snprintf(name, sizeof name, "/point_%02zu", k);
    const std::string pg = kSeriesGroup + name;
    const auto& ser = p.series;
    SeriesWriter sw = out.series(pg + "/series", {"time_s", "travel_m", "depth_m", "ft_N_m", "fn_N_m", "target_N_m"},
                                 {"s", "m", "m", "N/m", "N/m", "N/m"}, "force series of the cut (interval means)");
    for (std::size_t i = 0; i < ser.size(); ++i)
      sw.append({ser.time_s[i], ser.travel_m[i], ser.depth_m[i], ser.ft_N_m[i], ser.fn_N_m[i], ser.target_N_m[i]});
    sw.flush();
    out.write_scalar(pg + "/window_start_m", p.sum.window.start_travel_m, "m", "steady window start (travel)");
    out.write_scalar(pg + "/window_end_m", p.sum.window.end_travel_m, "m", "steady window end (travel)");
    if (p.params.fields.enabled) dem_cut_write_fields(out, pg + "/fields", p.params.fields, p.fields, p.profile);
  }
}

/// A (group, rpm) cell: Fn, Ft, aggressiveness and depth averaged over its finished replicates
/// (dem::replicate_mean).
struct Cell {
  std::size_t group = 0;
  double rpm = 0;
  std::size_t n = 0;
  dem::ReplicateMean q[4];  ///< fn_N_m, ft_N_m, aggressiveness, depth_m
};

std::vector<Cell> series_cells(const Plan& plan) {
  const dem::MeanEstimate dem::CuttingSummary::*qm[4] = {&dem::CuttingSummary::fn_N_m, &dem::CuttingSummary::ft_N_m,
                                                          &dem::CuttingSummary::aggressiveness,
                                                          &dem::CuttingSummary::depth_m};
  std::vector<Cell> cells(plan.ncell);
  for (std::size_t gi = 0; gi < plan.groups.size(); ++gi)
    for (std::size_t k : plan.groups[gi].points) {
      cells[plan.pts[k].cell].group = gi;
      cells[plan.pts[k].cell].rpm = plan.pts[k].rpm;
    }
  for (std::size_t ci = 0; ci < cells.size(); ++ci) {
    std::vector<const Point*> in;
    for (const Point& p : plan.pts)
      if (p.cell == ci && p.done && !p.failed) in.push_back(&p);
    cells[ci].n = in.size();
    for (int q = 0; q < 4; ++q) {
      std::vector<double> x, se;
      for (const Point* p : in) x.push_back((p->sum.*qm[q]).mean), se.push_back((p->sum.*qm[q]).se);
      cells[ci].q[q] = dem::replicate_mean(x, se);
    }
  }
  return cells;
}

void write_series_means(Output& out, const std::vector<Cell>& cells) {
  SeriesWriter mw = out.series(
      kSeriesGroup + "/means",
      {"group", "rpm", "n", "fn_N_m", "fn_se_N_m", "ft_N_m", "ft_se_N_m", "aggressiveness", "aggressiveness_se",
       "depth_m", "depth_se_m", "fn_spread_se_N_m", "ft_spread_se_N_m"},
      {"-", "rev/min", "-", "N/m", "N/m", "N/m", "N/m", "-", "-", "m", "m", "N/m", "N/m"},
      "per (group, rpm): mean over the replicates; se = max(replicate spread s/sqrt(n), sqrt(sum se_i^2)/n); "
      "spread_se NaN with one replicate");
  for (const Cell& cl : cells)
    mw.append({static_cast<double>(cl.group), cl.rpm, static_cast<double>(cl.n), cl.q[0].mean, cl.q[0].se, cl.q[1].mean,
               cl.q[1].se, cl.q[2].mean, cl.q[2].se, cl.q[3].mean, cl.q[3].se, cl.q[0].spread_se, cl.q[1].spread_se});
  mw.flush();
}

/// Trends per group through the cell means against rpm (dem::fit_trend).
void write_series_trends(Output& out, const std::vector<Group>& groups, const std::vector<Cell>& cells, double zmin) {
  struct Q {
    const char* key;
    int q;
    const char* unit;
  };
  const Q qs[] = {{"fn_N_m", 0, "N/m"}, {"ft_N_m", 1, "N/m"}, {"aggressiveness", 2, "-"}, {"depth_m", 3, "m"}};
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const Group& g = groups[gi];
    char name[48];
    std::snprintf(name, sizeof name, "/trends/group_%02zu", gi);
    const std::string tg = kSeriesGroup + name;
    out.attr(tg, "rate_model", g.rate_model);
    out.attr(tg, "variant", g.variant);
    out.attr(tg, "target_force_N_m", g.force_N_m);
    const std::string sk = "dem_cut_series.groups." + std::to_string(gi) + ".";
    out.summary(sk + "rate_model", g.rate_model);
    out.summary(sk + "variant", g.variant);
    out.summary(sk + "target_force_N_m", g.force_N_m);
    for (const Q& q : qs) {
      std::vector<double> x, y, s;
      for (const Cell& cl : cells) {
        if (cl.group != gi || cl.n == 0) continue;
        x.push_back(cl.rpm);
        y.push_back(cl.q[q.q].mean);
        s.push_back(cl.q[q.q].se);
      }
      const dem::Trend tr = dem::fit_trend(x, y, s, zmin);
      const std::string qk = tg + "/" + q.key;
      out.write_scalar(qk + "/slope_per_rpm", tr.slope, std::string(q.unit) + " per rev/min", "weighted LS slope");
      out.write_scalar(qk + "/slope_se_per_rpm", tr.slope_se, std::string(q.unit) + " per rev/min",
                       "its standard error (scaled by sqrt(chi2/dof) when > 1)");
      out.write_scalar(qk + "/z", tr.z, "-", "slope / standard error");
      out.write_scalar(qk + "/chi2_dof", tr.chi2_dof, "-", "reduced chi-square of the line (NaN: 2 points)");
      out.write_scalar(qk + "/rel_change", tr.rel_change, "-", "(value at the highest rpm - at the lowest) / at the lowest");
      out.write_scalar(qk + "/rel_change_se", tr.rel_change_se, "-", "its standard error");
      out.write_string(qk + "/verdict", tr.verdict, "rises / falls (|z| > trend_sigma) or no trend");
      const std::string sq = sk + q.key + ".";
      out.summary(sq + "slope_per_rpm", tr.slope);
      out.summary(sq + "slope_se_per_rpm", tr.slope_se);
      out.summary(sq + "z", tr.z);
      out.summary(sq + "rel_change", tr.rel_change);
      out.summary(sq + "rel_change_se", tr.rel_change_se);
      out.summary(sq + "verdict", tr.verdict);
    }
  }
}

void summarize_series(const Case& c, Output& out, const Plan& plan, const ObtainedSpecimen& spec, const SeriesCost& cost) {
  const std::string& G = kSeriesGroup;
  const std::string S = "dem_cut_series.";
  const std::string& figure = c.table("cut_series").str("figure");
  std::size_t ndone = 0, nfailed = 0;
  for (const Point& p : plan.pts) ndone += p.done && !p.failed, nfailed += p.failed;
  out.attr(G, "figure", figure);
  out.write_scalar(G + "/cost/wall_time_s", cost.wall_s, "s", "wall time of the cuts");
  out.write_int(G + "/cost/workers", cost.workers, "concurrent cuts");
  out.write_int(G + "/specimen/particles", static_cast<long>(spec.specimen.size()), "particles");
  out.write_int(G + "/interrupted", cost.interrupted ? 1 : 0, "1: stopped by the user");
  out.summary(S + "figure", figure);
  out.summary(S + "points", plan.pts.size());
  out.summary(S + "replicates", plan.nrep);
  out.summary(S + "points_done", ndone);
  out.summary(S + "points_failed", nfailed);
  out.summary(S + "groups_count", plan.groups.size());
  out.summary(S + "particles", spec.specimen.size());
  out.summary(S + "workers", cost.workers);
  out.summary(S + "wall_time_s", cost.wall_s);
  out.summary_bool(S + "interrupted", cost.interrupted);
  if (!cost.first_error.empty()) out.summary(S + "first_error", cost.first_error);
}

void run_series(const Case& c, Output& out, RunContext& ctx) {
  const CutSetup cs = dem_cut_setup(c);
  Plan plan = plan_series(c, cs);
  const std::vector<ObtainedSpecimen> specs = series_specimens(c, cs, plan.nrep, ctx);
  const SeriesCost cost = run_series_points(cs, plan.pts, specs, ctx);
  write_series_points(out, plan.pts);
  write_series_point_data(out, plan.pts);
  const std::vector<Cell> cells = series_cells(plan);
  write_series_means(out, cells);
  write_series_trends(out, plan.groups, cells, c.table("cut_series").real("trend_sigma"));
  summarize_series(c, out, plan, specs.front(), cost);
}

}  // namespace

void register_dem_cut_series() {
  SchemaRegistry& r = registry();
  register_series_table(r);
  std::vector<std::string> tables = kDemTables;
  tables.push_back("cut");
  tables.push_back("cut_series");
  r.add_scene({"dem_cut_series",
               "Set of dem_cut runs over rpm (x force level x cutter variant x rate model) on one specimen, run "
               "concurrently, with per-group trend fits (seed 4 figure set).",
               tables});
  add_scene({"dem_cut_series",
             [](const Case& c) { (void)plan_series(c, dem_cut_setup(c)); },
             [](const Case& c, Output& out, RunContext& ctx) { run_series(c, out, ctx); }});
}

}  // namespace drillsim::app
