// Force-map files (HDF5 C API, every hid_t owned by an RAII handle) and bit-design files
// (TOML). Both are inputs the user names in a case, so every problem is an InputError that
// names the file and says what is wrong and what was expected.
#include "coupling_case.hpp"

#include "drillsim/app/run.hpp"
#include "drillsim/util/text.hpp"

#include <hdf5.h>
#include <toml++/toml.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <optional>
#include <set>

namespace drillsim::app {

namespace fs = std::filesystem;
namespace cp = drillsim::coupling;

namespace {

constexpr const char* kSchema = "drillsim.force_map";
constexpr long kSchemaVersion = 1;

using util::num;

class Id {
 public:
  using Closer = herr_t (*)(hid_t);
  Id(hid_t id, Closer c) : id_(id), c_(c) {}
  ~Id() {
    if (id_ >= 0) c_(id_);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_), c_(o.c_) { o.id_ = -1; }
  Id& operator=(Id&&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  /// Close now; the closer's status (negative on failure).
  herr_t close() {
    const herr_t r = id_ >= 0 ? c_(id_) : 0;
    id_ = -1;
    return r;
  }

 private:
  hid_t id_;
  Closer c_;
};

/// Silence the HDF5 error stack printout while this lives (errors are reported by us).
struct QuietH5 {
  H5E_auto2_t fn = nullptr;
  void* data = nullptr;
  QuietH5() {
    H5Eget_auto2(H5E_DEFAULT, &fn, &data);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietH5() { H5Eset_auto2(H5E_DEFAULT, fn, data); }
};

void need(herr_t r, const std::string& what) {
  if (r < 0) throw std::runtime_error("HDF5: cannot " + what);
}

Id vlen_string_type() {
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  need(H5Tset_size(t.get(), H5T_VARIABLE), "set string size");
  need(H5Tset_cset(t.get(), H5T_CSET_UTF8), "set string charset");
  return t;
}

void attr_string(hid_t obj, const std::string& name, const std::string& v) {
  Id t = vlen_string_type();
  Id s(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(H5Acreate2(obj, name.c_str(), t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) throw std::runtime_error("HDF5: cannot create attribute " + name);
  const char* p = v.c_str();
  need(H5Awrite(a.get(), t.get(), &p), "write attribute " + name);
}

void attr_number(hid_t obj, const std::string& name, double v) {
  Id s(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) throw std::runtime_error("HDF5: cannot create attribute " + name);
  need(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &v), "write attribute " + name);
}

void attr_int(hid_t obj, const std::string& name, long v) {
  Id s(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(H5Acreate2(obj, name.c_str(), H5T_STD_I64LE, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) throw std::runtime_error("HDF5: cannot create attribute " + name);
  const long long x = v;
  need(H5Awrite(a.get(), H5T_NATIVE_LLONG, &x), "write attribute " + name);
}

void dataset(hid_t loc, const std::string& name, const std::vector<double>& v, const std::vector<hsize_t>& dims,
             const std::string& unit, const std::string& doc) {
  Id s(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Id d(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, s.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) throw std::runtime_error("HDF5: cannot create dataset " + name);
  need(H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "write " + name);
  attr_string(d.get(), "unit", unit);
  attr_string(d.get(), "doc", doc);
}

bool has_attr(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

/// A string attribute (variable or fixed length); nullopt when absent or not a string.
std::optional<std::string> read_attr_string(hid_t obj, const std::string& name) {
  if (!has_attr(obj, name)) return std::nullopt;
  Id a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  Id t(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(t.get()) != H5T_STRING) return std::nullopt;
  if (H5Tis_variable_str(t.get()) > 0) {
    Id mt = vlen_string_type();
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
  if (!has_attr(obj, name)) return std::nullopt;
  Id a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  Id t(H5Aget_type(a.get()), H5Tclose);
  const H5T_class_t k = H5Tget_class(t.get());
  if (k != H5T_FLOAT && k != H5T_INTEGER) return std::nullopt;
  double v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0) return std::nullopt;
  return v;
}

}  // namespace

std::string case_relative(const Case& c, const std::string& p) {
  const fs::path q(p);
  if (q.empty() || q.is_absolute()) return p;
  return (fs::path(c.file()).parent_path() / q).lexically_normal().string();
}

void write_map_file(const std::string& path, const cp::ForceMapData& m) {
  cp::validate(m);
  const QuietH5 quiet;
  const fs::path final_path(path);
  if (final_path.has_parent_path()) fs::create_directories(final_path.parent_path());
  const std::string tmp = path + ".tmp";
  {
    Id f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!f.ok()) throw std::runtime_error("cannot create the force-map file " + tmp);
    attr_string(f.get(), "schema", kSchema);
    attr_int(f.get(), "schema_version", kSchemaVersion);
    attr_string(f.get(), "drillsim_version", version_string());
    attr_string(f.get(), "created", util::iso8601_utc_now());
    Id axes(H5Gcreate2(f.get(), "axes", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    const bool wear = m.wear_m.size() > 1;
    std::vector<hsize_t> dims{m.speed_m_s.size(), m.doc_m.size()};
    if (wear) dims.push_back(m.wear_m.size());
    dataset(axes.get(), "speed_m_s", m.speed_m_s, {m.speed_m_s.size()}, "m/s", "cutting speed (first axis)");
    dataset(axes.get(), "doc_m", m.doc_m, {m.doc_m.size()}, "m", "depth of cut (second axis)");
    if (wear) dataset(axes.get(), "wear_m", m.wear_m, {m.wear_m.size()}, "m", "wear-flat length (third axis)");
    const std::string shape = wear ? "(speed, doc, wear)" : "(speed, doc)";
    dataset(f.get(), "ft_N_m", m.ft_N_m, dims, "N/m", "tangential cutter force per unit length, mean " + shape);
    dataset(f.get(), "fn_N_m", m.fn_N_m, dims, "N/m", "normal cutter force per unit length, mean " + shape);
    dataset(f.get(), "ft_se_N_m", m.ft_se_N_m, dims, "N/m", "standard error of ft_N_m");
    dataset(f.get(), "fn_se_N_m", m.fn_se_N_m, dims, "N/m", "standard error of fn_N_m");
    if (!m.ft_fn_corr.empty())
      dataset(f.get(), "ft_fn_corr", m.ft_fn_corr, dims, "-",
              "correlation of the errors of ft_N_m and fn_N_m at each point (nodes independent of each other)");
    Id pg(H5Gcreate2(f.get(), "provenance", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    const cp::Provenance& p = m.provenance;
    attr_string(pg.get(), "case_file", p.case_file);
    attr_string(pg.get(), "case_hash", p.case_hash);
    attr_string(pg.get(), "code_version", p.code_version.empty() ? version_string() : p.code_version);
    attr_string(pg.get(), "created_utc", p.created_utc.empty() ? util::iso8601_utc_now() : p.created_utc);
    attr_string(pg.get(), "runner", p.runner);
    attr_string(pg.get(), "runner_doc", p.runner_doc);
    attr_string(pg.get(), "rate_model", p.rate_model);
    attr_string(pg.get(), "error_model", p.error_model.empty() ? (m.has_errors() ? "unstated" : "none") : p.error_model);
    attr_number(pg.get(), "back_rake_deg", p.back_rake_deg);
    attr_number(pg.get(), "chamfer_m", p.chamfer_m);
    attr_number(pg.get(), "wear_flat_m", wear ? std::nan("") : (m.wear_m.empty() ? p.wear_flat_m : m.wear_m[0]));
    attr_number(pg.get(), "cost_s", p.cost_s);
    // Groups first, so that the file's close is the real one and its status can be checked:
    // a map that did not reach the disk (disk full) must not get its final name.
    pg.close();
    axes.close();
    if (f.close() < 0) {
      note_hdf5_close_failed();
      throw std::runtime_error("HDF5: closing the force-map file " + tmp + " failed (disk full?); " +
                               path + " was not replaced");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + ec.message());
}

cp::ForceMapData read_map_file(const std::string& path, const std::string& what) {
  const std::string head = path + ": ";
  auto fail = [&](const std::string& msg) -> void { throw InputError(head + msg + " (" + what + ")"); };
  std::error_code ec;
  if (!fs::exists(path, ec)) fail("force-map file not found");
  if (fs::is_directory(path, ec)) fail("is a directory, not a force-map file");
  const QuietH5 quiet;
  if (H5Fis_hdf5(path.c_str()) <= 0) fail("not an HDF5 file (a force map is written by the force_map scene)");
  Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.ok()) fail("cannot open the HDF5 file");
  const auto schema = read_attr_string(f.get(), "schema");
  if (!schema)
    fail(std::string("not a drillsim force map: the root attribute 'schema' is missing (expected '") + kSchema + "')");
  if (*schema != kSchema)
    fail("not a drillsim force map: root attribute 'schema' is '" + *schema + "', expected '" + kSchema + "'");
  const auto ver = read_attr_number(f.get(), "schema_version");
  if (!ver || *ver != static_cast<double>(kSchemaVersion))
    fail("force-map schema_version " + (ver ? num(*ver) : std::string("(missing)")) + " is not supported (this build reads " +
         std::to_string(kSchemaVersion) + ")");

  auto exists = [&](const std::string& p) {
    // H5Lexists on each component (it fails on a missing intermediate group).
    std::string cur;
    std::size_t pos = 1;
    while (pos <= p.size()) {
      const std::size_t next = p.find('/', pos);
      cur = p.substr(0, next == std::string::npos ? p.size() : next);
      if (H5Lexists(f.get(), cur.c_str(), H5P_DEFAULT) <= 0) return false;
      if (next == std::string::npos) break;
      pos = next + 1;
    }
    return true;
  };
  auto read = [&](const std::string& p, const std::string& unit, std::vector<hsize_t>* dims_out) {
    Id d(H5Dopen2(f.get(), p.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.ok()) fail("'" + p + "' is not a dataset");
    Id s(H5Dget_space(d.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(s.get());
    std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
    if (rank > 0) H5Sget_simple_extent_dims(s.get(), dims.data(), nullptr);
    std::size_t n = 1;
    for (hsize_t k : dims) n *= static_cast<std::size_t>(k);
    Id t(H5Dget_type(d.get()), H5Tclose);
    if (H5Tget_class(t.get()) != H5T_FLOAT && H5Tget_class(t.get()) != H5T_INTEGER) fail("'" + p + "' is not numeric");
    std::vector<double> v(n);
    if (n > 0 && H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      fail("cannot read '" + p + "'");
    const auto u = read_attr_string(d.get(), "unit");
    if (!u) fail("'" + p + "' has no 'unit' attribute (expected '" + unit + "')");
    if (*u != unit) fail("'" + p + "' has unit '" + *u + "', expected '" + unit + "'");
    if (dims_out) *dims_out = dims;
    return v;
  };
  cp::ForceMapData m;
  struct AxisSpec {
    const char* path;
    const char* desc;
    std::vector<double>* out;
  };
  for (const AxisSpec& a : {AxisSpec{"/axes/speed_m_s", "cutting speed [m/s]", &m.speed_m_s},
                            AxisSpec{"/axes/doc_m", "depth of cut [m]", &m.doc_m}}) {
    if (!exists(a.path)) fail(std::string("the force map lacks the axis '") + a.path + "' (" + a.desc + ")");
    std::vector<hsize_t> dims;
    *a.out = read(a.path, std::string(a.path) == "/axes/doc_m" ? "m" : "m/s", &dims);
    if (dims.size() != 1) fail(std::string("axis '") + a.path + "' must be one-dimensional");
  }
  const bool wear = exists("/axes/wear_m");
  if (wear) m.wear_m = read("/axes/wear_m", "m", nullptr);
  std::vector<hsize_t> want{m.speed_m_s.size(), m.doc_m.size()};
  if (wear && m.wear_m.size() > 1) want.push_back(m.wear_m.size());
  auto shape_text = [](const std::vector<hsize_t>& d) {
    std::string s;
    for (std::size_t i = 0; i < d.size(); ++i) s += (i ? " x " : "") + std::to_string(d[i]);
    return s.empty() ? std::string("scalar") : s;
  };
  for (auto [name, out] : std::vector<std::pair<std::string, std::vector<double>*>>{
           {"/ft_N_m", &m.ft_N_m}, {"/fn_N_m", &m.fn_N_m}, {"/ft_se_N_m", &m.ft_se_N_m}, {"/fn_se_N_m", &m.fn_se_N_m}}) {
    if (!exists(name)) fail("the force map lacks the dataset '" + name + "'");
    std::vector<hsize_t> dims;
    *out = read(name, "N/m", &dims);
    if (dims != want)
      fail("'" + name + "' has shape " + shape_text(dims) + "; the axes (speed, doc" + (want.size() == 3 ? ", wear" : "") +
           ") need " + shape_text(want));
  }
  if (exists("/ft_fn_corr")) {
    std::vector<hsize_t> dims;
    m.ft_fn_corr = read("/ft_fn_corr", "-", &dims);
    if (dims != want)
      fail("'/ft_fn_corr' has shape " + shape_text(dims) + "; the axes need " + shape_text(want));
  }
  if (exists("/provenance")) {
    Id pg(H5Gopen2(f.get(), "/provenance", H5P_DEFAULT), H5Gclose);
    cp::Provenance& p = m.provenance;
    auto s = [&](const char* k) { return read_attr_string(pg.get(), k).value_or(""); };
    auto d = [&](const char* k, double def) { return read_attr_number(pg.get(), k).value_or(def); };
    p.case_file = s("case_file");
    p.case_hash = s("case_hash");
    p.code_version = s("code_version");
    p.created_utc = s("created_utc");
    p.runner = s("runner");
    p.runner_doc = s("runner_doc");
    p.rate_model = s("rate_model");
    p.error_model = s("error_model");
    p.back_rake_deg = d("back_rake_deg", std::nan(""));
    p.chamfer_m = d("chamfer_m", std::nan(""));
    p.wear_flat_m = d("wear_flat_m", 0.0);
    p.cost_s = d("cost_s", 0.0);
  }
  if (m.wear_m.size() == 1) m.provenance.wear_flat_m = m.wear_m[0];
  if (!std::isfinite(m.provenance.wear_flat_m)) m.provenance.wear_flat_m = 0.0;
  try {
    cp::validate(m);
  } catch (const std::invalid_argument& e) {
    fail(std::string("invalid force map: ") + e.what());
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// Bit design files

namespace {

struct BitKeys {
  static const std::set<std::string>& top() {
    static const std::set<std::string> k{"name", "radius_m", "blades", "defaults", "cutter"};
    return k;
  }
  static const std::set<std::string>& cutter() {
    static const std::set<std::string> k{"radius_m", "blade", "blades", "back_rake_deg", "chamfer_m",
                                         "wear_flat_m", "width_m", "doc_share"};
    return k;
  }
};

std::string keys_text(const std::set<std::string>& k) { return util::join(k, ", "); }

std::string line_of(const toml::node& n) {
  return n.source().begin.line ? " (line " + std::to_string(n.source().begin.line) + ")" : std::string();
}

}  // namespace

cp::BitDesign read_bit_file(const std::string& path, const std::string& what) {
  const std::string head = path + ": ";
  auto fail = [&](const std::string& msg) -> void { throw InputError(head + msg + " (" + what + ")"); };
  std::error_code ec;
  if (!fs::exists(path, ec)) fail("bit design file not found");
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw InputError(path + ":" + std::to_string(e.source().begin.line) + ":" + std::to_string(e.source().begin.column) +
                     ": TOML syntax error: " + std::string(e.description()) + " (" + what + ")");
  }
  auto real = [&](const toml::node& n, const std::string& key) -> double {
    if (auto v = n.value<double>()) return *v;
    fail("'" + key + "'" + line_of(n) + " must be a number");
    return 0;
  };
  auto integer = [&](const toml::node& n, const std::string& key) -> int {
    if (n.is_integer()) return static_cast<int>(*n.value<int64_t>());
    fail("'" + key + "'" + line_of(n) + " must be an integer");
    return 0;
  };
  for (auto&& [k, v] : root)
    if (!BitKeys::top().count(std::string(k.str())))
      fail("unknown key '" + std::string(k.str()) + "'" + line_of(v) + "; allowed: " + keys_text(BitKeys::top()));
  cp::BitDesign b;
  b.name = root["name"].value_or(fs::path(path).stem().string());
  if (auto* n = root.get("radius_m")) b.radius_m = real(*n, "radius_m");
  else fail("missing 'radius_m' (bit radius [m])");
  if (auto* n = root.get("blades")) b.blades = integer(*n, "blades");
  else fail("missing 'blades' (number of blades)");
  cp::Cutter def;
  def.width_m = 0;
  auto read_cutter = [&](const toml::table& t, cp::Cutter c, const std::string& where, std::vector<int>* blades) {
    for (auto&& [k, v] : t) {
      const std::string key(k.str());
      if (!BitKeys::cutter().count(key) || (blades == nullptr && (key == "blade" || key == "blades")))
        fail(where + ": unknown key '" + key + "'" + line_of(v) + "; allowed: " + keys_text(BitKeys::cutter()));
      if (key == "radius_m") c.radius_m = real(v, where + "." + key);
      else if (key == "back_rake_deg") c.back_rake_deg = real(v, where + "." + key);
      else if (key == "chamfer_m") c.chamfer_m = real(v, where + "." + key);
      else if (key == "wear_flat_m") c.wear_flat_m = real(v, where + "." + key);
      else if (key == "width_m") c.width_m = real(v, where + "." + key);
      else if (key == "doc_share") c.doc_share = real(v, where + "." + key);
      else if (key == "blade") blades->assign(1, integer(v, where + ".blade"));
      else if (key == "blades") {
        const toml::array* a = v.as_array();
        if (!a || a->empty()) fail(where + ".blades" + line_of(v) + " must be a non-empty array of blade indices");
        blades->clear();
        for (const toml::node& x : *a) blades->push_back(integer(x, where + ".blades"));
      }
    }
    return c;
  };
  if (auto* d = root.get("defaults")) {
    if (!d->is_table()) fail("'defaults'" + line_of(*d) + " must be a table of cutter fields");
    def = read_cutter(*d->as_table(), def, "[defaults]", nullptr);
  }
  const toml::node* cs = root.get("cutter");
  if (!cs) fail("no [[cutter]] entries");
  const toml::array* arr = cs->as_array();
  if (!arr || !arr->is_array_of_tables()) fail("'cutter'" + line_of(*cs) + " must be an array of tables ([[cutter]])");
  int entry = 0;
  for (const toml::node& n : *arr) {
    ++entry;
    const std::string where = "[[cutter]] entry " + std::to_string(entry) + line_of(n);
    std::vector<int> blades;
    const cp::Cutter c = read_cutter(*n.as_table(), def, where, &blades);
    if (!n.as_table()->contains("radius_m")) fail(where + ": missing 'radius_m'");
    if (blades.empty()) fail(where + ": missing 'blade' (or 'blades = [...]')");
    for (int bl : blades) {
      cp::Cutter x = c;
      x.blade = bl;
      b.cutters.push_back(x);
    }
  }
  try {
    cp::validate(b);
  } catch (const cp::BitDesignError& e) {
    fail(std::string(e.what()) + " (cutters are numbered in file order, one per listed blade)");
  }
  return b;
}

}  // namespace drillsim::app
