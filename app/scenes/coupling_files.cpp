// Force-map files (through the HDF5 layer, drillsim/h5/h5.hpp) and bit-design files
// (TOML). Both are inputs the user names in a case, so every problem is an InputError that
// names the file and says what is wrong and what was expected.
#include "coupling_case.hpp"

#include "drillsim/app/run.hpp"
#include "drillsim/h5/h5.hpp"
#include "drillsim/util/text.hpp"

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

using h5::Handle;

}  // namespace

std::string case_relative(const Case& c, const std::string& p) {
  const fs::path q(p);
  if (q.empty() || q.is_absolute()) return p;
  return (fs::path(c.file()).parent_path() / q).lexically_normal().string();
}

void write_map_file(const std::string& path, const cp::ForceMapData& m) {
  cp::validate(m);
  const fs::path final_path(path);
  if (final_path.has_parent_path()) fs::create_directories(final_path.parent_path());
  h5::Staged f(path, path + ".tmp", "force-map file");
  h5::attr(f.get(), "schema", kSchema);
  h5::attr_int(f.get(), "schema_version", kSchemaVersion);
  h5::attr(f.get(), "drillsim_version", version_string());
  h5::attr(f.get(), "created", util::iso8601_utc_now());
  {
    Handle axes = h5::make(H5Gcreate2(f.get(), "axes", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "create group axes");
    const bool wear = m.wear_m.size() > 1;
    std::vector<hsize_t> dims{m.speed_m_s.size(), m.doc_m.size()};
    if (wear) dims.push_back(m.wear_m.size());
    h5::dataset(axes.get(), "speed_m_s", m.speed_m_s, {m.speed_m_s.size()}, "m/s", "cutting speed (first axis)");
    h5::dataset(axes.get(), "doc_m", m.doc_m, {m.doc_m.size()}, "m", "depth of cut (second axis)");
    if (wear) h5::dataset(axes.get(), "wear_m", m.wear_m, {m.wear_m.size()}, "m", "wear-flat length (third axis)");
    const std::string shape = wear ? "(speed, doc, wear)" : "(speed, doc)";
    h5::dataset(f.get(), "ft_N_m", m.ft_N_m, dims, "N/m", "tangential cutter force per unit length, mean " + shape);
    h5::dataset(f.get(), "fn_N_m", m.fn_N_m, dims, "N/m", "normal cutter force per unit length, mean " + shape);
    h5::dataset(f.get(), "ft_se_N_m", m.ft_se_N_m, dims, "N/m", "standard error of ft_N_m");
    h5::dataset(f.get(), "fn_se_N_m", m.fn_se_N_m, dims, "N/m", "standard error of fn_N_m");
    if (!m.ft_fn_corr.empty())
      h5::dataset(f.get(), "ft_fn_corr", m.ft_fn_corr, dims, "-",
                  "correlation of the errors of ft_N_m and fn_N_m at each point (nodes independent of each other)");
    Handle pg = h5::make(H5Gcreate2(f.get(), "provenance", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                         "create group provenance");
    const cp::Provenance& p = m.provenance;
    h5::attr(pg.get(), "case_file", p.case_file);
    h5::attr(pg.get(), "case_hash", p.case_hash);
    h5::attr(pg.get(), "code_version", p.code_version.empty() ? version_string() : p.code_version);
    h5::attr(pg.get(), "created_utc", p.created_utc.empty() ? util::iso8601_utc_now() : p.created_utc);
    h5::attr(pg.get(), "runner", p.runner);
    h5::attr(pg.get(), "runner_doc", p.runner_doc);
    h5::attr(pg.get(), "rate_model", p.rate_model);
    h5::attr(pg.get(), "error_model", p.error_model.empty() ? (m.has_errors() ? "unstated" : "none") : p.error_model);
    h5::attr(pg.get(), "back_rake_deg", p.back_rake_deg);
    h5::attr(pg.get(), "chamfer_m", p.chamfer_m);
    h5::attr(pg.get(), "wear_flat_m", wear ? std::nan("") : (m.wear_m.empty() ? p.wear_flat_m : m.wear_m[0]));
    h5::attr(pg.get(), "cost_s", p.cost_s);
  }
  // A map that did not reach the disk (disk full) must not get its final name.
  f.commit();
}

namespace {
/// An open force-map file with the checks of its reading: every failure is an InputError
/// naming the file and what asked for it.
struct MapReader {
  std::string path, what;
  Handle f;

  [[noreturn]] void fail(const std::string& msg) const { throw InputError(path + ": " + msg + " (" + what + ")"); }
  bool exists(const std::string& p) const { return h5::exists(f.get(), p); }

  /// The file, its schema and version.
  void open() {
    std::error_code ec;
    if (!fs::exists(path, ec)) fail("force-map file not found");
    if (fs::is_directory(path, ec)) fail("is a directory, not a force-map file");
    h5::quiet();
    if (H5Fis_hdf5(path.c_str()) <= 0) fail("not an HDF5 file (a force map is written by the force_map scene)");
    f = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!f) fail("cannot open the HDF5 file");
    const auto schema = h5::read_attr_string(f.get(), "schema");
    if (!schema)
      fail(std::string("not a drillsim force map: the root attribute 'schema' is missing (expected '") + kSchema + "')");
    if (*schema != kSchema)
      fail("not a drillsim force map: root attribute 'schema' is '" + *schema + "', expected '" + kSchema + "'");
    const auto ver = h5::read_attr_number(f.get(), "schema_version");
    if (!ver || *ver != static_cast<double>(kSchemaVersion))
      fail("force-map schema_version " + (ver ? num(*ver) : std::string("(missing)")) + " is not supported (this build reads " +
           std::to_string(kSchemaVersion) + ")");
  }

  /// A numeric dataset with its unit checked; its shape into *dims_out.
  std::vector<double> read(const std::string& p, const std::string& unit, std::vector<hsize_t>* dims_out) const {
    Handle d(H5Dopen2(f.get(), p.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d) fail("'" + p + "' is not a dataset");
    Handle s(H5Dget_space(d.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(s.get());
    std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
    if (rank > 0) H5Sget_simple_extent_dims(s.get(), dims.data(), nullptr);
    std::size_t n = 1;
    for (hsize_t k : dims) n *= static_cast<std::size_t>(k);
    Handle t(H5Dget_type(d.get()), H5Tclose);
    if (H5Tget_class(t.get()) != H5T_FLOAT && H5Tget_class(t.get()) != H5T_INTEGER) fail("'" + p + "' is not numeric");
    std::vector<double> v(n);
    if (n > 0 && H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      fail("cannot read '" + p + "'");
    const auto u = h5::read_attr_string(d.get(), "unit");
    if (!u) fail("'" + p + "' has no 'unit' attribute (expected '" + unit + "')");
    if (*u != unit) fail("'" + p + "' has unit '" + *u + "', expected '" + unit + "'");
    if (dims_out) *dims_out = dims;
    return v;
  }

  /// The speed and depth axes, and the wear axis when there is one.
  void read_axes(cp::ForceMapData& m) const {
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
    if (exists("/axes/wear_m")) m.wear_m = read("/axes/wear_m", "m", nullptr);
  }

  /// The node values, each of the axes' shape.
  void read_values(cp::ForceMapData& m) const {
    std::vector<hsize_t> want{m.speed_m_s.size(), m.doc_m.size()};
    if (m.wear_m.size() > 1) want.push_back(m.wear_m.size());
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
      if (dims != want) fail("'/ft_fn_corr' has shape " + shape_text(dims) + "; the axes need " + shape_text(want));
    }
  }

  void read_provenance(cp::Provenance& p) const {
    if (!exists("/provenance")) return;
    Handle pg(H5Gopen2(f.get(), "/provenance", H5P_DEFAULT), H5Gclose);
    auto s = [&](const char* k) { return h5::read_attr_string(pg.get(), k).value_or(""); };
    auto d = [&](const char* k, double def) { return h5::read_attr_number(pg.get(), k).value_or(def); };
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
};
}  // namespace

cp::ForceMapData read_map_file(const std::string& path, const std::string& what) {
  MapReader r{path, what, {}};
  r.open();
  cp::ForceMapData m;
  r.read_axes(m);
  r.read_values(m);
  r.read_provenance(m.provenance);
  if (m.wear_m.size() == 1) m.provenance.wear_flat_m = m.wear_m[0];
  if (!std::isfinite(m.provenance.wear_flat_m)) m.provenance.wear_flat_m = 0.0;
  try {
    cp::validate(m);
  } catch (const std::invalid_argument& e) {
    r.fail(std::string("invalid force map: ") + e.what());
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

namespace {
/// The checks of a bit design file's reading: every failure is an InputError naming the file
/// and what asked for it.
struct BitReader {
  std::string path, what;

  [[noreturn]] void fail(const std::string& msg) const { throw InputError(path + ": " + msg + " (" + what + ")"); }
  double real(const toml::node& n, const std::string& key) const {
    if (auto v = n.value<double>()) return *v;
    fail("'" + key + "'" + line_of(n) + " must be a number");
  }
  int integer(const toml::node& n, const std::string& key) const {
    if (n.is_integer()) return static_cast<int>(*n.value<int64_t>());
    fail("'" + key + "'" + line_of(n) + " must be an integer");
  }

  /// One cutter's fields over c (the defaults); blades: its blade indices ([defaults]: null,
  /// where blade keys are not allowed).
  cp::Cutter cutter(const toml::table& t, cp::Cutter c, const std::string& where, std::vector<int>* blades) const {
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
  }

  /// The [[cutter]] entries over the defaults, one cutter per listed blade, in file order.
  void cutters(const toml::table& root, const cp::Cutter& def, cp::BitDesign& b) const {
    const toml::node* cs = root.get("cutter");
    if (!cs) fail("no [[cutter]] entries");
    const toml::array* arr = cs->as_array();
    if (!arr || !arr->is_array_of_tables()) fail("'cutter'" + line_of(*cs) + " must be an array of tables ([[cutter]])");
    int entry = 0;
    for (const toml::node& n : *arr) {
      ++entry;
      const std::string where = "[[cutter]] entry " + std::to_string(entry) + line_of(n);
      std::vector<int> blades;
      const cp::Cutter c = cutter(*n.as_table(), def, where, &blades);
      if (!n.as_table()->contains("radius_m")) fail(where + ": missing 'radius_m'");
      if (blades.empty()) fail(where + ": missing 'blade' (or 'blades = [...]')");
      for (int bl : blades) {
        cp::Cutter x = c;
        x.blade = bl;
        b.cutters.push_back(x);
      }
    }
  }
};
}  // namespace

cp::BitDesign read_bit_file(const std::string& path, const std::string& what) {
  const BitReader r{path, what};
  std::error_code ec;
  if (!fs::exists(path, ec)) r.fail("bit design file not found");
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw InputError(path + ":" + std::to_string(e.source().begin.line) + ":" + std::to_string(e.source().begin.column) +
                     ": TOML syntax error: " + std::string(e.description()) + " (" + what + ")");
  }
  for (auto&& [k, v] : root)
    if (!BitKeys::top().count(std::string(k.str())))
      r.fail("unknown key '" + std::string(k.str()) + "'" + line_of(v) + "; allowed: " + keys_text(BitKeys::top()));
  cp::BitDesign b;
  b.name = root["name"].value_or(fs::path(path).stem().string());
  if (auto* n = root.get("radius_m")) b.radius_m = r.real(*n, "radius_m");
  else r.fail("missing 'radius_m' (bit radius [m])");
  if (auto* n = root.get("blades")) b.blades = r.integer(*n, "blades");
  else r.fail("missing 'blades' (number of blades)");
  cp::Cutter def;
  def.width_m = 0;
  if (auto* d = root.get("defaults")) {
    if (!d->is_table()) r.fail("'defaults'" + line_of(*d) + " must be a table of cutter fields");
    def = r.cutter(*d->as_table(), def, "[defaults]", nullptr);
  }
  r.cutters(root, def, b);
  try {
    cp::validate(b);
  } catch (const cp::BitDesignError& e) {
    r.fail(std::string(e.what()) + " (cutters are numbered in file order, one per listed blade)");
  }
  return b;
}

}  // namespace drillsim::app
