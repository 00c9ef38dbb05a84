// NumPy .npy files (format 1.0 / 2.0 / 3.0, little-endian, C order): what numpy.load reads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace df3d {

// dtype descriptors df3d reads and writes.
template <typename T>
struct NpyDtype;
template <>
struct NpyDtype<float> {
  static constexpr const char* kDescr = "<f4";
};
template <>
struct NpyDtype<double> {
  static constexpr const char* kDescr = "<f8";
};
template <>
struct NpyDtype<std::int32_t> {
  static constexpr const char* kDescr = "<i4";
};
template <>
struct NpyDtype<std::int64_t> {
  static constexpr const char* kDescr = "<i8";
};
template <>
struct NpyDtype<std::uint8_t> {
  static constexpr const char* kDescr = "|u1";
};

struct NpyArray {
  std::string descr;               // e.g. "<f4"
  std::vector<std::size_t> shape;  // C order
  std::vector<std::uint8_t> bytes;

  std::size_t size() const;  // number of elements
  // Typed view; throws InputError if the dtype is not T's.
  template <typename T>
  const T* data() const {
    CheckDtype(NpyDtype<T>::kDescr);
    return reinterpret_cast<const T*>(bytes.data());
  }

 private:
  void CheckDtype(const char* expected) const;
  friend NpyArray ReadNpy(const std::filesystem::path& path);
  std::string origin_;
};

// Throws InputError naming the file for a bad magic, header, dtype, Fortran order or a size
// that does not match the shape.
NpyArray ReadNpy(const std::filesystem::path& path);

// The header alone (checked as ReadNpy does, against the file's size), and where the data starts,
// for reading a large array a piece at a time.
struct NpyHeaderInfo {
  std::string descr;
  std::vector<std::size_t> shape;
  std::size_t data_offset = 0;  // bytes from the start of the file
};
NpyHeaderInfo ReadNpyHeader(const std::filesystem::path& path);
// Reads `bytes` bytes from `offset` bytes into the data.
void ReadNpyData(const std::filesystem::path& path, const NpyHeaderInfo& header, std::size_t offset,
                 std::size_t bytes, void* out);

// Writes atomically.
void WriteNpy(const std::filesystem::path& path, const std::string& descr,
              const std::vector<std::size_t>& shape, const void* data, std::size_t num_bytes);

template <typename T>
void WriteNpy(const std::filesystem::path& path, const std::vector<std::size_t>& shape, const T* data) {
  std::size_t count = 1;
  for (const std::size_t d : shape) count *= d;
  WriteNpy(path, NpyDtype<T>::kDescr, shape, data, count * sizeof(T));
}

// The .npy header for an array (magic, version, padded dict), for writers that stream data.
std::string NpyHeader(const std::string& descr, const std::vector<std::size_t>& shape);

}  // namespace df3d
