// Writes an HDF5 file object by object, each named by its absolute path ("/general/devices"):
// groups, scalar and array datasets, attributes and soft links, with the types h5py gives them
// (strings variable-length UTF-8, numbers little-endian). Any failure throws InputError naming
// the file and the object.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace df3d::exchange {

class H5Writer {
 public:
  // Creates `path`, replacing any file there.
  explicit H5Writer(std::filesystem::path path);
  ~H5Writer();
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;

  void Group(const std::string& name);
  // A soft link at `name` to the object at the absolute path `target`.
  void SoftLink(const std::string& name, const std::string& target);

  // Datasets. `shape` is C order; values.size() must be its product.
  void Text(const std::string& name, const std::string& value);
  // One dimension; `extendable` leaves it unlimited (chunked), for lists that grow.
  void Texts(const std::string& name, const std::vector<std::string>& values, bool extendable = false);
  void Float64(const std::string& name, double value);
  void Float64s(const std::string& name, const std::vector<double>& values,
                const std::vector<hsize_t>& shape);
  void Float32s(const std::string& name, const std::vector<float>& values, const std::vector<hsize_t>& shape);
  void UInt8s(const std::string& name, const std::vector<std::uint8_t>& values,
              const std::vector<hsize_t>& shape);

  // Scalar attributes of the group or dataset at `object`.
  void TextAttribute(const std::string& object, const std::string& name, const std::string& value);
  void Float32Attribute(const std::string& object, const std::string& name, float value);
  void Int32Attribute(const std::string& object, const std::string& name, std::int32_t value);

  // Closes the file; throws if HDF5 could not write it out. The destructor closes silently.
  void Close();

 private:
  void Array(const std::string& name, hid_t file_type, hid_t memory_type, const void* data,
             const std::vector<hsize_t>& shape, std::size_t count);
  void Attribute(const std::string& object, const std::string& name, hid_t file_type, hid_t memory_type,
                 const void* value);
  [[noreturn]] void Fail(const std::string& what, const std::string& name) const;

  std::filesystem::path path_;
  hid_t file_ = -1;
};

}  // namespace df3d::exchange
