// DEM lab scenes (dem_ucs, dem_biaxial) through the CLI on a tiny specimen, the specimen file
// round trip and cache, thread-count independence of the outputs, the ParaView snapshots, the
// and bad input (the evaluation functions: tests/dem/test_lab_fits.cpp) (exit code 2 with a message naming the field).
#include "drillsim/h5/h5.hpp"
#include "../../app/scenes/dem_specimen.hpp"
#include "drillsim/dem/lab_fits.hpp"

#include "../support/cli_harness.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

using namespace drillsim::app;
namespace h5 = drillsim::h5;
namespace dem = drillsim::dem;
namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {

const fs::path kTiny = fs::path(DRILLSIM_SOURCE_DIR) / "tests" / "app" / "data" / "dem_tiny" / "ucs_tiny.toml";

using drillsim::test::exe;
using drillsim::test::quoted;
using drillsim::test::Result;
using drillsim::test::slurp;
using drillsim::test::TempDir;

/// Run the tiny case into dir/name with the specimen cache in dir/cache.
Result run_tiny(const fs::path& dir, const std::string& name, std::vector<std::string> sets = {},
                const std::string& env = {}) {
  std::vector<std::string> a{"run", kTiny.string(), "--quiet", "--out", (dir / name).string(), "--set",
                             "specimen.cache_dir=" + (dir / "cache").string()};
  for (const auto& s : sets) a.insert(a.end(), {"--set", s});
  return exe(a, env);
}

nlohmann::json summary(const fs::path& run) { return nlohmann::json::parse(slurp(run / "summary.json")); }

/// Every dataset under root as raw bytes (path → bytes), for bitwise comparisons.
std::map<std::string, std::string> datasets(const fs::path& file, const std::string& root, const std::string& skip) {
  std::map<std::string, std::string> out;
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  struct Ctx {
    hid_t f;
    std::string root, skip;
    std::map<std::string, std::string>* out;
  } ctx{f, root, skip, &out};
  auto visit = [](hid_t, const char* name, const H5O_info_t* info, void* data) -> herr_t {
    auto& c = *static_cast<Ctx*>(data);
    const std::string path = "/" + std::string(name);
    if (info->type != H5O_TYPE_DATASET || path.rfind(c.root, 0) != 0 || path.find(c.skip) != std::string::npos) return 0;
    hid_t d = H5Dopen2(c.f, path.c_str(), H5P_DEFAULT);
    hid_t t = H5Dget_type(d);
    std::string bytes;
    if (H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) > 0) {
      char* s = nullptr;
      hid_t mt = H5Tcopy(H5T_C_S1);
      H5Tset_size(mt, H5T_VARIABLE);
      H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, &s);
      bytes = s ? s : "";
      H5free_memory(s);
      H5Tclose(mt);
    } else {
      hid_t sp = H5Dget_space(d);
      const hssize_t np = H5Sget_simple_extent_npoints(sp);
      bytes.assign(static_cast<std::size_t>(np) * H5Tget_size(t), '\0');
      if (np > 0) H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
      H5Sclose(sp);
    }
    (*c.out)[path] = bytes;
    H5Tclose(t);
    H5Dclose(d);
    return 0;
  };
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, visit, &ctx, H5O_INFO_BASIC);  // HDF5 1.10 API
  H5Fclose(f);
  return out;
}

void require_identical(const std::map<std::string, std::string>& a, const std::map<std::string, std::string>& b) {
  REQUIRE(a.size() == b.size());
  REQUIRE(a.size() > 20u);
  for (const auto& [k, v] : a) {
    INFO("dataset " << k);
    REQUIRE(b.count(k) == 1u);
    CHECK(b.at(k) == v);
  }
}

std::vector<double> column(const std::vector<double>& m, std::size_t cols, std::size_t c) {
  std::vector<double> out;
  for (std::size_t k = c; k < m.size(); k += cols) out.push_back(m[k]);
  return out;
}

}  // namespace

