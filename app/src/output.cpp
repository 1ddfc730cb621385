// Run outputs through the HDF5 layer (drillsim/h5/h5.hpp: every hid_t owned by a Handle) and nlohmann_json.
// The file is written as NAME.h5.tmp and renamed to NAME.h5 by close(); summary.json likewise
// goes through summary.json.tmp. The default (earliest) file-format bounds are kept so that a
// file flushed with H5Fflush can be read after a crash without h5clear.
#include "drillsim/app/output.hpp"

#include "drillsim/app/run.hpp"
#include "drillsim/h5/h5.hpp"
#include "drillsim/util/text.hpp"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <stdexcept>

namespace drillsim::app {

namespace fs = std::filesystem;

namespace {

using h5::check;
using h5::make;
using H5Handle = h5::Handle;

/// "/a/b/c" from "a/b/c" or "/a/b/c/"; rejects empty components.
std::string normalize(const std::string& path) {
  std::string p = path;
  if (p.empty() || p[0] != '/') p = "/" + p;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  if (p.find("//") != std::string::npos)
    throw std::invalid_argument("output: malformed HDF5 path '" + path + "'");
  return p;
}

const std::vector<std::string>& reserved_summary_keys() {
  static const std::vector<std::string> keys{"status", "wall_time_s", "drillsim_version",
                                             "h5_file", "output_error", "valid_rows"};
  return keys;
}

}  // namespace

bool hdf5_close_failed() { return h5::close_failed(); }
void note_hdf5_close_failed() { h5::note_close_failed(); }

// ---------------------------------------------------------------------------------------------
// OutputDirLock

std::string first_non_directory(const std::string& path) {
  const fs::path p(path);
  fs::path cur;
  for (const fs::path& part : p) {
    cur /= part;
    std::error_code ec;
    const fs::file_status st = fs::status(cur, ec);
    if (ec || !fs::exists(st)) return {};
    if (!fs::is_directory(st)) return cur.string();
  }
  return {};
}

void check_output_dir(const std::string& dir0) {
  const std::string dir = dir0.empty() ? "." : dir0;
  const std::string shown = "output directory '" + dir + "'";
  std::string bare = dir;
  while (bare.size() > 1 && bare.back() == '/') bare.pop_back();
  if (const std::string f = first_non_directory(bare); !f.empty())
    throw OutputDirError(shown + (f == bare ? std::string(" is a file, not a directory")
                                            : " lies under '" + f + "', which is a file") +
                         " (choose another --out)");
  fs::path p = fs::absolute(fs::path(bare)).lexically_normal();
  std::error_code ec;
  while (!fs::exists(p, ec) && p.has_parent_path() && p != p.parent_path()) p = p.parent_path();
  if (::access(p.c_str(), W_OK | X_OK) != 0)
    throw OutputDirError(shown + " is not writable: " + p.string() + ": " + std::strerror(errno) +
                         " (choose another --out)");
}

OutputDirLock::OutputDirLock(const std::string& dir) : dir_(dir.empty() ? "." : dir) {
  const std::string shown = "output directory '" + dir_ + "'";
  std::string bare = dir_;
  while (bare.size() > 1 && bare.back() == '/') bare.pop_back();
  if (const std::string f = first_non_directory(bare); !f.empty())
    throw OutputDirError(shown + (f == bare
                                      ? std::string(" is a file, not a directory")
                                      : " lies under '" + f + "', which is a file") +
                         " (choose another --out)");
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec)
    throw OutputDirError("cannot create " + shown + ": " + ec.message() + " (choose another --out)");
  const std::string lock_path = (fs::path(dir_) / ".lock").string();
  // O_CREAT without O_TRUNC: opening never changes a file another run may be using.
  fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0 || ::access(dir_.c_str(), W_OK | X_OK) != 0) {
    const int e = errno;
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    throw OutputDirError(shown + " is not writable: cannot create " + lock_path + ": " +
                         std::strerror(e) + " (choose another --out)");
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    char buf[32] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    std::string owner;
    if (n > 0) {
      std::string pid(buf, static_cast<std::size_t>(n));
      while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
      if (!pid.empty() && pid.find_first_not_of("0123456789") == std::string::npos)
        owner = " (pid " + pid + ")";
    }
    ::close(fd_);
    fd_ = -1;
    if (e == EWOULDBLOCK)
      throw OutputDirError(shown + " is in use by another drillsim run" + owner +
                           "; wait for it to finish or choose another --out");
    throw OutputDirError("cannot lock " + lock_path + ": " + std::strerror(e));
  }
  // Ours now: record the pid for the message a second run prints (best effort).
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t ignored = ::pwrite(fd_, pid.data(), pid.size(), 0);
    (void)ignored;
  }
}

