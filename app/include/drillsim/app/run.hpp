#pragma once
// What a scene gets at run time: progress reporting and the Ctrl-C flag, and the scene registry.
#include "drillsim/app/case.hpp"
#include "drillsim/app/output.hpp"

#include <chrono>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace drillsim::app {

/// A run that fails (integrator gives up, ...): exit code 1, reason on stderr.
class RunError : public std::runtime_error {
 public:
  explicit RunError(const std::string& msg) : std::runtime_error(msg) {}
};

/// The messages of a run: warnings, progress lines and the end-of-run report go to the message
/// stream (the CLI's stderr) and, while a run log is open, also to OUT/run.log (line by line,
/// flushed, so a killed run keeps what it said). Thread-safe.
namespace runlog {
/// nullptr: std::cerr.
void set_stream(std::ostream* s);
/// Open (truncate) the run log; "" or the reason it could not be opened (the run goes on:
/// the log is a copy of what the terminal shows).
std::string open(const std::string& path);
void close();
bool is_open();
/// A message: one or more lines (a missing final newline is added), to the stream and the log.
void message(const std::string& text);
/// Only into the log (progress lines while the terminal shows its own).
void log_only(const std::string& text);
}  // namespace runlog

/// Progress of the running task (percent, rate, ETA) for tasks longer than a few seconds: on a
/// terminal as one line redrawn in place; otherwise (a pipe, a batch job, mpirun) a line every
/// `interval_s` seconds through runlog::message; the run log gets a line every interval in
/// both cases, also when quiet. Also carries the SIGINT flag.
class RunContext {
 public:
  /// threads: worker threads scenes may use (≥ 1; 0 = the machine's hardware threads).
  /// Results never depend on it (scenes parallelise over independent points or reduce in a
  /// fixed order); it is stored in the output for provenance.
  /// interval_s: seconds between progress lines off a terminal and in the run log.
  explicit RunContext(bool quiet, int threads = 1, double interval_s = kDefaultProgressInterval_s);
  static constexpr double kDefaultProgressInterval_s = 15.0;
  /// Start a named task whose progress goes from 0 to total (in `unit`, e.g. "s simulated").
  void begin(const std::string& task, double total, const std::string& unit);
  /// Report progress; returns false when the user pressed Ctrl-C (the caller stops, writes
  /// what it has and returns normally; the run is then marked "interrupted").
  bool update(double done);
  /// The same, with the progress computed only when a line is due (a sweep's totals over
  /// several ranks read from files, say).
  bool update(const std::function<double()>& done);
  void end();
  bool interrupted() const;
  int threads() const { return threads_; }
  /// The user named the thread count (--threads N), rather than taking the machine's.
  bool threads_given() const { return threads_given_; }
  double elapsed_s() const;

 private:
  bool tty_;    ///< redraw one line on the terminal
  bool lines_;  ///< progress lines on the message stream (not a terminal, not quiet)
  double interval_s_;
  int threads_ = 1;
  bool threads_given_ = false;
  std::string task_, unit_;
  double total_ = 0.0;
  std::chrono::steady_clock::time_point start_, task_start_, last_print_, last_line_;
  bool printed_ = false;      ///< the terminal line is showing
  bool line_written_ = false; ///< a progress line of this task went to the stream or log
  double done_ = 0.0;
};

/// Install the SIGINT/SIGTERM handler that sets the interrupt flag (a second signal: default
/// action) and ignore SIGXFSZ so that a file-size limit is a failed write, not a kill.
void install_interrupt_handler();
bool interrupt_requested();
/// The signal that set the flag (SIGINT or SIGTERM; request_interrupt() counts as SIGINT), 0
/// when none did.
int interrupt_signal();
/// Set / clear the interrupt flag by hand (tests; a scene that wants the run to stop early).
void request_interrupt();
void clear_interrupt();

/// Resource limits a case is checked against before any work (docs/FILE_SAFETY.md): the
/// estimated peak memory of the run and the size of what it writes. Set from the command line
/// (--max-memory GB, --max-output GB); the defaults are kDefaultMaxMemory_GB and
/// kDefaultMaxOutput_GB.
inline constexpr double kDefaultMaxMemory_GB = 8.0;
inline constexpr double kDefaultMaxOutput_GB = 20.0;
struct ResourceLimits {
  double memory_bytes = kDefaultMaxMemory_GB * 1e9;
  double output_bytes = kDefaultMaxOutput_GB * 1e9;
  int threads = 1;  ///< worker threads of the run (memory of parallel points scales with it)
};
const ResourceLimits& resource_limits();
void set_resource_limits(const ResourceLimits& l);
/// "3.2 GB", "850 MB", "12 kB".
std::string bytes_text(double bytes);
/// InputError (exit 2) when an estimate exceeds its limit: "FILE: <what> needs an estimated
/// <bytes> of memory (<how>), more than the limit of <limit> (drillsim --max-memory GB)".
void check_memory_estimate(const Case& c, double bytes, const std::string& what, const std::string& how);
void check_output_estimate(const Case& c, double bytes, const std::string& what, const std::string& how);

struct Scene {
  std::string name;
  /// Scene-level checks beyond the schema (cross-field, geometry); throws InputError.
  std::function<void(const Case&)> validate;
  /// Run and write into out (under the group "/<name>").
  std::function<void(const Case&, Output&, RunContext&)> run;
};

/// Adding a scene with the name of a registered one replaces it. find_scene() returns nullptr
/// for an unknown name; its pointers stay valid while further scenes are added.
void add_scene(Scene s);
const Scene* find_scene(const std::string& name);
std::vector<std::string> scene_names();  ///< registered scenes, in registration order
/// Registers the schema tables and the scenes (defined in the scene layer).
void register_all_scenes();

std::string version_string();  ///< drillsim project version + git describe

}  // namespace drillsim::app