TEST_CASE("dem_ucs tiny run: positive peak and modulus, the curve's initial slope is the modulus", "[app][dem]") {
  TempDir t;
  const Result r = run_tiny(t.path, "run");
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto s = summary(t.path / "run");
  REQUIRE(s["status"] == "complete");
  const auto& u = s["dem_ucs"];
  const double ucs = u["ucs_Pa"], et = u["youngs_modulus_tangent_Pa"], es = u["youngs_modulus_secant_Pa"];
  CHECK(std::isfinite(ucs));
  CHECK(ucs > 0);
  CHECK(std::isfinite(et));
  CHECK(et > 0);
  CHECK(es > 0);
  CHECK(u["specimen_source"] == "generated");
  CHECK(u["stop_reason"] == "post-peak drop");
  CHECK(static_cast<double>(u["particle_steps_per_s"]) > 0);
  // The reported tangent is the least-squares slope over the pre-peak points with q in
  // [0.3, 0.7] of the peak (refitted here: same definition, 1e-9); the initial slope over
  // [0.1, 0.5] matches it within 10 %: pre-peak microcracking softens a 5 mm specimen's curve
  // by a few per cent (5.8 % on this seed), more than rounding-level changes of the contact
  // arithmetic move it.
  h5::Handle f = h5::open_file((t.path / "run" / "ucs_tiny.h5").string(), h5::Mode::Read);
  const auto dims = h5::shape(f.get(), "/dem_ucs/test_0/series");
  REQUIRE(dims.size() == 2u);
  const auto m = h5::read_f64(f.get(), "/dem_ucs/test_0/series");
  const auto ea = column(m, dims[1], 2), q = column(m, dims[1], 6);
  const std::size_t ipk = static_cast<std::size_t>(std::max_element(q.begin(), q.end()) - q.begin());
  CHECK(q[ipk] == Approx(ucs).epsilon(1e-12));
  auto window_slope = [&](double lo, double hi) {
    std::vector<double> x, y;
    for (std::size_t k = 0; k <= ipk; ++k)
      if (q[k] >= lo * q[ipk] && q[k] <= hi * q[ipk]) x.push_back(ea[k]), y.push_back(q[k]);
    REQUIRE(x.size() >= 10u);
    return dem::ls_slope(x, y);
  };
  CHECK(window_slope(0.3, 0.7) == Approx(et).epsilon(1e-9));
  const double slope = window_slope(0.1, 0.5);
  INFO("initial slope " << slope << " Pa, reported tangent " << et << ", secant " << es);
  CHECK(slope == Approx(et).epsilon(0.10));
  CHECK(slope == Approx(es).epsilon(0.10));
}

