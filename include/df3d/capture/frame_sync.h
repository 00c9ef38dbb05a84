// Which trigger each camera's frames belong to, and which frames a camera lost.
//
// Frames are numbered by trigger: the first frame of a recording is index 0, and a later frame's
// index follows from the camera's frame ids (block ids) and, when the cameras are triggered at a
// known rate, from its timestamps. A gap in either is a dropped frame: counted, never closed up,
// so that frame i of every camera is the same instant.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace df3d::capture {

struct FrameSyncOptions {
  // Period between triggers, nanoseconds (1e9 / frame rate).
  double period_ns = 1e7;
  // Also count timestamp gaps (a missed trigger does not advance a camera's frame id); off for
  // free-running cameras, whose own clock makes the frames.
  bool check_timestamps = true;
  // A timestamp step longer than this many periods means frames were lost in between.
  double gap_periods = 1.5;
  // Largest frame id before the counter wraps (GigE Vision 1: 16 bits, and id 0 is never used).
  std::uint64_t frame_id_wrap = 65535;
};

// One camera's frame indices as frames arrive.
class FrameSync {
 public:
  explicit FrameSync(FrameSyncOptions options) : options_(options) {}

  // The index of a frame with this id and camera timestamp (ns); advances by at least 1.
  std::int64_t Next(std::uint64_t frame_id, std::uint64_t timestamp_ns);

  // Frames lost so far between the first and the latest frame.
  std::int64_t dropped() const { return dropped_; }

 private:
  FrameSyncOptions options_;
  std::optional<std::uint64_t> last_id_;
  std::uint64_t last_timestamp_ns_ = 0;
  std::int64_t index_ = -1;
  std::int64_t dropped_ = 0;
};

// The indices in [0, expected) that `written` (ascending) lacks: a camera's lost frames, the
// first 1000 of them.
std::vector<std::int64_t> MissingIndices(const std::vector<std::int64_t>& written, std::int64_t expected);

// A recording is complete when every camera wrote all `expected` frames.
bool AllFramesPresent(const std::vector<std::int64_t>& frames_per_camera, std::int64_t expected);

}  // namespace df3d::capture
