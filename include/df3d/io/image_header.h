// Image size from a JPEG or PNG header, without decoding the pixels.
#pragma once

#include <filesystem>
#include <optional>

namespace df3d {

struct ImageSize {
  int width = 0;
  int height = 0;
};

// nullopt if the file is not a readable JPEG or PNG (truncated header, other format).
std::optional<ImageSize> ReadImageSize(const std::filesystem::path& path);

}  // namespace df3d
