// The HDF5 layer (see drillsim/h5/h5.hpp).
#include "drillsim/h5/h5.hpp"

#include <atomic>
#include <cstring>
#include <filesystem>
#include <functional>
#include <numeric>
#include <stdexcept>

namespace drillsim::h5 {

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = -1;
  }
  return *this;
}

herr_t Handle::reset() {
  herr_t r = 0;
  if (id_ >= 0 && closer_) r = closer_(id_);
  id_ = -1;
  return r;
}

void quiet() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

namespace {
herr_t collect_error(unsigned /*n*/, const H5E_error2_t* err, void* data) {
  auto* out = static_cast<std::string*>(data);
  if (err && err->desc && *err->desc) *out = err->desc;  // keep the innermost description
  return 0;
}

std::atomic<bool> g_close_failed{false};
}  // namespace

std::string error_detail() {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &detail);
  H5Eclear2(H5E_DEFAULT);
  for (char& c : detail)
    if (c == '\n') c = ' ';
  return detail.empty() ? std::string() : " (" + detail + ")";
}

void fail(const std::string& what) { throw std::runtime_error("HDF5: " + what + error_detail()); }

Handle make(hid_t id, Handle::Closer closer, const std::string& what) { return Handle(check(id, what), closer); }

bool close_failed() { return g_close_failed.load(); }
void note_close_failed() { g_close_failed.store(true); }

Handle string_type() {
  Handle t = make(H5Tcopy(H5T_C_S1), H5Tclose, "copy string type");
  check(H5Tset_size(t.get(), H5T_VARIABLE), "set string size");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "set string charset");
  return t;
}

Handle dataspace(const std::vector<hsize_t>& dims, const std::vector<hsize_t>& maxdims) {
  if (dims.empty()) return make(H5Screate(H5S_SCALAR), H5Sclose, "create scalar dataspace");
  return make(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.empty() ? nullptr : maxdims.data()),
              H5Sclose, "create dataspace");
}

Handle intermediate_groups() {
  Handle p = make(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "create link property list");
  check(H5Pset_create_intermediate_group(p.get(), 1), "set intermediate groups");
  return p;
}

// ---------------------------------------------------------------------------------------------
// Objects

namespace {
/// A new attribute name on obj (one of that name removed first).
Handle new_attr(hid_t obj, const std::string& name, hid_t type, hid_t space) {
  if (check(H5Aexists(obj, name.c_str()), "check attribute " + name) > 0)
    check(H5Adelete(obj, name.c_str()), "delete attribute " + name);
  return make(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "create attribute " + name);
}
}  // namespace

void attr(hid_t obj, const std::string& name, const std::string& value) {
  Handle type = string_type();
  Handle space = dataspace({});
  Handle a = new_attr(obj, name, type.get(), space.get());
  const char* p = value.c_str();
  check(H5Awrite(a.get(), type.get(), &p), "write attribute " + name);
}

void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& values) {
  Handle type = string_type();
  Handle space = dataspace({static_cast<hsize_t>(values.size())});
  Handle a = new_attr(obj, name, type.get(), space.get());
  std::vector<const char*> ptrs;
  for (const std::string& s : values) ptrs.push_back(s.c_str());
  if (!ptrs.empty()) check(H5Awrite(a.get(), type.get(), ptrs.data()), "write attribute " + name);
}

void attr(hid_t obj, const std::string& name, double value) {
  Handle space = dataspace({});
  Handle a = new_attr(obj, name, H5T_IEEE_F64LE, space.get());
  check(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value), "write attribute " + name);
}

void attr_int(hid_t obj, const std::string& name, long long value) {
  Handle space = dataspace({});
  Handle a = new_attr(obj, name, H5T_STD_I64LE, space.get());
  check(H5Awrite(a.get(), H5T_NATIVE_LLONG, &value), "write attribute " + name);
}

