#pragma once
// Run outputs: one HDF5 file per run (written as NAME.h5.tmp, renamed to NAME.h5 when closed),
// datasets carrying "unit" and "doc" attributes, appendable time series flushed as they grow,
// and summary.json with the headline numbers. Every HDF5 id is owned by an RAII handle.
#include <Eigen/Dense>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace drillsim::app {

/// The output directory cannot be used: it is a file, lies under a file, is not writable, or
/// another run holds its lock. The command line reports it as bad input (exit 2).
class OutputDirError : public std::runtime_error {
 public:
  explicit OutputDirError(const std::string& msg) : std::runtime_error(msg) {}
};

/// Exclusive use of an output directory while the object lives. Creates DIR (and its parents)
/// and DIR/.lock without truncating anything, then holds flock(LOCK_EX) on DIR/.lock, so a
/// second run into DIR fails here, before it creates or truncates any file. The lock file
/// (holding the owner's pid) stays behind; the lock goes with the process, even on SIGKILL.
/// Throws OutputDirError naming the path.
class OutputDirLock {
 public:
  explicit OutputDirLock(const std::string& dir);
  ~OutputDirLock();
  OutputDirLock(const OutputDirLock&) = delete;
  OutputDirLock& operator=(const OutputDirLock&) = delete;
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  int fd_ = -1;
};

/// The first existing component of path (from the root down) that is not a directory, or ""
/// (a path "under a file" cannot be created).
std::string first_non_directory(const std::string& path);

/// The checks of OutputDirLock that need no change on disk (for `drillsim check`): DIR is not
/// a file, lies under no file, and it (or its nearest existing parent) is writable. Throws
/// OutputDirError.
void check_output_dir(const std::string& dir);

/// True once an H5Fclose failed (disk full, file-size limit). HDF5 keeps such a file half
/// closed and crashes on it in its exit handler, so the program should leave with _exit()
/// after flushing its own streams (cli_main(argc, argv) does).
bool hdf5_close_failed();
void note_hdf5_close_failed();  ///< for HDF5 files written outside Output

/// Appendable 2D table (rows × columns) in one chunked dataset plus per-column unit attributes.
/// The dataset's int64 attribute valid_rows counts the rows that hold data: updated after each
/// file flush to the rows written before it (so after a kill it never exceeds what reached the
/// disk) and to every row by the close; rows beyond it (a write that failed after the extent
/// grew, or data still in memory at a kill) read as zeros and are not data. Output::close()
/// also lists it per series in summary.json ("valid_rows": {path: rows}).
/// Rows are buffered (up to one chunk) and written by append() when the buffer is full, by
/// flush() (which also calls H5Fflush so that the file on disk holds every row so far), by the
/// destructor, and by Output::close(); a buffer write also flushes the file when the last flush
/// is more than 10 s old. Using a writer after its Output closed is a logic_error.
class SeriesWriter {
 public:
  SeriesWriter();
  ~SeriesWriter();
  SeriesWriter(SeriesWriter&&) noexcept;
  SeriesWriter& operator=(SeriesWriter&&) noexcept;
  void append(const std::vector<double>& row);  ///< row.size() == number of columns
  void flush();
  std::size_t rows() const;
  struct Impl;
 private:
  std::unique_ptr<Impl> impl_;
  friend class Output;
};

class Output {
 public:
  /// Opens DIR/NAME.h5.tmp for writing; creates DIR if needed. Writes the root attributes
  /// drillsim_version, created (ISO 8601 UTC) and status = "running" (replaced by close()).
  /// Errors (directory, HDF5) are std::runtime_error.
  Output(const std::string& dir, const std::string& name = "drillsim");
  ~Output();  ///< if not closed: closes as incomplete (status "failed"), keeps the file
  Output(const Output&) = delete;
  Output& operator=(const Output&) = delete;

  const std::string& dir() const;
  std::string h5_path() const;  ///< final path DIR/NAME.h5
  std::string tmp_path() const;  ///< DIR/NAME.h5.tmp, the file while it is being written
  std::string summary_path() const;  ///< DIR/summary.json
  bool is_closed() const;

