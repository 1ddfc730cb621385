// Scene force_map: a sweep of single-cutter points over cutting speed × depth of cut (× wear)
// by a pluggable point runner, in parallel on threads and across MPI ranks, restartable, into a
// force-map file (docs/COUPLING.md).
//
// Flow: rank 0 reads the per-point results files of earlier (killed or partial) runs, decides
// which points are left and broadcasts them; every rank runs every size-th of them on its
// threads, appending each finished point to its own results file (fsync'd: a killed sweep loses
// at most the points that were running); rank 0 gathers the new points, merges and writes the
// map once every point is there. A results file from a different sweep (its fingerprint: the
// runner's tables and the sweep axes, exactly) is refused unless restart = "fresh".
#include "coupling_case.hpp"
#include "coupling_mpi.hpp"
#include "dem_case.hpp"

#include "drillsim/app/run.hpp"
#include "drillsim/coupling/synthetic.hpp"
#include "drillsim/util/text.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace drillsim::app {

namespace fs = std::filesystem;
namespace cp = drillsim::coupling;

// ---------------------------------------------------------------------------------------------
// Point runners by name

namespace {
std::vector<PointRunnerFactory>& runners() {
  static std::vector<PointRunnerFactory> r;
  return r;
}
const PointRunnerFactory* find_runner(const std::string& name) {
  for (const auto& f : runners())
    if (f.name == name) return &f;
  return nullptr;
}



void register_analytic_table(SchemaRegistry& r) {
  r.add_table({"force_map.analytic",
               "Analytic point runner: the synthetic single-cutter rate law of coupling/synthetic.hpp "
               "(Ft = eps phi(d; n) + mu sigma l, Fn = zeta(v) eps phi(d; n_n) + sigma l).",
               false, 0, 1,
               {choice("form", "linear", {"linear", "saturating"},
                       "zeta(v): linear zeta0[1 + beta(v/v_ref - 1)] or saturating zeta0[1 + beta (v_c/v_ref)(1 - exp(-(v - v_ref)/v_c))]"),
                real("specific_energy_Pa", "Pa", 100e6, 0, 1e10, "intrinsic specific energy eps", true),
                real("ds_ratio", "-", 0.8, 0, 10, "zeta0 = drilling strength / specific energy at v_ref", true),
                real("rate_sensitivity", "-", 0.5, 0, 10, "beta (linear form: < 1)"),
                real("reference_speed_m_s", "m/s", 0.3393, 0, 100, "v_ref (60 rpm at half an 8.5-in bit radius: 0.3393)", true),
                real("saturation_speed_m_s", "m/s", 0.5, 0, 100, "v_c of the saturating form", true),
                real("doc_exponent", "-", 1.0, 0, 2, "n of Ft in phi(d) = d_ref (d/d_ref)^n (1 = proportional)", true),
                real("normal_doc_exponent", "-", -1.0, -1, 2, "n of Fn (-1: as doc_exponent; 0 not allowed)"),
                real("reference_doc_m", "m", 1e-3, 0, 1, "d_ref", true),
                real("contact_strength_Pa", "Pa", 60e6, 0, 1e10, "wear-flat contact stress sigma"),
                real("friction", "-", 0.6, 0, 5, "wear-flat friction mu"),
                real("noise_rel", "-", 0.0, 0, 1, "seeded relative pseudo-noise, reported as the standard error (tests)"),
                real("point_cost_s", "s", 0.0, 0, 3600, "sleep per point, to exercise long sweeps (tests)")}});
}

void register_analytic_runner() {
  add_point_runner({"analytic", "synthetic rate law (exact, optional seeded noise)", {"force_map.analytic"},
                    [](const Case& c, std::string* doc) -> cp::PointRunner {
                      try {
                        const cp::SyntheticRateLaw law(analytic_runner_params(c));
                        if (doc) *doc = law.describe();
                        return law.runner();
                      } catch (const std::invalid_argument& e) {
                        throw InputError(c.file() + ": [force_map.analytic]: " + e.what());
                      }
                    }});
}

// ---------------------------------------------------------------------------------------------
// Per-point results file: "# drillsim force_map points v1 fingerprint F" then one line per
// point, numbers as hex floats (exact round trip), each line closed by a checksum so that a
// line torn by a kill is recognised and ignored.

constexpr const char* kHeader = "# drillsim force_map points v1 fingerprint ";

std::string point_line(const cp::SweepPoint& p, const cp::PointResult& r) {
  std::string s = "P ";
  s += std::to_string(p.index);
  for (double x : {p.speed_m_s, p.doc_m, p.wear_m, r.ft_N_m, r.fn_N_m, r.ft_se_N_m, r.fn_se_N_m, r.wall_s, r.work, r.ft_fn_corr}) {
    s += ' ';
    s += util::hex_float(x);
  }
  const std::string sum = cp::hex64(cp::fnv1a64(s));
  s += ' ';
  s += sum;
  s += '\n';
  return s;
}

class ResultsFile {
 public:
  ResultsFile(const std::string& path, const std::string& fingerprint) : path_(path) {
    const bool fresh = !fs::exists(path);
    fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
    if (fd_ < 0) throw RunError("force_map: cannot open the results file " + path);
    if (fresh) put(kHeader + fingerprint + "\n");
  }
  ~ResultsFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;
  void put(const std::string& line) {
    const char* p = line.data();
    std::size_t left = line.size();
    while (left > 0) {
      const ssize_t n = ::write(fd_, p, left);
      if (n < 0) throw RunError("force_map: cannot write the results file " + path_);
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    ::fsync(fd_);  // a point is expensive: keep it even if the machine goes down
  }

 private:
  std::string path_;
  int fd_ = -1;
};

struct Loaded {
  std::map<std::size_t, cp::PointResult> results;
  std::size_t torn = 0;
};

/// Read every rank*.txt in dir; points must match the sweep (index and coordinates).
Loaded read_results(const std::string& dir, const std::string& fingerprint, const std::vector<cp::SweepPoint>& pts,
                    const std::string& case_file) {
  Loaded L;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return L;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("rank", 0) != 0 || e.path().extension() != ".txt") continue;
    std::ifstream in(e.path());
    std::string line;
    if (!std::getline(in, line)) continue;  // empty (killed before the header): ignore
    if (line.rfind(kHeader, 0) != 0)
      throw InputError(e.path().string() + ": not a force_map results file (" + case_file + ")");
    const std::string fp = line.substr(std::string(kHeader).size());
    if (fp != fingerprint)
      throw InputError(e.path().string() + ": holds the points of a different sweep (fingerprint " + fp +
                       ", the case " + case_file + " gives " + fingerprint +
                       "): set force_map.restart = \"fresh\" to discard them, or write the map elsewhere (force_map.map_file)");
    while (std::getline(in, line)) {
      const std::size_t cut = line.rfind(' ');
      if (line.rfind("P ", 0) != 0 || cut == std::string::npos ||
          cp::hex64(cp::fnv1a64(line.substr(0, cut))) != line.substr(cut + 1)) {
        ++L.torn;
        continue;
      }
      std::istringstream ss(line.substr(2, cut - 2));
      std::size_t idx = 0;
      ss >> idx;
      std::vector<double> x;
      std::string tok;
      while (ss >> tok) x.push_back(std::strtod(tok.c_str(), nullptr));
      // 9 numbers: a line written before the error correlation was recorded (taken as 0).
      if ((x.size() != 9 && x.size() != 10) || idx >= pts.size() || x[0] != pts[idx].speed_m_s || x[1] != pts[idx].doc_m ||
          x[2] != pts[idx].wear_m) {
        ++L.torn;
        continue;
      }
      cp::PointResult r;
      r.ft_N_m = x[3];
      r.fn_N_m = x[4];
      r.ft_se_N_m = x[5];
      r.fn_se_N_m = x[6];
      r.wall_s = x[7];
      r.work = x[8];
      r.ft_fn_corr = x.size() > 9 ? x[9] : 0.0;
      L.results[idx] = r;
    }
  }
  return L;
}

