// The drillsim command line: the executable (DRILLSIM_EXE) on tests/app/data/*.toml, and the
// run flow in-process (cli_main) with scenes registered by this test.
#include "drillsim/app/cli.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/app/schema.hpp"
#include "drillsim/drillstring/ode.hpp"

#include "../support/cli_harness.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

using namespace drillsim::app;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

const fs::path kData = fs::path(DRILLSIM_SOURCE_DIR) / "tests" / "app" / "data";

using drillsim::test::exe;
using drillsim::test::quoted;
using drillsim::test::Result;
using drillsim::test::slurp;
using drillsim::test::TempDir;

std::string data(const std::string& name) { return (kData / name).string(); }

/// In-process run through cli_main.
Result cli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  Result r;
  r.code = cli_main(args, out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

std::string root_status(const fs::path& h5) {
  hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  hid_t a = H5Aopen_by_name(f, "/", "status", H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(a >= 0);
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  char* s = nullptr;
  REQUIRE(H5Aread(a, t, &s) >= 0);
  std::string out = s;
  H5free_memory(s);
  H5Tclose(t);
  H5Aclose(a);
  H5Fclose(f);
  return out;
}

/// Scenes for the in-process tests: "cli_test" does what its [cli_test] table says.
void register_test_scenes() {
  static bool done = false;
  if (done) return;
  done = true;
  registry().add_table({"cli_test", "what the test scene does", false, 0, 0,
                        {integer("rows", 10, 0, 1000000, "rows of the series"),
                         choice("outcome", "ok",
                                {"ok", "run_error", "integration_error", "input_error",
                                 "interrupt"},
                                "how the run ends"),
                         real("limit", "-", 1.0, 0.0, 10.0, "checked by validate()"),
                         real("row_sleep_s", "s", 0.0, 0.0, 1.0, "pause per row (progress tests)")}});
  registry().add_scene({"cli_test", "in-process CLI test scene", {"cli_test"}});
  registry().add_scene({"cli_test_no_impl", "a schema without an implementation", {}});
  Scene s;
  s.name = "cli_test";
  s.validate = [](const Case& c) {
    const CaseTable& t = c.table("cli_test");
    if (t.real("limit") > 5.0) t.fail("limit", "<= 5 for this scene");
  };
  s.run = [](const Case& c, Output& out, RunContext& ctx) {
    const CaseTable& t = c.table("cli_test");
    SeriesWriter w = out.series("/cli_test/series", {"i"}, {"-"}, "row index");
    const long rows = t.integer("rows");
    ctx.begin("cli_test", static_cast<double>(rows), "rows");
    const auto pause = std::chrono::duration<double>(t.real("row_sleep_s"));
    for (long i = 0; i < rows; ++i) {
      w.append({static_cast<double>(i)});
      if (pause.count() > 0) std::this_thread::sleep_for(pause);
      if (!ctx.update(static_cast<double>(i))) break;
    }
    ctx.end();
    out.summary("cli_test.rows", w.rows());
    if (t.real("limit") > 2.0) out.warning("cli_test", "limit above 2");
    const std::string& outcome = t.str("outcome");
    if (outcome == "run_error") throw RunError("the test scene gave up");
    if (outcome == "integration_error")
      throw drillsim::ds::IntegrationError("too much work", 0.5);
    if (outcome == "input_error") t.fail("outcome", "anything but input_error");
    if (outcome == "interrupt") request_interrupt();
  };
  add_scene(s);
}

std::string write_case(const fs::path& dir, const std::string& name, const std::string& body) {
  const fs::path p = dir / name;
  std::ofstream(p) << body;
  return p.string();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The executable

TEST_CASE("drillsim --version and --help", "[app]") {
  const Result v = exe({"--version"});
  CHECK(v.code == 0);
  CHECK(v.out == "drillsim " + version_string() + "\n");
  const Result h = exe({"--help"});
  CHECK(h.code == 0);
  CHECK_THAT(h.out, Contains("usage:"));
  CHECK_THAT(h.out, Contains("drillsim run CASE.toml [--out DIR] [--set key=value ...] [--threads N] [--quiet]"));
  CHECK(exe({"run", "--help"}).code == 0);
}

TEST_CASE("drillsim bad command lines exit 2", "[app]") {
  const Result none = exe({});
  CHECK(none.code == 2);
  CHECK_THAT(none.err, Contains("drillsim: error: no command given"));
  const Result unknown = exe({"frobnicate"});
  CHECK(unknown.code == 2);
  CHECK_THAT(unknown.err, Contains("unknown command 'frobnicate'"));
  const Result opt = exe({"run", data("unknown_scene.toml"), "--bogus"});
  CHECK(opt.code == 2);
  CHECK_THAT(opt.err, Contains("unknown option '--bogus'"));
  const Result nocase = exe({"run"});
  CHECK(nocase.code == 2);
  CHECK_THAT(nocase.err, Contains("needs a case file"));
  const Result toml = exe({"case.toml"});
  CHECK(toml.code == 2);
  CHECK_THAT(toml.err, Contains("did you mean 'drillsim run case.toml'?"));
}

TEST_CASE("drillsim run on a missing case file exits 2", "[app]") {
  TempDir tmp;
  const Result r = exe({"run", "/nonexistent/case.toml", "--out", (tmp.path / "o").string()});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("drillsim: error: /nonexistent/case.toml: cannot read case file"));
  CHECK_FALSE(fs::exists(tmp.path / "o"));
}

TEST_CASE("drillsim reports TOML syntax errors with the line", "[app]") {
  TempDir tmp;
  const std::string file = data("syntax_error.toml");
  const Result r = exe({"run", file, "--out", (tmp.path / "o").string()});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains(file + ":3:"));
  CHECK_THAT(r.err, Contains("TOML syntax error"));
  CHECK_FALSE(fs::exists(tmp.path / "o"));  // nothing written for bad input
  CHECK(exe({"check", file}).code == 2);
}

TEST_CASE("drillsim reports an unknown scene", "[app]") {
  TempDir tmp;
  const Result r = exe({"run", data("unknown_scene.toml"), "--out", (tmp.path / "o").string()});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("unknown_scene.toml: unknown scene 'no_such_scene'"));
  CHECK_THAT(r.err, Contains("available:"));
  CHECK_FALSE(fs::exists(tmp.path / "o"));
}

