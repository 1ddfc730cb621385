// The drillsim command line. Flow of `run`: parse arguments → register the scenes → load and
// validate the case (schema + each scene's validate) → lock the output directory → only then
// open the output → write the provenance → run the scenes → close as complete / interrupted /
// failed.
#include "drillsim/app/cli.hpp"

#include "drillsim/app/case.hpp"
#include "drillsim/app/output.hpp"
#include "drillsim/app/report.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/app/schema.hpp"
#include "drillsim/drillstring/ode.hpp"
#include "drillsim/util/text.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cerrno>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>

namespace drillsim::app {

namespace {

struct Options {
  std::string command;
  std::string case_path;
  std::string out_dir;
  std::vector<std::string> sets;
  bool quiet = false;
  int threads = 0;  ///< --threads; 0 = hardware threads
  double progress_s = RunContext::kDefaultProgressInterval_s;  ///< --progress
  std::string format = "png";  ///< plot --format
  ResourceLimits limits;  ///< --max-memory, --max-output
  std::string command_line;  ///< for provenance
};

/// A bad command line: message for stderr, exit code 2.
struct UsageError {
  std::string msg;
};

using util::join;

void ensure_registered() {
  static std::once_flag once;
  std::call_once(once, [] { register_all_scenes(); });
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_of(" \t\n'\"\\$`*?[]{}();&|<>!#~") == std::string::npos)
    return s;
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

const std::vector<std::string>& commands() {
  static const std::vector<std::string> c{"run", "check", "show", "plot", "schema", "help"};
  return c;
}

bool is_command(const std::string& c) {
  const auto& cs = commands();
  return std::find(cs.begin(), cs.end(), c) != cs.end() && c != "help";
}

/// Parse the arguments after the program name. Returns nullopt when --help/--version was
/// handled (printing to out).
std::optional<Options> parse(const std::vector<std::string>& args, std::ostream& out) {
  if (args.empty()) throw UsageError{"no command given\n\n" + usage_text()};
  Options o;
  o.command_line = "drillsim";
  for (const std::string& a : args) {
    o.command_line += ' ';
    o.command_line += shell_quote(a);
  }
  const std::string& cmd = args.front();
  if (cmd == "--help" || cmd == "-h") {
    out << usage_text();
    return std::nullopt;
  }
  if (cmd == "help") {
    out << (args.size() > 1 ? command_help(args[1]) : usage_text());
    return std::nullopt;
  }
  if (cmd == "--version") {
    out << "drillsim " << version_string() << "\n";
    return std::nullopt;
  }
  if (!is_command(cmd)) {
    std::string hint;
    if (cmd.size() > 5 && cmd.compare(cmd.size() - 5, 5, ".toml") == 0)
      hint = " (did you mean 'drillsim run " + cmd + "'?)";
    else if (!cmd.empty() && cmd[0] == '-')
      throw UsageError{"unknown option '" + cmd + "' (see 'drillsim --help')"};
    throw UsageError{"unknown command '" + cmd + "'" + hint + "; commands: " + join(commands(), ", ") +
                     " (see 'drillsim --help')"};
  }
  o.command = cmd;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](const std::string& opt) -> std::string {
      if (a.size() > opt.size() && a.compare(0, opt.size() + 1, opt + "=") == 0)
        return a.substr(opt.size() + 1);
      if (i + 1 >= args.size()) throw UsageError{opt + " needs a value"};
      return args[++i];
    };
    auto is = [&](const std::string& opt) {
      return a == opt || a.compare(0, opt.size() + 1, opt + "=") == 0;
    };
    if (a == "--help" || a == "-h") {
      out << command_help(cmd);
      return std::nullopt;
    }
    if (cmd == "schema") throw UsageError{"'schema' takes no arguments, got '" + a + "'"};
    auto only = [&](std::initializer_list<const char*> cmds, const std::string& opt) {
      for (const char* c : cmds)
        if (cmd == c) return;
      throw UsageError{opt + " is not an option of '" + cmd + "' (see 'drillsim " + cmd + " --help')"};
    };
    if (is("--set")) {
      only({"run", "check", "show"}, "--set");
      o.sets.push_back(value("--set"));
    } else if (is("--out")) {
      if (cmd != "run" && cmd != "check") throw UsageError{"--out is only used by 'run' and 'check'"};
      o.out_dir = value("--out");
      if (o.out_dir.empty()) throw UsageError{"--out needs a directory"};
    } else if (a == "--quiet" || a == "-q") {
      only({"run", "check"}, a);  // check: accepted for scripts that pass it to both
      o.quiet = true;
    } else if (is("--progress")) {
      only({"run"}, "--progress");
      const std::string v = value("--progress");
      char* end = nullptr;
      const double sec = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !(sec >= 0.1) || !(sec <= 86400))
        throw UsageError{"--progress needs seconds in [0.1, 86400], got '" + v + "'"};
      o.progress_s = sec;
    } else if (is("--format")) {
      only({"plot"}, "--format");
      o.format = value("--format");
      if (o.format != "png" && o.format != "pdf")
        throw UsageError{"--format needs png or pdf, got '" + o.format + "'"};
    } else if (is("--threads")) {
      only({"run"}, "--threads");
      const std::string v = value("--threads");
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || n < 1 || n > 1024)
        throw UsageError{"--threads needs a whole number in [1, 1024], got '" + v + "'"};
      o.threads = static_cast<int>(n);
    } else if (is("--max-memory") || is("--max-output")) {
      only({"run", "check"}, is("--max-memory") ? "--max-memory" : "--max-output");
      const bool mem = is("--max-memory");
      const std::string opt = mem ? "--max-memory" : "--max-output";
      const std::string v = value(opt);
      char* end = nullptr;
      const double gb = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !(gb > 0) || !(gb <= 1e6))
        throw UsageError{opt + " needs a size in GB in (0, 1e6], got '" + v + "'"};
      (mem ? o.limits.memory_bytes : o.limits.output_bytes) = gb * 1e9;
    } else if (a.size() > 1 && a[0] == '-') {
      throw UsageError{"unknown option '" + a + "' for '" + cmd + "' (see 'drillsim --help')"};
    } else if (o.case_path.empty()) {
      o.case_path = a;
    } else {
      throw UsageError{"unexpected argument '" + a + "': '" + cmd + "' takes one case file"};
    }
  }
  if (cmd == "plot" && o.case_path.empty())
    throw UsageError{"'plot' needs a run directory: drillsim plot OUT"};
  if (cmd != "schema" && o.case_path.empty())
    throw UsageError{"'" + cmd + "' needs a case file: drillsim " + cmd + " CASE.toml"};
  return o;
}