OutputDirLock::~OutputDirLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

// ---------------------------------------------------------------------------------------------
// SeriesWriter

namespace {
using Clock = std::chrono::steady_clock;
/// Series buffers that fill up also flush the file when the last flush is older than this, so
/// a long run keeps its data on disk even if the scene never calls flush().
constexpr double kAutoFlush_s = 10.0;

struct SeriesState;

/// The open file as seen by its series writers.
struct FileState {
  hid_t file = -1;  ///< not owned (Output::Impl owns it)
  Clock::time_point last_flush = Clock::now();
  std::vector<std::weak_ptr<SeriesState>> series;  ///< to mark their valid rows after a flush
  void flush();
};

/// Shared between the SeriesWriter and the Output that created it (so close() can finish it).
struct SeriesState {
  H5Handle dset;
  std::shared_ptr<FileState> file;
  std::string path;
  std::size_t ncols = 0;
  std::size_t chunk_rows = 1;
  hsize_t rows_written = 0;
  std::vector<double> buffer;  ///< row-major, whole rows
  bool open = true;

  std::size_t buffered_rows() const { return buffer.size() / ncols; }

  void write_buffer() {
    const std::size_t n = buffered_rows();
    if (n == 0) return;
    const hsize_t new_rows = rows_written + n;
    const hsize_t extent[2] = {new_rows, static_cast<hsize_t>(ncols)};
    check(H5Dset_extent(dset.get(), extent), "extend " + path);
    H5Handle fspace = make(H5Dget_space(dset.get()), H5Sclose, "get dataspace of " + path);
    const hsize_t start[2] = {rows_written, 0};
    const hsize_t count[2] = {static_cast<hsize_t>(n), static_cast<hsize_t>(ncols)};
    check(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr),
          "select rows of " + path);
    H5Handle mspace = h5::dataspace({count[0], count[1]});
    check(H5Dwrite(dset.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), H5P_DEFAULT,
                   buffer.data()),
          "write rows of " + path);
    rows_written = new_rows;
    buffer.clear();
  }

  /// Attribute valid_rows = rows: the rows of the dataset that hold data. Rows beyond it (a
  /// write that failed after the extent grew, or a kill before the data reached the disk)
  /// read as zeros and are not data.
  void mark_valid(hsize_t rows) {
    const long long v = static_cast<long long>(rows);
    if (check(H5Aexists(dset.get(), "valid_rows"), "check attribute valid_rows of " + path) > 0) {
      H5Handle a = make(H5Aopen(dset.get(), "valid_rows", H5P_DEFAULT), H5Aclose, "open valid_rows of " + path);
      check(H5Awrite(a.get(), H5T_NATIVE_LLONG, &v), "write valid_rows of " + path);
    } else {
      h5::attr_int(dset.get(), "valid_rows", v);
    }
    valid_rows = rows;
  }
  hsize_t valid_rows = 0;

  /// Write what is buffered, mark every row valid and release the dataset (idempotent). A
  /// failed write leaves valid_rows at the rows written before it.
  void finish() {
    if (!open) return;
    open = false;
    write_buffer();
    mark_valid(rows_written);
    dset.reset();
  }
};