// ---------------------------------------------------------------------------------------------

cp::SweepAxes sweep_axes(const Case& c) {
  const CaseTable& t = c.table("force_map");
  cp::SweepAxes a;
  a.speed_m_s = t.list("speed_m_s");
  a.doc_m = t.list("doc_m");
  a.wear_m = t.list("wear_m");
  a.rate_model = t.str("rate_model");
  a.seed = static_cast<std::uint64_t>(t.integer("seed"));
  return a;
}

/// Exact text of everything that decides the points' numbers.
std::string fingerprint(const Case& c, const PointRunnerFactory& f) {
  std::string s = "runner=" + f.name + "\n";
  const CaseTable& t = c.table("force_map");
  for (const char* k : {"speed_m_s", "doc_m", "wear_m", "rate_model", "seed"})
    s += std::string(k) + "=" + format_value(t.values_.at(k)) + "\n";
  for (const std::string& tab : f.tables) {
    // [rock] with the rock file it names read in (its values, not its name, key the points).
    const CaseTable t_tab = tab == "rock" ? rock_table(c) : c.table(tab);
    for (const auto& [k, v] : t_tab.values_) {
      if (tab == "rock" && k == "file") continue;
      std::string val = format_value(v);
      if (const double* d = std::get_if<double>(&v)) val = util::hex_float(*d);  // exact
      s += tab + "." + k + "=" + val + "\n";
    }
  }
  return cp::hex64(cp::fnv1a64(s));
}

