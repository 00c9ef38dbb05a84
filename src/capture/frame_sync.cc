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
  for (std::int64_t lost = 1; lost < step; ++lost) {
    if (dropped_indices_.size() < 1000) dropped_indices_.push_back(index_ + lost);
  }
  dropped_ += step - 1;
  index_ += step;
  last_id_ = frame_id;
  last_timestamp_ns_ = timestamp_ns;
  return index_;
}

bool AllFramesPresent(const std::vector<CameraTally>& tallies, std::int64_t expected) {
  for (const CameraTally& tally : tallies) {
    if (tally.frames != expected || tally.dropped != 0) return false;
  }
  return !tallies.empty();
}

}  // namespace df3d::capture