TEST_CASE("specimen files: the save/load round trip is exact", "[app][dem]") {
  TempDir t;
  dem::SpecimenParams sp;
  sp.width_m = 0.005;
  sp.height_m = 0.005;
  sp.seed = 11;
  sp.confining_pressure_Pa = 5e6;
  dem::ContactModel cm;
  cm.bond.enabled = true;
  cm.rolling.model = dem::RollingParams::Model::Tergeist;
  const dem::GeneratedSpecimen g = dem::generate_specimen(sp, cm);
  REQUIRE(g.specimen.size() > 50u);
  REQUIRE(!g.specimen.bonds.empty());
  REQUIRE(!g.specimen.contacts.empty());
  SpecimenInfo info;
  info.parameters = specimen_parameters_text(sp, cm);
  info.hash = fnv1a_hex(info.parameters);
  info.porosity = g.porosity;
  info.coordination = g.coordination;
  const std::string path = (t.path / "sub" / "s.h5").string();
  save_specimen(path, g.specimen, info);
  SpecimenInfo back;
  const dem::Specimen s = load_specimen(path, &back);
  const dem::Specimen& a = g.specimen;
  CHECK(s.x == a.x);
  CHECK(s.y == a.y);
  CHECK(s.radius == a.radius);
  CHECK(s.theta == a.theta);
  CHECK(s.density == a.density);
  CHECK(s.vx == a.vx);
  CHECK(s.vy == a.vy);
  CHECK(s.omega == a.omega);
  CHECK(s.flags == a.flags);
  CHECK(s.group == a.group);
  REQUIRE(s.bonds.size() == a.bonds.size());
  for (std::size_t k = 0; k < a.bonds.size(); ++k) {
    const auto &p = a.bonds[k], &q = s.bonds[k];
    CHECK((p.i == q.i && p.j == q.j && p.intact == q.intact));
    CHECK((p.sigma_c_Pa == q.sigma_c_Pa && p.tau_c_Pa == q.tau_c_Pa));
    CHECK((p.state.fn_N == q.state.fn_N && p.state.fs_N == q.state.fs_N && p.state.m_Nm == q.state.m_Nm));
  }
  REQUIRE(s.contacts.size() == a.contacts.size());
  for (std::size_t k = 0; k < a.contacts.size(); ++k) {
    const auto &p = a.contacts[k], &q = s.contacts[k];
    CHECK((p.i == q.i && p.j == q.j && p.fs_N == q.fs_N && p.delta_max_m == q.delta_max_m && p.moment_N_m == q.moment_N_m));
  }
  CHECK(back.parameters == info.parameters);
  CHECK(back.hash == info.hash);
  CHECK(back.porosity == info.porosity);
  // The hash keys the generating parameters: any change gives another key, threads none.
  dem::SpecimenParams sp2 = sp;
  sp2.seed = 12;
  CHECK(fnv1a_hex(specimen_parameters_text(sp2, cm)) != info.hash);
  sp2 = sp;
  sp2.threads = 2;
  CHECK(fnv1a_hex(specimen_parameters_text(sp2, cm)) == info.hash);
  dem::ContactModel cm2 = cm;
  cm2.bond.tensile_strength_Pa.mean = 126e6;
  CHECK(fnv1a_hex(specimen_parameters_text(sp, cm2)) != info.hash);
  CHECK_THROWS_WITH(load_specimen((t.path / "none.h5").string()), Contains("does not exist"));
}

TEST_CASE("dem_ucs: a reused (cached) specimen gives bitwise identical results", "[app][dem]") {
  TempDir t;
  const Result a = run_tiny(t.path, "a"), b = run_tiny(t.path, "b");
  INFO(a.err << b.err);
  REQUIRE(a.code == 0);
  REQUIRE(b.code == 0);
  CHECK(summary(t.path / "a")["dem_ucs"]["specimen_source"] == "generated");
  CHECK(summary(t.path / "b")["dem_ucs"]["specimen_source"] == "cache");
  require_identical(datasets(t.path / "a" / "ucs_tiny.h5", "/dem_ucs", "/cost"),
                    datasets(t.path / "b" / "ucs_tiny.h5", "/dem_ucs", "/cost"));
  // A named specimen file is loaded as it is, and also gives the same results.
  const std::string file = summary(t.path / "a")["dem_ucs"]["specimen_file"];
  const Result c = run_tiny(t.path, "c", {"specimen.file=" + file, "specimen.cache_dir=/nonexistent"});
  INFO(c.err);
  REQUIRE(c.code == 0);
  CHECK(summary(t.path / "c")["dem_ucs"]["specimen_source"] == "file");
  require_identical(datasets(t.path / "a" / "ucs_tiny.h5", "/dem_ucs", "/cost"),
                    datasets(t.path / "c" / "ucs_tiny.h5", "/dem_ucs", "/cost"));
}