std::optional<std::string> read_attr_string(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) <= 0) return std::nullopt;
  Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  Handle t(H5Aget_type(a.get()), H5Tclose);
  Handle sp(H5Aget_space(a.get()), H5Sclose);
  if (H5Tget_class(t.get()) != H5T_STRING || H5Sget_simple_extent_npoints(sp.get()) != 1) return std::nullopt;
  if (H5Tis_variable_str(t.get()) > 0) {
    Handle mt = string_type();
    char* p = nullptr;
    if (H5Aread(a.get(), mt.get(), &p) < 0 || !p) return std::nullopt;
    std::string s(p);
    H5free_memory(p);
    return s;
  }
  const std::size_t n = H5Tget_size(t.get());
  std::string s(n, '\0');
  if (H5Aread(a.get(), t.get(), s.data()) < 0) return std::nullopt;
  s.resize(std::strlen(s.c_str()));
  return s;
}

std::optional<double> read_attr_number(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) <= 0) return std::nullopt;
  Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  Handle t(H5Aget_type(a.get()), H5Tclose);
  Handle sp(H5Aget_space(a.get()), H5Sclose);
  const H5T_class_t k = H5Tget_class(t.get());
  if ((k != H5T_FLOAT && k != H5T_INTEGER) || H5Sget_simple_extent_npoints(sp.get()) != 1) return std::nullopt;
  double v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0) return std::nullopt;
  return v;
}

void unit_doc(hid_t obj, const std::string& unit, const std::string& doc) {
  attr(obj, "unit", unit);
  attr(obj, "doc", doc);
}

bool exists(hid_t loc, const std::string& path) {
  if (path.empty()) return false;
  if (path == "/") return true;
  std::size_t k = path[0] == '/' ? 1 : 0;
  while (k <= path.size()) {
    const auto e = path.find('/', k);
    const std::string prefix = path.substr(0, e);
    if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;  // absent, or under a dataset
    if (e == std::string::npos) break;
    k = e + 1;
  }
  return true;
}

void dataset(hid_t loc, const std::string& name, const std::vector<double>& data, const std::vector<hsize_t>& dims,
             const std::string& unit, const std::string& doc) {
  Handle s = dataspace(dims);
  Handle d = make(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, s.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
                  "create dataset " + name);
  if (!data.empty()) check(H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "write " + name);
  unit_doc(d.get(), unit, doc);
}

// ---------------------------------------------------------------------------------------------
// Paths in a file