TEST_CASE("docs/CASES.md is the output of drillsim schema", "[app]") {
  const Result r = exe({"schema"});
  REQUIRE(r.code == 0);
  const fs::path doc = fs::path(DRILLSIM_SOURCE_DIR) / "docs" / "CASES.md";
  INFO("regenerate with: build/bin/drillsim schema > docs/CASES.md");
  REQUIRE(fs::exists(doc));
  if (slurp(doc) != r.out)
    FAIL("docs/CASES.md is stale; regenerate with: build/bin/drillsim schema > docs/CASES.md");
}

// These need the lead's scene tables (string_modes; [bit] radius_m in (0, 1] m;
// [[string.section]] length_m, od_m, id_m).
TEST_CASE("drillsim check accepts a valid string_modes case", "[app][needs-scenes]") {
  const Result r = exe({"check", data("string_modes_ok.toml")});
  CHECK(r.code == 0);
  CHECK(r.out == data("string_modes_ok.toml") + ": ok (scenes: string_modes)\n");
  CHECK(r.err.empty());
}

TEST_CASE("drillsim --threads: a bad count exits 2, the map does not depend on it", "[app]") {
  for (const char* bad : {"0", "-1", "two", "2000"}) {
    const Result r = exe({"check", data("stability_small.toml"), "--threads", bad});
    INFO(bad << ": " << r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("--threads"));
  }
  TempDir d1, d2;
  REQUIRE(exe({"run", data("stability_small.toml"), "--out", d1.path.string(), "--threads", "1", "--quiet"}).code == 0);
  REQUIRE(exe({"run", data("stability_small.toml"), "--out", d2.path.string(), "--threads", "2", "--quiet"}).code == 0);
  auto map = [](const fs::path& h5) {
    hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t ds = H5Dopen2(f, "/string_stability/map/max_growth_rate_1_s", H5P_DEFAULT);
    hid_t sp = H5Dget_space(ds);
    std::vector<double> v(static_cast<size_t>(H5Sget_simple_extent_npoints(sp)));
    H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(sp);
    H5Dclose(ds);
    H5Fclose(f);
    return v;
  };
  const auto a = map(d1.path / "stability_small.h5"), b = map(d2.path / "stability_small.h5");
  REQUIRE(a.size() == 24);
  CHECK(a == b);  // bitwise: each WOB row is computed independently (continuation within the row)
}