TEST_CASE("dem_biaxial: 1 and 2 threads give bitwise identical HDF5 results", "[app][dem]") {
  TempDir t;
  const std::vector<std::string> sets{"scene=dem_biaxial", "biaxial.confining_pressures_Pa=[0, 10e6]",
                                      "loading.max_strain=0.0015"};
  std::vector<std::string> s1 = sets, s2 = sets;
  s1.push_back("dem.threads=1");
  s2.push_back("dem.threads=2");
  // Passive OpenMP waiting: on shared (CI) cores libgomp's spin-wait makes each of the ~10^4 tiny
  // parallel steps cost a scheduler slice; the results do not depend on it.
  const Result a = run_tiny(t.path, "t1", s1), b = run_tiny(t.path, "t2", s2, "OMP_WAIT_POLICY=PASSIVE ");
  INFO(a.err << b.err);
  REQUIRE(a.code == 0);
  REQUIRE(b.code == 0);
  const auto sa = summary(t.path / "t1"), sb = summary(t.path / "t2");
  CHECK(sa["dem_biaxial"]["threads"] == 1.0);
  CHECK(sb["dem_biaxial"]["threads"] == 2.0);
  CHECK(sa["dem_biaxial"]["test_1"]["confining_pressure_Pa"] == 10e6);
  require_identical(datasets(t.path / "t1" / "ucs_tiny.h5", "/dem_biaxial", "/cost"),
                    datasets(t.path / "t2" / "ucs_tiny.h5", "/dem_biaxial", "/cost"));
}

TEST_CASE("dem_ucs: --threads N reaches the simulation unless the case names dem.threads", "[app][dem]") {
  TempDir t;
  auto run = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> a{"run", kTiny.string(), "--quiet", "--out", (t.path / name).string(), "--set",
                               "specimen.cache_dir=" + (t.path / "cache").string(), "--set", "loading.max_strain=0.001"};
    a.insert(a.end(), extra.begin(), extra.end());
    return exe(a, "OMP_WAIT_POLICY=PASSIVE ");
  };
  const Result none = run("none", {}), given = run("given", {"--threads", "2"}),
               named = run("named", {"--threads", "2", "--set", "dem.threads=1"});
  INFO(none.err << given.err << named.err);
  REQUIRE(none.code == 0);
  REQUIRE(given.code == 0);
  REQUIRE(named.code == 0);
  CHECK(summary(t.path / "none")["dem_ucs"]["threads"] == 1.0);   // no --threads: one thread
  CHECK(summary(t.path / "given")["dem_ucs"]["threads"] == 2.0);  // --threads 2 reaches the DEM
  CHECK(summary(t.path / "named")["dem_ucs"]["threads"] == 1.0);  // the case's dem.threads wins
  // and the thread count changes nothing
  require_identical(datasets(t.path / "none" / "ucs_tiny.h5", "/dem_ucs", "/cost"),
                    datasets(t.path / "given" / "ucs_tiny.h5", "/dem_ucs", "/cost"));
}

TEST_CASE("dem snapshots: the XDMF file references datasets that exist with the right shapes", "[app][dem]") {
  TempDir t;
  // A confined test (pressure boundary, drift correction) with and without snapshots.
  const std::vector<std::string> sets{"scene=dem_biaxial", "biaxial.confining_pressures_Pa=[10e6]",
                                      "loading.max_strain=0.001"};
  std::vector<std::string> with = sets;
  with.push_back("dem.snapshot_every_steps=10000");
  const Result r = run_tiny(t.path, "s", with), n = run_tiny(t.path, "n", sets);
  INFO(r.err << n.err);
  REQUIRE(r.code == 0);
  REQUIRE(n.code == 0);
  // Writing snapshots does not change the results.
  require_identical(datasets(t.path / "s" / "ucs_tiny.h5", "/dem_biaxial", "/cost"),
                    datasets(t.path / "n" / "ucs_tiny.h5", "/dem_biaxial", "/cost"));
  const auto s = summary(t.path / "s");
  const std::string xmf_name = s["dem_biaxial"]["snapshots_xmf"], h5_name = s["dem_biaxial"]["snapshots_h5"];
  const fs::path xmf = t.path / "s" / xmf_name;
  REQUIRE(fs::exists(xmf));
  const std::string text = slurp(xmf);
  CHECK_THAT(text, Contains("CollectionType=\"Temporal\""));
  CHECK_THAT(text, Contains("TopologyType=\"Polyvertex\""));
  CHECK_THAT(text, Contains("TopologyType=\"Polyline\""));
  h5::Handle f = h5::open_file((t.path / "s" / h5_name).string(), h5::Mode::Read);
  const std::regex item("<DataItem Dimensions=\"([0-9 ]+)\"[^>]*>([^:<]+):([^<]+)</DataItem>");
  std::size_t items = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), item); it != std::sregex_iterator(); ++it) {
    const std::string dims = (*it)[1], file = (*it)[2], path = (*it)[3];
    INFO("DataItem " << file << ":" << path << " [" << dims << "]");
    CHECK(file == h5_name);
    REQUIRE(h5::exists(f.get(), path));
    std::vector<hsize_t> want;
    std::istringstream ds(dims);
    for (hsize_t d; ds >> d;) want.push_back(d);
    CHECK(h5::shape(f.get(), path) == want);
    ++items;
  }
  const std::regex time("<Time Value=\"([^\"]+)\"/>");
  const auto times = std::distance(std::sregex_iterator(text.begin(), text.end(), time), std::sregex_iterator());
  const double snaps = s["dem_biaxial"]["snapshots"];
  CHECK(static_cast<double>(times) == snaps);
  CHECK(snaps >= 3);
  CHECK(items == static_cast<std::size_t>(times) * 12u);  // 10 particle (kinematic incl.) + 2 bond items per step
}

