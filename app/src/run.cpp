// Run-time services for scenes: progress on stderr, the Ctrl-C flag, and the scene registry.
#include "drillsim/app/run.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <thread>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>

namespace drillsim::app {

// ---------------------------------------------------------------------------------------------
// Interrupt flag

namespace {

// 0 = no interrupt, else the signal number that asked to stop (SIGINT or SIGTERM).
std::atomic<int> g_interrupt{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_signal(int sig) {
  if (g_interrupt.load() != 0) {
    // A second SIGINT or SIGTERM: give up at once with the default action.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_interrupt.store(sig);
  static const char int_msg[] =
      "\ndrillsim: interrupt requested: stopping and saving what was computed "
      "(Ctrl-C again to abort)\n";
  static const char term_msg[] =
      "\ndrillsim: SIGTERM received: stopping and saving what was computed "
      "(a second SIGTERM aborts)\n";
  const char* msg = sig == SIGTERM ? term_msg : int_msg;
  const std::size_t len = sig == SIGTERM ? sizeof term_msg - 1 : sizeof int_msg - 1;
  const ssize_t ignored = ::write(2, msg, len);  // async-signal-safe
  (void)ignored;
}

}  // namespace

void install_interrupt_handler() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // Past a file-size limit, write() should fail with EFBIG (reported as a failed write and a
  // failed run) instead of SIGXFSZ killing the process with the outputs half written.
  std::signal(SIGXFSZ, SIG_IGN);
}

bool interrupt_requested() { return g_interrupt.load() != 0; }
int interrupt_signal() { return g_interrupt.load(); }
void request_interrupt() { g_interrupt.store(SIGINT); }
void clear_interrupt() { g_interrupt.store(0); }

// ---------------------------------------------------------------------------------------------
// Resource limits

namespace {
ResourceLimits g_limits;
}

const ResourceLimits& resource_limits() { return g_limits; }
void set_resource_limits(const ResourceLimits& l) { g_limits = l; }

std::string bytes_text(double b) {
  char buf[64];
  const char* unit = "B";
  double v = b;
  for (const char* u : {"kB", "MB", "GB", "TB", "PB"}) {
    if (v < 1000.0) break;
    v /= 1000.0;
    unit = u;
  }
  std::snprintf(buf, sizeof buf, v < 10 && unit[0] != 'B' ? "%.1f %s" : "%.0f %s", v, unit);
  return buf;
}

namespace {
void check_estimate(const Case& c, double bytes, double limit, const std::string& what,
                    const std::string& how, const char* kind, const char* option) {
  if (!(bytes > limit)) return;
  throw InputError(c.file() + ": " + what + " needs an estimated " + bytes_text(bytes) + " of " + kind +
                   " (" + how + "), more than the limit of " + bytes_text(limit) +
                   " (raise it with drillsim run --" + option + " GB, or make the case smaller)");
}
}  // namespace

void check_memory_estimate(const Case& c, double bytes, const std::string& what, const std::string& how) {
  check_estimate(c, bytes, g_limits.memory_bytes, what, how, "memory", "max-memory");
}

void check_output_estimate(const Case& c, double bytes, const std::string& what, const std::string& how) {
  check_estimate(c, bytes, g_limits.output_bytes, what, how, "output", "max-output");
}

// ---------------------------------------------------------------------------------------------
// RunContext

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::string duration_text(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  } else if (s < 3600) {
    std::snprintf(buf, sizeof buf, "%d min %02d s", static_cast<int>(s / 60),
                  static_cast<int>(std::fmod(s, 60.0)));
  } else {
    std::snprintf(buf, sizeof buf, "%d h %02d min", static_cast<int>(s / 3600),
                  static_cast<int>(std::fmod(s, 3600.0) / 60));
  }
  return buf;
}

constexpr double kQuietStart_s = 2.0;     // no progress line for tasks shorter than this
constexpr double kPrintInterval_s = 0.5;  // at most this often

}  // namespace

RunContext::RunContext(bool quiet, int threads)
    : show_(!quiet && ::isatty(2) == 1),
      start_(Clock::now()),
      task_start_(start_),
      last_print_(start_) {
  threads_ = threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  threads_given_ = threads > 0;
}

void RunContext::begin(const std::string& task, double total, const std::string& unit) {
  if (printed_) end();
  task_ = task;
  total_ = total;
  unit_ = unit;
  task_start_ = Clock::now();
  last_print_ = task_start_;
  printed_ = false;
}

bool RunContext::update(double done) {
  if (show_) {
    const auto now = Clock::now();
    const double run_s = seconds(now - task_start_);
    if (run_s > kQuietStart_s && seconds(now - last_print_) >= kPrintInterval_s) {
      last_print_ = now;
      printed_ = true;
      const double rate = run_s > 0 ? done / run_s : 0.0;
      char line[256];
      if (total_ > 0) {
        const double pct = std::clamp(100.0 * done / total_, 0.0, 100.0);
        const double eta = rate > 0 ? (total_ - done) / rate : NAN;
        std::snprintf(line, sizeof line, "\r[%s] %.1f %% | %.3g %s/s | ETA %s\033[K",
                      task_.c_str(), pct, rate, unit_.c_str(), duration_text(eta).c_str());
      } else {
        std::snprintf(line, sizeof line, "\r[%s] %.3g %s | %.3g %s/s\033[K", task_.c_str(),
                      done, unit_.c_str(), rate, unit_.c_str());
      }
      std::fputs(line, stderr);
      std::fflush(stderr);
    }
  }
  return !interrupt_requested();
}

void RunContext::end() {
  if (show_ && printed_) {
    char line[256];
    std::snprintf(line, sizeof line, "\r[%s] %s after %s\033[K\n", task_.c_str(),
                  interrupt_requested() ? "interrupted" : "done",
                  duration_text(seconds(Clock::now() - task_start_)).c_str());
    std::fputs(line, stderr);
    std::fflush(stderr);
  }
  printed_ = false;
}

bool RunContext::interrupted() const { return interrupt_requested(); }

double RunContext::elapsed_s() const { return seconds(Clock::now() - start_); }

// ---------------------------------------------------------------------------------------------
// Scene registry

namespace {
std::deque<Scene>& scenes() {  // deque: find_scene pointers stay valid as scenes are added
  static std::deque<Scene> s;
  return s;
}
}  // namespace

void add_scene(Scene s) {
  for (Scene& old : scenes()) {
    if (old.name == s.name) {
      old = std::move(s);
      return;
    }
  }
  scenes().push_back(std::move(s));
}

const Scene* find_scene(const std::string& name) {
  for (const Scene& s : scenes())
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<std::string> scene_names() {
  std::vector<std::string> out;
  for (const Scene& s : scenes()) out.push_back(s.name);
  return out;
}

}  // namespace drillsim::app
