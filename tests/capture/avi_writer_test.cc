#include "avi_writer.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "df3d/util/error.h"
#include "testing.h"

namespace df3d::capture {
namespace {

// Frame k: a dark image with a bright bar at a position that encodes k.
cv::Mat TestFrame(int k) {
  cv::Mat image(480, 960, CV_8UC1, cv::Scalar(20));
  cv::rectangle(image, cv::Rect(10 + 9 * k, 100, 6, 280), cv::Scalar(230), cv::FILLED);
  return image;
}

std::vector<std::uint8_t> Jpeg(const cv::Mat& image) {
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95});
  return jpeg;
}

// Reads every frame as grey.
std::vector<cv::Mat> ReadVideo(const std::filesystem::path& path) {
  cv::VideoCapture capture(path.string());
  std::vector<cv::Mat> frames;
  cv::Mat frame;
  while (capture.isOpened() && capture.read(frame)) {
    cv::Mat grey;
    if (frame.channels() == 3)
      cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    else
      grey = frame.clone();
    frames.push_back(grey);
  }
  return frames;
}

TEST(MjpegAviWriter, OpenCvReadsEveryFrameInOrder) {
  testing::TempDir dir;
  const auto path = dir / "camera_0.avi";
  {
    MjpegAviWriter writer(path, 960, 480, 100.0);
    for (int k = 0; k < 40; ++k) writer.Write(Jpeg(TestFrame(k)));
    writer.Close();
    EXPECT_EQ(writer.frames(), 40);
  }
  cv::VideoCapture capture(path.string());
  ASSERT_TRUE(capture.isOpened());
  EXPECT_NEAR(capture.get(cv::CAP_PROP_FPS), 100.0, 1e-6);
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_COUNT), 40);
  const std::vector<cv::Mat> frames = ReadVideo(path);
  ASSERT_EQ(frames.size(), 40u);
  for (int k = 0; k < 40; ++k) {
    ASSERT_EQ(frames[k].size(), cv::Size(960, 480));
    cv::Mat difference;
    cv::absdiff(frames[k], TestFrame(k), difference);
    EXPECT_LT(cv::mean(difference)[0], 1.5) << "frame " << k;  // JPEG quality 95
  }
}

TEST(MjpegAviWriter, AWriterKilledMidwayLeavesTheFramesOfItsLastHeaderReadable) {
  testing::TempDir dir;
  const auto path = dir / "camera_0.avi";
  const pid_t child = fork();
  if (child == 0) {
    MjpegAviWriter writer(path, 960, 480, 100.0, 100);
    for (int k = 0; k < 250; ++k) writer.Write(Jpeg(TestFrame(k % 100)));
    _exit(0);  // no Close(), no destructor: as if killed
  }
  int status = 0;
  waitpid(child, &status, 0);
  const std::vector<cv::Mat> frames = ReadVideo(path);
  EXPECT_GE(frames.size(), 200u);
  EXPECT_LE(frames.size(), 250u);
}

TEST(MjpegAviWriter, AnUncreatableFileIsAnInputErrorNamingIt) {
  try {
    MjpegAviWriter writer("/nonexistent-folder/camera_0.avi", 960, 480, 100.0);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-folder/camera_0.avi"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace df3d::capture
