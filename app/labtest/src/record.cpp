// Test records: CSV (header + rows) and HDF5 (one 1-D dataset per column) readers, unit
// conversion to SI, and the checks the evaluation relies on.
#include "drillsim/labtest/record.hpp"

#include "drillsim/h5/h5.hpp"
#include "drillsim/util/text.hpp"


#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <vector>

namespace drillsim::labtest {

namespace {

namespace fs = std::filesystem;
using Where = std::function<std::string(long)>;

/// Ten significant digits: a record's values as its messages quote them.
std::string num(double v) { return util::format_g(v, 10); }

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string unquote(std::string s) {
  s = trim(s);
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front())
    s = s.substr(1, s.size() - 2);
  return s;
}

double unit_scale(const std::string& unit, const std::map<std::string, double>& table,
                  const std::string& what) {
  auto it = table.find(unit);
  if (it == table.end()) throw std::invalid_argument("unknown " + what + " unit '" + unit + "'");
  return it->second;
}

/// The role of each column: case field, header name and SI unit (for messages).
struct Role {
  std::string field, name, unit;
};

std::vector<Role> roles(const ColumnSpec& c) {
  const std::string p = c.field_prefix.empty() ? "" : c.field_prefix + ".";
  std::vector<Role> r{{p + "time", c.time, c.time_unit},
                      {p + "displacement", c.displacement, c.displacement_unit},
                      {p + "rotation", c.rotation, c.rotation_unit},
                      {p + "axial", c.axial, c.force_unit},
                      {p + "tangential", c.tangential, c.force_unit}};
  if (!c.radial.empty()) r.push_back({p + "radial", c.radial, c.force_unit});
  return r;
}

std::string joined(const std::vector<std::string>& v) {
  const std::string s = util::join(v, ", ");
  return s.empty() ? std::string("(none)") : s;
}

[[noreturn]] void missing_column(const std::string& src, const Role& r,
                                 const std::vector<std::string>& present, const std::string& kind) {
  throw DataError(src + ": " + kind + " '" + r.name + "' (" + r.field +
                  ") is missing: allowed one of the " + kind + "s present: " + joined(present));
}

void check_finite(const std::string& src, const Role& r, const Eigen::VectorXd& v,
                  const Where& where) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw DataError(src + ": " + where(static_cast<long>(i)) + ", column '" + r.name + "' = " +
                      num(v[i]) + " is not finite: allowed a finite number [" + r.unit + "]");
}

// ---------------------------------------------------------------------------------------------
// CSV

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

struct RawColumns {
  std::vector<Eigen::VectorXd> cols;  ///< in the order of roles()
  Where where;
};

RawColumns read_csv(const std::string& path, const std::vector<Role>& rs) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path + ": cannot read record: " + std::strerror(errno));
  std::string line, header;
  long lineno = 0, header_line = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    header = t;
    header_line = lineno;
    break;
  }
  if (header.empty())
    throw DataError(path +
                    ": no header line: allowed a CSV file whose first line names the "
                    "columns (e.g. time_s,displacement_mm,angle_deg,fn_N,ft_N,fr_N)");
  char sep = ',';
  if (header.find(',') == std::string::npos) {
    if (header.find(';') != std::string::npos)
      sep = ';';
    else if (header.find('\t') != std::string::npos)
      sep = '\t';
  }
  std::vector<std::string> names;
  for (const std::string& h : split(header, sep)) names.push_back(unquote(h));
  std::vector<std::size_t> idx;
  for (const Role& r : rs) {
    auto it = std::find(names.begin(), names.end(), r.name);
    if (it == names.end()) missing_column(path, r, names, "column");
    idx.push_back(static_cast<std::size_t>(it - names.begin()));
  }
  const std::size_t need = *std::max_element(idx.begin(), idx.end()) + 1;
  std::vector<std::vector<double>> vals(rs.size());
  std::vector<long> lines;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> cells = split(t, sep);
    if (cells.size() < need)
      throw DataError(path + ": line " + std::to_string(lineno) + " has " +
                      std::to_string(cells.size()) + " fields: allowed " +
                      std::to_string(names.size()) + " as in the header (line " +
                      std::to_string(header_line) + ")");
    for (std::size_t k = 0; k < rs.size(); ++k) {
      std::string cell = unquote(cells[idx[k]]);
      const std::string shown = cell;
      if (!cell.empty() && cell[0] == '+') cell.erase(0, 1);
      double v = 0;
      const char* b = cell.data();
      const char* e = b + cell.size();
      const auto res = std::from_chars(b, e, v);
      if (cell.empty() || res.ec != std::errc() || res.ptr != e)
        throw DataError(path + ": line " + std::to_string(lineno) + ", column '" + rs[k].name +
                        "' = '" + shown + "' is not a number: allowed a finite number [" +
                        rs[k].unit + "]");
      if (!std::isfinite(v))
        throw DataError(path + ": line " + std::to_string(lineno) + ", column '" + rs[k].name +
                        "' = " + shown + " is not finite: allowed a finite number [" + rs[k].unit +
                        "]");
      vals[k].push_back(v);
    }
    lines.push_back(lineno);
  }
  RawColumns raw;
  for (auto& v : vals)
    raw.cols.push_back(Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  raw.where = [lines](long i) {
    return "line " + std::to_string(lines[static_cast<std::size_t>(i)]);
  };
  return raw;
}

