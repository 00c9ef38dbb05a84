#include "h5_writer.h"

#include "df3d/util/error.h"
#include "h5_handle.h"

namespace df3d::exchange {
namespace fs = std::filesystem;
namespace {

// Variable-length UTF-8 strings, as h5py writes a Python str; the caller closes it.
hid_t NewTextType() {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  return type;
}

}  // namespace

H5Writer::H5Writer(fs::path path) : path_(std::move(path)) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // failures are reported by the exceptions below
  file_ = H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) ThrowInputError("cannot create {} (is the folder writable?)", path_.string());
}

H5Writer::~H5Writer() {
  if (file_ >= 0) H5Fclose(file_);
}

void H5Writer::Fail(const std::string& what, const std::string& name) const {
  ThrowInputError("{}: HDF5 could not write {} '{}' (disk full?)", path_.string(), what, name);
}

void H5Writer::Group(const std::string& name) {
  const H5Handle group(H5Gcreate2(file_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (group.get() < 0) Fail("group", name);
}

void H5Writer::SoftLink(const std::string& name, const std::string& target) {
  if (H5Lcreate_soft(target.c_str(), file_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0) Fail("link", name);
}

void H5Writer::Text(const std::string& name, const std::string& value) {
  const H5Handle type(NewTextType(), H5Tclose);
  const H5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  const H5Handle set(
      H5Dcreate2(file_, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  const char* text = value.c_str();
  if (set.get() < 0 || H5Dwrite(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &text) < 0) {
    Fail("dataset", name);
  }
}

void H5Writer::Texts(const std::string& name, const std::vector<std::string>& values, bool extendable) {
  const H5Handle type(NewTextType(), H5Tclose);
  const hsize_t size = values.size(), unlimited = H5S_UNLIMITED, chunk = 1;
  const H5Handle space(H5Screate_simple(1, &size, extendable ? &unlimited : nullptr), H5Sclose);
  const H5Handle properties(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (extendable) H5Pset_chunk(properties.get(), 1, &chunk);
  const H5Handle set(
      H5Dcreate2(file_, name.c_str(), type.get(), space.get(), H5P_DEFAULT, properties.get(), H5P_DEFAULT),
      H5Dclose);
  std::vector<const char*> texts;
  for (const std::string& v : values) texts.push_back(v.c_str());
  if (set.get() < 0 ||
      (!texts.empty() && H5Dwrite(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, texts.data()) < 0)) {
    Fail("dataset", name);
  }
}

void H5Writer::Float64(const std::string& name, double value) {
  Array(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, {}, 1);
}

void H5Writer::Float64s(const std::string& name, const std::vector<double>& values,
                        const std::vector<hsize_t>& shape) {
  Array(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(), shape, values.size());
}

void H5Writer::Float32s(const std::string& name, const std::vector<float>& values,
                        const std::vector<hsize_t>& shape) {
  Array(name, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, values.data(), shape, values.size());
}

void H5Writer::UInt8s(const std::string& name, const std::vector<std::uint8_t>& values,
                      const std::vector<hsize_t>& shape) {
  Array(name, H5T_STD_U8LE, H5T_NATIVE_UINT8, values.data(), shape, values.size());
}

void H5Writer::Array(const std::string& name, hid_t file_type, hid_t memory_type, const void* data,
                     const std::vector<hsize_t>& shape, std::size_t count) {
  hsize_t expected = 1;
  for (const hsize_t n : shape) expected *= n;
  if (expected != count) {
    throw InternalError(
        fmt::format("{}: dataset '{}' has {} values for its shape", path_.string(), name, count));
  }
  const H5Handle space(shape.empty()
                           ? H5Screate(H5S_SCALAR)
                           : H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr),
                       H5Sclose);
  const H5Handle set(
      H5Dcreate2(file_, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  if (set.get() < 0 ||
      (count > 0 && H5Dwrite(set.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)) {
    Fail("dataset", name);
  }
}

void H5Writer::TextAttribute(const std::string& object, const std::string& name, const std::string& value) {
  const H5Handle type(NewTextType(), H5Tclose);
  const char* text = value.c_str();
  Attribute(object, name, type.get(), type.get(), &text);
}

void H5Writer::Float32Attribute(const std::string& object, const std::string& name, float value) {
  Attribute(object, name, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, &value);
}

void H5Writer::Int32Attribute(const std::string& object, const std::string& name, std::int32_t value) {
  Attribute(object, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &value);
}

void H5Writer::Attribute(const std::string& object, const std::string& name, hid_t file_type,
                         hid_t memory_type, const void* value) {
  const H5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  const H5Handle attribute(H5Acreate_by_name(file_, object.c_str(), name.c_str(), file_type, space.get(),
                                             H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                           H5Aclose);
  if (attribute.get() < 0 || H5Awrite(attribute.get(), memory_type, value) < 0) {
    Fail("attribute", object + "@" + name);
  }
}

void H5Writer::Close() {
  const hid_t file = file_;
  file_ = -1;
  const bool flushed = H5Fflush(file, H5F_SCOPE_LOCAL) >= 0;
  if (H5Fclose(file) < 0 || !flushed) {
    ThrowInputError("{}: HDF5 could not write the file out (disk full?)", path_.string());
  }
}

}  // namespace df3d::exchange
