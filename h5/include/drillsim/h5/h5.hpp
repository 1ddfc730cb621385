#pragma once
// The HDF5 layer of every drillsim file (docs/OUTPUTS.md): each hid_t is owned by a Handle;
// errors are std::runtime_error "HDF5: <what> (<HDF5's innermost message>)"; HDF5's own
// error-stack printout is off. Two levels:
//  - objects (hid_t of a file, group or dataset): attributes, datasets, existence;
//  - paths in a file ("/a/b/c", groups created on demand): typed n-d datasets with unit and
//    doc attributes, attributes, reading back.
// A file that must never be seen half written goes through Staged (written as a temporary,
// its close checked, then renamed into place).
#include <hdf5.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace drillsim::h5 {

/// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() { reset(); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  hid_t get() const { return id_; }
  explicit operator bool() const { return id_ >= 0; }
  /// Close now; the closer's status (negative on failure).
  herr_t reset();

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

/// Turn off HDF5's error-stack printout (our exceptions report errors); once per process.
void quiet();
/// " (innermost description of the HDF5 error stack)" or "" (the stack is cleared).
std::string error_detail();
/// Throws runtime_error("HDF5: " + what + error_detail()).
[[noreturn]] void fail(const std::string& what);
/// r (a status, a tri-state or an id) when not negative; else fail(what).
template <class T>
T check(T r, const std::string& what) {
  if (r < 0) fail(what);
  return r;
}
/// check(id) owned by a Handle closing it with closer.
Handle make(hid_t id, Handle::Closer closer, const std::string& what);

/// True once an H5Fclose failed (disk full, file-size limit). HDF5 keeps such a file half
/// closed and crashes on it in its exit handler, so the program should leave with _exit().
bool close_failed();
void note_close_failed();

Handle string_type();  ///< variable-length UTF-8 strings
/// Simple dataspace of dims (scalar when dims is empty), maxdims as H5Screate_simple.
Handle dataspace(const std::vector<hsize_t>& dims, const std::vector<hsize_t>& maxdims = {});
/// Link creation list that creates missing intermediate groups.
Handle intermediate_groups();

// --- objects ---------------------------------------------------------------------------------

/// Attributes on obj, replacing one of the same name: variable-length string, 1-D string
/// array, IEEE float64 and int64.
void attr(hid_t obj, const std::string& name, const std::string& value);
void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& values);
void attr(hid_t obj, const std::string& name, double value);
void attr_int(hid_t obj, const std::string& name, long long value);
/// A string attribute (variable or fixed length); nullopt when absent or not one string.
std::optional<std::string> read_attr_string(hid_t obj, const std::string& name);
/// A numeric attribute as double; nullopt when absent or not one number.
std::optional<double> read_attr_number(hid_t obj, const std::string& name);
/// The string attributes "unit" and "doc".
void unit_doc(hid_t obj, const std::string& unit, const std::string& doc);

/// Whether path exists below loc, checked component by component (so that a missing parent
/// is no error). "/" always exists.
bool exists(hid_t loc, const std::string& path);
/// A new float64 dataset name at loc with shape dims, written from data, with unit and doc.
void dataset(hid_t loc, const std::string& name, const std::vector<double>& data, const std::vector<hsize_t>& dims,
             const std::string& unit, const std::string& doc);

// --- paths in a file ---------------------------------------------------------------------------

enum class Mode { Create, Read, ReadWrite };
/// Open or create (truncating) a file.
Handle open_file(const std::string& path, Mode mode);
/// Group at path (created with its parents when missing, if create).
Handle group(hid_t file, const std::string& path, bool create);

// Datasets of native types with shape dims (row-major), replacing a dataset at path; the
// product of dims must equal the size of the data. unit/doc become string attributes when not
// empty.
void write(hid_t file, const std::string& path, const std::vector<double>& v, const std::vector<hsize_t>& dims,
           const std::string& unit = {}, const std::string& doc = {});
void write(hid_t file, const std::string& path, const std::vector<std::int32_t>& v, const std::vector<hsize_t>& dims,
           const std::string& unit = {}, const std::string& doc = {});
void write(hid_t file, const std::string& path, const std::vector<std::uint32_t>& v, const std::vector<hsize_t>& dims,
           const std::string& unit = {}, const std::string& doc = {});
void write(hid_t file, const std::string& path, const std::vector<std::uint8_t>& v, const std::vector<hsize_t>& dims,
           const std::string& unit = {}, const std::string& doc = {});

std::vector<double> read_f64(hid_t file, const std::string& path);
std::vector<std::int32_t> read_i32(hid_t file, const std::string& path);
std::vector<std::uint32_t> read_u32(hid_t file, const std::string& path);
std::vector<std::uint8_t> read_u8(hid_t file, const std::string& path);
std::vector<hsize_t> shape(hid_t file, const std::string& path);

// Attributes on a group or dataset at path ("/" = root).
void attr(hid_t file, const std::string& path, const std::string& name, const std::string& value);
void attr(hid_t file, const std::string& path, const std::string& name, double value);
std::string attr_string(hid_t file, const std::string& path, const std::string& name);
double attr_double(hid_t file, const std::string& path, const std::string& name);

// --- staged files ------------------------------------------------------------------------------

/// A new HDF5 file written as `tmp` and renamed to `path` by commit(), so that `path` is either
/// the earlier file or the complete new one. Closing the file closes every object still open in
/// it (H5F_CLOSE_STRONG). Without commit() the destructor closes `tmp` and leaves it.
class Staged {
 public:
  /// Creates (truncating) tmp; throws runtime_error("cannot create the <what> <tmp>").
  Staged(std::string path, std::string tmp, std::string what);
  hid_t get() const { return file_.get(); }
  /// Close (checked: a failed close notes close_failed() and throws naming what, tmp and path)
  /// and rename tmp to path (throws naming both).
  void commit();

 private:
  std::string path_, tmp_, what_;
  Handle file_;
};

}  // namespace drillsim::h5