/// The force-map file the sweep writes (docs/FILE_SAFETY.md): map_file "" = OUT/force_map.h5,
/// a relative path inside OUT, an absolute path as given (the user named it).
std::string map_output_path(const Case& c) {
  const std::string mf = c.table("force_map").str("map_file");
  return c.output_path(mf.empty() ? std::string("force_map.h5") : mf);
}

/// What would make writing the map or its points fail or destroy something, before any work:
/// a directory (or a path under a file) where the map goes, a map that is an input of the
/// run, a points directory that is a file or holds another sweep's points.
void check_map_output(const Case& c, const PointRunnerFactory& f) {
  const CaseTable& t = c.table("force_map");
  const std::string map = map_output_path(c), pts_dir = map + ".points";
  std::error_code ec;
  if (fs::is_directory(map, ec))
    t.fail("map_file", "a file path, not a directory", "the map would be written to " + map);
  if (const std::string file = first_non_directory(fs::absolute(map).parent_path().string()); !file.empty())
    t.fail("map_file", "a path that lies under no file", file + " is a file");
  if (fs::exists(pts_dir, ec) && !fs::is_directory(pts_dir, ec))
    t.fail("map_file", "a path whose .points is not a file", pts_dir + " is a file");
  c.check_not_input(map, "force_map.map_file");
  if (t.str("restart") != "fresh")
    (void)read_results(pts_dir, fingerprint(c, f), cp::sweep_points(sweep_axes(c)), c.file());
}

void validate_force_map(const Case& c) {
  const CaseTable& t = c.table("force_map");
  const PointRunnerFactory* f = find_runner(t.str("runner"));
  if (!f) t.fail("runner", "a point runner of this build");
  try {
    (void)cp::sweep_points(sweep_axes(c));
  } catch (const std::invalid_argument& e) {
    throw InputError(c.file() + ": [force_map]: " + e.what());
  }
  (void)f->make(c, nullptr);
  check_map_output(c, *f);
}

void write_slices(Output& out, const std::string& g, const cp::SweepAxes& a, const std::vector<double>& v,
                  const std::string& name, const std::string& doc) {
  const std::size_t nv = a.speed_m_s.size(), nd = a.doc_m.size(), nw = a.wear_m.size();
  for (std::size_t k = 0; k < nw; ++k) {
    Eigen::MatrixXd M(nv, nd);
    for (std::size_t i = 0; i < nv; ++i)
      for (std::size_t j = 0; j < nd; ++j) M(i, j) = v[(i * nd + j) * nw + k];
    out.write(g + "/wear_" + std::to_string(k) + "/" + name, M, "N/m", doc + " (speed x doc); NaN = not run");
  }
}

