// The HDF5 layer (h5/): datasets and attributes read back exactly with their unit and doc,
// existence through missing parents, and staged files that reach their name only by commit().
#include "drillsim/h5/h5.hpp"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>

namespace h5 = drillsim::h5;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("drillsim_test_h5_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}
}  // namespace

TEST_CASE("h5: typed datasets and attributes round-trip exactly, with unit and doc", "[h5]") {
  const std::string path = scratch("roundtrip.h5").string();
  const std::vector<double> x{0.1, -2.5e-300, std::numeric_limits<double>::denorm_min(), 1.0 / 3.0, 6.02e23, -0.0};
  const std::vector<std::int32_t> g{-7, 0, 2147483647};
  const std::vector<std::uint8_t> b{0, 1, 255, 3};
  {
    h5::Handle f = h5::open_file(path, h5::Mode::Create);
    h5::write(f.get(), "/a/b/x", x, {2, 3}, "m", "positions");
    h5::write(f.get(), "/a/g", g, {3});
    h5::write(f.get(), "/a/b/flags", b, {4}, "-", "bits");
    h5::write(f.get(), "/a/b/x", x, {6}, "m/s", "replaced");  // a dataset of the same path is replaced
    h5::attr(f.get(), "/a", "note", "grains");
    h5::attr(f.get(), "/a", "porosity", 0.1234567890123456);
    h5::attr(f.get(), "/a", "porosity", 0.25);  // replaced
    h5::Handle grp = h5::group(f.get(), "/a/b", false);
    h5::attr_int(grp.get(), "count", -(1LL << 53) - 1);
    h5::attr_strings(grp.get(), "columns", {"t_s", "f_N"});
    h5::dataset(grp.get(), "y", {1.5, 2.5}, {2}, "N", "force");
  }
  h5::Handle f = h5::open_file(path, h5::Mode::Read);
  const std::vector<double> rx = h5::read_f64(f.get(), "/a/b/x");
  REQUIRE(rx.size() == x.size());
  for (std::size_t k = 0; k < x.size(); ++k) CHECK(std::signbit(rx[k]) == std::signbit(x[k]));
  CHECK(rx == x);
  CHECK(h5::shape(f.get(), "/a/b/x") == std::vector<hsize_t>{6});
  CHECK(h5::attr_string(f.get(), "/a/b/x", "unit") == "m/s");
  CHECK(h5::attr_string(f.get(), "/a/b/x", "doc") == "replaced");
  CHECK(h5::read_i32(f.get(), "/a/g") == g);
  CHECK(h5::read_u8(f.get(), "/a/b/flags") == b);
  CHECK(h5::attr_string(f.get(), "/a", "note") == "grains");
  CHECK(h5::attr_double(f.get(), "/a", "porosity") == 0.25);
  h5::Handle grp = h5::group(f.get(), "/a/b", false);
  CHECK(h5::read_attr_number(grp.get(), "count") == static_cast<double>(-(1LL << 53) - 1));
  CHECK(h5::read_attr_string(grp.get(), "columns") == std::nullopt);  // an array, not a string
  CHECK(h5::read_attr_string(grp.get(), "absent") == std::nullopt);
  CHECK(h5::read_f64(f.get(), "/a/b/y") == std::vector<double>{1.5, 2.5});
  h5::Handle y(H5Dopen2(f.get(), "/a/b/y", H5P_DEFAULT), H5Dclose);
  CHECK(h5::read_attr_string(y.get(), "unit") == std::string("N"));
  // Unit and doc only where given (path level); without the attribute absent, not "".
  h5::Handle gd(H5Dopen2(f.get(), "/a/g", H5P_DEFAULT), H5Dclose);
  CHECK(h5::read_attr_string(gd.get(), "unit") == std::nullopt);
  CHECK(h5::exists(f.get(), "/a/b/x"));
  CHECK_FALSE(h5::exists(f.get(), "/a/c/x"));   // a missing parent is no error
  CHECK_FALSE(h5::exists(f.get(), "/a/b/x/z"));  // nor a path under a dataset
  CHECK(h5::exists(f.get(), "/"));
  CHECK_THROWS_AS(h5::read_f64(f.get(), "/a/none"), std::runtime_error);
  CHECK_THROWS_WITH(h5::group(f.get(), "/q", false), "HDF5: no group /q");
  CHECK_THROWS_AS(h5::write(f.get(), "/a/w", x, {4}), std::logic_error);  // 6 values, shape of 4
}

TEST_CASE("h5: a staged file gets its name only by commit; without it the earlier file stays", "[h5]") {
  const fs::path path = scratch("staged.h5"), tmp = scratch("staged.h5.tmp");
  {
    h5::Staged s(path.string(), tmp.string(), "test file");
    h5::attr(s.get(), "/", "run", "first");
    CHECK(fs::exists(tmp));
    CHECK_FALSE(fs::exists(path));
    s.commit();
  }
  CHECK(fs::exists(path));
  CHECK_FALSE(fs::exists(tmp));
  {
    h5::Staged s(path.string(), tmp.string(), "test file");
    h5::attr(s.get(), "/", "run", "second");
    h5::Handle g = h5::make(H5Gcreate2(s.get(), "open", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "create group");
    // no commit: an exception or an early return leaves the earlier file and the temporary
  }
  CHECK(fs::exists(tmp));
  {
    h5::Handle f = h5::open_file(path.string(), h5::Mode::Read);
    CHECK(h5::attr_string(f.get(), "/", "run") == "first");
  }
  {
    h5::Staged s(path.string(), tmp.string(), "test file");  // truncates the temporary
    h5::attr(s.get(), "/", "run", "third");
    h5::Handle g = h5::make(H5Gcreate2(s.get(), "still_open", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "create group");
    s.commit();  // the group still open does not keep the file open (strong close)
  }
  h5::Handle f = h5::open_file(path.string(), h5::Mode::Read);
  CHECK(h5::attr_string(f.get(), "/", "run") == "third");
  CHECK(h5::exists(f.get(), "/still_open"));
  CHECK_THROWS_WITH(h5::Staged((scratch("x") / "no" / "f.h5").string(), (scratch("x") / "no" / "f.h5.tmp").string(), "test file"),
                    Catch::Matchers::StartsWith("cannot create the test file "));
  CHECK_FALSE(h5::close_failed());
}
