// What `df3d capture`'s capture.json says about a recording's frames (private to io).
#pragma once

#include <filesystem>
#include <optional>

namespace df3d::io_internal {

// nullopt if `root` has no capture.json. Otherwise the number of frames that every camera
// recorded in order from the first trigger: all of them for a complete trial, fewer for one that
// was stopped early (Ctrl-C, a failure), whose cameras then hold different numbers of frames.
// Throws InputError naming the file, the camera and its lost frames if a camera lost frames in
// the middle: its later frames belong to other triggers than the other cameras' frames.
std::optional<int> UsableCaptureFrames(const std::filesystem::path& root);

}  // namespace df3d::io_internal
