#include "df3d/capture/frame_sync.h"

#include <cmath>

namespace df3d::capture {

std::int64_t FrameSync::Next(std::uint64_t frame_id, std::uint64_t timestamp_ns) {
  if (!last_id_) {
    last_id_ = frame_id;
    last_timestamp_ns_ = timestamp_ns;
    index_ = 0;
    return index_;
  }
  std::int64_t step = 1;
  if (frame_id > *last_id_) {
    step = static_cast<std::int64_t>(frame_id - *last_id_);
  } else if (*last_id_ > options_.frame_id_wrap / 2 && frame_id < options_.frame_id_wrap / 2) {
    // The counter wrapped past frame_id_wrap back to 1.
    step = static_cast<std::int64_t>(options_.frame_id_wrap - *last_id_ + frame_id);
  }
  if (options_.check_timestamps && timestamp_ns > last_timestamp_ns_ && options_.period_ns > 0) {
    const double periods = static_cast<double>(timestamp_ns - last_timestamp_ns_) / options_.period_ns;
    if (periods > options_.gap_periods) step = std::max<std::int64_t>(step, std::llround(periods));
  }
  dropped_ += step - 1;
  index_ += step;
  last_id_ = frame_id;
  last_timestamp_ns_ = timestamp_ns;
  return index_;
}

std::vector<std::int64_t> MissingIndices(const std::vector<std::int64_t>& written, std::int64_t expected) {
  std::vector<std::int64_t> missing;
  std::size_t next = 0;
  for (std::int64_t k = 0; k < expected && missing.size() < 1000; ++k) {
    while (next < written.size() && written[next] < k) ++next;
    if (next < written.size() && written[next] == k) continue;
    missing.push_back(k);
  }
  return missing;
}

bool AllFramesPresent(const std::vector<std::int64_t>& frames_per_camera, std::int64_t expected) {
  for (const std::int64_t frames : frames_per_camera) {
    if (frames != expected) return false;
  }
  return !frames_per_camera.empty();
}

}  // namespace df3d::capture
