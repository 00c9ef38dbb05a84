#include "df3d/capture/frame_sync.h"

#include <gtest/gtest.h>

namespace df3d::capture {
namespace {

constexpr std::uint64_t kPeriod = 10'000'000;  // 100 fps

TEST(FrameSync, ConsecutiveFramesAreConsecutiveIndices) {
  FrameSync sync({});
  for (std::uint64_t i = 0; i < 10; ++i)
    EXPECT_EQ(sync.Next(100 + i, 5 * kPeriod + i * kPeriod), static_cast<std::int64_t>(i));
  EXPECT_EQ(sync.dropped(), 0);
}

TEST(FrameSync, AGapInFrameIdsIsCountedAndNotClosedUp) {
  FrameSync sync({});
  EXPECT_EQ(sync.Next(1, 0), 0);
  EXPECT_EQ(sync.Next(2, kPeriod), 1);
  EXPECT_EQ(sync.Next(5, 4 * kPeriod), 4);  // ids 3 and 4 lost
  EXPECT_EQ(sync.dropped(), 2);
  EXPECT_EQ(MissingIndices({0, 1, 4}, 5), (std::vector<std::int64_t>{2, 3}));
}

TEST(FrameSync, SixteenBitFrameIdsWrapWithoutALoss) {
  FrameSync sync({});
  EXPECT_EQ(sync.Next(65534, 0), 0);
  EXPECT_EQ(sync.Next(65535, kPeriod), 1);
  EXPECT_EQ(sync.Next(1, 2 * kPeriod), 2);  // GigE Vision skips id 0
  EXPECT_EQ(sync.Next(3, 4 * kPeriod), 4);
  EXPECT_EQ(sync.dropped(), 1);
}

TEST(FrameSync, AMissedTriggerShowsInTheTimestampsOnly) {
  FrameSync sync({});
  EXPECT_EQ(sync.Next(7, 0), 0);
  EXPECT_EQ(sync.Next(8, kPeriod), 1);
  EXPECT_EQ(sync.Next(9, 4 * kPeriod), 4);  // the camera saw no trigger for 3 periods
  EXPECT_EQ(sync.dropped(), 2);
}

TEST(FrameSync, FreeRunningCamerasIgnoreTimestampJitter) {
  FrameSyncOptions options;
  options.check_timestamps = false;
  FrameSync sync(options);
  EXPECT_EQ(sync.Next(7, 0), 0);
  EXPECT_EQ(sync.Next(8, 3 * kPeriod), 1);
  EXPECT_EQ(sync.dropped(), 0);
}

TEST(FrameSync, MissingIndicesAreWhatACameraDidNotWriteUpToTheEnd) {
  EXPECT_EQ(MissingIndices({0, 2, 3}, 6), (std::vector<std::int64_t>{1, 4, 5}));  // inside and at the end
  EXPECT_EQ(MissingIndices({}, 3), (std::vector<std::int64_t>{0, 1, 2}));
  EXPECT_EQ(MissingIndices({0, 1, 2}, 3), std::vector<std::int64_t>{});
  EXPECT_EQ(MissingIndices({}, 5000).size(), 1000u);  // capped
}

TEST(FrameSync, TalliesAreCompleteOnlyWithEveryFrameOfEveryCamera) {
  EXPECT_TRUE(AllFramesPresent({900, 900}, 900));
  EXPECT_FALSE(AllFramesPresent({900, 899}, 900));
  EXPECT_FALSE(AllFramesPresent({}, 900));
}

}  // namespace
}  // namespace df3d::capture
