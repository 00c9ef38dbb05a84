#include "df3d/io/npy.h"

#include <cstring>
#include <fstream>

#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/parse.h"

namespace df3d {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicSize = 6;

std::size_t ItemSize(const std::string& descr) {
  if (descr == "<f4" || descr == "<i4" || descr == "<u4") return 4;
  if (descr == "<f8" || descr == "<i8" || descr == "<u8") return 8;
  if (descr == "<i2" || descr == "<u2" || descr == "<f2") return 2;
  if (descr == "|u1" || descr == "|i1" || descr == "|b1") return 1;
  return 0;
}

// Value of 'key' in the header dict, as text: a quoted string, a tuple, or a bare word.
std::string DictValue(const std::string& header, const std::string& key, const std::string& origin) {
  const std::size_t at = header.find("'" + key + "'");
  const std::size_t colon = at == std::string::npos ? at : header.find(':', at);
  if (colon == std::string::npos) ThrowInputError("{}: .npy header has no '{}'", origin, key);
  std::size_t begin = header.find_first_not_of(' ', colon + 1);
  if (begin == std::string::npos) ThrowInputError("{}: malformed .npy header", origin);
  std::size_t end = std::string::npos;
  const char first = header[begin];
  if (first == '(') {
    end = header.find(')', begin);
    if (end != std::string::npos) ++end;
  } else if (first == '\'' || first == '"') {
    end = header.find(first, begin + 1);
    if (end != std::string::npos) ++end;
  } else {
    end = header.find_first_of(",}", begin);
  }
  if (end == std::string::npos) ThrowInputError("{}: malformed .npy header", origin);
  return std::string(Trim(std::string_view(header).substr(begin, end - begin)));
}

}  // namespace

std::size_t NpyArray::size() const {
  std::size_t count = 1;
  for (const std::size_t d : shape) count *= d;
  return count;
}

void NpyArray::CheckDtype(const char* expected) const {
  if (descr != expected) {
    ThrowInputError("{}: dtype is '{}', expected '{}'", origin_.empty() ? "array" : origin_, descr, expected);
  }
}

std::string NpyHeader(const std::string& descr, const std::vector<std::size_t>& shape) {
  std::string dims;
  for (std::size_t i = 0; i < shape.size(); ++i) dims += (i ? ", " : "") + std::to_string(shape[i]);
  if (shape.size() == 1) dims += ",";
  std::string dict = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': ({}), }}", descr, dims);
  // Version 1.0 when the header fits 65535 bytes; total header length a multiple of 64.
  const bool v1 = dict.size() + 1 + kMagicSize + 4 < 65535;
  const std::size_t prefix = kMagicSize + 2 + (v1 ? 2 : 4);
  const std::size_t total = (prefix + dict.size() + 1 + 63) / 64 * 64;
  dict += std::string(total - prefix - dict.size() - 1, ' ') + "\n";
  std::string header(kMagic, kMagicSize);
  header += v1 ? '\x01' : '\x02';
  header += '\x00';
  const std::size_t length = dict.size();
  header += static_cast<char>(length & 0xff);
  header += static_cast<char>((length >> 8) & 0xff);
  if (!v1) {
    header += static_cast<char>((length >> 16) & 0xff);
    header += static_cast<char>((length >> 24) & 0xff);
  }
  return header + dict;
}

void WriteNpy(const std::filesystem::path& path, const std::string& descr,
              const std::vector<std::size_t>& shape, const void* data, std::size_t num_bytes) {
  std::size_t count = 1;
  for (const std::size_t d : shape) count *= d;
  DF3D_CHECK(ItemSize(descr) * count == num_bytes);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << NpyHeader(descr, shape);
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(num_bytes));
  });
}