TEST_CASE("every shipped case file passes drillsim check", "[app][cases]") {
  // The README points users at cases/: each must stay valid as the schema evolves.
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(DRILLSIM_SOURCE_DIR) / "cases")) {
    // Bit designs (cases/bits/) and rock files (cases/rocks/) are data files read by cases, not
    // cases: a rock file is checked as the rock of the quick UCS case.
    if (e.path().extension() != ".toml" || e.path().parent_path().filename() == "bits") continue;
    ++n;
    const bool rock = e.path().parent_path().filename() == "rocks";
    const Result r = rock ? exe({"check", (fs::path(DRILLSIM_SOURCE_DIR) / "cases" / "dem_ucs_quick.toml").string(),
                                 "--set", "rock.file=" + e.path().string()})
                          : exe({"check", e.path().string()});
    INFO(e.path().string() << ": " << r.err);
    CHECK(r.code == 0);
  }
  CHECK(n >= 3);
}

TEST_CASE("drillsim rejects an unknown key naming the closest one", "[app][needs-scenes]") {
  const std::string file = data("unknown_key.toml");
  const Result r = exe({"check", file});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("drillsim: error: " + file +
                             ": unknown key 'bit.raduis_m' (line 6): did you mean 'bit.radius_m'?"));
}

TEST_CASE("drillsim rejects out-of-range values", "[app][needs-scenes]") {
  TempDir tmp;
  const std::string file = data("out_of_range.toml");
  const Result r = exe({"run", file, "--out", (tmp.path / "o").string()});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains(file + ": field 'bit.radius_m' = -0.1 is out of range: allowed (0, 1] [m]"));
  CHECK_FALSE(fs::exists(tmp.path / "o"));

  const Result s = exe({"check", data("string_modes_ok.toml"), "--set", "bit.radius_m=2"});
  CHECK(s.code == 2);
  CHECK_THAT(s.err, Contains("--set: field 'bit.radius_m' = 2 is out of range: allowed (0, 1] [m]"));

  const Result idx = exe({"check", data("string_modes_ok.toml"), "--set",
                          "string.section.5.length_m=300"});
  CHECK(idx.code == 2);
  CHECK_THAT(idx.err, Contains("item 5 of 'string.section' does not exist"));
}

TEST_CASE("drillsim rejects values of the wrong type", "[app][needs-scenes]") {
  const std::string file = data("wrong_type.toml");
  const Result r = exe({"check", file});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains(file + ": field 'bit.radius_m' (line 5): expected a real number [m], "
                                    "got string \"abc\""));
}

// ---------------------------------------------------------------------------------------------
// The run flow, in-process with the test scene

