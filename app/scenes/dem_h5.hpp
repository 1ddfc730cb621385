#pragma once
// A small RAII layer over the HDF5 C API for the DEM files the app owns besides the run output
// (specimen files, particle snapshots): typed n-d datasets, string/number attributes, reading
// back. Every hid_t is owned by an H5Id. Errors are std::runtime_error naming the object.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace drillsim::app::h5 {

/// Owns one HDF5 identifier.
class H5Id {
 public:
  using Closer = herr_t (*)(hid_t);
  H5Id() = default;
  H5Id(hid_t id, Closer c) : id_(id), close_(c) {}
  ~H5Id() { reset(); }
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  H5Id(H5Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  H5Id& operator=(H5Id&& o) noexcept;
  hid_t get() const { return id_; }
  void reset();

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

enum class Mode { Create, Read, ReadWrite };
/// Open or create (truncating) a file; no HDF5 error stack is printed.
H5Id open_file(const std::string& path, Mode mode);
/// Group at path (created with its parents when missing, if create).
H5Id group(hid_t file, const std::string& path, bool create);
bool exists(hid_t file, const std::string& path);

// Datasets of native types with shape dims (row-major); the product of dims must equal the
// size of the data. unit/doc become string attributes when not empty.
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

}  // namespace drillsim::app::h5
