// Output: HDF5 datasets with units, tmp-then-rename, series, summary.json — read back with the
// HDF5 C API and nlohmann_json.
#include "drillsim/app/output.hpp"
#include "drillsim/app/run.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

using namespace drillsim::app;
namespace fs = std::filesystem;

namespace {

/// A fresh directory under the system temp dir, removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    static int n = 0;
    path = fs::temp_directory_path() /
           ("drillsim_test_output_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
    fs::remove_all(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

/// Minimal RAII reader for the test.
struct Id {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Id() {
    if (id >= 0) close(id);
  }
};

std::string read_string_attr(hid_t obj, const char* name) {
  Id a{H5Aopen(obj, name, H5P_DEFAULT), H5Aclose};
  REQUIRE(a.id >= 0);
  Id t{H5Aget_type(a.id), H5Tclose};
  REQUIRE(H5Tis_variable_str(t.id) > 0);
  Id mt{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(mt.id, H5T_VARIABLE);
  H5Tset_cset(mt.id, H5T_CSET_UTF8);
  char* s = nullptr;
  REQUIRE(H5Aread(a.id, mt.id, &s) >= 0);
  std::string out = s ? s : "";
  H5free_memory(s);
  return out;
}

std::vector<std::string> read_strings_attr(hid_t obj, const char* name) {
  Id a{H5Aopen(obj, name, H5P_DEFAULT), H5Aclose};
  REQUIRE(a.id >= 0);
  Id sp{H5Aget_space(a.id), H5Sclose};
  const hssize_t n = H5Sget_simple_extent_npoints(sp.id);
  Id mt{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(mt.id, H5T_VARIABLE);
  H5Tset_cset(mt.id, H5T_CSET_UTF8);
  std::vector<char*> ptrs(static_cast<std::size_t>(n));
  REQUIRE(H5Aread(a.id, mt.id, ptrs.data()) >= 0);
  std::vector<std::string> out;
  for (char* p : ptrs) {
    out.emplace_back(p);
    H5free_memory(p);
  }
  return out;
}

double read_double_attr(hid_t obj, const char* name) {
  Id a{H5Aopen(obj, name, H5P_DEFAULT), H5Aclose};
  REQUIRE(a.id >= 0);
  double v = 0;
  REQUIRE(H5Aread(a.id, H5T_NATIVE_DOUBLE, &v) >= 0);
  return v;
}

std::string read_string_dataset(hid_t file, const char* path) {
  Id d{H5Dopen2(file, path, H5P_DEFAULT), H5Dclose};
  REQUIRE(d.id >= 0);
  Id mt{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(mt.id, H5T_VARIABLE);
  H5Tset_cset(mt.id, H5T_CSET_UTF8);
  char* s = nullptr;
  REQUIRE(H5Dread(d.id, mt.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, &s) >= 0);
  std::string out = s ? s : "";
  H5free_memory(s);
  return out;
}

/// Doubles of a dataset and its shape.
std::vector<double> read_doubles(hid_t file, const char* path, std::vector<hsize_t>* shape) {
  Id d{H5Dopen2(file, path, H5P_DEFAULT), H5Dclose};
  REQUIRE(d.id >= 0);
  Id sp{H5Dget_space(d.id), H5Sclose};
  const int rank = H5Sget_simple_extent_ndims(sp.id);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(sp.id, dims.data(), nullptr);
  if (shape) *shape = dims;
  std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp.id)));
  if (!v.empty()) REQUIRE(H5Dread(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
  return v;
}

std::string dataset_attr(hid_t file, const char* path, const char* attr) {
  Id d{H5Oopen(file, path, H5P_DEFAULT), H5Oclose};
  REQUIRE(d.id >= 0);
  return read_string_attr(d.id, attr);
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  REQUIRE(in.good());
  return nlohmann::json::parse(in);
}

}  // namespace

TEST_CASE("datasets carry units and docs, tmp file renamed on close", "[app]") {
  TempDir tmp;
  const std::string dir = (tmp.path / "run").string();
  {
    Output out(dir, "test");
    CHECK(fs::exists(out.tmp_path()));
    CHECK_FALSE(fs::exists(out.h5_path()));
    CHECK(out.h5_path() == (fs::path(dir) / "test.h5").string());

    Eigen::VectorXd v(3);
    v << 1.0, 2.0, 3.0;
    out.write("/scene/v", v, "m", "a vector");
    Eigen::MatrixXd m(2, 3);
    m << 1, 2, 3, 4, 5, 6;
    out.write("scene/sub/m", m, "N", "a matrix");  // no leading '/', nested groups
    out.write("/scene/list", std::vector<double>{7.0, 8.0}, "s", "a list");
    Eigen::VectorXcd c(2);
    c << std::complex<double>(1, 2), std::complex<double>(3, -4);
    out.write("/scene/modes", c, "rad/s", "eigenvalues");
    out.write_scalar("/scene/x", 4.5, "kg", "a scalar");
    out.write_int("/scene/n", 42, "a count");
    out.write_string("/case/text", "scene = \"x\"\n");
    out.write_strings("/scene/names", {"a", "bb"}, "names");
    out.attr("/", "case_file", "cases/x.toml");
    out.attr("/", "threads", 1.0);
    out.attr_int("/", "count", 3);
    out.attr("/scene", "doc", "the scene group");
    out.write_scalar("/scene/x", 5.5, "kg", "replaced");  // same path: replaced
    out.close("complete", 1.25);
    CHECK(out.is_closed());
    CHECK_FALSE(fs::exists(out.tmp_path()));
    CHECK(fs::exists(out.h5_path()));
    CHECK_THROWS_AS(out.close("complete", 1.0), std::logic_error);
    CHECK_THROWS_AS(out.write_scalar("/late", 1.0, "-", ""), std::logic_error);
  }

  Id f{H5Fopen((fs::path(dir) / "test.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  REQUIRE(f.id >= 0);
  std::vector<hsize_t> shape;
  CHECK(read_doubles(f.id, "/scene/v", &shape) == std::vector<double>{1, 2, 3});
  CHECK(shape == std::vector<hsize_t>{3});
  CHECK(dataset_attr(f.id, "/scene/v", "unit") == "m");
  CHECK(dataset_attr(f.id, "/scene/v", "doc") == "a vector");
  CHECK(read_doubles(f.id, "/scene/sub/m", &shape) == std::vector<double>{1, 2, 3, 4, 5, 6});
  CHECK(shape == std::vector<hsize_t>{2, 3});  // row-major (rows, cols)
  CHECK(dataset_attr(f.id, "/scene/sub/m", "unit") == "N");
  CHECK(read_doubles(f.id, "/scene/list", &shape) == std::vector<double>{7, 8});
  CHECK(read_doubles(f.id, "/scene/modes", &shape) == std::vector<double>{1, 2, 3, -4});
  CHECK(shape == std::vector<hsize_t>{2, 2});
  CHECK_THAT(dataset_attr(f.id, "/scene/modes", "layout"), Catch::Matchers::Contains("re, im"));
  CHECK(read_doubles(f.id, "/scene/x", &shape) == std::vector<double>{5.5});
  CHECK(shape.empty());
  CHECK(dataset_attr(f.id, "/scene/x", "doc") == "replaced");
  CHECK(dataset_attr(f.id, "/scene/n", "unit") == "-");
  CHECK(read_string_dataset(f.id, "/case/text") == "scene = \"x\"\n");
  CHECK(dataset_attr(f.id, "/case/text", "unit").empty());
  CHECK(dataset_attr(f.id, "/scene", "doc") == "the scene group");

  Id root{H5Gopen2(f.id, "/", H5P_DEFAULT), H5Gclose};
  CHECK(read_string_attr(root.id, "status") == "complete");
  CHECK(read_double_attr(root.id, "wall_time_s") == 1.25);
  CHECK(read_string_attr(root.id, "drillsim_version") == version_string());
  CHECK(read_string_attr(root.id, "case_file") == "cases/x.toml");
  CHECK(read_double_attr(root.id, "threads") == 1.0);
  const std::string created = read_string_attr(root.id, "created");
  CHECK(created.size() == 20);  // 2024-01-31T12:34:56Z
  CHECK(created.back() == 'Z');
  CHECK(created[10] == 'T');

  const nlohmann::json j = read_json(fs::path(dir) / "summary.json");
  CHECK(j["status"] == "complete");
  CHECK(j["wall_time_s"] == 1.25);
  CHECK(j["h5_file"] == "test.h5");
  CHECK_FALSE(fs::exists(fs::path(dir) / "summary.json.tmp"));
}

TEST_CASE("an Output destroyed without close() is kept and marked failed", "[app]") {
  TempDir tmp;
  const std::string dir = (tmp.path / "run").string();
  {
    Output out(dir, "crash");
    out.write_scalar("/a/x", 1.0, "m", "x");
    out.summary("a.x", 1.0);
  }
  CHECK_FALSE(fs::exists(fs::path(dir) / "crash.h5.tmp"));
  Id f{H5Fopen((fs::path(dir) / "crash.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  REQUIRE(f.id >= 0);
  Id root{H5Gopen2(f.id, "/", H5P_DEFAULT), H5Gclose};
  CHECK(read_string_attr(root.id, "status") == "failed");
  CHECK(read_doubles(f.id, "/a/x", nullptr) == std::vector<double>{1.0});
  const nlohmann::json j = read_json(fs::path(dir) / "summary.json");
  CHECK(j["status"] == "failed");
  CHECK(j["a"]["x"] == 1.0);
}

TEST_CASE("series append, flush readable before close, and finished by close", "[app]") {
  TempDir tmp;
  const std::string dir = (tmp.path / "run").string();
  Output out(dir, "series");
  SeriesWriter w = out.series("/scene/series", {"t_s", "omega_rad_s", "wob_N"},
                              {"s", "rad/s", "N"}, "time series");
  for (int i = 0; i < 5; ++i) w.append({i * 0.1, 2.0 * i, 100.0 + i});
  CHECK(w.rows() == 5);
  CHECK_THROWS_AS(w.append({1.0}), std::invalid_argument);
  w.flush();

  // What is on disk after flush() is a complete HDF5 file: read a copy of the tmp file.
  const fs::path copy = tmp.path / "copy.h5";
  fs::copy_file(out.tmp_path(), copy);
  {
    Id f{H5Fopen(copy.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
    REQUIRE(f.id >= 0);
    std::vector<hsize_t> shape;
    const std::vector<double> v = read_doubles(f.id, "/scene/series", &shape);
    REQUIRE(shape == std::vector<hsize_t>{5, 3});
    CHECK(v[3 * 4 + 0] == Approx(0.4));
    CHECK(v[3 * 4 + 1] == 8.0);
    CHECK(v[3 * 4 + 2] == 104.0);
    Id d{H5Dopen2(f.id, "/scene/series", H5P_DEFAULT), H5Dclose};
    CHECK(read_strings_attr(d.id, "columns") ==
          std::vector<std::string>{"t_s", "omega_rad_s", "wob_N"});
    CHECK(read_strings_attr(d.id, "units") == std::vector<std::string>{"s", "rad/s", "N"});
    CHECK(read_string_attr(d.id, "doc") == "time series");
    Id root{H5Gopen2(f.id, "/", H5P_DEFAULT), H5Gclose};
    CHECK(read_string_attr(root.id, "status") == "running");
  }

  // Many more rows than one chunk; the last ones are only buffered until close().
  for (int i = 5; i < 20000; ++i) w.append({i * 0.1, 2.0 * i, 100.0 + i});
  CHECK(w.rows() == 20000);
  out.summary("scene.rows", 20000.0);
  out.summary("scene.method", "bdf");
  out.summary("case", "cases/x.toml");
  out.close("interrupted", 2.0);
  CHECK_THROWS_AS(w.append({0.0, 0.0, 0.0}), std::logic_error);

  Id f{H5Fopen(out.h5_path().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  REQUIRE(f.id >= 0);
  std::vector<hsize_t> shape;
  const std::vector<double> v = read_doubles(f.id, "/scene/series", &shape);
  REQUIRE(shape == std::vector<hsize_t>{20000, 3});
  CHECK(v[3 * 19999 + 2] == 100.0 + 19999);
  Id root{H5Gopen2(f.id, "/", H5P_DEFAULT), H5Gclose};
  CHECK(read_string_attr(root.id, "status") == "interrupted");

  const nlohmann::json j = read_json(fs::path(dir) / "summary.json");
  CHECK(j["status"] == "interrupted");
  CHECK(j["wall_time_s"] == 2.0);
  CHECK(j["drillsim_version"] == version_string());
  CHECK(j["case"] == "cases/x.toml");
  CHECK(j["scene"]["rows"] == 20000.0);
  CHECK(j["scene"]["method"] == "bdf");
}

TEST_CASE("summary keys are checked", "[app]") {
  TempDir tmp;
  Output out((tmp.path / "run").string(), "s");
  out.summary("a.b", 1.0);
  CHECK_THROWS_AS(out.summary("a.b.c", 1.0), std::logic_error);  // a.b is a value
  CHECK_THROWS_AS(out.summary("a", 2.0), std::logic_error);      // a holds entries
  CHECK_THROWS_AS(out.summary("status", "x"), std::logic_error);  // reserved
  CHECK_THROWS_AS(out.summary("a..b", 1.0), std::logic_error);
  out.summary("a.b", 3.0);  // overwriting a value is fine
  CHECK_THROWS_AS(out.close("done", 0.0), std::invalid_argument);
  out.close("complete", 0.0);
  CHECK(read_json(tmp.path / "run" / "summary.json")["a"]["b"] == 3.0);
}

TEST_CASE("a series writer destroyed before close() has its rows written", "[app]") {
  TempDir tmp;
  Output out((tmp.path / "run").string(), "s");
  {
    SeriesWriter w = out.series("/x/s", {"a"}, {"m"}, "one column");
    w.append({1.0});
    w.append({2.0});
  }  // rows written when the writer goes away
  out.close("complete", 0.0);
  Id f{H5Fopen(out.h5_path().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  REQUIRE(f.id >= 0);
  CHECK(read_doubles(f.id, "/x/s", nullptr) == std::vector<double>{1.0, 2.0});
  CHECK(dataset_attr(f.id, "/x/s", "unit") == "m");
}

TEST_CASE("RunContext reports the interrupt flag", "[app]") {
  clear_interrupt();
  RunContext ctx(true);
  ctx.begin("task", 10.0, "s simulated");
  CHECK(ctx.update(1.0));
  CHECK_FALSE(ctx.interrupted());
  request_interrupt();
  CHECK_FALSE(ctx.update(2.0));
  CHECK(ctx.interrupted());
  ctx.end();
  clear_interrupt();
  CHECK(ctx.threads() == 1);
  CHECK(ctx.elapsed_s() >= 0.0);
}