/// Rank 0's decisions, broadcast to every rank: the map path, the points left (their indices)
/// and the results of earlier runs (rank 0 only). A problem there stops every rank.
struct SweepPlan {
  std::string map_path;
  Loaded loaded;
  std::vector<double> todo_idx;
};

SweepPlan plan_sweep(const Case& c, const PointRunnerFactory& f, const std::vector<cp::SweepPoint>& pts,
                     const std::string& fp, const mpi::World& w) {
  const CaseTable& t = c.table("force_map");
  SweepPlan plan;
  std::string status;
  if (w.rank == 0) {
    try {
      plan.map_path = map_output_path(c);
      check_map_output(c, f);  // again: the directory may have changed since the validation
      const std::string dir = plan.map_path + ".points";
      if (t.str("restart") == "fresh") fs::remove_all(dir);
      fs::create_directories(dir);
      plan.loaded = read_results(dir, fp, pts, c.file());
      const std::size_t cap = t.integer("max_new_points") > 0 ? static_cast<std::size_t>(t.integer("max_new_points")) : pts.size();
      for (const auto& p : pts)
        if (!plan.loaded.results.count(p.index) && plan.todo_idx.size() < cap) plan.todo_idx.push_back(static_cast<double>(p.index));
    } catch (const InputError& e) {
      status = std::string("I") + e.what();
    } catch (const std::exception& e) {
      status = std::string("R") + e.what();
    }
  }
  mpi::bcast(status);
  if (!status.empty()) {
    if (status[0] == 'I') throw InputError(status.substr(1));
    throw RunError(status.substr(1));
  }
  mpi::bcast(plan.map_path);
  mpi::bcast(plan.todo_idx);
  return plan;
}

/// This rank's share of the points left (every size-th) and what became of them.
struct RankShare {
  std::vector<cp::SweepPoint> mine;
  std::vector<std::optional<cp::PointResult>> res;  ///< per point of mine; empty: not finished
  std::string failure;
};

/// Runs this rank's share on its threads, each finished point appended to the rank's results
/// file. Every failure is caught so that all ranks reach the gather. Progress: rank 0 reports the
/// whole sweep, counting the points every rank has written to its results file (read only when
/// a line is due); the other ranks log their own share.
RankShare run_share(const Case& c, const SweepPlan& plan, const cp::PointRunner& runner,
                    const std::vector<cp::SweepPoint>& pts, const std::string& fp, const mpi::World& w, RunContext& ctx) {
  RankShare s;
  for (std::size_t k = static_cast<std::size_t>(w.rank); k < plan.todo_idx.size(); k += static_cast<std::size_t>(w.size))
    s.mine.push_back(pts[static_cast<std::size_t>(plan.todo_idx[k])]);
  ctx.begin(w.size > 1 && w.rank == 0 ? "force_map sweep, " + std::to_string(w.size) + " ranks" : "force_map sweep",
            static_cast<double>(w.rank == 0 ? plan.todo_idx.size() : s.mine.size()), "points");
  try {
    ResultsFile file(plan.map_path + ".points/rank" + std::to_string(w.rank) + ".txt", fp);
    cp::SweepRunOptions o;
    o.threads = ctx.threads();
    std::size_t shown = 0;
    o.on_done = [&](const cp::SweepPoint& p, const cp::PointResult& r) {
      file.put(point_line(p, r));
      ++shown;
      if (w.rank != 0 || w.size == 1) {
        ctx.update(static_cast<double>(shown));
        return;
      }
      ctx.update([&] {
        try {
          const Loaded now = read_results(plan.map_path + ".points", fp, pts, c.file());
          return static_cast<double>(now.results.size() - std::min(now.results.size(), plan.loaded.results.size()));
        } catch (const std::exception&) {
          return static_cast<double>(shown);  // a file being written: this rank's count
        }
      });
    };
    o.keep_going = [](std::size_t) { return !interrupt_requested(); };
    (void)cp::run_points(s.mine, runner, o, s.res);  // fills res as points finish, also on failure
  } catch (const std::exception& e) {
    s.failure = e.what();
  }
  s.res.resize(s.mine.size());
  ctx.end();
  return s;
}