/// Close a run that failed, keeping what it wrote; never throws.
void close_failed(Output& o, const std::string& msg, double wall_s) {
  if (o.is_closed()) return;
  try {
    o.summary("error", msg);
  } catch (const std::exception&) {
    // "error" already used as a group by a scene: the status still says "failed".
  }
  try {
    o.close("failed", wall_s);
  } catch (const std::exception& e) {
    runlog::message("drillsim: warning: closing " + o.h5_path() + ": " + truncate_message(e.what()));
  }
}

/// Every line of a (multi-line) input error, each as "drillsim: error: …".
std::string error_lines(const std::string& msg) {
  constexpr std::size_t kMaxErrors = 50;
  std::string out;
  std::size_t n = 0, start = 0;
  for (; start <= msg.size() && n < kMaxErrors; ++n) {
    const auto nl = msg.find('\n', start);
    out += "drillsim: error: " + truncate_message(msg.substr(start, nl - start)) + "\n";
    if (nl == std::string::npos) return out;
    start = nl + 1;
  }
  if (start < msg.size()) out += "drillsim: error: ... (more errors not shown)\n";
  return out;
}

/// Load and validate the case as `run` would (schema, the scenes' own checks, the run's own
/// files never its inputs); throws InputError.
Case load_validated(const Options& opt, const std::string& base_dir, const std::string& stem,
                    std::vector<const Scene*>* scenes) {
  ensure_registered();
  Case c = load_case(opt.case_path, opt.sets);
  c.out_dir_ = base_dir;  // scenes resolve their outputs (maps, caches) inside it
  std::vector<std::string> errors;  // each scene's checks, all scenes
  for (const std::string& name : c.scenes()) {
    const Scene* s = find_scene(name);
    if (!s) {
      const auto names = scene_names();
      throw InputError(c.file() + ": scene '" + name +
                       "' has a schema but no implementation in this build (available: " +
                       (names.empty() ? std::string("none") : join(names, ", ")) + ")");
    }
    try {
      if (s->validate) s->validate(c);
    } catch (const InputError& e) {
      errors.insert(errors.end(), e.all().begin(), e.all().end());
    }
    if (scenes) scenes->push_back(s);
  }
  if (!errors.empty()) throw InputError(errors);
  for (const char* f : {".h5", ".h5.tmp"})  // the run's own files are never one of its inputs
    c.check_not_input((std::filesystem::path(base_dir) / (stem + f)).string(), "--out");
  for (const char* f : {"summary.json", "run.log"})
    c.check_not_input((std::filesystem::path(base_dir) / f).string(), "--out");
  return c;
}

