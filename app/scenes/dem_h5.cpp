// RAII HDF5 helpers of the DEM app files (specimens, snapshots); see dem_h5.hpp.
#include "dem_h5.hpp"

#include <functional>
#include <numeric>
#include <stdexcept>

namespace drillsim::app::h5 {

H5Id& H5Id::operator=(H5Id&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
  }
  return *this;
}

void H5Id::reset() {
  if (id_ >= 0 && close_) close_(id_);
  id_ = -1;
}

namespace {

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw std::runtime_error("HDF5: cannot " + what);
  return id;
}

void quiet() {
  static bool done = false;
  if (!done) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by our exceptions
    done = true;
  }
}

std::pair<std::string, std::string> split(const std::string& path) {
  const auto k = path.rfind('/');
  if (k == std::string::npos) return {"/", path};
  return {k == 0 ? "/" : path.substr(0, k), path.substr(k + 1)};
}

H5Id string_type() {
  H5Id t(check(H5Tcopy(H5T_C_S1), "copy the string type"), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

H5Id open_object(hid_t file, const std::string& path) {
  return H5Id(check(H5Oopen(file, path.c_str(), H5P_DEFAULT), "open " + path), H5Oclose);
}

template <class T>
void write_any(hid_t file, const std::string& path, const std::vector<T>& v, const std::vector<hsize_t>& dims,
               hid_t type, const std::string& unit, const std::string& doc) {
  const hsize_t n = std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
  if (n != v.size()) throw std::logic_error("h5::write " + path + ": data size does not match the shape");
  const auto [parent, name] = split(path);
  H5Id g = group(file, parent, true);
  if (H5Lexists(g.get(), name.c_str(), H5P_DEFAULT) > 0) H5Ldelete(g.get(), name.c_str(), H5P_DEFAULT);
  H5Id space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "create a dataspace"),
             H5Sclose);
  H5Id d(check(H5Dcreate2(g.get(), name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               "create " + path),
         H5Dclose);
  if (n > 0 && H5Dwrite(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    throw std::runtime_error("HDF5: cannot write " + path);
  if (!unit.empty()) attr(file, path, "unit", unit);
  if (!doc.empty()) attr(file, path, "doc", doc);
}

template <class T>
std::vector<T> read_any(hid_t file, const std::string& path, hid_t type) {
  H5Id d(check(H5Dopen2(file, path.c_str(), H5P_DEFAULT), "open dataset " + path), H5Dclose);
  H5Id space(check(H5Dget_space(d.get()), "get the dataspace of " + path), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  std::vector<T> out(static_cast<std::size_t>(n));
  if (n > 0 && H5Dread(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw std::runtime_error("HDF5: cannot read " + path);
  return out;
}

}  // namespace

H5Id open_file(const std::string& path, Mode mode) {
  quiet();
  hid_t id = -1;
  if (mode == Mode::Create) id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  else id = H5Fopen(path.c_str(), mode == Mode::Read ? H5F_ACC_RDONLY : H5F_ACC_RDWR, H5P_DEFAULT);
  return H5Id(check(id, (mode == Mode::Create ? "create " : "open ") + path), H5Fclose);
}

bool exists(hid_t file, const std::string& path) {
  if (path == "/") return true;
  // Walk the path: H5Lexists needs every parent to exist.
  std::string cur;
  std::size_t k = path[0] == '/' ? 1 : 0;
  while (k <= path.size()) {
    const auto e = path.find('/', k);
    cur.push_back('/');
    cur.append(path, k, e == std::string::npos ? std::string::npos : e - k);
    if (H5Lexists(file, cur.c_str(), H5P_DEFAULT) <= 0) return false;
    if (e == std::string::npos) break;
    k = e + 1;
  }
  return true;
}

H5Id group(hid_t file, const std::string& path, bool create) {
  if (path == "/" || path.empty()) return H5Id(check(H5Gopen2(file, "/", H5P_DEFAULT), "open /"), H5Gclose);
  if (exists(file, path)) return H5Id(check(H5Gopen2(file, path.c_str(), H5P_DEFAULT), "open group " + path), H5Gclose);
  if (!create) throw std::runtime_error("HDF5: no group " + path);
  H5Id lcpl(check(H5Pcreate(H5P_LINK_CREATE), "create a property list"), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  return H5Id(check(H5Gcreate2(file, path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), "create group " + path),
              H5Gclose);
}

void write(hid_t f, const std::string& p, const std::vector<double>& v, const std::vector<hsize_t>& d,
           const std::string& u, const std::string& doc) {
  write_any(f, p, v, d, H5T_NATIVE_DOUBLE, u, doc);
}
void write(hid_t f, const std::string& p, const std::vector<std::int32_t>& v, const std::vector<hsize_t>& d,
           const std::string& u, const std::string& doc) {
  write_any(f, p, v, d, H5T_NATIVE_INT32, u, doc);
}
void write(hid_t f, const std::string& p, const std::vector<std::uint32_t>& v, const std::vector<hsize_t>& d,
           const std::string& u, const std::string& doc) {
  write_any(f, p, v, d, H5T_NATIVE_UINT32, u, doc);
}
void write(hid_t f, const std::string& p, const std::vector<std::uint8_t>& v, const std::vector<hsize_t>& d,
           const std::string& u, const std::string& doc) {
  write_any(f, p, v, d, H5T_NATIVE_UINT8, u, doc);
}

std::vector<double> read_f64(hid_t f, const std::string& p) { return read_any<double>(f, p, H5T_NATIVE_DOUBLE); }
std::vector<std::int32_t> read_i32(hid_t f, const std::string& p) { return read_any<std::int32_t>(f, p, H5T_NATIVE_INT32); }
std::vector<std::uint32_t> read_u32(hid_t f, const std::string& p) {
  return read_any<std::uint32_t>(f, p, H5T_NATIVE_UINT32);
}
std::vector<std::uint8_t> read_u8(hid_t f, const std::string& p) { return read_any<std::uint8_t>(f, p, H5T_NATIVE_UINT8); }

std::vector<hsize_t> shape(hid_t f, const std::string& p) {
  H5Id d(check(H5Dopen2(f, p.c_str(), H5P_DEFAULT), "open dataset " + p), H5Dclose);
  H5Id space(check(H5Dget_space(d.get()), "get the dataspace of " + p), H5Sclose);
  const int nd = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(nd, 0)));
  if (nd > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

void attr(hid_t f, const std::string& path, const std::string& name, const std::string& value) {
  H5Id o = open_object(f, path);
  if (H5Aexists(o.get(), name.c_str()) > 0) H5Adelete(o.get(), name.c_str());
  H5Id t = string_type();
  H5Id s(check(H5Screate(H5S_SCALAR), "create a scalar dataspace"), H5Sclose);
  H5Id a(check(H5Acreate2(o.get(), name.c_str(), t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT),
               "create attribute " + name + " of " + path),
         H5Aclose);
  const char* p = value.c_str();
  if (H5Awrite(a.get(), t.get(), &p) < 0) throw std::runtime_error("HDF5: cannot write attribute " + name);
}

void attr(hid_t f, const std::string& path, const std::string& name, double value) {
  H5Id o = open_object(f, path);
  if (H5Aexists(o.get(), name.c_str()) > 0) H5Adelete(o.get(), name.c_str());
  H5Id s(check(H5Screate(H5S_SCALAR), "create a scalar dataspace"), H5Sclose);
  H5Id a(check(H5Acreate2(o.get(), name.c_str(), H5T_NATIVE_DOUBLE, s.get(), H5P_DEFAULT, H5P_DEFAULT),
               "create attribute " + name + " of " + path),
         H5Aclose);
  if (H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value) < 0) throw std::runtime_error("HDF5: cannot write attribute " + name);
}

std::string attr_string(hid_t f, const std::string& path, const std::string& name) {
  H5Id o = open_object(f, path);
  H5Id a(check(H5Aopen(o.get(), name.c_str(), H5P_DEFAULT), "open attribute " + name + " of " + path), H5Aclose);
  H5Id t = string_type();
  char* s = nullptr;
  if (H5Aread(a.get(), t.get(), &s) < 0) throw std::runtime_error("HDF5: cannot read attribute " + name);
  std::string out = s ? s : "";
  H5free_memory(s);
  return out;
}

double attr_double(hid_t f, const std::string& path, const std::string& name) {
  H5Id o = open_object(f, path);
  H5Id a(check(H5Aopen(o.get(), name.c_str(), H5P_DEFAULT), "open attribute " + name + " of " + path), H5Aclose);
  double v = 0.0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0) throw std::runtime_error("HDF5: cannot read attribute " + name);
  return v;
}

}  // namespace drillsim::app::h5