namespace {
std::pair<std::string, std::string> split(const std::string& path) {
  const auto k = path.rfind('/');
  if (k == std::string::npos) return {"/", path};
  return {k == 0 ? "/" : path.substr(0, k), path.substr(k + 1)};
}

Handle open_object(hid_t file, const std::string& path) {
  return make(H5Oopen(file, path.c_str(), H5P_DEFAULT), H5Oclose, "cannot open " + path);
}

template <class T>
void write_any(hid_t file, const std::string& path, const std::vector<T>& v, const std::vector<hsize_t>& dims, hid_t type,
               const std::string& unit, const std::string& doc) {
  const hsize_t n = std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
  if (n != v.size()) throw std::logic_error("h5::write " + path + ": data size does not match the shape");
  const auto [parent, name] = split(path);
  Handle g = group(file, parent, true);
  if (H5Lexists(g.get(), name.c_str(), H5P_DEFAULT) > 0) check(H5Ldelete(g.get(), name.c_str(), H5P_DEFAULT), "replace " + path);
  Handle space = make(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose, "create a dataspace");
  Handle d = make(H5Dcreate2(g.get(), name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
                  "cannot create " + path);
  if (n > 0) check(H5Dwrite(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "cannot write " + path);
  if (!unit.empty()) attr(d.get(), "unit", unit);
  if (!doc.empty()) attr(d.get(), "doc", doc);
}

template <class T>
std::vector<T> read_any(hid_t file, const std::string& path, hid_t type) {
  Handle d = make(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose, "cannot open dataset " + path);
  Handle space = make(H5Dget_space(d.get()), H5Sclose, "cannot get the dataspace of " + path);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  std::vector<T> out(static_cast<std::size_t>(n));
  if (n > 0) check(H5Dread(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), "cannot read " + path);
  return out;
}
}  // namespace

Handle open_file(const std::string& path, Mode mode) {
  quiet();
  hid_t id = -1;
  if (mode == Mode::Create) id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  else id = H5Fopen(path.c_str(), mode == Mode::Read ? H5F_ACC_RDONLY : H5F_ACC_RDWR, H5P_DEFAULT);
  return make(id, H5Fclose, (mode == Mode::Create ? "cannot create " : "cannot open ") + path);
}

Handle group(hid_t file, const std::string& path, bool create) {
  if (path == "/" || path.empty()) return make(H5Gopen2(file, "/", H5P_DEFAULT), H5Gclose, "cannot open /");
  if (exists(file, path)) return make(H5Gopen2(file, path.c_str(), H5P_DEFAULT), H5Gclose, "cannot open group " + path);
  if (!create) throw std::runtime_error("HDF5: no group " + path);
  Handle lcpl = intermediate_groups();
  return make(H5Gcreate2(file, path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "cannot create group " + path);
}

void write(hid_t f, const std::string& p, const std::vector<double>& v, const std::vector<hsize_t>& d, const std::string& u,
           const std::string& doc) {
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
std::vector<std::uint32_t> read_u32(hid_t f, const std::string& p) { return read_any<std::uint32_t>(f, p, H5T_NATIVE_UINT32); }
std::vector<std::uint8_t> read_u8(hid_t f, const std::string& p) { return read_any<std::uint8_t>(f, p, H5T_NATIVE_UINT8); }

std::vector<hsize_t> shape(hid_t f, const std::string& p) {
  Handle d = make(H5Dopen2(f, p.c_str(), H5P_DEFAULT), H5Dclose, "cannot open dataset " + p);
  Handle space = make(H5Dget_space(d.get()), H5Sclose, "cannot get the dataspace of " + p);
  const int nd = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(nd, 0)));
  if (nd > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

void attr(hid_t f, const std::string& path, const std::string& name, const std::string& value) {
  Handle o = open_object(f, path);
  attr(o.get(), name, value);
}

void attr(hid_t f, const std::string& path, const std::string& name, double value) {
  Handle o = open_object(f, path);
  attr(o.get(), name, value);
}

std::string attr_string(hid_t f, const std::string& path, const std::string& name) {
  Handle o = open_object(f, path);
  Handle a = make(H5Aopen(o.get(), name.c_str(), H5P_DEFAULT), H5Aclose, "cannot open attribute " + name + " of " + path);
  Handle t = string_type();
  char* s = nullptr;
  check(H5Aread(a.get(), t.get(), &s), "cannot read attribute " + name);
  std::string out = s ? s : "";
  H5free_memory(s);
  return out;
}

double attr_double(hid_t f, const std::string& path, const std::string& name) {
  Handle o = open_object(f, path);
  Handle a = make(H5Aopen(o.get(), name.c_str(), H5P_DEFAULT), H5Aclose, "cannot open attribute " + name + " of " + path);
  double v = 0.0;
  check(H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v), "cannot read attribute " + name);
  return v;
}

// ---------------------------------------------------------------------------------------------
// Staged files

Staged::Staged(std::string path, std::string tmp, std::string what)
    : path_(std::move(path)), tmp_(std::move(tmp)), what_(std::move(what)) {
  quiet();
  Handle fapl = make(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "create file access list");
  // Closing the file closes every object still open in it, so that the checked close is the
  // real one (a forgotten id cannot keep it open past the rename).
  check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), "set close degree");
  file_ = Handle(H5Fcreate(tmp_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
  if (!file_) throw std::runtime_error("cannot create the " + what_ + " " + tmp_);
}

void Staged::commit() {
  if (file_.reset() < 0) {
    note_close_failed();
    throw std::runtime_error("HDF5: closing the " + what_ + " " + tmp_ + " failed (disk full?); " + path_ +
                             " was not replaced");
  }
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp_ + " to " + path_ + ": " + ec.message());
}

}  // namespace drillsim::h5