/// Rank 0's merge of every rank's share with the earlier results. The gathered vectors are
/// [failed, (index, ft, fn, ft_se, fn_se, wall, work, corr)*].
struct Merged {
  std::map<std::size_t, cp::PointResult> results;
  std::size_t ran_now = 0;
  std::size_t failed_ranks = 0;
};

std::vector<double> pack_share(const RankShare& s) {
  std::vector<double> send{s.failure.empty() ? 0.0 : 1.0};
  for (std::size_t k = 0; k < s.mine.size(); ++k)
    if (s.res[k]) {
      const cp::PointResult& r = *s.res[k];
      send.insert(send.end(), {static_cast<double>(s.mine[k].index), r.ft_N_m, r.fn_N_m, r.ft_se_N_m, r.fn_se_N_m, r.wall_s,
                               r.work, r.ft_fn_corr});
    }
  return send;
}

Merged merge_shares(const std::vector<std::vector<double>>& all, const Loaded& loaded) {
  Merged m;
  m.results = loaded.results;
  for (const auto& v : all) {
    if (!v.empty() && v[0] != 0.0) ++m.failed_ranks;
    for (std::size_t k = 1; k + 8 <= v.size(); k += 8) {
      cp::PointResult p;
      p.ft_N_m = v[k + 1];
      p.fn_N_m = v[k + 2];
      p.ft_se_N_m = v[k + 3];
      p.fn_se_N_m = v[k + 4];
      p.wall_s = v[k + 5];
      p.work = v[k + 6];
      p.ft_fn_corr = v[k + 7];
      m.results[static_cast<std::size_t>(v[k])] = p;
      ++m.ran_now;
    }
  }
  return m;
}

/// The sweep's node values so far (NaN: not run) into the output, with the cost summary.
void write_sweep_results(Output& out, const cp::SweepAxes& axes, std::size_t n, const Merged& m, const SweepPlan& plan) {
  const std::string g = "/force_map";
  std::vector<double> ft(n, NAN), fn(n, NAN), fts(n, NAN), fns(n, NAN), wall(n, NAN);
  double cost = 0, se_rel = 0;
  for (const auto& [i, r] : m.results) {
    ft[i] = r.ft_N_m;
    fn[i] = r.fn_N_m;
    fts[i] = r.ft_se_N_m;
    fns[i] = r.fn_se_N_m;
    wall[i] = r.wall_s;
    cost += r.wall_s;
    if (std::abs(r.ft_N_m) > 0) se_rel = std::max(se_rel, r.ft_se_N_m / std::abs(r.ft_N_m));
    if (std::abs(r.fn_N_m) > 0) se_rel = std::max(se_rel, r.fn_se_N_m / std::abs(r.fn_N_m));
  }
  out.write(g + "/speed_m_s", axes.speed_m_s, "m/s", "cutting speeds of the sweep");
  out.write(g + "/doc_m", axes.doc_m, "m", "depths of cut of the sweep");
  out.write(g + "/wear_m", axes.wear_m, "m", "wear-flat lengths of the sweep (slices wear_0, wear_1, ...)");
  write_slices(out, g, axes, ft, "ft_N_m", "tangential force per unit length");
  write_slices(out, g, axes, fn, "fn_N_m", "normal force per unit length");
  write_slices(out, g, axes, fts, "ft_se_N_m", "standard error of ft");
  write_slices(out, g, axes, fns, "fn_se_N_m", "standard error of fn");
  out.write(g + "/point_wall_s", wall, "s", "wall time per point (index order); NaN = not run");
  out.summary("force_map.points", n);
  out.summary("force_map.points_done", m.results.size());
  out.summary("force_map.points_from_file", plan.loaded.results.size());
  out.summary("force_map.points_run_now", m.ran_now);
  out.summary("force_map.torn_lines_ignored", plan.loaded.torn);
  out.summary("force_map.cost_s", cost);
  out.summary("force_map.seconds_per_point", m.results.empty() ? 0.0 : cost / static_cast<double>(m.results.size()));
  out.summary("force_map.max_relative_se", se_rel);
  out.summary("force_map.map_file", plan.map_path);
}

