#include "df3d/capture/frame_writer.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "testing.h"

namespace df3d::capture {
namespace {

Frame MakeFrame(int camera, std::int64_t index, int width = 320, int height = 160) {
  Frame frame;
  frame.camera = camera;
  frame.index = index;
  frame.frame_id = static_cast<std::uint64_t>(index + 1);
  frame.timestamp_ns = static_cast<std::uint64_t>(index) * 10'000'000;
  frame.width = width;
  frame.height = height;
  frame.pixels.assign(static_cast<std::size_t>(width * height), static_cast<std::uint8_t>(10 + index));
  return frame;
}

TEST(FrameWriter, WritesOneVideoPerCameraWithEveryFrame) {
  testing::TempDir dir;
  FrameWriterOptions options;
  options.min_free_mb = 0;
  FrameWriter writer(dir / "images", {0, 3}, 320, 160, options);
  for (int k = 0; k < 30; ++k) {
    ASSERT_TRUE(writer.Push(MakeFrame(0, k)));
    ASSERT_TRUE(writer.Push(MakeFrame(3, k)));
  }
  const std::vector<WrittenCamera> written = writer.Finish();
  EXPECT_FALSE(writer.Error()) << *writer.Error();
  ASSERT_EQ(written.size(), 2u);
  EXPECT_EQ(written[1].camera, 3);
  EXPECT_EQ(written[1].frames, 30);
  EXPECT_EQ(written[1].indices.back(), 29);
  cv::VideoCapture video((dir / "images" / "camera_3.avi").string());
  ASSERT_TRUE(video.isOpened());
  cv::Mat frame;
  int frames = 0;
  double last_mean = 0;
  while (video.read(frame)) {
    ++frames;
    last_mean = cv::mean(frame)[0];
  }
  EXPECT_EQ(frames, 30);
  EXPECT_NEAR(last_mean, 10 + 29, 1.0);  // frames in order
}

TEST(FrameWriter, ImagesAreNamedByTriggerIndexSoADroppedFrameLeavesAGap) {
  testing::TempDir dir;
  FrameWriterOptions options;
  options.format = "images";
  options.min_free_mb = 0;
  FrameWriter writer(dir / "images", {2}, 320, 160, options);
  for (const int k : {0, 1, 3}) ASSERT_TRUE(writer.Push(MakeFrame(2, k)));
  writer.Finish();
  EXPECT_TRUE(std::filesystem::exists(dir / "images" / "camera_2_img_1.jpg"));
  EXPECT_FALSE(std::filesystem::exists(dir / "images" / "camera_2_img_2.jpg"));
  const cv::Mat image = cv::imread((dir / "images" / "camera_2_img_3.jpg").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.channels(), 1);
  EXPECT_NEAR(cv::mean(image)[0], 13, 1.0);
}

TEST(FrameWriter, AFullQueueStopsWritingWithAClearMessage) {
  testing::TempDir dir;
  FrameWriterOptions options;
  options.queue_frames = 2;
  options.threads = 1;
  options.min_free_mb = 0;
  FrameWriter writer(dir / "images", {0}, 960, 480, options);
  bool refused = false;
  for (int k = 0; k < 200 && !refused; ++k) refused = !writer.Push(MakeFrame(0, k, 960, 480));
  EXPECT_TRUE(refused);
  ASSERT_TRUE(writer.Error());
  EXPECT_NE(writer.Error()->find("the disk does not keep up"), std::string::npos) << *writer.Error();
  const auto written = writer.Finish();
  cv::VideoCapture video((dir / "images" / "camera_0.avi").string());
  EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_COUNT), written[0].frames);  // what was written is readable
}

TEST(FrameWriter, StopsBeforeTheDiskIsFullAndKeepsTheFramesWritten) {
  testing::TempDir dir;
  FrameWriterOptions options;
  options.min_free_mb = 1e15;  // more than any disk has
  FrameWriter writer(dir / "images", {0}, 320, 160, options);
  writer.Push(MakeFrame(0, 0));
  const auto written = writer.Finish();
  ASSERT_TRUE(writer.Error());
  EXPECT_NE(writer.Error()->find("the disk is almost full"), std::string::npos) << *writer.Error();
  EXPECT_NE(writer.Error()->find((dir / "images").string()), std::string::npos) << *writer.Error();
  EXPECT_EQ(written[0].frames, 0);
  EXPECT_FALSE(writer.Push(MakeFrame(0, 1)));
}

TEST(FrameWriter, AFrameOfAnotherSizeIsAnErrorNamingCameraAndFrame) {
  testing::TempDir dir;
  FrameWriterOptions options;
  options.min_free_mb = 0;
  FrameWriter writer(dir / "images", {5}, 320, 160, options);
  writer.Push(MakeFrame(5, 7, 640, 160));
  writer.Finish();
  ASSERT_TRUE(writer.Error());
  EXPECT_NE(writer.Error()->find("camera 5, frame 7: 640x160"), std::string::npos) << *writer.Error();
}

}  // namespace
}  // namespace df3d::capture