void FileState::flush() {
  check(H5Fflush(file, H5F_SCOPE_LOCAL), "flush");
  last_flush = Clock::now();
  // Rows written before this flush are on disk now. The new count lands with the next flush
  // (or the close), so the count in the file never exceeds the rows that reached the disk.
  for (auto& w : series)
    if (auto st = w.lock(); st && st->open) st->mark_valid(st->rows_written);
}
}  // namespace

struct SeriesWriter::Impl {
  std::shared_ptr<SeriesState> state;
};

SeriesWriter::SeriesWriter() = default;
SeriesWriter::SeriesWriter(SeriesWriter&&) noexcept = default;

SeriesWriter& SeriesWriter::operator=(SeriesWriter&& o) noexcept {
  if (this != &o) {
    if (impl_ && impl_->state) {
      try {
        impl_->state->finish();
      } catch (const std::exception& e) {
        std::cerr << "drillsim: warning: " << e.what() << "\n";
      }
    }
    impl_ = std::move(o.impl_);
  }
  return *this;
}

SeriesWriter::~SeriesWriter() {
  if (impl_ && impl_->state) {
    try {
      impl_->state->finish();
    } catch (const std::exception& e) {
      std::cerr << "drillsim: warning: " << e.what() << "\n";
    }
  }
}

namespace {
SeriesState& live_state(const std::unique_ptr<SeriesWriter::Impl>& impl) {
  if (!impl || !impl->state) throw std::logic_error("SeriesWriter: not attached to an Output");
  if (!impl->state->open)
    throw std::logic_error("SeriesWriter '" + impl->state->path + "' used after it was closed");
  return *impl->state;
}
}  // namespace

void SeriesWriter::append(const std::vector<double>& row) {
  SeriesState& s = live_state(impl_);
  if (row.size() != s.ncols)
    throw std::invalid_argument("SeriesWriter '" + s.path + "': row has " +
                                std::to_string(row.size()) + " values, expected " +
                                std::to_string(s.ncols));
  s.buffer.insert(s.buffer.end(), row.begin(), row.end());
  if (s.buffered_rows() >= s.chunk_rows) {
    s.write_buffer();
    if (std::chrono::duration<double>(Clock::now() - s.file->last_flush).count() > kAutoFlush_s)
      s.file->flush();
  }
}

void SeriesWriter::flush() {
  SeriesState& s = live_state(impl_);
  s.write_buffer();
  s.file->flush();
}

std::size_t SeriesWriter::rows() const {
  if (!impl_ || !impl_->state) return 0;
  return static_cast<std::size_t>(impl_->state->rows_written) + impl_->state->buffered_rows();
}

// ---------------------------------------------------------------------------------------------
// Output

struct Output::Impl {
  std::string dir, name;
  H5Handle file;
  std::vector<std::shared_ptr<SeriesState>> series;
  nlohmann::ordered_json summary = nlohmann::ordered_json::object();
  std::vector<Output::Note> warnings;
  mutable std::mutex warnings_mutex;  // scenes may warn from worker threads
  std::shared_ptr<FileState> file_state = std::make_shared<FileState>();
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  bool closed = false;

  hid_t fid() const {
    if (closed) throw std::logic_error("output " + name + ".h5: used after close()");
    return file.get();
  }

  std::string final_path() const { return (fs::path(dir) / (name + ".h5")).string(); }
  std::string tmp_path() const { return (fs::path(dir) / (name + ".h5.tmp")).string(); }

  /// 1 dataset, 2 group, 0 absent; walks the components so missing parents are not errors.
  int kind(const std::string& path) const {
    if (path == "/") return 2;
    if (!h5::exists(fid(), path)) return 0;
    H5Handle obj = make(H5Oopen(fid(), path.c_str(), H5P_DEFAULT), H5Oclose, "open " + path);
    const H5I_type_t t = H5Iget_type(obj.get());
    return t == H5I_DATASET ? 1 : t == H5I_GROUP ? 2 : 3;
  }