// ---------------------------------------------------------------------------------------------
// HDF5

using h5::Handle;

herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->push_back(name);
  return 0;
}

RawColumns read_h5(const std::string& path, const std::vector<Role>& rs, const std::string& group) {
  h5::quiet();  // errors are reported as DataError below
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw DataError(path + ": cannot read record: " +
                    (fs::exists(path, ec) ? "not a regular file" : std::strerror(ENOENT)));
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw DataError(path + ": not an HDF5 file: allowed .h5/.hdf5 files written by HDF5");
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (f.get() < 0) throw DataError(path + ": cannot open as HDF5");
  if (group != "/" && H5Lexists(f.get(), group.c_str(), H5P_DEFAULT) <= 0)
    throw DataError(path + ": group '" + group +
                    "' (h5_group) is missing: allowed an existing group");
  Handle g(H5Gopen2(f.get(), group.c_str(), H5P_DEFAULT), H5Gclose);
  if (g.get() < 0) throw DataError(path + ": '" + group + "' is not a group: allowed a group");
  std::vector<std::string> present;
  H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_name, &present);
  RawColumns raw;
  hssize_t len = -1;
  for (const Role& r : rs) {
    if (std::find(present.begin(), present.end(), r.name) == present.end())
      missing_column(path, r, present, "dataset");
    Handle d(H5Dopen2(g.get(), r.name.c_str(), H5P_DEFAULT), H5Dclose);
    if (d.get() < 0)
      throw DataError(path + ": '" + r.name + "' is not a dataset: allowed a 1-D dataset");
    Handle t(H5Dget_type(d.get()), H5Tclose);
    const H5T_class_t cls = H5Tget_class(t.get());
    if (cls != H5T_FLOAT && cls != H5T_INTEGER)
      throw DataError(path + ": dataset '" + r.name +
                      "' is not numeric: allowed a 1-D numeric dataset");
    Handle s(H5Dget_space(d.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(s.get());
    hsize_t dims[2] = {0, 0};
    if (rank >= 1 && rank <= 2) H5Sget_simple_extent_dims(s.get(), dims, nullptr);
    if (!(rank == 1 || (rank == 2 && dims[1] == 1)))
      throw DataError(path + ": dataset '" + r.name + "' has rank " + std::to_string(rank) +
                      ": allowed a 1-D dataset");
    const hssize_t n = H5Sget_simple_extent_npoints(s.get());
    if (len >= 0 && n != len)
      throw DataError(path + ": dataset '" + r.name + "' has " + std::to_string(n) +
                      " values: allowed " + std::to_string(len) + " like '" + rs.front().name +
                      "'");
    len = n;
    Eigen::VectorXd v(static_cast<Eigen::Index>(n));
    if (n > 0 && H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      throw DataError(path + ": cannot read dataset '" + r.name + "'");
    raw.cols.push_back(std::move(v));
  }
  raw.where = [](long i) { return "item " + std::to_string(i); };
  return raw;
}

// ---------------------------------------------------------------------------------------------
// Conversion and checks

Record convert(const std::string& src, const ColumnSpec& c, const SurfaceSpec& surf,
               const std::vector<Role>& rs, RawColumns raw) {
  Record rec;
  rec.source = src;
  rec.rotation_column = c.rotation;
  for (std::size_t k = 0; k < rs.size(); ++k) check_finite(src, rs[k], raw.cols[k], raw.where);
  const Eigen::Index n = raw.cols[0].size();
  if (n < 16) throw DataError(src + ": " + std::to_string(n) + " data rows: allowed at least 16");
  const Role& tr = rs[0];
  const double ts = unit_scale(c.time_unit, {{"s", 1.0}, {"ms", 1e-3}}, "time");
  rec.time_s = raw.cols[0] * ts;
  std::vector<double> steps(static_cast<std::size_t>(n - 1));
  for (Eigen::Index i = 1; i < n; ++i) {
    const double dt = rec.time_s[i] - rec.time_s[i - 1];
    if (!(dt > 0))
      throw DataError(src + ": " + raw.where(static_cast<long>(i)) + ", column '" + tr.name +
                      "' = " + num(raw.cols[0][i]) + " is not after the previous time " +
                      num(raw.cols[0][i - 1]) + ": allowed strictly increasing times [" + tr.unit +
                      "]");
    steps[static_cast<std::size_t>(i - 1)] = dt;
  }
  std::vector<double> sorted = steps;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                   sorted.end());
  const double med = sorted[sorted.size() / 2];
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (std::fabs(steps[i] - med) > 0.01 * med)
      throw DataError(src + ": " + raw.where(static_cast<long>(i + 1)) + ", column '" + tr.name +
                      "': time step " + num(steps[i] / ts) + " " + tr.unit + " is " +
                      num(std::round(100 * std::fabs(steps[i] - med) / med)) +
                      " % off the median step " + num(med / ts) + " " + tr.unit +
                      ": allowed within 1 % (the zero-phase filter needs uniform sampling)");
  rec.sample_rate_Hz = static_cast<double>(n - 1) / (rec.time_s[n - 1] - rec.time_s[0]);

  const double ds =
      unit_scale(c.displacement_unit, {{"m", 1.0}, {"mm", 1e-3}, {"um", 1e-6}, {"in", 0.0254}},
                 "displacement");
  const Eigen::VectorXd disp = raw.cols[1] * ds;
  const double ref = surf.first_sample ? disp[0] : surf.displacement_m;
  rec.depth_m = (disp.array() - ref) * (c.displacement_down ? 1.0 : -1.0);

  // Rotation: angles are unwrapped (steps beyond half a turn are wraps of the encoder), speeds
  // integrated with the trapezoidal rule; a rock turning the other way is mirrored.
  const Role& rr = rs[2];
  const std::string& ru = c.rotation_unit;
  Eigen::VectorXd th(n);
  const bool speed = ru == "rpm" || ru == "rad_s";
  if (speed) {
    const double s = ru == "rpm" ? 2 * M_PI / 60 : 1.0;
    th[0] = 0;
    for (Eigen::Index i = 1; i < n; ++i) {
      const double step =
          0.5 * s * (raw.cols[2][i] + raw.cols[2][i - 1]) * (rec.time_s[i] - rec.time_s[i - 1]);
      if (std::fabs(step) >= M_PI)
        throw DataError(src + ": " + raw.where(static_cast<long>(i)) + ", column '" + rr.name +
                        "' = " + num(raw.cols[2][i]) + " turns the rock " +
                        num(std::fabs(step) * 180 / M_PI) +
                        " deg in one sample: allowed less than 180 deg per sample");
      th[i] = th[i - 1] + step;
    }
  } else {
    const double s =
        unit_scale(ru, {{"deg", M_PI / 180}, {"rad", 1.0}, {"rev", 2 * M_PI}}, "rotation");
    th[0] = 0;
    for (Eigen::Index i = 1; i < n; ++i) {
      double step = s * (raw.cols[2][i] - raw.cols[2][i - 1]);
      step -= 2 * M_PI * std::round(step / (2 * M_PI));
      th[i] = th[i - 1] + step;
    }
  }
  if (th[n - 1] < 0) th = -th;
  if (!(th[n - 1] > 0))
    throw DataError(src + ": column '" + rr.name + "' shows no rotation: allowed a turning rock (" +
                    rr.field + " in " + rr.unit + ")");
  for (Eigen::Index i = 1; i < n; ++i)
    if (th[i] < th[i - 1])
      throw DataError(src + ": " + raw.where(static_cast<long>(i)) + ", column '" + rr.name +
                      "' = " + num(raw.cols[2][i]) + " turns the rock backward by " +
                      num((th[i - 1] - th[i]) * 180 / M_PI) +
                      " deg: allowed a rock turning one way");
  rec.angle_rad = th;

  const double fsc =
      unit_scale(c.force_unit, {{"N", 1.0}, {"kN", 1e3}, {"lbf", 4.4482216152605}}, "force");
  rec.fn_N = raw.cols[3] * fsc;
  rec.ft_N = raw.cols[4] * fsc;
  rec.has_radial = rs.size() > 5;
  rec.fr_N = rec.has_radial ? Eigen::VectorXd(raw.cols[5] * fsc) : Eigen::VectorXd::Zero(n);
  return rec;
}

}  // namespace

