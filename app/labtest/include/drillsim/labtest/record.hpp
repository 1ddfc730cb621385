#pragma once
// One single-cutter test record (seed paper §2.1: cutter vertical displacement, rock rotation,
// axial, tangential and radial force over time) read from CSV or HDF5, converted to SI and
// checked. Every problem with the data is a DataError whose message names the file, the column,
// the row, the value and what is allowed.
#include <Eigen/Dense>

#include <stdexcept>
#include <string>

namespace drillsim::labtest {

class DataError : public std::runtime_error {
 public:
  explicit DataError(const std::string& msg) : std::runtime_error(msg) {}
};

/// Which columns (CSV header names or HDF5 dataset names) hold what, and in which unit.
/// `field_*` are the names of the case fields that chose each column, quoted in messages.
struct ColumnSpec {
  std::string time = "time_s", displacement = "displacement_mm", rotation = "angle_deg",
              axial = "fn_N", tangential = "ft_N", radial = "fr_N";  ///< radial "" = absent
  std::string time_unit = "s";                                       ///< s, ms
  std::string displacement_unit = "mm";                              ///< m, mm, um, in
  bool displacement_down = true;         ///< readings grow as the cutter moves into the rock
  std::string rotation_unit = "deg";     ///< angle: deg, rad, rev; speed: rpm, rad_s
  std::string force_unit = "N";          ///< N, kN, lbf
  std::string h5_group = "/";            ///< HDF5: group holding one 1-D dataset per column
  std::string field_prefix = "columns";  ///< e.g. "cutter_test.columns" for messages
};

/// How the rock surface is found: the cutter touches it at the first sample, or at a given
/// displacement reading (converted to m, same sign convention as the record).
struct SurfaceSpec {
  bool first_sample = true;
  double displacement_m = 0.0;
};

struct Record {
  std::string source;                ///< file path as given (for messages)
  Eigen::VectorXd time_s;            ///< strictly increasing, uniformly sampled
  Eigen::VectorXd depth_m;           ///< cutter penetration below the original surface (down +)
  Eigen::VectorXd angle_rad;         ///< rock rotation, unwrapped, non-decreasing from 0
  Eigen::VectorXd fn_N, ft_N, fr_N;  ///< axial (normal), tangential, radial force
  bool has_radial = false;           ///< fr_N is zero when false
  double sample_rate_Hz = 0;         ///< 1 / mean step
  std::string rotation_column;       ///< header name of the rotation column (for messages)
  long rows() const { return static_cast<long>(time_s.size()); }
};

/// Read by extension: .csv / .txt (comma, semicolon or tab separated, one header line, '#'
/// comment lines and blank lines skipped) or .h5 / .hdf5. Checks: the file exists and parses,
/// every column is present, every value is a finite number, at least 16 rows, time strictly
/// increasing with steps within 1 % of the median step (the filter assumes uniform sampling),
/// the rock turning one way by less than half a turn per sample. Throws DataError.
Record read_record(const std::string& path, const ColumnSpec& cols, const SurfaceSpec& surface);

/// The same conversions and checks on columns already in memory, in the units of `cols`
/// (tests, other readers); rows are named "row I" (0-based) in messages. fr may be null.
Record make_record(const std::string& source, const ColumnSpec& cols, const SurfaceSpec& surface,
                   const Eigen::VectorXd& time, const Eigen::VectorXd& displacement,
                   const Eigen::VectorXd& rotation, const Eigen::VectorXd& fn,
                   const Eigen::VectorXd& ft, const Eigen::VectorXd* fr);

}  // namespace drillsim::labtest