/// The files of the run that are on disk (final names, or the .tmp a failed close left).
std::vector<std::string> run_files(const Output& o, const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const std::string& f : {o.h5_path(), o.tmp_path(), o.summary_path(),
                               (std::filesystem::path(dir) / "run.log").string()})
    if (std::filesystem::exists(f, ec)) files.push_back(f);
  return files;
}

int run_or_check(const Options& opt, std::ostream& out, std::ostream& err) {
  if (opt.command == "run") {
    clear_interrupt();
    install_interrupt_handler();
  }
  runlog::set_stream(&err);
  struct LogGuard {
    ~LogGuard() {
      runlog::close();
      runlog::set_stream(nullptr);
    }
  } log_guard;
  RunContext ctx(opt.quiet, opt.threads, opt.progress_s);
  ResourceLimits limits = opt.limits;
  limits.threads = ctx.threads();
  set_resource_limits(limits);

  std::string stem = std::filesystem::path(opt.case_path).stem().string();
  if (stem.empty()) stem = "drillsim";
  const std::string base_dir =
      opt.out_dir.empty() ? (std::filesystem::path("out") / stem).string() : opt.out_dir;

  // 1. Everything that can be wrong with the input is found here, before any output exists.
  Case c;
  std::vector<const Scene*> scenes;
  try {
    c = load_validated(opt, base_dir, stem, &scenes);
  } catch (const InputError& e) {
    err << error_lines(e.what());
    return kExitBadInput;
  }
  if (opt.command == "show") {
    out << resolved_case_toml(c);
    return kExitOk;
  }
  if (opt.command == "check") {
    try {
      check_output_dir(base_dir);  // what the run's lock would refuse, without creating anything
    } catch (const OutputDirError& e) {
      err << "drillsim: error: " << truncate_message(e.what()) << "\n";
      return kExitBadInput;
    }
    out << opt.case_path << ": ok (scenes: " << join(c.scenes(), ", ") << ")\n";
    return kExitOk;
  }

  // 2. Output and provenance.
  std::string dir = base_dir;
  // Under mpirun every rank runs this; ranks > 0 keep their run record in DIR/rankN so that
  // no two processes write one file (rank 0 writes DIR and merges what the scene shares).
  bool rank0 = true;
  for (const char* var : {"OMPI_COMM_WORLD_RANK", "PMI_RANK"})
    if (const char* r = std::getenv(var); r && std::atoi(r) > 0) {
      dir = (std::filesystem::path(dir) / ("rank" + std::string(r))).string();
      rank0 = false;
      break;
    }
  // The lock comes before anything in DIR is created or truncated: a second run into DIR
  // stops here and leaves the first run's files alone. Held until this function returns.
  std::optional<OutputDirLock> lock;
  try {
    lock.emplace(dir);
  } catch (const OutputDirError& e) {
    err << "drillsim: error: " << truncate_message(e.what()) << "\n";
    return kExitBadInput;
  }
  // Ranks > 0 say nothing on the terminal (rank 0 reports the sweep); they keep their log.
  std::ostringstream quiet_rank;
  if (!rank0) runlog::set_stream(&quiet_rank);
  const std::string log_error = runlog::open((std::filesystem::path(dir) / "run.log").string());
  if (!log_error.empty()) runlog::message("drillsim: warning: no run log: " + log_error);
  runlog::log_only("drillsim " + version_string() + ": " + opt.command_line + "\n(pid " +
                   std::to_string(::getpid()) + ", " + std::to_string(ctx.threads()) + " threads, output " + dir + ")");
  std::optional<Output> o;
  try {
    o.emplace(dir, stem);
    o->attr("/", "case_file", c.file());
    o->attr("/", "title", c.title());
    o->attr("/", "scenes", join(c.scenes(), ", "));
    o->attr("/", "command_line", opt.command_line);
    o->attr_int("/", "threads", ctx.threads());
    o->write_string("/case/text", c.text(), "case file text as read");
    o->write_string("/case/overrides", c.overrides_text(),
                    "--set overrides applied after the case file, one key=value per line");
    o->summary("case", c.file());
    if (!c.title().empty()) o->summary("title", c.title());
    for (const std::string& name : c.scenes()) {
      const SceneSchema* sc = registry().scene(name);
      o->attr("/" + name, "doc", sc ? sc->doc : std::string());
    }
  } catch (const std::exception& e) {
    if (o) close_failed(*o, truncate_message(e.what()), ctx.elapsed_s());
    runlog::message("drillsim: failed: cannot write the output in " + dir + ": " + truncate_message(e.what()));
    return kExitRunFailed;
  }

  // 3. Run.
  std::string status_line;
  int code = kExitOk;
  try {
    for (const Scene* s : scenes) {
      if (interrupt_requested()) break;
      if (s->run) s->run(c, *o, ctx);
      ctx.end();
      o->flush();
    }
    o->close(interrupt_requested() ? "interrupted" : "complete", ctx.elapsed_s());
  } catch (const InputError& e) {
    ctx.end();
    close_failed(*o, truncate_message(e.what()), ctx.elapsed_s());
    status_line = "drillsim: error: " + truncate_message(e.what());
    code = kExitBadInput;
  } catch (const ds::IntegrationError& e) {
    ctx.end();
    const std::string msg = std::string(truncate_message(e.what())) + " (integrator gave up at t = " +
                            format_number(e.time()) + " s)";
    close_failed(*o, msg, ctx.elapsed_s());
    status_line = "drillsim: failed: " + msg;
    code = kExitRunFailed;
  } catch (const std::exception& e) {
    ctx.end();
    close_failed(*o, truncate_message(e.what()), ctx.elapsed_s());
    status_line = "drillsim: failed: " + truncate_message(e.what());
    code = kExitRunFailed;
  } catch (...) {
    ctx.end();
    close_failed(*o, "unknown exception", ctx.elapsed_s());
    status_line = "drillsim: failed: unknown exception";
    code = kExitRunFailed;
  }

  char wall[32];
  std::snprintf(wall, sizeof wall, "%.3g", ctx.elapsed_s());
  if (code == kExitOk && interrupt_requested()) {
    const bool term = interrupt_signal() == SIGTERM;
    status_line = std::string("drillsim: ") + (term ? "terminated (SIGTERM)" : "interrupted") +
                  ": kept the partial results (status \"interrupted\") in " + o->h5_path();
    code = term ? kExitTerminated : kExitInterrupted;
  } else if (code == kExitOk) {
    status_line = "drillsim: complete: " + c.file() + " (" + join(c.scenes(), ", ") + ") in " + wall + " s";
  }
  RunReport rep;
  rep.status_line = status_line;
  rep.scenes = c.scenes();
  rep.summary_json = o->summary_text();
  rep.warnings = o->warnings();
  rep.files = run_files(*o, dir);
  if (code == kExitOk || code == kExitInterrupted || code == kExitTerminated) rep.plot_hint = "drillsim plot " + dir;
  const std::string text = format_report(rep);
  if (opt.quiet && code == kExitOk)
    runlog::log_only(text);
  else
    runlog::message(text);
  (void)out;
  return code;
}

