#pragma once
// What a scene gets at run time: progress reporting and the Ctrl-C flag, and the scene registry.
#include "drillsim/app/case.hpp"
#include "drillsim/app/output.hpp"

#include <chrono>
#include <functional>
#include <string>
#include <vector>

namespace drillsim::app {

/// A run that fails (integrator gives up, ...): exit code 1, reason on stderr.
class RunError : public std::runtime_error {
 public:
  explicit RunError(const std::string& msg) : std::runtime_error(msg) {}
};

/// Progress on stderr (percent, rate, ETA) for runs longer than a few seconds; silent when
/// quiet or when stderr is not a terminal. Also carries the SIGINT flag.
class RunContext {
 public:
  /// threads: worker threads scenes may use (≥ 1; 0 = the machine's hardware threads).
  /// Results never depend on it (scenes parallelise over independent points or reduce in a
  /// fixed order); it is stored in the output for provenance.
  explicit RunContext(bool quiet, int threads = 1);
  /// Start a named task whose progress goes from 0 to total (in `unit`, e.g. "s simulated").
  void begin(const std::string& task, double total, const std::string& unit);
  /// Report progress; returns false when the user pressed Ctrl-C (the caller stops, writes
  /// what it has and returns normally; the run is then marked "interrupted").
  bool update(double done);
  void end();
  bool interrupted() const;
  int threads() const { return threads_; }
  /// The user named the thread count (--threads N), rather than taking the machine's.
  bool threads_given() const { return threads_given_; }
  double elapsed_s() const;

 private:
  bool show_;
  int threads_ = 1;
  bool threads_given_ = false;
  std::string task_, unit_;
  double total_ = 0.0;
  std::chrono::steady_clock::time_point start_, task_start_, last_print_;
  bool printed_ = false;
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