  /// Prepare path for a new dataset: remove an existing dataset there (never a group).
  void make_room(const std::string& path) {
    const int k = kind(path);
    if (k == 0) return;
    if (k != 1)
      throw std::logic_error("output: '" + path + "' is a group, cannot write a dataset there");
    check(H5Ldelete(fid(), path.c_str(), H5P_DEFAULT), "replace " + path);
  }

  H5Handle open_object(const std::string& path, bool create_group) {
    const int k = kind(path);
    if (k == 0) {
      if (!create_group) throw std::logic_error("output: '" + path + "' does not exist");
      H5Handle l = h5::intermediate_groups();
      H5Handle g = make(H5Gcreate2(fid(), path.c_str(), l.get(), H5P_DEFAULT, H5P_DEFAULT),
                        H5Gclose, "create group " + path);
    }
    return make(H5Oopen(fid(), path.c_str(), H5P_DEFAULT), H5Oclose, "open " + path);
  }


  H5Handle create_dataset(const std::string& path0, hid_t file_type,
                          const std::vector<hsize_t>& dims, const std::vector<hsize_t>& maxdims = {},
                          hid_t dcpl = H5P_DEFAULT) {
    const std::string path = normalize(path0);
    make_room(path);
    H5Handle space = h5::dataspace(dims, maxdims);
    H5Handle l = h5::intermediate_groups();
    return make(H5Dcreate2(fid(), path.c_str(), file_type, space.get(), l.get(), dcpl,
                           H5P_DEFAULT),
                H5Dclose, "create dataset " + path);
  }

  void write_doubles(const std::string& path, const double* data, const std::vector<hsize_t>& dims,
                     const std::string& unit, const std::string& doc) {
    H5Handle d = create_dataset(path, H5T_IEEE_F64LE, dims);
    hsize_t n = 1;
    for (hsize_t x : dims) n *= x;
    if (n > 0)
      check(H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
            "write " + path);
    h5::unit_doc(d.get(), unit, doc);
  }

  /// Finish every series (the first failure is rethrown after all were tried) and note the
  /// rows each holds for summary.json.
  void finish_series() {
    std::exception_ptr first;
    for (auto& st : series) {
      try {
        st->finish();
      } catch (...) {
        if (!first) first = std::current_exception();
      }
      valid_rows[st->path] = static_cast<long long>(st->valid_rows);
    }
    series.clear();
    if (first) std::rethrow_exception(first);
  }
  nlohmann::ordered_json valid_rows = nlohmann::ordered_json::object();
};

Output::Output(const std::string& dir, const std::string& name) : impl_(std::make_unique<Impl>()) {
  h5::quiet();
  if (name.empty() || name.find('/') != std::string::npos)
    throw std::invalid_argument("output: invalid file name '" + name + "'");
  impl_->dir = dir.empty() ? "." : dir;
  impl_->name = name;
  std::error_code ec;
  fs::create_directories(impl_->dir, ec);
  if (ec)
    throw std::runtime_error("cannot create output directory '" + impl_->dir +
                             "': " + ec.message());
  H5Handle fapl = make(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "create file access list");
  // Closing the file closes every object still open in it (a forgotten id cannot keep the
  // file open past the rename).
  check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), "set close degree");
  const std::string tmp = impl_->tmp_path();
  impl_->file = make(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose,
                     "create " + tmp);
  impl_->file_state->file = impl_->file.get();
  attr("/", "drillsim_version", version_string());
  attr("/", "created", util::iso8601_utc_now());
  attr("/", "status", "running");
}

Output::~Output() {
  if (!impl_ || impl_->closed) return;
  try {
    close("failed", std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                                  impl_->start).count());
  } catch (const std::exception& e) {
    std::cerr << "drillsim: warning: closing " << impl_->final_path() << ": " << e.what()
              << "\n";
  }
}

const std::string& Output::dir() const { return impl_->dir; }
std::string Output::h5_path() const { return impl_->final_path(); }
std::string Output::tmp_path() const { return impl_->tmp_path(); }
std::string Output::summary_path() const {
  return (fs::path(impl_->dir) / "summary.json").string();
}
bool Output::is_closed() const { return impl_->closed; }

