#include "df3d/io/image_header.h"

#include <array>
#include <fstream>

namespace df3d {
namespace {

int BigEndian16(const unsigned char* p) { return (p[0] << 8) | p[1]; }
long BigEndian32(const unsigned char* p) {
  return (static_cast<long>(p[0]) << 24) | (p[1] << 16) | (p[2] << 8) | p[3];
}

std::optional<ImageSize> PngSize(std::ifstream& in) {
  // Signature (8), IHDR length (4), "IHDR" (4), width (4), height (4).
  std::array<unsigned char, 24> h{};
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(h.data()), h.size())) return std::nullopt;
  if (h[12] != 'I' || h[13] != 'H' || h[14] != 'D' || h[15] != 'R') return std::nullopt;
  return ImageSize{static_cast<int>(BigEndian32(&h[16])), static_cast<int>(BigEndian32(&h[20]))};
}

std::optional<ImageSize> JpegSize(std::ifstream& in) {
  in.seekg(2);
  std::array<unsigned char, 9> segment{};
  while (in.read(reinterpret_cast<char*>(segment.data()), 4)) {
    if (segment[0] != 0xFF) return std::nullopt;
    const unsigned char marker = segment[1];
    if (marker == 0xFF) {  // fill byte: re-read from the second byte
      in.seekg(-3, std::ios::cur);
      continue;
    }
    const int length = BigEndian16(&segment[2]);
    if (length < 2) return std::nullopt;
    const bool start_of_frame =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (start_of_frame) {
      // Precision (1), height (2), width (2).
      if (!in.read(reinterpret_cast<char*>(segment.data()), 5)) return std::nullopt;
      return ImageSize{BigEndian16(&segment[3]), BigEndian16(&segment[1])};
    }
    if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // end of image / scan, no frame
    in.seekg(length - 2, std::ios::cur);
  }
  return std::nullopt;
}

}  // namespace

std::optional<ImageSize> ReadImageSize(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 8> magic{};
  if (!in.read(reinterpret_cast<char*>(magic.data()), magic.size())) return std::nullopt;
  std::optional<ImageSize> size;
  if (magic[0] == 0x89 && magic[1] == 'P' && magic[2] == 'N' && magic[3] == 'G') size = PngSize(in);
  if (magic[0] == 0xFF && magic[1] == 0xD8) size = JpegSize(in);
  if (size && (size->width <= 0 || size->height <= 0)) return std::nullopt;
  return size;
}

}  // namespace df3d