TEST_CASE("cli run writes the HDF5 file and summary.json", "[app]") {
  register_test_scenes();
  TempDir tmp;
  const std::string file = write_case(tmp.path, "ok.toml",
                                      "scene = \"cli_test\"\ntitle = \"t\"\n[cli_test]\nrows = 7\n");
  const fs::path out_dir = tmp.path / "o";
  const Result r = cli({"run", file, "--out", out_dir.string(), "--set", "cli_test.rows=5"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.empty());
  // The end-of-run report: status first, then the files.
  CHECK(r.err.rfind("drillsim: complete: " + file + " (cli_test) in ", 0) == 0);
  CHECK_THAT(r.err, Contains("files: " + (out_dir / "ok.h5").string() + " " + (out_dir / "summary.json").string() +
                             " " + (out_dir / "run.log").string() + "\n"));
  CHECK_THAT(r.err, Contains("plots: drillsim plot " + out_dir.string() + "\n"));
  CHECK(fs::exists(out_dir / "ok.h5"));
  CHECK_FALSE(fs::exists(out_dir / "ok.h5.tmp"));
  CHECK(root_status(out_dir / "ok.h5") == "complete");
  const nlohmann::json j = nlohmann::json::parse(slurp(out_dir / "summary.json"));
  CHECK(j["status"] == "complete");
  CHECK(j["case"] == file);
  CHECK(j["title"] == "t");
  CHECK(j["cli_test"]["rows"].is_number_integer());
  CHECK(j["cli_test"]["rows"] == 5);
  CHECK(j["drillsim_version"] == version_string());
  CHECK(j["wall_time_s"].get<double>() >= 0.0);

  // Provenance: case text and overrides.
  hid_t f = H5Fopen((out_dir / "ok.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  CHECK(H5Lexists(f, "/case", H5P_DEFAULT) > 0);
  CHECK(H5Lexists(f, "/case/text", H5P_DEFAULT) > 0);
  CHECK(H5Lexists(f, "/case/overrides", H5P_DEFAULT) > 0);
  CHECK(H5Lexists(f, "/cli_test/series", H5P_DEFAULT) > 0);
  for (const char* a : {"drillsim_version", "created", "status", "wall_time_s", "threads",
                        "case_file"})
    CHECK(H5Aexists_by_name(f, "/", a, H5P_DEFAULT) > 0);
  H5Fclose(f);

  // The same report ends run.log, after the run's first line (version and command line).
  const std::string log = slurp(out_dir / "run.log");
  CHECK(log.rfind("drillsim " + version_string() + ": drillsim run ", 0) == 0);
  CHECK_THAT(log, Contains(r.err));

  // Quiet: nothing on stdout or stderr, the report still in run.log.
  const Result q = cli({"run", file, "--out", out_dir.string(), "--quiet"});
  CHECK(q.code == 0);
  CHECK(q.out.empty());
  CHECK(q.err.empty());
  CHECK_THAT(slurp(out_dir / "run.log"), Contains("drillsim: complete: "));
}

TEST_CASE("cli run uses out/<case stem> by default", "[app]") {
  register_test_scenes();
  TempDir tmp;
  const std::string file = write_case(tmp.path, "stem_case.toml", "scene = \"cli_test\"\n");
  const fs::path cwd = fs::current_path();
  fs::current_path(tmp.path);
  const Result r = cli({"run", file, "--quiet"});
  fs::current_path(cwd);
  CHECK(r.code == 0);
  CHECK(fs::exists(tmp.path / "out" / "stem_case" / "stem_case.h5"));
  CHECK(fs::exists(tmp.path / "out" / "stem_case" / "summary.json"));
}

TEST_CASE("cli check validates with the scene's own checks", "[app]") {
  register_test_scenes();
  TempDir tmp;
  const std::string file = write_case(tmp.path, "c.toml", "scene = \"cli_test\"\n");
  const Result ok = cli({"check", file});
  CHECK(ok.code == 0);
  CHECK(ok.out == file + ": ok (scenes: cli_test)\n");
  const Result bad = cli({"check", file, "--set", "cli_test.limit=7"});
  CHECK(bad.code == 2);
  CHECK(bad.err ==
        "drillsim: error: --set: field 'cli_test.limit' = 7 is out of range: allowed <= 5 for "
        "this scene\n");
  const Result noimpl = cli({"check", write_case(tmp.path, "n.toml", "scene = \"cli_test_no_impl\"\n")});
  CHECK(noimpl.code == 2);
  CHECK_THAT(noimpl.err, Contains("scene 'cli_test_no_impl' has a schema but no implementation"));
  // check validates --out as run would (a file is refused), and creates nothing.
  const std::string not_dir = write_case(tmp.path, "f.txt", "x");
  const Result od = cli({"check", file, "--out", not_dir});
  CHECK(od.code == 2);
  CHECK_THAT(od.err, Contains("is a file, not a directory"));
  CHECK(cli({"check", file, "--out", (tmp.path / "new").string()}).code == 0);
  CHECK_FALSE(fs::exists(tmp.path / "new"));
}

TEST_CASE("cli run: bad input found by validate() leaves no output", "[app]") {
  register_test_scenes();
  TempDir tmp;
  const std::string file = write_case(tmp.path, "v.toml", "scene = \"cli_test\"\n[cli_test]\nlimit = 6\n");
  const Result r = cli({"run", file, "--out", (tmp.path / "o").string()});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("field 'cli_test.limit' = 6"));
  CHECK_FALSE(fs::exists(tmp.path / "o"));
}

TEST_CASE("cli run: failures exit 1 and keep the file marked failed", "[app]") {
  register_test_scenes();
  TempDir tmp;
  const std::string file = write_case(tmp.path, "f.toml", "scene = \"cli_test\"\n");
  const fs::path o = tmp.path / "o";

  const Result run_error = cli({"run", file, "--out", o.string(), "--set", "cli_test.outcome=run_error"});
  CHECK(run_error.code == 1);
  CHECK(run_error.err.rfind("drillsim: failed: the test scene gave up\n", 0) == 0);
  CHECK(root_status(o / "f.h5") == "failed");
  const nlohmann::json j = nlohmann::json::parse(slurp(o / "summary.json"));
  CHECK(j["status"] == "failed");
  CHECK(j["error"] == "the test scene gave up");
  CHECK(j["cli_test"]["rows"] == 10.0);  // what it had

  const Result ie = cli({"run", file, "--out", o.string(), "--set", "cli_test.outcome=integration_error"});
  CHECK(ie.code == 1);
  CHECK_THAT(ie.err, Contains("drillsim: failed: too much work (integrator gave up at t = 0.5 s)"));
  CHECK(root_status(o / "f.h5") == "failed");

  const Result in = cli({"run", file, "--out", o.string(), "--set", "cli_test.outcome=input_error"});
  CHECK(in.code == 2);
  CHECK_THAT(in.err, Contains("drillsim: error: --set: field 'cli_test.outcome'"));
}

TEST_CASE("cli run: an interrupt keeps the results marked interrupted", "[app]") {
  register_test_scenes();
  TempDir tmp;
  const std::string file = write_case(tmp.path, "i.toml", "scene = \"cli_test\"\n");
  const fs::path o = tmp.path / "o";
  const Result r = cli({"run", file, "--out", o.string(), "--set", "cli_test.outcome=interrupt"});
  clear_interrupt();
  CHECK(r.code == 130);
  CHECK_THAT(r.err, Contains("drillsim: interrupted"));
  CHECK(root_status(o / "i.h5") == "interrupted");
  CHECK(nlohmann::json::parse(slurp(o / "summary.json"))["status"] == "interrupted");
}

TEST_CASE("cli run: progress lines off a terminal, in stderr and run.log", "[app]") {
  register_test_scenes();
  TempDir tmp;
  // 12 rows x 50 ms with a line every 0.1 s: stderr is not a terminal here (a string stream),
  // so the lines go to it; several must appear, each with percent and ETA, then "done after".
  const std::string file = write_case(tmp.path, "p.toml",
                                      "scene = \"cli_test\"\n[cli_test]\nrows = 12\nrow_sleep_s = 0.05\n");
  const fs::path o = tmp.path / "o";
  const Result r = cli({"run", file, "--out", o.string(), "--progress", "0.1"});
  REQUIRE(r.code == 0);
  std::size_t lines = 0;
  for (std::size_t p = r.err.find("drillsim: [cli_test] "); p != std::string::npos;
       p = r.err.find("drillsim: [cli_test] ", p + 1))
    ++lines;
  CHECK(lines >= 3);  // ~0.6 s of rows: about five progress lines and the closing one
  CHECK_THAT(r.err, Contains(" % ("));
  CHECK_THAT(r.err, Contains(" of 12 rows) | "));
  CHECK_THAT(r.err, Contains("| ETA "));
  CHECK_THAT(r.err, Contains("drillsim: [cli_test] done after "));
  // The progress lines come before the report, and run.log has them too.
  CHECK(r.err.find("drillsim: [cli_test] ") < r.err.find("drillsim: complete: "));
  const std::string log = slurp(o / "run.log");
  CHECK_THAT(log, Contains("| ETA "));
  CHECK_THAT(log, Contains("drillsim: [cli_test] done after "));
  // --quiet: nothing on stderr, the progress still in run.log.
  const Result q = cli({"run", file, "--out", o.string(), "--progress", "0.1", "--quiet"});
  REQUIRE(q.code == 0);
  CHECK(q.err.empty());
  CHECK_THAT(slurp(o / "run.log"), Contains("| ETA "));
  // Bad intervals are bad input.
  CHECK(cli({"run", file, "--progress", "0"}).code == 2);
  CHECK(cli({"run", file, "--progress", "x"}).code == 2);
}

TEST_CASE("cli run: warnings are repeated in the end-of-run report", "[app]") {
  register_test_scenes();
  TempDir tmp;
  const std::string file = write_case(tmp.path, "w.toml", "scene = \"cli_test\"\n[cli_test]\nlimit = 3\n");
  const fs::path o = tmp.path / "o";
  const Result r = cli({"run", file, "--out", o.string()});
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err, Contains("\nwarnings (1):\n  cli_test: limit above 2\nfiles: "));
  // A failed run reports what it had and where the files are, status first.
  const Result f = cli({"run", file, "--out", o.string(), "--set", "cli_test.outcome=run_error"});
  CHECK(f.code == 1);
  CHECK(f.err.rfind("drillsim: failed: the test scene gave up\n", 0) == 0);
  CHECK_THAT(f.err, Contains("warnings (1):"));
  CHECK_THAT(f.err, Contains("files: " + (o / "w.h5").string()));
  CHECK_THAT(slurp(o / "run.log"), Contains("drillsim: failed: the test scene gave up\n"));
}

TEST_CASE("cli check reports every error of the case, in file order", "[app]") {
  register_test_scenes();
  TempDir tmp;
  // Three errors; TOML tables iterate their keys alphabetically, the report must not.
  const std::string file = write_case(tmp.path, "e.toml",
                                      "scene = \"cli_test\"\n"
                                      "[cli_test]\n"
                                      "rows = -1\n"              // line 3: out of range
                                      "outcome = \"maybe\"\n"    // line 4: not a choice
                                      "limmit = 2\n"             // line 5: unknown key
                                      "limit = \"high\"\n");     // line 6: wrong type
  const Result r = cli({"check", file, "--set", "cli_test.row_sleep_s=5"});
  CHECK(r.code == 2);
  INFO(r.err);
  const auto p1 = r.err.find("'cli_test.rows' = -1");
  const auto p2 = r.err.find("'cli_test.outcome' = \"maybe\"");
  const auto p3 = r.err.find("unknown key 'cli_test.limmit'");
  const auto p4 = r.err.find("field 'cli_test.limit'");
  const auto p5 = r.err.find("--set: field 'cli_test.row_sleep_s' = 5");
  REQUIRE(p1 != std::string::npos);
  REQUIRE(p2 != std::string::npos);
  REQUIRE(p3 != std::string::npos);
  REQUIRE(p4 != std::string::npos);
  REQUIRE(p5 != std::string::npos);
  CHECK(p1 < p2);
  CHECK(p2 < p3);
  CHECK(p3 < p4);
  CHECK(p4 < p5);  // the command line's after the file's
  // One "drillsim: error: " line per error.
  std::size_t n = 0;
  for (std::size_t p = r.err.find("drillsim: error: "); p != std::string::npos; p = r.err.find("drillsim: error: ", p + 1)) ++n;
  CHECK(n == 5);
}

TEST_CASE("cli show prints the resolved case, which loads back to the same case", "[app]") {
  register_test_scenes();
  TempDir tmp;
  const std::string file = write_case(tmp.path, "s.toml", "scene = \"cli_test\"\ntitle = \"t\"\n[cli_test]\nrows = 3\n");
  const Result r = cli({"show", file, "--set", "cli_test.limit=2.5"});
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("scene = [\"cli_test\"]\n"));
  CHECK_THAT(r.out, Contains("[cli_test]\nrows = 3\noutcome = \"ok\"  # default\nlimit = 2.5  # --set\n"));
  const Case back = load_case_text(r.out, "shown.toml", {});
  const Case orig = load_case(file, {"cli_test.limit=2.5"});
  CHECK(back.table("cli_test").values_ == orig.table("cli_test").values_);
  CHECK(back.title() == "t");
  // show writes nothing and validates like check.
  CHECK_FALSE(fs::exists(fs::path("out") / "s"));
  CHECK(cli({"show", file, "--set", "cli_test.rows=-3"}).code == 2);
}