Record read_record(const std::string& path, const ColumnSpec& cols, const SurfaceSpec& surface) {
  const std::vector<Role> rs = roles(cols);
  const std::string ext = lower(fs::path(path).extension().string());
  if (ext == ".csv" || ext == ".txt") return convert(path, cols, surface, rs, read_csv(path, rs));
  if (ext == ".h5" || ext == ".hdf5")
    return convert(path, cols, surface, rs, read_h5(path, rs, cols.h5_group));
  throw DataError(path + ": unknown record format '" + ext + "': allowed .csv, .txt, .h5, .hdf5");
}

Record make_record(const std::string& source, const ColumnSpec& cols, const SurfaceSpec& surface,
                   const Eigen::VectorXd& time, const Eigen::VectorXd& displacement,
                   const Eigen::VectorXd& rotation, const Eigen::VectorXd& fn,
                   const Eigen::VectorXd& ft, const Eigen::VectorXd* fr) {
  ColumnSpec c = cols;
  if (!fr) c.radial.clear();
  const std::vector<Role> rs = roles(c);
  RawColumns raw;
  raw.cols = {time, displacement, rotation, fn, ft};
  if (fr) raw.cols.push_back(*fr);
  for (const auto& v : raw.cols)
    if (v.size() != time.size()) throw std::invalid_argument("make_record: column sizes differ");
  raw.where = [](long i) { return "row " + std::to_string(i); };
  return convert(source, c, surface, rs, std::move(raw));
}

}  // namespace drillsim::labtest