/// The complete map with its provenance into the map file.
void write_complete_map(const Case& c, Output& out, const PointRunnerFactory& f, const std::string& runner_doc,
                        const cp::SweepAxes& axes, const Merged& m, const std::string& map_path) {
  const CaseTable& t = c.table("force_map");
  cp::Provenance prov;
  prov.case_file = c.file();
  prov.case_hash = cp::hex64(cp::fnv1a64(c.text() + "\n--set\n" + c.overrides_text()));
  prov.code_version = version_string();
  prov.runner = f.name;
  prov.runner_doc = runner_doc;
  prov.back_rake_deg = t.real("back_rake_deg") >= 0 ? t.real("back_rake_deg") : NAN;
  prov.chamfer_m = t.real("chamfer_m") >= 0 ? t.real("chamfer_m") : NAN;
  cp::ForceMapData data = cp::assemble_map(axes, m.results, prov);
  // How the errors were estimated (docs/COUPLING.md, "Errors through the chain").
  data.provenance.error_model = !data.has_errors() ? "none" : f.name == "analytic" ? "pseudo_noise" : "window_se";
  if (f.name == "analytic") data.ft_fn_corr.clear();  // independent pseudo-noise
  out.attr("/force_map", "error_model", data.provenance.error_model);
  out.summary("force_map.error_model", data.provenance.error_model);
  write_map_file(map_path, data);
  out.summary_bool("force_map.complete", true);
}

void run_force_map(const Case& c, Output& out, RunContext& ctx) {
  const mpi::World w = mpi::world();
  const PointRunnerFactory& f = *find_runner(c.table("force_map").str("runner"));
  std::string runner_doc;
  const cp::PointRunner runner = f.make(c, &runner_doc);
  const cp::SweepAxes axes = sweep_axes(c);
  const std::vector<cp::SweepPoint> pts = cp::sweep_points(axes);
  const std::string fp = fingerprint(c, f);
  const SweepPlan plan = plan_sweep(c, f, pts, fp, w);
  const RankShare share = run_share(c, plan, runner, pts, fp, w, ctx);
  const auto all = mpi::gather(pack_share(share));
  const std::string g = "/force_map";
  out.attr(g, "runner", f.name);
  out.attr(g, "runner_doc", runner_doc);
  out.attr(g, "fingerprint", fp);
  out.attr_int(g, "rank", w.rank);
  out.attr_int(g, "ranks", w.size);
  out.summary("force_map.runner", f.name);
  out.summary("force_map.ranks", w.size);
  out.summary("force_map.threads", ctx.threads());
  out.summary("force_map.points_this_rank", share.mine.size());
  if (w.rank != 0) {
    if (!share.failure.empty()) throw RunError("force_map (rank " + std::to_string(w.rank) + "): " + share.failure);
    return;  // rank 0 merges and writes the map
  }
  const Merged m = merge_shares(all, plan.loaded);
  write_sweep_results(out, axes, pts.size(), m, plan);
  if (m.failed_ranks > 0 || !share.failure.empty())
    throw RunError("force_map: a point runner failed" + (share.failure.empty() ? std::string() : ": " + share.failure) +
                   (m.failed_ranks == 0 ? std::string() : " (ranks with failures: " + std::to_string(m.failed_ranks) + ")") +
                   "; the finished points are kept in " + plan.map_path + ".points for a restart");
  if (m.results.size() < pts.size()) {
    out.summary_bool("force_map.complete", false);
    // Not finished (max_new_points or Ctrl-C): the run counts as interrupted; run it again.
    request_interrupt();
    return;
  }
  write_complete_map(c, out, f, runner_doc, axes, m, plan.map_path);
}

}  // namespace