TEST_CASE("dem scenes reject bad input with exit code 2 naming the field", "[app][dem]") {
  TempDir t;
  struct Bad {
    std::string set, field, text;
  };
  const std::vector<Bad> bad{
      {"rock.radius_m=-3e-4", "'rock.radius_m' = -3e-04", "(0, 0.1]"},
      {"rock.radius_spread_m=4e-4", "'rock.radius_spread_m' = 4e-04", "every draw must be > 0"},
      {"specimen.target_porosity=0.05", "'specimen.target_porosity' = 0.05", "[0.10, 0.30]"},
      {"dem.time_step_s=1e-7", "'dem.time_step_s' = 1e-07", "critical time step"},
      {"dem.time_step_factor=1.5", "'dem.time_step_factor' = 1.5", "(0, 1]"},
      {"rock.contact_modulus_Pa=0", "'rock.contact_modulus_Pa' = 0", "out of range"},
      {"rock.bond_modulus_Pa=0", "'rock.bond_modulus_Pa' = 0", "out of range"},
      {"rock.bond_tensile_strength_Pa=-1.25e8", "'rock.bond_tensile_strength_Pa' = -125000000", "out of range"},
      {"rock.bond_shear_strength_Pa=-1e6", "'rock.bond_shear_strength_Pa' = -1000000", "out of range"},
      {"rock.bond_tensile_strength_spread_Pa=6e7", "'rock.bond_tensile_strength_spread_Pa' = 60000000", "> 0"},
      {"rock.rate_model=E", "'rock.rate_model'", "one of: none, C, D"},
      {"rock.rate_model=D", "'rock.rate_model'", "elastoplastic"},
      {"specimen.width_m=0.002", "'specimen.width_m' = 0.002", "largest radius"},
  };
  for (const Bad& b : bad) {
    const Result r = run_tiny(t.path, "bad", {b.set});
    INFO("--set " << b.set << "\nstderr: " << r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains(b.field));
    CHECK_THAT(r.err, Contains(b.text));
    CHECK_THAT(r.err, Contains("ucs_tiny.toml") || Contains("--set"));
    CHECK_FALSE(fs::exists(t.path / "bad"));  // found before any output is written
  }
  // A porosity target in the allowed range that the packing cannot reach is found by the
  // generation: still exit code 2, with the porosity the packing jams at.
  const Result r = run_tiny(t.path, "jam", {"specimen.target_porosity=0.28"});
  INFO(r.err);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("'specimen.target_porosity' = 0.28"));
  CHECK_THAT(r.err, Contains("jams at porosity"));
}
