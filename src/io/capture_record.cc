#include "capture_record.h"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "df3d/util/error.h"

namespace df3d::io_internal {

std::optional<int> UsableCaptureFrames(const std::filesystem::path& root) {
  const std::filesystem::path path = root / "capture.json";
  std::ifstream in(path);
  if (!in) return std::nullopt;
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: not valid JSON: {}", path.string(), e.what());
  }
  try {
    std::optional<int> usable;
    for (const auto& camera : json.at("cameras")) {
      const int frames = camera.at("frames").get<int>();
      const auto lost = camera.at("dropped_frames").get<std::vector<int>>();
      // Frames 0..frames-1 are in order exactly when nothing was lost before the last one kept.
      std::vector<int> inside;
      for (const int index : lost) {
        if (index < frames) inside.push_back(index);
      }
      if (!inside.empty()) {
        std::string list;
        for (std::size_t i = 0; i < std::min<std::size_t>(inside.size(), 10); ++i) {
          list += (list.empty() ? "" : ", ") + std::to_string(inside[i]);
        }
        ThrowInputError(
            "{}: camera {} lost frame{} {}{} during the recording, so its later frames are not those of the "
            "other cameras; record the trial again",
            path.string(), camera.at("id").get<int>(), inside.size() > 1 ? "s" : "", list,
            inside.size() > 10 ? ", ..." : "");
      }
      if (frames <= 0) {
        ThrowInputError("{}: camera {} recorded no frame; nothing to process", path.string(),
                        camera.at("id").get<int>());
      }
      usable = std::min(usable.value_or(frames), frames);
    }
    return usable;
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: expected cameras[] with frames and dropped_frames, as df3d capture writes: {}",
                    path.string(), e.what());
  }
}

}  // namespace df3d::io_internal
