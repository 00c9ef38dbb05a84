// Video files through OpenCV's VideoCapture (private to the io module).
#pragma once

#include <filesystem>

namespace df3d::io_internal {

struct VideoInfo {
  int frames = 0;
  int width = 0;
  int height = 0;
};

// Throws InputError naming the file and camera if it cannot be opened or reports no frames.
VideoInfo ProbeVideo(const std::filesystem::path& path, int camera_id);

}  // namespace df3d::io_internal
