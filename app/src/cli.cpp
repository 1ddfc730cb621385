// The drillsim command line. Flow of `run`: parse arguments → register the scenes → load and
// validate the case (schema + each scene's validate) → lock the output directory → only then
// open the output → write the provenance → run the scenes → close as complete / interrupted /
// failed.
#include "drillsim/app/cli.hpp"

#include "drillsim/app/case.hpp"
#include "drillsim/app/output.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/app/schema.hpp"
#include "drillsim/drillstring/ode.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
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
  ResourceLimits limits;  ///< --max-memory, --max-output
  std::string command_line;  ///< for provenance
};

/// A bad command line: message for stderr, exit code 2.
struct UsageError {
  std::string msg;
};

std::string join(const std::vector<std::string>& items, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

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
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    out << usage_text();
    return std::nullopt;
  }
  if (cmd == "--version") {
    out << "drillsim " << version_string() << "\n";
    return std::nullopt;
  }
  if (cmd != "run" && cmd != "check" && cmd != "schema") {
    std::string hint;
    if (cmd.size() > 5 && cmd.compare(cmd.size() - 5, 5, ".toml") == 0)
      hint = " (did you mean 'drillsim run " + cmd + "'?)";
    else if (!cmd.empty() && cmd[0] == '-')
      throw UsageError{"unknown option '" + cmd + "' (see 'drillsim --help')"};
    throw UsageError{"unknown command '" + cmd + "'" + hint +
                     "; commands: run, check, schema (see 'drillsim --help')"};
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
      out << usage_text();
      return std::nullopt;
    }
    if (cmd == "schema") throw UsageError{"'schema' takes no arguments, got '" + a + "'"};
    if (is("--set")) {
      o.sets.push_back(value("--set"));
    } else if (is("--out")) {
      if (cmd != "run" && cmd != "check") throw UsageError{"--out is only used by 'run' and 'check'"};
      o.out_dir = value("--out");
      if (o.out_dir.empty()) throw UsageError{"--out needs a directory"};
    } else if (a == "--quiet" || a == "-q") {
      o.quiet = true;
    } else if (is("--threads")) {
      const std::string v = value("--threads");
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || n < 1 || n > 1024)
        throw UsageError{"--threads needs a whole number in [1, 1024], got '" + v + "'"};
      o.threads = static_cast<int>(n);
    } else if (is("--max-memory") || is("--max-output")) {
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
  if (cmd != "schema" && o.case_path.empty())
    throw UsageError{"'" + cmd + "' needs a case file: drillsim " + cmd + " CASE.toml"};
  return o;
}

/// Close a run that failed, keeping what it wrote; never throws.
void close_failed(Output& o, const std::string& msg, double wall_s, std::ostream& err) {
  if (o.is_closed()) return;
  try {
    o.summary("error", msg);
  } catch (const std::exception&) {
    // "error" already used as a group by a scene: the status still says "failed".
  }
  try {
    o.close("failed", wall_s);
  } catch (const std::exception& e) {
    err << "drillsim: warning: closing " << o.h5_path() << ": " << truncate_message(e.what()) << "\n";
  }
}