  /// Groups are created on demand ("/string_time/series"; a path without the leading '/' is
  /// taken from the root). Writing to the path of an existing dataset replaces it. Every
  /// dataset gets the string attributes "unit" and "doc".
  void write(const std::string& path, const Eigen::VectorXd& v, const std::string& unit,
             const std::string& doc);
  void write(const std::string& path, const Eigen::MatrixXd& m, const std::string& unit,
             const std::string& doc);  ///< row-major on disk, shape (rows, cols)
  void write(const std::string& path, const std::vector<double>& v, const std::string& unit,
             const std::string& doc);
  void write(const std::string& path, const Eigen::VectorXcd& v, const std::string& unit,
             const std::string& doc);  ///< complex as (n, 2) [re, im] with attribute "layout"
  void write_scalar(const std::string& path, double v, const std::string& unit,
                    const std::string& doc);
  void write_int(const std::string& path, long v, const std::string& doc,
                 const std::string& unit = "-");
  /// Variable-length UTF-8 string (scalar dataset); unit "".
  void write_string(const std::string& path, const std::string& s, const std::string& doc = {});
  void write_strings(const std::string& path, const std::vector<std::string>& s,
                     const std::string& doc = {});
  /// Attribute on an existing group or dataset (created if it is a group path). Replaces an
  /// attribute of the same name. "/" is the root group.
  void attr(const std::string& path, const std::string& name, const std::string& value);
  void attr(const std::string& path, const std::string& name, double value);
  void attr_int(const std::string& path, const std::string& name, long value);  ///< int64

  /// Appendable series at path with named columns and their units.
  SeriesWriter series(const std::string& path, const std::vector<std::string>& columns,
                      const std::vector<std::string>& units, const std::string& doc);

  void flush();

  /// Summary entries (summary.json): "scene.key" -> number / string, nested by the dots
  /// ({"scene": {"key": ...}}), in insertion order. The keys written by close() (status,
  /// wall_time_s, drillsim_version, h5_file, output_error) are reserved; a key that would turn an existing
  /// entry into an object (or the reverse) is a logic_error.
  void summary(const std::string& key, double value);
  void summary(const std::string& key, const std::string& value);
  void summary(const std::string& key, const char* value) { summary(key, std::string(value)); }
  /// Counts are JSON integers (12, not 12.0).
  void summary(const std::string& key, long long value);
  void summary(const std::string& key, int value) { summary(key, static_cast<long long>(value)); }
  void summary(const std::string& key, long value) { summary(key, static_cast<long long>(value)); }
  void summary(const std::string& key, unsigned value) { summary(key, static_cast<long long>(value)); }
  void summary(const std::string& key, unsigned long value) { summary(key, static_cast<long long>(value)); }
  void summary(const std::string& key, unsigned long long value) {
    summary(key, static_cast<long long>(value));
  }
  void summary_bool(const std::string& key, bool value);  ///< a JSON true/false
  /// A JSON value given as text (lists of records); std::invalid_argument if it does not parse.
  void summary_json(const std::string& key, const std::string& json_text);
  /// summary.json as it stands (without the keys close() adds), for the end-of-run report.
  std::string summary_text() const;

  /// A warning about the numbers of a scene, collected for the end-of-run report (the scene
  /// also keeps it in its own /<scene>/warnings dataset). In order of arrival.
  void warning(const std::string& scene, const std::string& text);
  struct Note {
    std::string scene, text;
  };
  std::vector<Note> warnings() const;

  /// Close the file and write summary.json. status: "complete", "interrupted" or "failed".
  /// Root attributes written here: status, wall_time_s. A file that closed cleanly is renamed
  /// to NAME.h5 whatever the status, so an interrupted or failed run keeps what it had (marked
  /// by its status). Every write is checked, and nothing that failed is renamed into place:
  ///  - the HDF5 file failed (a write, the close or its fsync): it stays NAME.h5.tmp, an
  ///    earlier NAME.h5 is left alone, and summary.json records status "failed", the error
  ///    and h5_file = "NAME.h5.tmp";
  ///  - summary.json.tmp failed (write, close or fsync): it is removed, an earlier summary.json
  ///    is left alone, and the HDF5 file also stays NAME.h5.tmp (the two final files always
  ///    belong to the same run).
  /// Either failure throws std::runtime_error after the rest was done. Closing twice is a
  /// logic_error.
  void close(const std::string& status, double wall_time_s);

  struct Impl;
 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace drillsim::app
