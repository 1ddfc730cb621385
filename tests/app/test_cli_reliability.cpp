// What a run does to its output directory when things go wrong around it: a second run into
// the same --out, SIGTERM, files that cannot be written, an unusable --out, and case files
// nested deeply enough to overflow a recursive parser.
#include "drillsim/app/cli.hpp"
#include "drillsim/app/output.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/app/schema.hpp"

#include "../support/cli_harness.hpp"
#include "../support/h5_read.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

using namespace drillsim::app;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

using drillsim::test::exe;
using drillsim::test::quoted;
using drillsim::test::Result;
using drillsim::test::shell;
using drillsim::test::slurp;
using drillsim::test::TempDir;

const fs::path kCases = fs::path(DRILLSIM_SOURCE_DIR) / "cases";

Result cli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  Result r;
  r.code = cli_main(args, out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

/// Root attribute "status", or "" when the file cannot be opened as HDF5.
std::string root_status(const fs::path& h5) { return drillsim::test::h5_string_attr(h5, "/", "status"); }

/// Rows of a 2D dataset, or -1.
long dataset_rows(const fs::path& h5, const std::string& path) {
  hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return -1;
  long rows = -1;
  hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (d >= 0) {
    hid_t s = H5Dget_space(d);
    hsize_t dims[2] = {0, 0};
    if (H5Sget_simple_extent_dims(s, dims, nullptr) == 2) rows = static_cast<long>(dims[0]);
    H5Sclose(s);
    H5Dclose(d);
  }
  H5Fclose(f);
  return rows;
}

/// The attribute valid_rows of a series, or -1.
long valid_rows(const fs::path& h5, const std::string& path) {
  return static_cast<long>(drillsim::test::h5_int_attr(h5, path, "valid_rows"));
}

/// Column col of rows [0, n) of a 2D dataset (empty when it cannot be read).
std::vector<double> column(const fs::path& h5, const std::string& path, long n, int col) {
  std::vector<hsize_t> dims;
  const std::vector<double> all = drillsim::test::h5_doubles(h5, path, &dims);
  std::vector<double> out;
  if (dims.size() != 2) return out;
  for (long i = 0; i < n && static_cast<hsize_t>(i) < dims[0]; ++i)
    out.push_back(all[static_cast<std::size_t>(i) * dims[1] + static_cast<std::size_t>(col)]);
  return out;
}

/// Scenes of this file: "rel_test" appends `rows` rows and writes `summary_keys` summary entries.
void register_scenes() {
  static bool done = false;
  if (done) return;
  done = true;
  registry().add_table({"rel_test", "what the test scene writes", false, 0, 0,
                        {integer("rows", 10, 0, 100000000, "rows of the series"),
                         integer("summary_keys", 0, 0, 1000000, "entries in summary.json")}});
  registry().add_scene({"rel_test", "in-process reliability test scene", {"rel_test"}});
  Scene s;
  s.name = "rel_test";
  s.run = [](const Case& c, Output& out, RunContext& ctx) {
    const CaseTable& t = c.table("rel_test");
    SeriesWriter w = out.series("/rel_test/series", {"i", "i2"}, {"-", "-"}, "row index");
    const long rows = t.integer("rows");
    for (long i = 0; i < rows; ++i) {
      const double x = static_cast<double>(i);
      w.append({x, x * x});
      if (!ctx.update(static_cast<double>(i))) break;
    }
    for (long k = 0; k < t.integer("summary_keys"); ++k)
      out.summary("rel_test.k" + std::to_string(k), static_cast<double>(k));
  };
  add_scene(s);
}

std::string write_file(const fs::path& p, const std::string& body) {
  std::ofstream(p) << body;
  return p.string();
}

/// hfto_quick's string as a case of the given scenes simulating duration_s (about 1 s of wall
/// time per simulated second, so the run lasts long enough to be interfered with).
std::string long_string_case(const fs::path& dir, double duration_s,
                             const std::string& scenes = "\"string_time\"") {
  std::string text = slurp(kCases / "hfto_quick.toml");
  text = std::regex_replace(text, std::regex("^scene = .*$", std::regex::multiline),
                            "scene = " + scenes);
  text = std::regex_replace(text, std::regex("^duration_s = .*$", std::regex::multiline),
                            "duration_s = " + std::to_string(duration_s));
  return write_file(dir / "long.toml", text);
}

/// Start drillsim in the background; its pid goes to DIR/pid and its exit code to DIR/rc.
void start_background(const fs::path& dir, const std::vector<std::string>& args) {
  std::string cmd = drillsim::test::quoted(DRILLSIM_EXE);
  for (const std::string& a : args) {
    cmd += ' ';
    cmd += drillsim::test::quoted(a);
  }
  const std::string script = cmd + " >" + drillsim::test::quoted((dir / "log_out").string()) + " 2>" +
                             drillsim::test::quoted((dir / "log_err").string()) + " & echo $! >" +
                             drillsim::test::quoted((dir / "pid.tmp").string()) + "; mv " +
                             drillsim::test::quoted((dir / "pid.tmp").string()) + " " +
                             drillsim::test::quoted((dir / "pid").string()) + "; wait $!; echo $? >" +
                             drillsim::test::quoted((dir / "rc.tmp").string()) + "; mv " +
                             drillsim::test::quoted((dir / "rc.tmp").string()) + " " +
                             drillsim::test::quoted((dir / "rc").string());
  REQUIRE(std::system(("sh -c " + drillsim::test::quoted(script) + " &").c_str()) == 0);
}

bool wait_for(const fs::path& p, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (fs::exists(p)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return fs::exists(p);
}

int read_int(const fs::path& p) { return std::stoi(slurp(p)); }

/// Run `drillsim run FILE --out O --quiet EXTRA...` in the background, send it `sig` delay_ms
/// after its .h5.tmp reached min_bytes (a time run's file passes 100 kB with its first flushed
/// rows: 2000 samples x 7 channels; waiting for it, not for a fixed time, keeps the test
/// independent of the build's speed, e.g. under the sanitizers) and wait until it ended.
/// Returns the directory holding its pid, exit code (rc) and stderr (log_err).
fs::path signal_run(const fs::path& tmp, const std::string& file, const fs::path& o, int sig, int delay_ms,
                    const std::vector<std::string>& extra = {}, std::uintmax_t min_bytes = 0) {
  const fs::path bg = tmp / "bg";
  fs::create_directories(bg);
  std::vector<std::string> args{"run", file, "--out", o.string(), "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  start_background(bg, args);
  REQUIRE(wait_for(bg / "pid", 10.0));
  const fs::path h5 = o / (fs::path(file).stem().string() + ".h5.tmp");
  REQUIRE(wait_for(h5, 30.0));
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  std::error_code ec;
  while (fs::file_size(h5, ec) < min_bytes && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(fs::file_size(h5, ec) >= min_bytes);
  std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
  REQUIRE(::kill(read_int(bg / "pid"), sig) == 0);
  REQUIRE(wait_for(bg / "rc", 30.0));
  return bg;
}

/// Restores the file-size limit on scope exit.
struct FileSizeLimit {
  rlimit old{};
  explicit FileSizeLimit(rlim_t bytes) {
    std::signal(SIGXFSZ, SIG_IGN);  // the limit makes write() fail instead of killing us
    getrlimit(RLIMIT_FSIZE, &old);
    rlimit lim = old;
    lim.rlim_cur = bytes;
    REQUIRE(setrlimit(RLIMIT_FSIZE, &lim) == 0);
  }
  ~FileSizeLimit() { setrlimit(RLIMIT_FSIZE, &old); }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// One run per output directory

TEST_CASE("a second run into a locked --out exits 2 and touches nothing", "[app][reliability]") {
  register_scenes();
  TempDir tmp;
  const std::string file = write_file(tmp.path / "f.toml", "scene = \"rel_test\"\n");
  const fs::path o = tmp.path / "o";
  fs::create_directories(o);
  // What a first run has open: its .tmp file, and an earlier complete result.
  write_file(o / "f.h5.tmp", "first run's data");
  write_file(o / "summary.json", "{\"status\": \"complete\"}\n");
  {
    OutputDirLock first(o.string());
    const Result r = cli({"run", file, "--out", o.string()});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("output directory '" + o.string() + "' is in use by another "
                               "drillsim run (pid " + std::to_string(::getpid()) + ")"));
    CHECK(slurp(o / "f.h5.tmp") == "first run's data");
    CHECK(slurp(o / "summary.json") == "{\"status\": \"complete\"}\n");
    CHECK_FALSE(fs::exists(o / "f.h5"));
    CHECK_FALSE(fs::exists(o / "summary.json.tmp"));
  }
  // Released with its holder: the next run goes ahead.
  const Result r = cli({"run", file, "--out", o.string(), "--quiet"});
  CHECK(r.code == 0);
  CHECK(root_status(o / "f.h5") == "complete");
}

TEST_CASE("two concurrent runs of one case into one --out: the second refuses, the first "
          "completes", "[app][reliability][slow]") {
  TempDir tmp;
  // The modes go into the file before the time run: truncating it then loses them.
  const std::string file = long_string_case(tmp.path, 3.0, "[\"string_modes\", \"string_time\"]");
  const fs::path o = tmp.path / "o";
  const fs::path bg = tmp.path / "bg";
  fs::create_directories(bg);
  start_background(bg, {"run", file, "--out", o.string(), "--quiet"});
  REQUIRE(wait_for(o / "long.h5.tmp", 10.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto tmp_size = fs::file_size(o / "long.h5.tmp");
  const Result second = exe({"run", file, "--out", o.string(), "--quiet"});
  INFO(second.err);
  CHECK(second.code == 2);
  CHECK_THAT(second.err, Contains("output directory '" + o.string() + "' is in use"));
  // The first run's file was not truncated by the second.
  CHECK(fs::file_size(o / "long.h5.tmp") >= tmp_size);
  REQUIRE(wait_for(bg / "rc", 60.0));
  INFO(slurp(bg / "log_err"));
  CHECK(read_int(bg / "rc") == 0);
  CHECK(root_status(o / "long.h5") == "complete");
  CHECK(dataset_rows(o / "long.h5", "/string_time/series") > 0);
  CHECK(nlohmann::json::parse(slurp(o / "summary.json"))["status"] == "complete");
  CHECK(fs::exists(o / ".lock"));  // stays: removing it would let a third run lock another file
}

// ---------------------------------------------------------------------------------------------
// SIGTERM

TEST_CASE("SIGTERM stops a run like Ctrl-C: partial results kept, exit 143",
          "[app][reliability][slow]") {
  TempDir tmp;
  const std::string file = long_string_case(tmp.path, 60.0);
  const fs::path o = tmp.path / "o";
  const fs::path bg = signal_run(tmp.path, file, o, SIGTERM, 500, {}, 100000);  // in the time loop
  INFO(slurp(bg / "log_err"));
  CHECK(read_int(bg / "rc") == kExitTerminated);
  CHECK_THAT(slurp(bg / "log_err"), Contains("terminated (SIGTERM): kept the partial results"));
  CHECK(root_status(o / "long.h5") == "interrupted");
  CHECK(dataset_rows(o / "long.h5", "/string_time/series") > 0);
  CHECK(nlohmann::json::parse(slurp(o / "summary.json"))["status"] == "interrupted");
}

TEST_CASE("SIGINT stops a run: partial results kept and marked, exit 130", "[app][reliability][slow]") {
  TempDir tmp;
  const std::string file = long_string_case(tmp.path, 60.0);
  const fs::path o = tmp.path / "o";
  const fs::path bg = signal_run(tmp.path, file, o, SIGINT, 500, {}, 100000);
  INFO(slurp(bg / "log_err"));
  CHECK(read_int(bg / "rc") == kExitInterrupted);
  CHECK(root_status(o / "long.h5") == "interrupted");
  const long rows = dataset_rows(o / "long.h5", "/string_time/series");
  CHECK(rows > 0);
  CHECK(valid_rows(o / "long.h5", "/string_time/series") == rows);
  const nlohmann::json j = nlohmann::json::parse(slurp(o / "summary.json"));
  CHECK(j["status"] == "interrupted");
  CHECK(j["valid_rows"]["/string_time/series"] == rows);
  // The metrics cover what was simulated: (rows - 1) samples at 4 kHz.
  CHECK(j["string_time"]["simulated_s"].get<double>() == Approx(static_cast<double>(rows - 1) / 4000.0).epsilon(1e-9));
}

TEST_CASE("SIGKILL mid run: the valid rows in the file are data", "[app][reliability][slow]") {
  TempDir tmp;
  const std::string file = long_string_case(tmp.path, 60.0);
  const fs::path o = tmp.path / "o";
  // The file passes 200 kB at its second flush (4000 samples): the count of the first is on disk.
  (void)signal_run(tmp.path, file, o, SIGKILL, 200, {}, 200000);
  CHECK_FALSE(fs::exists(o / "summary.json"));
  const long valid = valid_rows(o / "long.h5.tmp", "/string_time/series");
  const long extent = dataset_rows(o / "long.h5.tmp", "/string_time/series");
  INFO("valid " << valid << " of " << extent << " rows");
  REQUIRE(valid > 0);
  CHECK(valid <= extent);
  // Rows [0, valid) hold the samples t = i / 4 kHz; rows beyond it (zeros where the data did
  // not reach the disk) are not counted.
  const auto t = column(o / "long.h5.tmp", "/string_time/series", valid, 0);
  REQUIRE(static_cast<long>(t.size()) == valid);
  for (long i = 0; i < valid; ++i) REQUIRE(t[static_cast<std::size_t>(i)] == Approx(static_cast<double>(i) / 4000.0).margin(1e-12));
  // The lock went with the process: the next run goes ahead.
  CHECK(exe({"run", file, "--out", o.string(), "--quiet", "--set", "time.duration_s=0.05"}).code == 0);
}

TEST_CASE("SIGTERM between the dense solves of a stability map stops it promptly", "[app][reliability][slow]") {
  // A map of 20000 points (~0.01 s each): SIGTERM after 2 s stops it at the next point; the
  // points not computed stay NaN.
  TempDir tmp;
  std::string text = slurp(long_string_case(tmp.path, 1.0, "\"string_stability\""));
  const std::string file = write_file(tmp.path / "long.toml", text.substr(0, text.find("\n[time]")));
  const fs::path o = tmp.path / "o";
  const fs::path bg = signal_run(tmp.path, file, o, SIGTERM, 2000,
                                 {"--threads", "1", "--set", "stability.rpm_count=200", "--set", "stability.wob_count=100"});
  INFO(slurp(bg / "log_err"));
  CHECK(read_int(bg / "rc") == kExitTerminated);  // within signal_run's 30 s of the signal (the map: ~200 s)
  const nlohmann::json j = nlohmann::json::parse(slurp(o / "summary.json"));
  CHECK(j["status"] == "interrupted");
  // Stopped in the map, or (a slow build) before it started.
  CHECK((!j["string_stability"].contains("map") || j["string_stability"]["map"]["points"].get<double>() < 20000.0));
}

// ---------------------------------------------------------------------------------------------
// Failed writes are never renamed into place

TEST_CASE("an HDF5 file that cannot be written keeps its .tmp name and fails the run",
          "[app][reliability]") {
  register_scenes();
  TempDir tmp;
  const std::string file = write_file(tmp.path / "f.toml", "scene = \"rel_test\"\n");
  const fs::path o = tmp.path / "o";
  REQUIRE(cli({"run", file, "--out", o.string(), "--quiet", "--set", "rel_test.rows=5"}).code ==
          0);
  REQUIRE(root_status(o / "f.h5") == "complete");

  // In a child process: HDF5 keeps a file whose close failed half open for the rest of the
  // process (and crashes on it at exit), which must not leak into the other tests.
  const fs::path err_file = tmp.path / "err";
  std::cout.flush();
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    int code = 99;
    {
      FileSizeLimit limit(512 * 1024);  // the series below needs ~32 MB
      std::ostringstream out, err;
      code = cli_main({"run", file, "--out", o.string(), "--quiet", "--set",
                       "rel_test.rows=2000000"},
                      out, err);
      std::ofstream(err_file) << err.str();  // small: fits under the limit
    }
    ::_exit(code);
  }
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  const std::string err = slurp(err_file);
  INFO(err);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == kExitRunFailed);
  CHECK_THAT(err, Contains("HDF5"));
  CHECK_THAT(err, Contains("an earlier f.h5 or summary.json was not replaced"));
  // The earlier result is intact; the failed file is still the .tmp.
  CHECK(root_status(o / "f.h5") == "complete");
  CHECK(dataset_rows(o / "f.h5", "/rel_test/series") == 5);
  CHECK(fs::exists(o / "f.h5.tmp"));
  const nlohmann::json j = nlohmann::json::parse(slurp(o / "summary.json"));
  CHECK(j["status"] == "failed");
  CHECK(j["h5_file"] == "f.h5.tmp");
  CHECK(j.contains("output_error"));
  // The partial series says how many of its rows hold data: fewer than asked for, and (where
  // the half-written file still opens) rows [0, valid) are the rows appended, in order.
  const long valid = j["valid_rows"]["/rel_test/series"].get<long>();
  CHECK(valid > 0);
  CHECK(valid < 2000000);
  if (valid_rows(o / "f.h5.tmp", "/rel_test/series") >= 0) {
    CHECK(valid_rows(o / "f.h5.tmp", "/rel_test/series") <= valid);
    const auto i = column(o / "f.h5.tmp", "/rel_test/series", valid_rows(o / "f.h5.tmp", "/rel_test/series"), 0);
    for (std::size_t k = 0; k < i.size(); ++k) REQUIRE(i[k] == static_cast<double>(k));
  }
}

TEST_CASE("every series records its valid rows: attribute and summary.json", "[app][reliability]") {
  register_scenes();
  TempDir tmp;
  const std::string file = write_file(tmp.path / "f.toml", "scene = \"rel_test\"\n");
  const fs::path o = tmp.path / "o";
  REQUIRE(cli({"run", file, "--out", o.string(), "--quiet", "--set", "rel_test.rows=12345"}).code == 0);
  CHECK(valid_rows(o / "f.h5", "/rel_test/series") == 12345);
  CHECK(dataset_rows(o / "f.h5", "/rel_test/series") == 12345);
  CHECK(nlohmann::json::parse(slurp(o / "summary.json"))["valid_rows"]["/rel_test/series"] == 12345);
}

TEST_CASE("drillsim under a file-size limit: exit 1, no crash, nothing failed renamed",
          "[app][reliability]") {
  TempDir tmp;
  const std::string file = long_string_case(tmp.path, 0.3);
  const fs::path o = tmp.path / "o";
  std::string cmd = "ulimit -f 300; exec " + drillsim::test::quoted(DRILLSIM_EXE) + " run " + drillsim::test::quoted(file) +
                    " --quiet --out " + drillsim::test::quoted(o.string());
  const Result r = shell("sh -c " + drillsim::test::quoted(cmd));
  INFO(r.err);
  CHECK(r.code == kExitRunFailed);  // not 139 (HDF5's exit handler) or 153 (SIGXFSZ)
  CHECK_THAT(r.err, Contains("File too large"));
  CHECK_FALSE(fs::exists(o / "long.h5"));
  CHECK(fs::exists(o / "long.h5.tmp"));
  const nlohmann::json j = nlohmann::json::parse(slurp(o / "summary.json"));
  CHECK(j["status"] == "failed");
  CHECK(j["h5_file"] == "long.h5.tmp");
}

TEST_CASE("a summary.json that cannot be written never replaces the earlier one",
          "[app][reliability]") {
  register_scenes();
  TempDir tmp;
  const std::string file = write_file(tmp.path / "f.toml", "scene = \"rel_test\"\n");
  const fs::path o = tmp.path / "o";
  REQUIRE(cli({"run", file, "--out", o.string(), "--quiet", "--set", "rel_test.rows=5"}).code ==
          0);
  const std::string good_summary = slurp(o / "summary.json");
  REQUIRE_FALSE(good_summary.empty());

  Result r;
  {
    // The HDF5 file (a few rows) fits, summary.json (~700 kB) does not.
    FileSizeLimit limit(200 * 1024);
    r = cli({"run", file, "--out", o.string(), "--quiet", "--set", "rel_test.rows=7", "--set",
             "rel_test.summary_keys=30000"});
  }
  INFO(r.err);
  CHECK(r.code == kExitRunFailed);
  CHECK_THAT(r.err, Contains("summary.json.tmp"));
  CHECK(slurp(o / "summary.json") == good_summary);
  CHECK_FALSE(fs::exists(o / "summary.json.tmp"));
  // The two final files stay a pair from one run: the new HDF5 file waits as .tmp.
  CHECK(dataset_rows(o / "f.h5", "/rel_test/series") == 5);
  CHECK(dataset_rows(o / "f.h5.tmp", "/rel_test/series") == 7);
}

// ---------------------------------------------------------------------------------------------
// An unusable --out is bad input, found before any work

TEST_CASE("an --out that is a file, under a file or read-only exits 2 naming it",
          "[app][reliability]") {
  register_scenes();
  TempDir tmp;
  const std::string file = write_file(tmp.path / "f.toml", "scene = \"rel_test\"\n");
  const std::string plain = write_file(tmp.path / "plain", "not a directory");

  const Result is_file = cli({"run", file, "--out", plain});
  CHECK(is_file.code == 2);
  CHECK(is_file.err == "drillsim: error: output directory '" + plain +
                           "' is a file, not a directory (choose another --out)\n");
  CHECK(slurp(plain) == "not a directory");

  const std::string under = plain + "/sub/dir";
  const Result under_file = cli({"run", file, "--out", under});
  CHECK(under_file.code == 2);
  CHECK(under_file.err == "drillsim: error: output directory '" + under + "' lies under '" +
                              plain + "', which is a file (choose another --out)\n");

  // Read-only: a read-only tmpfs where mounting works (root in a container), else a
  // directory without write permission (not for root, who may write anyway).
  const fs::path ro = tmp.path / "ro";
  fs::create_directories(ro);
  bool mounted = ::mount("tmpfs", ro.c_str(), "tmpfs", MS_RDONLY, "size=64k") == 0;
  if (!mounted) {
    if (::geteuid() == 0) {
      WARN("cannot mount a read-only tmpfs as root: read-only --out not tested");
      return;
    }
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  }
  for (const fs::path& out : {ro, ro / "sub"}) {
    const Result r = cli({"run", file, "--out", out.string()});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("output directory '" + out.string() + "'"));
  }
  if (mounted) {
    ::umount(ro.c_str());
  } else {
    fs::permissions(ro, fs::perms::owner_all);
  }
}

// ---------------------------------------------------------------------------------------------
// Nesting depth

TEST_CASE("deeply nested TOML exits 2 naming the file, without a stack overflow",
          "[app][reliability]") {
  TempDir tmp;
  std::string dotted = "a";
  for (int i = 0; i < 50000; ++i) dotted += ".a";
  std::string arrays = std::string(100000, '[') + std::string(100000, ']');
  std::string inline_tables;
  for (int i = 0; i < 30000; ++i) inline_tables += "{a=";
  inline_tables += "1" + std::string(30000, '}');
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"header.toml", "scene = \"string_modes\"\n[" + dotted + "]\nx = 1\n"},
      {"aot.toml", "scene = \"string_modes\"\n[[" + dotted + "]]\n"},
      {"key.toml", "scene = \"string_modes\"\n" + dotted + " = 1\n"},
      {"arrays.toml", "scene = \"string_modes\"\nx = " + arrays + "\n"},
      {"inline.toml", "scene = \"string_modes\"\nx = " + inline_tables + "\n"},
      {"inline_key.toml", "scene = \"string_modes\"\nx = {" + dotted + " = 1}\n"},
  };
  for (const auto& [name, text] : cases) {
    const std::string file = write_file(tmp.path / name, text);
    const Result r = exe({"check", file});
    INFO(name << ": " << r.err.substr(0, 300));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains(file + ":"));
    CHECK_THAT(r.err, Contains("allowed at most 100 levels"));
    CHECK(r.err.size() < 400);  // not an echo of the nesting
  }
  // The same in a --set value.
  const std::string ok = write_file(tmp.path / "ok.toml", "scene = \"string_modes\"\n");
  const Result set = exe({"check", ok, "--set", "bit.radius_m={" + dotted + " = 1}"});
  CHECK(set.code == 2);
  CHECK_THAT(set.err, Contains("--set 'bit.radius_m'"));
  CHECK_THAT(set.err, Contains("allowed at most 100 levels"));
  // Nesting within the limit is left to the parser and the schema as before.
  const Result shallow = exe({"check", write_file(tmp.path / "shallow.toml",
                                                  "scene = \"string_modes\"\nx = [[[1]]]\n")});
  CHECK(shallow.code == 2);
  CHECK_THAT(shallow.err, !Contains("levels"));
}