void Output::write(const std::string& path, const Eigen::VectorXd& v, const std::string& unit,
                   const std::string& doc) {
  impl_->write_doubles(path, v.data(), {static_cast<hsize_t>(v.size())}, unit, doc);
}

void Output::write(const std::string& path, const Eigen::MatrixXd& m, const std::string& unit,
                   const std::string& doc) {
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = m;
  impl_->write_doubles(path, rm.data(),
                       {static_cast<hsize_t>(m.rows()), static_cast<hsize_t>(m.cols())}, unit,
                       doc);
}

void Output::write(const std::string& path, const std::vector<double>& v, const std::string& unit,
                   const std::string& doc) {
  impl_->write_doubles(path, v.data(), {static_cast<hsize_t>(v.size())}, unit, doc);
}

void Output::write(const std::string& path, const Eigen::VectorXcd& v, const std::string& unit,
                   const std::string& doc) {
  std::vector<double> data(static_cast<std::size_t>(v.size()) * 2);
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    data[2 * static_cast<std::size_t>(i)] = v[i].real();
    data[2 * static_cast<std::size_t>(i) + 1] = v[i].imag();
  }
  impl_->write_doubles(path, data.data(), {static_cast<hsize_t>(v.size()), 2}, unit, doc);
  H5Handle d = make(H5Dopen2(impl_->fid(), normalize(path).c_str(), H5P_DEFAULT), H5Dclose,
                    "open " + path);
  h5::attr(d.get(), "layout", "complex as (n, 2): [re, im]");
}

void Output::write_scalar(const std::string& path, double v, const std::string& unit,
                          const std::string& doc) {
  impl_->write_doubles(path, &v, {}, unit, doc);
}

void Output::write_int(const std::string& path, long v, const std::string& doc,
                       const std::string& unit) {
  H5Handle d = impl_->create_dataset(path, H5T_STD_I64LE, {});
  check(H5Dwrite(d.get(), H5T_NATIVE_LONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v), "write " + path);
  h5::unit_doc(d.get(), unit, doc);
}

void Output::write_string(const std::string& path, const std::string& s, const std::string& doc) {
  H5Handle type = h5::string_type();
  H5Handle d = impl_->create_dataset(path, type.get(), {});
  const char* p = s.c_str();
  check(H5Dwrite(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), "write " + path);
  h5::unit_doc(d.get(), "", doc);
}

void Output::write_strings(const std::string& path, const std::vector<std::string>& s,
                           const std::string& doc) {
  H5Handle type = h5::string_type();
  H5Handle d = impl_->create_dataset(path, type.get(), {static_cast<hsize_t>(s.size())});
  std::vector<const char*> ptrs;
  for (const std::string& x : s) ptrs.push_back(x.c_str());
  if (!ptrs.empty())
    check(H5Dwrite(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()),
          "write " + path);
  h5::unit_doc(d.get(), "", doc);
}

void Output::attr(const std::string& path, const std::string& name, const std::string& value) {
  H5Handle obj = impl_->open_object(normalize(path), true);
  h5::attr(obj.get(), name, value);
}

void Output::attr(const std::string& path, const std::string& name, double value) {
  H5Handle obj = impl_->open_object(normalize(path), true);
  h5::attr(obj.get(), name, value);
}

void Output::attr_int(const std::string& path, const std::string& name, long value) {
  H5Handle obj = impl_->open_object(normalize(path), true);
  h5::attr_int(obj.get(), name, value);
}