/// Where analysis/plot.py is: $DRILLSIM_ANALYSIS_DIR, the source tree this binary was built
/// from, or an installed share/drillsim/analysis beside the binary.
std::string find_plot_script() {
  std::vector<std::filesystem::path> dirs;
  if (const char* d = std::getenv("DRILLSIM_ANALYSIS_DIR")) dirs.emplace_back(d);
#ifdef DRILLSIM_SOURCE_DIR
  dirs.emplace_back(std::filesystem::path(DRILLSIM_SOURCE_DIR) / "analysis");
#endif
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path().parent_path() / "share" / "drillsim" / "analysis");
  for (const auto& d : dirs)
    if (std::filesystem::is_regular_file(d / "plot.py", ec)) return (d / "plot.py").string();
  return {};
}

/// drillsim plot OUT: every figure of the run in OUT/plots, by analysis/plot.py run with
/// $DRILLSIM_PYTHON, else Debian's /usr/bin/python3 (numpy, h5py, matplotlib), else python3.
int plot_command(const Options& opt, std::ostream& err) {
  std::error_code ec;
  if (!std::filesystem::is_directory(opt.case_path, ec)) {
    err << "drillsim: error: " << opt.case_path << ": not a run directory (drillsim plot OUT, with OUT the --out of a run)\n";
    return kExitBadInput;
  }
  const std::string script = find_plot_script();
  if (script.empty()) {
    err << "drillsim: error: analysis/plot.py not found (set DRILLSIM_ANALYSIS_DIR to the analysis/ folder of drillsim)\n";
    return kExitBadInput;
  }
  std::string python = "python3";
  if (const char* p = std::getenv("DRILLSIM_PYTHON"); p && *p)
    python = p;
  else if (std::filesystem::exists("/usr/bin/python3", ec))
    python = "/usr/bin/python3";
  std::vector<std::string> args{python, script, opt.case_path, "--format", opt.format};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  err.flush();
  std::cout.flush();
  pid_t pid = 0;
  if (const int rc = ::posix_spawnp(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ); rc != 0) {
    err << "drillsim: error: cannot start " << python << ": " << std::strerror(rc) << "\n";
    return kExitBadInput;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return kExitRunFailed;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return kExitRunFailed;
}

}  // namespace