TEST_CASE("cli per-command help", "[app]") {
  const Result run = cli({"run", "--help"});
  CHECK(run.code == 0);
  CHECK(run.out.rfind("usage: drillsim run CASE.toml", 0) == 0);
  CHECK_THAT(run.out, Contains("--progress S"));
  CHECK(cli({"help", "plot"}).out.rfind("usage: drillsim plot OUT", 0) == 0);
  CHECK(cli({"show", "--help"}).out.rfind("usage: drillsim show CASE.toml", 0) == 0);
  CHECK(cli({"check", "--help"}).out != cli({"--help"}).out);
  // An option of another command is refused, naming the command.
  const Result t = cli({"check", "x.toml", "--threads", "2"});
  CHECK(t.code == 2);
  CHECK_THAT(t.err, Contains("--threads is not an option of 'check'"));
  const Result p = cli({"plot", (fs::temp_directory_path() / "no_such_run_dir_drillsim").string()});
  CHECK(p.code == 2);
  CHECK_THAT(p.err, Contains("not a run directory"));
}

TEST_CASE("drillsim plot draws a run's figures, the Campbell diagram among them", "[app][plot]") {
  // A small string_stability case (map 6 x 4): plot finds the scene in the file and draws its
  // figures into OUT/plots through analysis/plot.py (Debian's python3 with matplotlib).
  TempDir tmp;
  const fs::path o = tmp.path / "o";
  REQUIRE(exe({"run", data("stability_small.toml"), "--out", o.string(), "--quiet"}).code == 0);
  const Result r = exe({"plot", o.string()});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  for (const char* f : {"campbell.png", "stability_map.png", "stability_point.png"}) {
    INFO(f);
    const std::string png = slurp(o / "plots" / f);
    REQUIRE(png.size() > 1000);
    CHECK(png.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);
    CHECK_THAT(r.out, Contains((o / "plots" / f).string()));
  }
  // A directory without a run: bad input from plot.py, passed on as the exit code.
  fs::create_directories(tmp.path / "empty");
  CHECK(exe({"plot", (tmp.path / "empty").string()}).code == 2);
}