NpyHeaderInfo ReadNpyHeader(const std::filesystem::path& path) {
  const std::string origin = path.string();
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) ThrowInputError("cannot read {}", origin);
  const auto file_size = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  char start[12] = {};
  in.read(start, sizeof(start));
  const auto got = static_cast<std::size_t>(in.gcount());
  if (got < 10 || std::memcmp(start, kMagic, kMagicSize) != 0) {
    ThrowInputError("{}: not a .npy file (bad magic)", origin);
  }
  const int major = static_cast<unsigned char>(start[kMagicSize]);
  std::size_t length = 0, prefix = 0;
  if (major == 1) {
    length = static_cast<unsigned char>(start[8]) | (static_cast<unsigned char>(start[9]) << 8);
    prefix = 10;
  } else if (major == 2 || major == 3) {
    if (got < 12) ThrowInputError("{}: truncated .npy header", origin);
    for (int i = 0; i < 4; ++i) {
      length |= static_cast<std::size_t>(static_cast<unsigned char>(start[8 + i])) << (8 * i);
    }
    prefix = 12;
  } else {
    ThrowInputError("{}: unsupported .npy format version {}", origin, major);
  }
  if (file_size < prefix + length) ThrowInputError("{}: truncated .npy header", origin);
  std::string header(length, '\0');
  in.seekg(static_cast<std::streamoff>(prefix));
  in.read(header.data(), static_cast<std::streamsize>(length));

  NpyHeaderInfo info;
  std::string descr = DictValue(header, "descr", origin);
  if (descr.size() < 2 || (descr.front() != '\'' && descr.front() != '"')) {
    ThrowInputError("{}: unsupported dtype {} (expected a simple little-endian type)", origin, descr);
  }
  info.descr = descr.substr(1, descr.size() - 2);
  if (info.descr.size() == 3 && info.descr[0] == '=') info.descr[0] = '<';
  if (ItemSize(info.descr) == 0) {
    ThrowInputError("{}: unsupported dtype '{}' (expected little-endian int, uint, float or bool)", origin,
                    info.descr);
  }
  if (DictValue(header, "fortran_order", origin) != "False") {
    ThrowInputError("{}: Fortran-ordered arrays are not supported (save with C order)", origin);
  }
  const std::string shape = DictValue(header, "shape", origin);
  if (shape.size() < 2 || shape.front() != '(' || shape.back() != ')') {
    ThrowInputError("{}: malformed shape {}", origin, shape);
  }
  std::string_view dims(shape);
  dims = dims.substr(1, dims.size() - 2);
  while (!Trim(dims).empty()) {
    const std::size_t comma = dims.find(',');
    const std::string_view dim = Trim(dims.substr(0, comma));
    if (!dim.empty()) {
      const auto value = ParseInt(dim);
      if (!value || *value < 0) ThrowInputError("{}: malformed shape {}", origin, shape);
      info.shape.push_back(static_cast<std::size_t>(*value));
    }
    if (comma == std::string_view::npos) break;
    dims.remove_prefix(comma + 1);
  }
  std::size_t count = 1;
  for (const std::size_t d : info.shape) count *= d;
  const std::size_t expected = count * ItemSize(info.descr);
  const std::size_t available = file_size - prefix - length;
  if (available != expected) {
    ThrowInputError("{}: {} bytes of data, but shape {} of '{}' needs {} (truncated file?)", origin,
                    available, shape, info.descr, expected);
  }
  info.data_offset = prefix + length;
  return info;
}

void ReadNpyData(const std::filesystem::path& path, const NpyHeaderInfo& header, std::size_t offset,
                 std::size_t bytes, void* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowInputError("cannot read {}", path.string());
  in.seekg(static_cast<std::streamoff>(header.data_offset + offset));
  in.read(static_cast<char*>(out), static_cast<std::streamsize>(bytes));
  if (static_cast<std::size_t>(in.gcount()) != bytes)
    ThrowInputError("{}: error while reading", path.string());
}

NpyArray ReadNpy(const std::filesystem::path& path) {
  const NpyHeaderInfo header = ReadNpyHeader(path);
  NpyArray array;
  array.origin_ = path.string();
  array.descr = header.descr;
  array.shape = header.shape;
  array.bytes.resize(array.size() * ItemSize(array.descr));
  ReadNpyData(path, header, 0, array.bytes.size(), array.bytes.data());
  return array;
}

}  // namespace df3d