namespace {
const char* kRunHelp =
    "usage: drillsim run CASE.toml [--out DIR] [--set key=value ...] [--threads N]\n"
    "                    [--progress S] [--quiet] [--max-memory GB] [--max-output GB]\n"
    "\n"
    "Validate the case, run its scene(s) and write DIR/<case>.h5, DIR/summary.json and\n"
    "DIR/run.log (default DIR: out/<case file name without .toml>). The run ends with a\n"
    "report on stderr (status, the headline numbers, every warning, the files), also at\n"
    "the end of DIR/run.log.\n"
    "\n"
    "  --out DIR        output directory; relative output paths of a case\n"
    "                   (force_map.map_file, the specimen cache) resolve inside it\n"
    "  --set key=value  override a case field, repeatable; the value is TOML, a bare\n"
    "                   word is a string: --set bit.radius_m=0.1,\n"
    "                   --set solver.method=adams, --set string.section.0.length_m=300\n"
    "                   (items of an array of tables by 0-based index)\n"
    "  --threads N      worker threads (default: all hardware threads); results do\n"
    "                   not depend on it\n"
    "  --progress S     seconds between progress lines when stderr is not a terminal\n"
    "                   (pipes, batch jobs, mpirun) and in run.log (default 15)\n"
    "  --quiet, -q      no progress lines and no report on success (run.log has both)\n"
    "  --max-memory GB  refuse (exit 2, before any work) a case whose estimated peak\n"
    "                   memory exceeds this (default 8 GB): dense matrices and\n"
    "                   eigenvalue solves of the string, time series held in memory\n"
    "  --max-output GB  the same for the estimated size of the files written\n"
    "                   (default 20 GB): sample count x channels, snapshots\n";
const char* kCheckHelp =
    "usage: drillsim check CASE.toml [--out DIR] [--set key=value ...] [--max-memory GB]\n"
    "                      [--max-output GB]\n"
    "\n"
    "Every validation 'run' does (the case, the --set overrides, the files it reads, the\n"
    "resource limits, DIR), without running or writing anything. Reports every error of\n"
    "the case file, in file order.\n";
const char* kShowHelp =
    "usage: drillsim show CASE.toml [--set key=value ...]\n"
    "\n"
    "Print the case as the scenes read it, as TOML: every table of its scenes with every\n"
    "field, defaults filled in (marked '# default') and the overrides applied (marked\n"
    "'# --set'). The output is itself a valid case file.\n";
const char* kPlotHelp =
    "usage: drillsim plot OUT [--format png|pdf]\n"
    "\n"
    "Draw every figure of the run in OUT (the --out of 'drillsim run') into OUT/plots,\n"
    "for each scene in the file, with analysis/plot.py (Python: $DRILLSIM_PYTHON, else\n"
    "/usr/bin/python3 with numpy, h5py and matplotlib; the script is looked up in\n"
    "$DRILLSIM_ANALYSIS_DIR, then the source tree drillsim was built from).\n";
const char* kSchemaHelp =
    "usage: drillsim schema\n"
    "\n"
    "Print the case-file reference (docs/CASES.md) as markdown.\n";
}  // namespace