SeriesWriter Output::series(const std::string& path0, const std::vector<std::string>& columns,
                            const std::vector<std::string>& units, const std::string& doc) {
  const std::string path = normalize(path0);
  if (columns.empty()) throw std::invalid_argument("output: series '" + path + "' has no columns");
  if (units.size() != columns.size())
    throw std::invalid_argument("output: series '" + path + "' has " +
                                std::to_string(columns.size()) + " columns but " +
                                std::to_string(units.size()) + " units");
  auto state = std::make_shared<SeriesState>();
  impl_->fid();  // throws when closed
  state->file = impl_->file_state;
  state->path = path;
  state->ncols = columns.size();
  state->chunk_rows = std::max<std::size_t>(1, 8192 / columns.size());  // ~64 KiB chunks
  H5Handle dcpl = make(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "create dataset property list");
  const hsize_t chunk[2] = {static_cast<hsize_t>(state->chunk_rows),
                            static_cast<hsize_t>(columns.size())};
  check(H5Pset_chunk(dcpl.get(), 2, chunk), "set chunk of " + path);
  state->dset = impl_->create_dataset(path, H5T_IEEE_F64LE, {0, chunk[1]},
                                      {H5S_UNLIMITED, chunk[1]}, dcpl.get());
  bool same = true;
  for (const std::string& u : units) same = same && u == units.front();
  h5::unit_doc(state->dset.get(), same ? units.front() : "per column: see 'units'", doc);
  h5::attr_strings(state->dset.get(), "columns", columns);
  h5::attr_strings(state->dset.get(), "units", units);
  state->mark_valid(0);
  impl_->series.push_back(state);
  impl_->file_state->series.push_back(state);
  SeriesWriter w;
  w.impl_ = std::make_unique<SeriesWriter::Impl>();
  w.impl_->state = std::move(state);
  return w;
}

void Output::flush() {
  impl_->fid();  // throws when closed
  for (auto& s : impl_->series)
    if (s->open) s->write_buffer();
  impl_->file_state->flush();
}

namespace {
/// The summary.json slot for a dotted key (created, nested by the dots), after checks.
nlohmann::ordered_json& summary_slot(nlohmann::ordered_json& root, const std::string& key) {
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot == std::string::npos ? dot : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  for (const std::string& p : parts)
    if (p.empty()) throw std::logic_error("output: malformed summary key '" + key + "'");
  for (const std::string& r : reserved_summary_keys())
    if (parts.front() == r)
      throw std::logic_error("output: summary key '" + key + "' is reserved (written by close)");
  nlohmann::ordered_json* node = &root;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const bool leaf = i + 1 == parts.size();
    auto it = node->find(parts[i]);
    if (it != node->end()) {
      if (leaf && it->is_object())
        throw std::logic_error("output: summary key '" + key + "' already holds entries");
      if (!leaf && !it->is_object())
        throw std::logic_error("output: summary key '" + key + "' conflicts with the value at '" +
                               parts[i] + "'");
    }
    node = &(*node)[parts[i]];
    if (!leaf && node->is_null()) *node = nlohmann::ordered_json::object();
  }
  return *node;
}
}  // namespace

void Output::summary(const std::string& key, double value) {
  if (impl_->closed) throw std::logic_error("output: summary() after close()");
  summary_slot(impl_->summary, key) = value;
}

void Output::summary_bool(const std::string& key, bool value) {
  if (impl_->closed) throw std::logic_error("output: summary() after close()");
  summary_slot(impl_->summary, key) = value;
}

void Output::summary_json(const std::string& key, const std::string& json_text) {
  if (impl_->closed) throw std::logic_error("output: summary() after close()");
  nlohmann::ordered_json v = nlohmann::ordered_json::parse(json_text, nullptr, false);
  if (v.is_discarded()) throw std::invalid_argument("output: summary_json(" + key + "): not JSON");
  summary_slot(impl_->summary, key) = std::move(v);
}

void Output::summary(const std::string& key, const std::string& value) {
  if (impl_->closed) throw std::logic_error("output: summary() after close()");
  summary_slot(impl_->summary, key) = value;
}

void Output::summary(const std::string& key, long long value) {
  if (impl_->closed) throw std::logic_error("output: summary() after close()");
  summary_slot(impl_->summary, key) = static_cast<std::int64_t>(value);
}

std::string Output::summary_text() const { return impl_->summary.dump(); }

void Output::warning(const std::string& scene, const std::string& text) {
  std::lock_guard<std::mutex> lock(impl_->warnings_mutex);
  impl_->warnings.push_back({scene, text});
}

