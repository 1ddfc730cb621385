// The force map's errors through the scenes (drillsim executable): a noisy analytic map records
// its error model; torque_curve's linearised slope error agrees with the sampled one; the
// string_stability verdict is consistent with its own critical slope and SE; bad standard
// errors and a required-but-missing error model are refused (exit 2) before any output;
// bit_compare of a bit against itself gives a zero slope difference and P = 1/2.
#include "../../app/scenes/coupling_case.hpp"
#include "../support/cli_harness.hpp"
#include "drillsim/coupling/uncertainty.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>

#include <filesystem>

using namespace drillsim;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;
using drillsim::test::exe;
using drillsim::test::Result;
using drillsim::test::slurp;
using drillsim::test::TempDir;

namespace {
const fs::path kCases = fs::path(DRILLSIM_SOURCE_DIR) / "cases";
const std::string kSharp = (kCases / "bits" / "pdc_8.5in_5blade_sharp.toml").string();
const std::string kExact = (kCases / "maps" / "synthetic_rate_map.h5").string();

nlohmann::json summary(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json")); }

// A noisy analytic map (3 % pseudo-noise, reported as the SE), sharp cutters only.
std::string noisy_map(TempDir& t) {
  const std::string c = t.file("m.toml",
                               "scene = \"force_map\"\n[force_map]\nspeed_m_s = [0.05, 0.3, 0.8, 2.0]\n"
                               "doc_m = [0.1e-3, 0.5e-3, 1.5e-3]\nwear_m = [0.0]\nseed = 11\nmap_file = \"noisy.h5\"\n"
                               "[force_map.analytic]\nrate_sensitivity = 0.5\nnoise_rel = 0.03\n");
  const Result r = exe({"run", c, "--out", t / "m", "--quiet"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  return (t.path / "m" / "noisy.h5").string();
}

std::string string_case(const std::string& map, const std::string& extra = {}) {
  return "scene = \"string_stability\"\n"
         "[[string.section]]\nlength_m = 600.0\nod_m = 0.127\nid_m = 0.1086\nmax_element_m = 20.0\n"
         "[[string.section]]\nlength_m = 100.0\nod_m = 0.1715\nid_m = 0.0714\nmax_element_m = 2.0\n"
         "[top_drive]\nrpm = 60.0\nkp_N_m_s = 300.0\nki_N_m = 1400.0\n[axial]\nwob_N = 100e3\n"
         "[bit]\nradius_m = 0.10795\nblades = 5\n"
         "[bit_rock]\nlaw = \"map\"\nmap_file = \"" + map + "\"\nbit_file = \"" + kSharp +
         "\"\nmap_speed_high = \"linear\"\nmap_speed_low = \"linear\"\nmap_doc_low = \"origin\"\nmap_doc_high = \"linear\"\n" +
         extra + "[damping]\ntorsional_ratios = [0.005]\n"
                 "[stability]\nmethod = \"full\"\nrpm_count = 4\nwob_count = 3\nreport_modes = 5\n";
}
}  // namespace

TEST_CASE("map errors through torque_curve and string_stability", "[coupling][cli][uncertainty]") {
  TempDir t;
  const std::string map = noisy_map(t);
  const coupling::ForceMapData m = app::read_map_file(map, "test");
  CHECK(m.provenance.error_model == "pseudo_noise");
  CHECK(m.has_errors());

  // torque_curve: the linearised slope SE and the sampled one (2000 realisations, 1.6 % sampling
  // error of an sd) agree within 10 % at 3 % node errors.
  const std::string tc = t.file("tc.toml", "scene = \"torque_curve\"\n[bit]\nradius_m = 0.10795\nblades = 5\n"
                                           "[bit_rock]\nlaw = \"map\"\nmap_file = \"" + map + "\"\nbit_file = \"" + kSharp +
                                               "\"\nmap_speed_high = \"linear\"\nmap_speed_low = \"linear\"\n"
                                               "map_doc_low = \"origin\"\nmap_doc_high = \"linear\"\n"
                                               "[torque_curve]\nrpm_count = 5\nwob_N = [60e3, 100e3]\nes_count = 3\n"
                                               "point_rpm = 60.0\npoint_wob_N = 100e3\n");
  REQUIRE(exe({"run", tc, "--out", t / "lin", "--quiet"}).code == 0);
  REQUIRE(exe({"run", tc, "--out", t / "smp", "--quiet", "--set", "bit_rock.map_error_method=sampled", "--set",
               "bit_rock.map_error_samples=2000"})
              .code == 0);
  const auto a = summary(t / "lin")["torque_curve"], b = summary(t / "smp")["torque_curve"];
  const double se = a["slope_se_N_m_s"];
  INFO("slope " << a["slope_N_m_s"].get<double>() << " +- " << se << " (sampled " << b["slope_se_N_m_s"].get<double>() << ")");
  REQUIRE(se > 0);
  CHECK(b["slope_se_N_m_s"].get<double>() == Approx(se).epsilon(0.10));
  CHECK(b["tob_se_N_m"].get<double>() == Approx(a["tob_se_N_m"].get<double>()).epsilon(0.10));
  // Planning: the replicates for a target SE follow 1/sqrt(n).
  CHECK(a["planning"]["replicates_for_sign_at_2se"].get<double>() ==
        std::max(1.0, std::ceil(std::pow(se / (std::abs(a["slope_N_m_s"].get<double>()) / 2), 2))));
  CHECK(a["coverage_outside_map"].get<double>() >= 0.0);

  // string_stability: the operating point's p_unstable is Φ((s* − ŝ)/SE) of its own critical slope.
  const std::string sc = t.file("s.toml", string_case(map));
  const Result r = exe({"run", sc, "--out", t / "st", "--quiet"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = summary(t / "st")["string_stability"];
  const double p = s["point"]["p_unstable"], crit = s["point"]["critical_slope_N_m_s"];
  const double slope = s["point"]["torque_slope_N_m_s"], sse = s["point"]["slope_se_N_m_s"];
  INFO("p " << p << ", slope " << slope << " +- " << sse << ", critical " << crit);
  CHECK(sse > 0);
  CHECK(p == Approx(coupling::normal_cdf((crit - slope) / sse)).margin(1e-12));
  CHECK(s["error_model"] == "linear");
  CHECK(s["map"]["p_unstable_max"].get<double>() >= 0.0);
  CHECK(s["map"]["p_unstable_max"].get<double>() <= 1.0);
  CHECK(s["map"]["p_unstable_max"].get<double>() >= s["map"]["p_unstable_mean"].get<double>());
}

TEST_CASE("bad map errors are refused before any output", "[coupling][cli][uncertainty]") {
  TempDir t;
  // A map without errors when the case requires them.
  const std::string c = t.file("s.toml", string_case(kExact, "map_errors = \"require\"\n"));
  Result r = exe({"run", c, "--out", t / "o", "--quiet"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("map_errors") && Contains("carries no standard errors"));
  CHECK(!fs::exists(t / "o"));
  // ... and a warning (not a failure) by default.
  r = exe({"run", c, "--out", t / "o2", "--quiet", "--set", "bit_rock.map_errors=use", "--set", "stability.map=false"});
  CHECK(r.code == 0);
  CHECK_THAT(summary(t / "o2")["string_stability"]["warnings"].get<std::string>(), Contains("carries no standard errors"));
  // A negative standard error in the file: exit 2 naming the file and the dataset.
  const fs::path bad = t.path / "bad.h5";
  fs::copy_file(kExact, bad);
  {
    const hid_t f = H5Fopen(bad.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, "/fn_se_N_m", H5P_DEFAULT);
    const hid_t sp = H5Dget_space(d);
    std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp)));
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    v[3] = -1.0;
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(sp);
    H5Dclose(d);
    H5Fclose(f);
  }
  r = exe({"check", t.file("b.toml", string_case(bad.string()))});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("bad.h5") && Contains("fn_se_N_m") && Contains("standard error"));
}

TEST_CASE("bit_compare of a bit against itself on a noisy map: zero difference, P = 1/2", "[coupling][cli][uncertainty]") {
  TempDir t;
  const std::string map = noisy_map(t);
  std::string text = string_case(map);
  text.replace(text.find("scene = \"string_stability\""), 26, "scene = \"bit_compare\"");
  text += "[bit_compare]\ntime_run = false\n[[bit_compare.bit]]\nlabel = \"a\"\nbit_file = \"" + kSharp +
          "\"\n[[bit_compare.bit]]\nlabel = \"b\"\nbit_file = \"" + kSharp + "\"\n";
  const Result r = exe({"run", t.file("bc.toml", text), "--out", t / "bc", "--quiet"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = summary(t / "bc")["bit_compare"];
  const auto p = s["pairs"]["a_vs_b"];
  // The same map's draws move both bits alike: every draw gives the same slope and area.
  CHECK(p["slope_diff_lo_N_m_s"].get<double>() == 0.0);
  CHECK(p["slope_diff_hi_N_m_s"].get<double>() == 0.0);
  CHECK(p["stable_area_diff_lo_rpm_kN"].get<double>() == 0.0);
  CHECK(p["p_more_stable"].get<double>() == 0.5);
  CHECK(s["a"]["slope_se_at_point_N_m_s"].get<double>() > 0);
  CHECK(s["a"]["stable_area_lo_rpm_kN"].get<double>() <= s["a"]["expected_stable_area_rpm_kN"].get<double>() + 1e-9);
  CHECK(s["a"]["stable_area_hi_rpm_kN"].get<double>() >= s["a"]["expected_stable_area_rpm_kN"].get<double>() - 1e-9);
}