int run_or_check(const Options& opt, std::ostream& out, std::ostream& err) {
  if (opt.command == "run") {
    clear_interrupt();
    install_interrupt_handler();
  }
  RunContext ctx(opt.quiet, opt.threads);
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
    ensure_registered();
    c = load_case(opt.case_path, opt.sets);
    c.out_dir_ = base_dir;  // scenes resolve their outputs (maps, caches) inside it
    for (const std::string& name : c.scenes()) {
      const Scene* s = find_scene(name);
      if (!s) {
        const auto names = scene_names();
        throw InputError(c.file() + ": scene '" + name +
                         "' has a schema but no implementation in this build (available: " +
                         (names.empty() ? std::string("none") : join(names, ", ")) + ")");
      }
      if (s->validate) s->validate(c);
      scenes.push_back(s);
    }
    for (const char* f : {".h5", ".h5.tmp"})  // the run's own files are never one of its inputs
      c.check_not_input((std::filesystem::path(base_dir) / (stem + f)).string(), "--out");
    c.check_not_input((std::filesystem::path(base_dir) / "summary.json").string(), "--out");
  } catch (const InputError& e) {
    err << "drillsim: error: " << truncate_message(e.what()) << "\n";
    return kExitBadInput;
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
  for (const char* var : {"OMPI_COMM_WORLD_RANK", "PMI_RANK"})
    if (const char* r = std::getenv(var); r && std::atoi(r) > 0) {
      dir = (std::filesystem::path(dir) / ("rank" + std::string(r))).string();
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
    if (o) close_failed(*o, truncate_message(e.what()), ctx.elapsed_s(), err);
    err << "drillsim: run failed: cannot write the output in " << dir << ": " << truncate_message(e.what())
        << "\n";
    return kExitRunFailed;
  }

  // 3. Run.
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
    close_failed(*o, truncate_message(e.what()), ctx.elapsed_s(), err);
    err << "drillsim: error: " << truncate_message(e.what()) << "\n";
    return kExitBadInput;
  } catch (const ds::IntegrationError& e) {
    ctx.end();
    const std::string msg = std::string(truncate_message(e.what())) + " (integrator gave up at t = " +
                            format_number(e.time()) + " s)";
    close_failed(*o, msg, ctx.elapsed_s(), err);
    err << "drillsim: run failed: " << msg << "\n";
    return kExitRunFailed;
  } catch (const std::exception& e) {
    ctx.end();
    close_failed(*o, truncate_message(e.what()), ctx.elapsed_s(), err);
    err << "drillsim: run failed: " << truncate_message(e.what()) << "\n";
    return kExitRunFailed;
  } catch (...) {
    ctx.end();
    close_failed(*o, "unknown exception", ctx.elapsed_s(), err);
    err << "drillsim: run failed: unknown exception\n";
    return kExitRunFailed;
  }

  char wall[32];
  std::snprintf(wall, sizeof wall, "%.3g", ctx.elapsed_s());
  if (interrupt_requested()) {
    const bool term = interrupt_signal() == SIGTERM;
    err << "drillsim: " << (term ? "terminated (SIGTERM)" : "interrupted")
        << ": kept the partial results (status \"interrupted\") in " << o->h5_path() << "\n";
    return term ? kExitTerminated : kExitInterrupted;
  }
  if (!opt.quiet)
    out << "drillsim: wrote " << o->h5_path() << " and " << o->summary_path() << " (" << wall
        << " s)\n";
  return kExitOk;
}

}  // namespace

std::string usage_text() {
  return "drillsim " + version_string() +
         " — drilling-dynamics simulator\n"
         "\n"
         "usage:\n"
         "  drillsim run CASE.toml [--out DIR] [--set key=value ...] [--threads N] [--quiet]\n"
         "               [--max-memory GB] [--max-output GB]\n"
         "  drillsim check CASE.toml [--out DIR] [--set key=value ...] [--max-memory GB]\n"
         "                 [--max-output GB]\n"
         "  drillsim schema\n"
         "  drillsim --help | --version\n"
         "\n"
         "commands:\n"
         "  run     validate the case, run its scene(s), write DIR/<case>.h5 and\n"
         "          DIR/summary.json (default DIR: out/<case file name without .toml>)\n"
         "  check   every validation 'run' does (the case, the --set overrides, the files it\n"
         "          reads, the resource limits, DIR), without running or writing anything\n"
         "  schema  print the case-file reference (docs/CASES.md) as markdown\n"
         "\n"
         "options:\n"
         "  --out DIR        output directory (run; check validates it); relative output\n"
         "                   paths of a case (force_map.map_file, the specimen cache)\n"
         "                   resolve inside it\n"
         "  --set key=value  override a case field, repeatable; the value is TOML, a bare\n"
         "                   word is a string: --set bit.radius_m=0.1,\n"
         "                   --set solver.method=adams, --set string.section.0.length_m=300\n"
         "                   (items of an array of tables by 0-based index)\n"
         "  --threads N      worker threads (default: all hardware threads); results do\n"
         "                   not depend on it\n"
         "  --max-memory GB  refuse (exit 2, before any work) a case whose estimated peak\n"
         "                   memory exceeds this (default 8 GB): dense matrices and\n"
         "                   eigenvalue solves of the string, time series held in memory\n"
         "  --max-output GB  the same for the estimated size of the files written\n"
         "                   (default 20 GB): sample count x channels, snapshots\n"
         "  --quiet, -q      no progress or summary lines (progress is only shown on a\n"
         "                   terminal, for runs longer than a few seconds)\n"
         "  --help, -h       this help\n"
         "  --version        print the version\n"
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
