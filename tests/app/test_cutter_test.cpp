// Scene cutter_test end to end on synthetic records (tests/support/labtest_synth.hpp: known DS,
// SE, noise and a spectral tone) and on bad input. The library's own tests: tests/labtest/.
#include "drillsim/app/cli.hpp"
#include "drillsim/labtest/analysis.hpp"

#include "../support/cli_harness.hpp"
#include "../support/labtest_synth.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace lt = drillsim::labtest;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

using namespace drillsim::test;

// ---------------------------------------------------------------------------------------------
// Running the executable

using drillsim::test::Result;
using drillsim::test::slurp;
using drillsim::test::TempDir;
Result run_exe(const std::vector<std::string>& args) { return drillsim::test::exe(args); }

/// A case with one [[cutter_test.test]] per (file, rpm); extra lines go into [cutter_test].
std::string write_case(const fs::path& dir,
                       const std::vector<std::pair<std::string, double>>& tests,
                       const std::string& extra = "", const std::string& columns = "") {
  std::ostringstream s;
  s << "scene = \"cutter_test\"\n[cutter_test]\n"
    << (extra.find("cutoff_Hz") == std::string::npos ? "cutoff_Hz = 10.0\n" : "") << extra << "\n";
  s << "[cutter_test.cutter]\ndiameter_m = 0.016\nchamfer_m = 0.0004064\nback_rake_deg = 20.0\n";
  s << "[cutter_test.columns]\n" << columns << "\n";
  for (const auto& [file, rpm] : tests)
    s << "[[cutter_test.test]]\nfile = \"" << file << "\"\nrpm = " << rpm << "\n";
  const fs::path p = dir / "case.toml";
  std::ofstream(p) << s.str();
  return p.string();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The scene through the executable

TEST_CASE("drillsim run cutter_test recovers DS, SE and the rate hardening, flags the tone",
          "[app][cutter_test]") {
  // Three tests with DS = 150 MPa (1 + 0.25 (rpm/60 - 1)), SE = 120 MPa, 20 N white noise; the
  // 60 rpm record carries a 37 Hz tone of 15 N on Fn. 99 % intervals must hold the truth.
  TempDir tmp;
  std::vector<std::pair<std::string, double>> tests;
  const std::vector<double> rpms{30, 60, 120};
  for (std::size_t k = 0; k < rpms.size(); ++k) {
    Synth s;
    s.rpm = rpms[k];
    s.fs = 400;
    s.revs = 6;
    s.ds = 150e6 * (1 + 0.25 * (s.rpm / 60 - 1));
    s.seed = 11 + static_cast<unsigned>(k);
    if (s.rpm == 60) {
      s.tone_Hz = 37;
      s.tone_amp = 15;
    }
    const std::string name = "rec_" + std::to_string(static_cast<int>(s.rpm)) + ".csv";
    write_csv(tmp.path / name, synth(s));
    tests.push_back({name, s.rpm});
  }
  const std::string file = write_case(tmp.path, tests, "confidence = 0.99\n");
  const fs::path out = tmp.path / "out";
  const Result r = run_exe({"run", file, "--out", out.string(), "--quiet"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "summary.json"))["cutter_test"];
  REQUIRE(j["tests"] == 3.0);
  for (std::size_t k = 0; k < rpms.size(); ++k) {
    char key[16];
    std::snprintf(key, sizeof key, "test_%02zu", k);
    const auto& t = j[key];
    const double ds_true = 150e6 * (1 + 0.25 * (rpms[k] / 60 - 1));
    INFO(key << ": DS " << t["drilling_strength_Pa"] << " +- " << t["drilling_strength_ci_Pa"]
             << ", SE " << t["specific_energy_Pa"] << " +- " << t["specific_energy_ci_Pa"]);
    CHECK(std::fabs(t["drilling_strength_Pa"].get<double>() - ds_true) <=
          t["drilling_strength_ci_Pa"].get<double>());
    CHECK(std::fabs(t["specific_energy_Pa"].get<double>() - 120e6) <=
          t["specific_energy_ci_Pa"].get<double>());
    CHECK(t["drilling_strength_ci_Pa"].get<double>() < 0.02 * ds_true);
    CHECK(t["noise_normal"] == true);
    if (rpms[k] == 60) {
      CHECK(t["tone"] == true);
      CHECK(t["tone_channel"] == "fn");
      CHECK(t["tone_frequency_Hz"].get<double>() == Approx(37.0).margin(400.0 / 256));
    } else {
      CHECK(t["tone"] == false);
    }
  }
  const auto& rate = j["rate"];
  const double slope = 150e6 * 0.25 / 60;
  INFO("DS slope " << rate["drilling_strength_Pa_per_rpm"] << " +- "
                   << rate["drilling_strength_Pa_per_rpm_ci"]);
  CHECK(std::fabs(rate["drilling_strength_Pa_per_rpm"].get<double>() - slope) <=
        rate["drilling_strength_Pa_per_rpm_ci"].get<double>());
  CHECK(std::fabs(rate["specific_energy_Pa_per_rpm"].get<double>()) <=
        rate["specific_energy_Pa_per_rpm_ci"].get<double>());
  CHECK(rate["aggressiveness_per_rpm"].get<double>() < 0);  // falling characteristic (§2.2)
  CHECK(j["calibration"]["ds_ratio"].get<double>() == Approx(1.25).epsilon(0.01));
  CHECK(j["calibration"]["rate_sensitivity"].get<double>() == Approx(0.25).margin(0.02));

  hid_t f = H5Fopen((out / "case.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  for (const char* d :
       {"/cutter_test/test_00/series/fn_N", "/cutter_test/test_01/blocks/aoc_m2",
        "/cutter_test/test_01/noise/fn/psd_N2_Hz", "/cutter_test/rate/drilling_strength_Pa",
        "/cutter_test/rate/fit/drilling_strength/linear_slope"})
    CHECK(H5Lexists(f, d, H5P_DEFAULT) > 0);
  H5Fclose(f);
}

TEST_CASE("drillsim run cutter_test reads HDF5 records", "[app][cutter_test]") {
  TempDir tmp;
  Synth s;
  s.fs = 300;
  const Columns c = synth(s);
  const fs::path h5 = tmp.path / "rec.h5";
  {
    hid_t f = H5Fcreate(h5.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t g = H5Gcreate2(f, "/test", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t n = static_cast<hsize_t>(c.t.size());
    const std::vector<std::pair<const char*, const Eigen::VectorXd*>> cols{
        {"t", &c.t}, {"z", &c.disp_mm}, {"a", &c.angle_deg}, {"fn", &c.fn}, {"ft", &c.ft}};
    for (const auto& [name, v] : cols) {
      hid_t sp = H5Screate_simple(1, &n, nullptr);
      hid_t d = H5Dcreate2(g, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v->data());
      H5Dclose(d);
      H5Sclose(sp);
    }
    H5Gclose(g);
    H5Fclose(f);
  }
  const std::string cols =
      "time = \"t\"\ndisplacement = \"z\"\nrotation = \"a\"\naxial = \"fn\"\ntangential = \"ft\"\n"
      "radial = \"\"\nh5_group = \"/test\"\n";
  const std::string file = write_case(tmp.path, {{"rec.h5", 60}}, "", cols);
  const Result r = run_exe({"run", file, "--out", (tmp.path / "o").string(), "--quiet"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto t =
      nlohmann::json::parse(slurp(tmp.path / "o" / "summary.json"))["cutter_test"]["test_00"];
  CHECK(t["drilling_strength_Pa"].get<double>() == Approx(150e6).epsilon(0.01));
  CHECK(t["specific_energy_Pa"].get<double>() == Approx(120e6).epsilon(0.01));

  const std::string bad = write_case(tmp.path, {{"rec.h5", 60}}, "", "h5_group = \"/test\"\n");
  const Result e = run_exe({"check", bad});
  CHECK(e.code == 2);
  CHECK_THAT(
      e.err,
      Contains("rec.h5: dataset 'time_s' (cutter_test.columns.time) is missing: allowed one of "
               "the datasets present: a, fn, ft, t, z"));
}

TEST_CASE("drillsim cutter_test rejects bad records with exit code 2", "[app][cutter_test]") {
  TempDir tmp;
  Synth s;
  s.fs = 100;
  s.revs = 4;
  const Columns good = synth(s);
  auto run_bad = [&](const std::string& name, const Columns& c, const std::string& extra = "",
                     const std::string& header =
                         "time_s,displacement_mm,angle_deg,fn_N,ft_N,fr_N") {
    write_csv(tmp.path / name, c, header);
    const std::string file = write_case(tmp.path, {{name, s.rpm}}, extra);
    const fs::path out = tmp.path / ("out_" + name);
    const Result r = run_exe({"run", file, "--out", out.string()});
    CHECK(r.code == 2);
    CHECK_FALSE(fs::exists(out));  // nothing written for bad input
    CHECK_THAT(r.err, Contains("drillsim: error: "));
    return r.err;
  };
  const std::string rec = (tmp.path / "").string();

  SECTION("missing column") {
    const std::string err =
        run_bad("missing.csv", good, "", "time_s,displacement_mm,angle_deg,fn_N,Ft,fr_N");
    CHECK_THAT(
        err,
        Contains(rec + "missing.csv: column 'ft_N' (cutter_test.columns.tangential) is missing: "
                       "allowed one of the columns present: time_s, displacement_mm, angle_deg, "
                       "fn_N, Ft, fr_N"));
  }
  SECTION("non-monotonic time") {
    Columns c = good;
    c.t[40] = c.t[38];
    const std::string err = run_bad("time.csv", c);
    CHECK_THAT(
        err,
        Contains(rec +
                 "time.csv: line 43, column 'time_s' = 0.38 is not after the previous time 0.39: "
                 "allowed strictly increasing times [s]"));
  }
  SECTION("NaN value") {
    Columns c = good;
    c.fn[57] = std::nan("");
    const std::string err = run_bad("nan.csv", c);
    CHECK_THAT(
        err,
        Contains(
            rec +
            "nan.csv: line 60, column 'fn_N' = nan is not finite: allowed a finite number [N]"));
  }
  SECTION("not a number") {
    write_csv(tmp.path / "text.csv", good);
    std::string body = slurp(tmp.path / "text.csv");
    body.replace(body.find("\n0.05,"), 6, "\nabc,");
    std::ofstream(tmp.path / "text.csv") << body;
    const std::string file = write_case(tmp.path, {{"text.csv", s.rpm}});
    const Result r = run_exe({"check", file});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("text.csv: line 8, column 'time_s' = 'abc' is not a number: allowed "
                               "a finite number [s]"));
  }
  SECTION("fewer than two revolutions") {
    Synth sh = s;
    sh.revs = 1.5;
    const std::string err = run_bad("short.csv", synth(sh));
    CHECK_THAT(
        err,
        Contains(
            rec +
            "short.csv: column 'angle_deg' (cutter_test.columns.rotation) covers 1.5 "
            "revolutions after the first contact: allowed at least 3 (cutter_test.drop_revolutions "
            "= 1 dropped, then 2 regression blocks at 1 per revolution)"));
  }
  SECTION("cutoff above the Nyquist frequency") {
    const std::string err = run_bad("nyquist.csv", good, "cutoff_Hz = 60.0\n");
    CHECK_THAT(
        err,
        Contains(
            "case.toml: field 'cutter_test.cutoff_Hz' = 60 is out of range: allowed < 50 [Hz], the "
            "Nyquist frequency of " +
            rec + "nyquist.csv (sampled at 100 Hz)"));
    // The same through --set, named as such.
    write_csv(tmp.path / "ok.csv", good);
    const Result r = run_exe(
        {"check", write_case(tmp.path, {{"ok.csv", s.rpm}}), "--set", "cutter_test.cutoff_Hz=50"});
    CHECK(r.code == 2);
    CHECK_THAT(
        r.err,
        Contains("--set: field 'cutter_test.cutoff_Hz' = 50 is out of range: allowed < 50 [Hz]"));
  }
  SECTION("rotation speed inconsistent with the test's rpm") {
    write_csv(tmp.path / "rpm.csv", good);
    const std::string file = write_case(tmp.path, {{"rpm.csv", 6.0}});
    const Result r = run_exe({"check", file});
    CHECK(r.code == 2);
    CHECK_THAT(
        r.err,
        Contains(
            "rpm.csv: column 'angle_deg' (cutter_test.columns.rotation) gives a mean rock speed of "
            "60 rev/min: allowed within 25 % of cutter_test.test[0].rpm = 6 rev/min"));
  }
  SECTION("missing record file and missing rpm") {
    const std::string file = write_case(tmp.path, {{"nope.csv", 60}});
    const Result r = run_exe({"check", file});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains(rec + "nope.csv: cannot read record: No such file or directory"));
    std::ofstream(tmp.path / "norpm.toml")
        << "scene = \"cutter_test\"\n[[cutter_test.test]]\nfile = \"x.csv\"\n";
    const Result m = run_exe({"check", (tmp.path / "norpm.toml").string()});
    CHECK(m.code == 2);
    CHECK_THAT(
        m.err,
        Contains("norpm.toml: field 'cutter_test.test[0].rpm' is missing: allowed the nominal rock "
                 "speed in (0, 10000] [rev/min]"));
  }
}
