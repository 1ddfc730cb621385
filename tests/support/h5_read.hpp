#pragma once
// Reading back what a run wrote, for tests: a dataset as doubles, an integer attribute.
#include <hdf5.h>

#include <filesystem>
#include <string>
#include <vector>

namespace drillsim::test {

/// Every value of a dataset as doubles (row-major) with its shape in *dims; empty when the
/// file or the dataset cannot be read.
inline std::vector<double> h5_doubles(const std::filesystem::path& file, const std::string& path,
                                      std::vector<hsize_t>* dims = nullptr) {
  std::vector<double> v;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return v;
  const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (d >= 0) {
    const hid_t s = H5Dget_space(d);
    std::vector<hsize_t> shape(static_cast<std::size_t>(std::max(0, H5Sget_simple_extent_ndims(s))));
    H5Sget_simple_extent_dims(s, shape.data(), nullptr);
    v.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
    if (!v.empty() && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0) v.clear();
    if (dims) *dims = shape;
    H5Sclose(s);
    H5Dclose(d);
  }
  H5Fclose(f);
  return v;
}

/// An integer attribute of the object at obj, or -1 when it cannot be read.
inline long long h5_int_attr(const std::filesystem::path& file, const std::string& obj, const std::string& name) {
  long long v = -1;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return v;
  const hid_t a = H5Aopen_by_name(f, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) {
    if (H5Aread(a, H5T_NATIVE_LLONG, &v) < 0) v = -1;
    H5Aclose(a);
  }
  H5Fclose(f);
  return v;
}

/// A variable-length string attribute of the object at obj, or "" when it cannot be read.
inline std::string h5_string_attr(const std::filesystem::path& file, const std::string& obj, const std::string& name) {
  std::string v;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return v;
  const hid_t a = H5Aopen_by_name(f, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) {
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    char* p = nullptr;
    if (H5Aread(a, t, &p) >= 0 && p) v = p;
    if (p) H5free_memory(p);
    H5Tclose(t);
    H5Aclose(a);
  }
  H5Fclose(f);
  return v;
}

}  // namespace drillsim::test