std::string command_help(const std::string& cmd) {
  if (cmd == "run") return kRunHelp;
  if (cmd == "check") return kCheckHelp;
  if (cmd == "show") return kShowHelp;
  if (cmd == "plot") return kPlotHelp;
  if (cmd == "schema") return kSchemaHelp;
  return usage_text();
}

std::string usage_text() {
  return "drillsim " + version_string() +
         " — drilling-dynamics simulator\n"
         "\n"
         "usage:\n"
         "  drillsim run CASE.toml [--out DIR] [--set key=value ...] [--threads N] [--quiet]\n"
         "               [--progress S] [--max-memory GB] [--max-output GB]\n"
         "  drillsim check CASE.toml [--out DIR] [--set key=value ...] [--max-memory GB]\n"
         "                 [--max-output GB]\n"
         "  drillsim show CASE.toml [--set key=value ...]\n"
         "  drillsim plot OUT [--format png|pdf]\n"
         "  drillsim schema\n"
         "  drillsim help COMMAND | --help | --version\n"
         "\n"
         "commands:\n"
         "  run     validate the case, run its scene(s), write DIR/<case>.h5,\n"
         "          DIR/summary.json and DIR/run.log, end with a report on stderr\n"
         "  check   every validation 'run' does, without running or writing anything\n"
         "  show    print the resolved case (defaults filled in, overrides applied) as TOML\n"
         "  plot    draw every figure of a run directory into OUT/plots\n"
         "  schema  print the case-file reference (docs/CASES.md) as markdown\n"
         "  help    the options of one command (also: drillsim COMMAND --help)\n"
         "\n"
         "exit codes: 0 success; 1 run failed (also when an output file could not be\n"
         "written: nothing that failed replaces an earlier file); 2 bad input (command\n"
         "line, case file, or an output directory that is a file, lies under a file, is\n"
         "not writable or is in use by another run); 130 interrupted by Ctrl-C (SIGINT),\n"
         "143 by SIGTERM: the partial results are kept, marked \"interrupted\". The\n"
         "reason is printed on stderr.\n";
}

int cli_main(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  try {
    const std::optional<Options> opt = parse(args, out);
    if (!opt) return kExitOk;
    if (opt->command == "schema") {
      ensure_registered();
      out << registry().markdown();
      return kExitOk;
    }
    if (opt->command == "plot") return plot_command(*opt, err);
    return run_or_check(*opt, out, err);
  } catch (const UsageError& e) {
    err << "drillsim: error: " << truncate_message(e.msg) << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    // Programming errors (a broken schema, ...), not the user's fault.
    err << "drillsim: internal error: " << truncate_message(e.what()) << "\n";
    return kExitRunFailed;
  }
}

int cli_main(int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
  const int code = cli_main(args, std::cout, std::cerr);
  std::cout.flush();
  std::cerr.flush();
  // After a failed H5Fclose, HDF5's exit handler segfaults on the half-closed file: skip the
  // exit handlers so the exit code stays the one reported (every file was closed or given up).
  if (hdf5_close_failed()) ::_exit(code);
  return code;
}

}  // namespace drillsim::app
