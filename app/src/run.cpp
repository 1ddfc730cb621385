// Run-time services for scenes: the run's messages and log, progress, the Ctrl-C flag, and the
// scene registry.
#include "drillsim/app/run.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <thread>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <iostream>
#include <mutex>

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
// Messages and the run log

namespace runlog {
namespace {
std::mutex g_mutex;
std::ostream* g_stream = nullptr;
std::FILE* g_log = nullptr;

std::string with_newline(const std::string& text) {
  return !text.empty() && text.back() == '\n' ? text : text + "\n";
}

void to_log(const std::string& text) {  // g_mutex held
  if (!g_log) return;
  // A failed write (disk full) loses only the copy: the terminal has the message.
  std::fputs(text.c_str(), g_log);
  std::fflush(g_log);
}
}  // namespace

void set_stream(std::ostream* s) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_stream = s;
}

std::string open(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_log) std::fclose(g_log);
  g_log = std::fopen(path.c_str(), "w");
  if (!g_log) return "cannot create " + path + ": " + std::strerror(errno);
  return {};
}

void close() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_log) std::fclose(g_log);
  g_log = nullptr;
}

bool is_open() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_log != nullptr;
}

void message(const std::string& text) {
  const std::string t = with_newline(text);
  std::lock_guard<std::mutex> lock(g_mutex);
  std::ostream& os = g_stream ? *g_stream : std::cerr;
  os << t;
  os.flush();
  to_log(t);
}

void log_only(const std::string& text) {
  const std::string t = with_newline(text);
  std::lock_guard<std::mutex> lock(g_mutex);
  to_log(t);
}
}  // namespace runlog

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

constexpr double kQuietStart_s = 2.0;     // no terminal line for tasks shorter than this
constexpr double kPrintInterval_s = 0.5;  // the terminal line at most this often

}  // namespace

RunContext::RunContext(bool quiet, int threads, double interval_s)
    : tty_(!quiet && ::isatty(2) == 1),
      lines_(!quiet && !tty_),
      interval_s_(interval_s > 0 ? interval_s : kDefaultProgressInterval_s),
      start_(Clock::now()),
      task_start_(start_),
      last_print_(start_),
      last_line_(start_) {
  threads_ = threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  threads_given_ = threads > 0;
}

void RunContext::begin(const std::string& task, double total, const std::string& unit) {
  end();
  task_ = task;
  total_ = total;
  unit_ = unit;
  done_ = 0.0;
  task_start_ = Clock::now();
  last_print_ = task_start_;
  last_line_ = task_start_;
  printed_ = false;
  line_written_ = false;
}

namespace {
/// "45.0 % (45 of 100 points) | 1.2 points/s | ETA 1 min 20 s", or without a total
/// "45 points | 1.2 points/s".
std::string progress_text(double done, double total, const std::string& unit, double run_s) {
  const double rate = run_s > 0 ? done / run_s : 0.0;
  char line[256];
  if (total > 0) {
    const double pct = std::clamp(100.0 * done / total, 0.0, 100.0);
    const double eta = rate > 0 ? (total - done) / rate : NAN;
    std::snprintf(line, sizeof line, "%.1f %% (%.4g of %.4g %s) | %.3g %s/s | ETA %s", pct, done,
                  total, unit.c_str(), rate, unit.c_str(), duration_text(eta).c_str());
  } else {
    std::snprintf(line, sizeof line, "%.4g %s | %.3g %s/s", done, unit.c_str(), rate, unit.c_str());
  }
  return line;
}
}  // namespace

bool RunContext::update(double done) {
  return update([done] { return done; });
}

bool RunContext::update(const std::function<double()>& done_fn) {
  const auto now = Clock::now();
  const double run_s = seconds(now - task_start_);
  const bool line_due = seconds(now - last_line_) >= interval_s_;
  const bool tty_due = tty_ && run_s > kQuietStart_s && seconds(now - last_print_) >= kPrintInterval_s;
  if (!line_due && !tty_due) return !interrupt_requested();
  done_ = done_fn();
  const std::string text = progress_text(done_, total_, unit_, run_s);
  if (tty_due) {
    last_print_ = now;
    printed_ = true;
    const std::string line = "\r[" + task_ + "] " + text + "\033[K";
    std::fputs(line.c_str(), stderr);
    std::fflush(stderr);
  }
  if (line_due) {
    last_line_ = now;
    line_written_ = true;
    const std::string line = "drillsim: [" + task_ + "] " + text + " | " + duration_text(elapsed_s()) + " into the run";
    if (lines_)
      runlog::message(line);
    else
      runlog::log_only(line);
  }
  return !interrupt_requested();
}

void RunContext::end() {
  const std::string how = interrupt_requested() ? "interrupted" : "done";
  const std::string after = duration_text(seconds(Clock::now() - task_start_));
  if (tty_ && printed_) {
    const std::string line = "\r[" + task_ + "] " + how + " after " + after + "\033[K\n";
    std::fputs(line.c_str(), stderr);
    std::fflush(stderr);
  }
  if (line_written_) {
    const std::string line = "drillsim: [" + task_ + "] " + how + " after " + after;
    if (lines_)
      runlog::message(line);
    else
      runlog::log_only(line);
  }
  printed_ = false;
  line_written_ = false;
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