// The analytic runner: coupling's synthetic rate law from [force_map.analytic].
cp::SyntheticRateParams analytic_runner_params(const Case& c) {
  const CaseTable& t = c.table("force_map.analytic");
  cp::SyntheticRateParams p;
  p.form = t.str("form") == "saturating" ? cp::RateForm::Saturating : cp::RateForm::Linear;
  p.specific_energy_Pa = t.real("specific_energy_Pa");
  p.ds_ratio = t.real("ds_ratio");
  p.rate_sensitivity = t.real("rate_sensitivity");
  p.reference_speed_m_s = t.real("reference_speed_m_s");
  p.saturation_speed_m_s = t.real("saturation_speed_m_s");
  p.doc_exponent = t.real("doc_exponent");
  p.normal_doc_exponent = t.real("normal_doc_exponent");
  p.reference_doc_m = t.real("reference_doc_m");
  p.contact_strength_Pa = t.real("contact_strength_Pa");
  p.friction = t.real("friction");
  p.noise_rel = t.real("noise_rel");
  p.point_cost_s = t.real("point_cost_s");
  return p;
}

void add_point_runner(PointRunnerFactory f) {
  for (auto& r : runners())
    if (r.name == f.name) {
      r = std::move(f);
      return;
    }
  runners().push_back(std::move(f));
}

void register_force_map(SchemaRegistry& r) {
  register_analytic_runner();
  std::vector<std::string> names, tables{"force_map"};
  for (const auto& f : runners()) {
    names.push_back(f.name);
    tables.insert(tables.end(), f.tables.begin(), f.tables.end());
  }
  r.add_table({"force_map", "Force-map sweep over cutting speed x depth of cut (x wear) of single-cutter points.", false, 0, 1,
               {choice("runner", "analytic", names, "point runner: what computes one (speed, depth, wear) point"),
                real_list("speed_m_s", "m/s", {0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0}, 0, 100, 2, 1000,
                          "cutting speeds (strictly increasing)"),
                real_list("doc_m", "m", {0.25e-3, 0.5e-3, 1e-3, 2e-3, 4e-3, 8e-3}, 0, 1, 2, 1000,
                          "depths of cut (strictly increasing, >= 0)"),
                real_list("wear_m", "m", {0.0}, 0, 0.05, 1, 100,
                          "wear-flat lengths; one value: a map without wear axis made at that wear"),
                text("rate_model", "none", "rock rate model the map is made with (recorded; DEM: none, C, D)"),
                integer("seed", 1, 0, 2147483647, "sweep seed (each point's seed is a hash of it and its index)"),
                text("map_file", "",
                     "force-map file to write (\"\": OUT/force_map.h5); a relative path lies inside the output "
                     "directory OUT, an absolute one is used as given; never one of the run's inputs"),
                choice("restart", "resume", {"resume", "fresh"},
                       "resume: skip the points in MAP.points/ from earlier runs of this sweep; fresh: discard them"),
                integer("max_new_points", 0, 0, 100000000,
                        "run at most this many new points now (0 = all); an unfinished sweep ends as interrupted"),
                real("back_rake_deg", "deg", 20.0, -1, 89.9, "cutter back rake the map is made for (-1: not stated)"),
                real("chamfer_m", "m", 0.406e-3, -1, 0.01, "cutter chamfer the map is made for (-1: not stated)")}});
  register_analytic_table(r);
  r.add_scene({"force_map",
               "Single-cutter force map: points run in parallel (threads, MPI ranks), restartable, written as an HDF5 map.",
               tables});
  add_scene({"force_map", validate_force_map, run_force_map});
}

}  // namespace drillsim::app