TEST_CASE("a force map that does not fit on the disk is not renamed into place",
          "[app][reliability]") {
  TempDir tmp;
  // A 64 kB tmpfs holds the sweep's points file (~48 kB) but not the map next to it (~21 kB).
  const fs::path small = tmp.path / "small";
  fs::create_directories(small);
  if (::mount("tmpfs", small.c_str(), "tmpfs", 0, "size=64k") != 0) {
    WARN("cannot mount a small tmpfs (needs root): full-disk force map not tested");
    return;
  }
  const fs::path map = small / "map.h5";
  const Result r = exe({"run", (kCases / "coupling_synthetic_map.toml").string(), "--quiet",
                        "--out", (tmp.path / "o").string(), "--set",
                        "force_map.map_file=" + map.string()});
  const bool map_exists = fs::exists(map), tmp_exists = fs::exists(small / "map.h5.tmp");
  ::umount(small.c_str());
  INFO(r.err);
  CHECK(r.code == kExitRunFailed);  // not 139 from HDF5's exit handler
  CHECK_THAT(r.err, Contains("closing the force-map file " + map.string() + ".tmp failed"));
  CHECK_FALSE(map_exists);
  CHECK(tmp_exists);
  CHECK(nlohmann::json::parse(slurp(tmp.path / "o" / "summary.json"))["status"] == "failed");
}