std::vector<Output::Note> Output::warnings() const {
  std::lock_guard<std::mutex> lock(impl_->warnings_mutex);
  return impl_->warnings;
}

namespace {
/// fsync a closed file by name: "" or the error.
std::string sync_file(const fs::path& p) {
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return "cannot open " + p.string() + " to sync it: " + std::strerror(errno);
  std::string err;
  if (::fsync(fd) != 0) err = "cannot sync " + p.string() + ": " + std::strerror(errno);
  ::close(fd);
  return err;
}

/// Write text to p (truncating), checking every step up to fsync: "" or the error.
std::string write_file_checked(const fs::path& p, const std::string& text) {
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot create " + p.string() + ": " + std::strerror(errno);
  std::size_t done = 0;
  std::string err;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = "cannot write " + p.string() + ": " + std::strerror(n < 0 ? errno : ENOSPC);
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (err.empty() && ::fsync(fd) != 0)
    err = "cannot sync " + p.string() + ": " + std::strerror(errno);
  if (::close(fd) != 0 && err.empty())
    err = "cannot close " + p.string() + ": " + std::strerror(errno);
  return err;
}
}  // namespace

void Output::close(const std::string& status0, double wall_time_s) {
  if (impl_->closed) throw std::logic_error("output " + impl_->name + ".h5: closed twice");
  if (status0 != "complete" && status0 != "interrupted" && status0 != "failed")
    throw std::invalid_argument("output: status must be complete, interrupted or failed, not '" +
                                status0 + "'");
  std::string status = status0;
  std::string h5_error;  // the HDF5 file is not sound: it must not get its final name
  try {
    impl_->finish_series();
    attr("/", "status", status);
    attr("/", "wall_time_s", wall_time_s);
  } catch (const std::exception& e) {
    h5_error = e.what();
  }
  impl_->closed = true;
  impl_->file_state->file = -1;
  if (impl_->file.reset() < 0) {
    note_hdf5_close_failed();
    if (h5_error.empty())
      h5_error = "HDF5: closing " + impl_->tmp_path() + " failed" + h5::error_detail();
  }
  if (h5_error.empty()) h5_error = sync_file(impl_->tmp_path());

  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  j["status"] = h5_error.empty() ? status : "failed";
  j["wall_time_s"] = wall_time_s;
  j["drillsim_version"] = version_string();
  j["h5_file"] = impl_->name + (h5_error.empty() ? ".h5" : ".h5.tmp");
  for (auto it = impl_->summary.begin(); it != impl_->summary.end(); ++it) j[it.key()] = it.value();
  if (!h5_error.empty()) j["output_error"] = h5_error;
  if (!impl_->valid_rows.empty()) j["valid_rows"] = impl_->valid_rows;
  const fs::path sum = fs::path(impl_->dir) / "summary.json";
  const fs::path sum_tmp = fs::path(impl_->dir) / "summary.json.tmp";
  std::string json_error = write_file_checked(sum_tmp, j.dump(2) + "\n");
  std::error_code ec;
  if (json_error.empty()) {
    fs::rename(sum_tmp, sum, ec);
    if (ec)
      json_error = "cannot rename " + sum_tmp.string() + " to " + sum.string() + ": " +
                   ec.message();
  }
  if (!json_error.empty()) fs::remove(sum_tmp, ec);  // never leave a partial summary

  std::string error = h5_error;
  if (error.empty() && json_error.empty()) {
    fs::rename(impl_->tmp_path(), impl_->final_path(), ec);
    if (ec)
      error = "cannot rename " + impl_->tmp_path() + " to " + impl_->final_path() + ": " +
              ec.message();
  }
  if (!json_error.empty()) error += (error.empty() ? "" : "; ") + json_error;
  if (!error.empty())
    throw std::runtime_error(error + " (kept the data written so far in " + impl_->tmp_path() +
                             "; an earlier " + impl_->name + ".h5 or summary.json was not replaced)");
}

}  // namespace drillsim::app
