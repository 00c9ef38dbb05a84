#include "df3d/io/experiment.h"

#include <fmt/ranges.h>
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "df3d/io/config_files.h"
#include "df3d/io/image_header.h"
#include "df3d/util/error.h"
#include "testing.h"

namespace df3d {
namespace {
namespace fs = std::filesystem;

Rig SmallRig() {
  Rig rig;
  rig.name = "small";
  rig.image_width = 64;
  rig.image_height = 32;
  for (int id : {0, 1, 2}) rig.cameras.push_back(RigCamera{id, "", false, {}, 0.0, 0.0});
  return rig;
}

void WriteImage(const fs::path& path, int width, int height, int value = 128) {
  fs::create_directories(path.parent_path());
  ASSERT_TRUE(cv::imwrite(path.string(), cv::Mat(height, width, CV_8UC1, cv::Scalar(value))));
}

// Cameras 0-2, frames 0-4, as DeepFly3D names them.
void WriteSmallExperiment(const fs::path& root, const std::string& pattern = "camera_{}_img_{}.jpg") {
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < 5; ++i)
      WriteImage(root / "images" / fmt::format(fmt::runtime(pattern), c, i), 64, 32, 40 * c + i);
  }
}

void ExpectDiscoveryError(const fs::path& root, std::initializer_list<std::string> parts) {
  try {
    DiscoverExperiment(root, SmallRig());
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& error) {
    for (const auto& part : parts) {
      EXPECT_NE(std::string(error.what()).find(part), std::string::npos)
          << "message '" << error.what() << "' lacks '" << part << "'";
    }
  }
}

TEST(ImageHeader, SizesOfJpegAndPngWithoutDecoding) {
  testing::TempDir dir;
  WriteImage(dir / "a.jpg", 123, 45);
  WriteImage(dir / "b.png", 7, 300);
  testing::WriteFile(dir / "c.jpg", "\xFF\xD8 garbage");
  EXPECT_EQ(ReadImageSize(dir / "a.jpg")->width, 123);
  EXPECT_EQ(ReadImageSize(dir / "a.jpg")->height, 45);
  EXPECT_EQ(ReadImageSize(dir / "b.png")->width, 7);
  EXPECT_EQ(ReadImageSize(dir / "b.png")->height, 300);
  EXPECT_FALSE(ReadImageSize(dir / "c.jpg"));
  EXPECT_FALSE(ReadImageSize(dir / "missing.jpg"));
}

TEST(DiscoverExperiment, DeepFly3DNamesPaddedOrNot) {
  for (const std::string pattern : {"camera_{}_img_{}.jpg", "camera_{}_img_{:06}.png"}) {
    testing::TempDir dir;
    WriteSmallExperiment(dir.path(), pattern);
    testing::WriteFile(dir / "images" / "notes.txt", "ignored");
    const Experiment e = DiscoverExperiment(dir.path(), SmallRig());
    EXPECT_EQ(e.source, FrameSourceKind::kImages);
    EXPECT_EQ(e.camera_ids, (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(e.num_frames, 5);
    EXPECT_EQ(e.width, 64);
    EXPECT_EQ(e.height, 32);
    FrameReader reader(e);
    const cv::Mat image = reader.Read(2, 3);
    EXPECT_EQ(image.type(), CV_8UC1);
    EXPECT_NEAR(image.at<unsigned char>(10, 10), 83, 2) << pattern;
  }
}

TEST(DiscoverExperiment, MissingFrameNamesCameraAndFrame) {
  testing::TempDir dir;
  WriteSmallExperiment(dir.path());
  fs::remove(dir / "images" / "camera_1_img_3.jpg");
  ExpectDiscoveryError(dir.path(), {"camera 1 has no frame 3"});
}

TEST(DiscoverExperiment, MissingCameraIsNamed) {
  testing::TempDir dir;
  WriteSmallExperiment(dir.path());
  for (int i = 0; i < 5; ++i) fs::remove(dir / "images" / fmt::format("camera_2_img_{}.jpg", i));
  ExpectDiscoveryError(dir.path(), {"camera 2 of rig 'small' has no images", "found cameras 0 1"});
}

TEST(DiscoverExperiment, MismatchedImageSizeNamesFileCameraAndFrame) {
  testing::TempDir dir;
  WriteSmallExperiment(dir.path());
  WriteImage(dir / "images" / "camera_2_img_4.jpg", 32, 32);
  ExpectDiscoveryError(dir.path(), {"camera_2_img_4.jpg (camera 2, frame 4) is 32x32", "64x32"});
}

TEST(DiscoverExperiment, ImagesOfAnotherSizeThanTheRigsAreRejected) {
  testing::TempDir dir;
  for (int c = 0; c < 3; ++c) WriteImage(dir / "images" / fmt::format("camera_{}_img_0.jpg", c), 48, 32);
  ExpectDiscoveryError(dir.path(), {"images are 48x32", "rig 'small' expects 64x32"});
}

TEST(DiscoverExperiment, UnreadableImageIsNamed) {
  testing::TempDir dir;
  WriteSmallExperiment(dir.path());
  testing::WriteFile(dir / "images" / "camera_0_img_2.jpg", "this is not a jpeg");
  ExpectDiscoveryError(dir.path(), {"camera_0_img_2.jpg (camera 0, frame 2): not a readable JPEG"});
}

TEST(DiscoverExperiment, AFrameMissingEverywhereOrAForeignCamera) {
  testing::TempDir dir;
  WriteSmallExperiment(dir.path());
  for (int c = 0; c < 3; ++c) fs::remove(dir / "images" / fmt::format("camera_{}_img_2.jpg", c));
  ExpectDiscoveryError(dir.path(), {"frame 2 is missing from every camera"});
  testing::TempDir other;
  WriteSmallExperiment(other.path());
  WriteImage(other / "images" / "camera_7_img_0.jpg", 64, 32);
  ExpectDiscoveryError(other.path(), {"camera 7 is not a camera of rig 'small'"});
  testing::TempDir empty;
  ExpectDiscoveryError(empty.path(), {"no images/ folder"});
}

// capture.json as df3d capture writes it: per camera, frames kept and the indices lost.
void WriteCaptureJson(const fs::path& root, const std::vector<std::pair<int, std::vector<int>>>& cameras) {
  std::vector<std::string> entries;
  for (std::size_t id = 0; id < cameras.size(); ++id) {
    const auto& [frames, lost] = cameras[id];
    entries.push_back(fmt::format("{{\"id\": {}, \"frames\": {}, \"dropped_frames\": [{}]}}", id, frames,
                                  fmt::join(lost, ", ")));
  }
  testing::WriteFile(root / "capture.json",
                     fmt::format("{{\"complete\": false, \"cameras\": [{}]}}\n", fmt::join(entries, ", ")));
}

TEST(DiscoverExperiment, ATrialStoppedEarlyGivesTheFramesEveryCameraHas) {
  testing::TempDir dir;
  WriteSmallExperiment(dir.path());
  fs::remove(dir / "images" / "camera_1_img_4.jpg");  // camera 1 stopped one frame early
  WriteCaptureJson(dir.path(), {{5, {}}, {4, {4}}, {5, {}}});
  const Experiment e = DiscoverExperiment(dir.path(), SmallRig());
  EXPECT_EQ(e.num_frames, 4);
  EXPECT_EQ(e.image_files[0].size(), 4u);
}

TEST(DiscoverExperiment, ACameraThatLostFramesInsideTheTrialIsRefused) {
  testing::TempDir dir;
  WriteSmallExperiment(dir.path());
  WriteCaptureJson(dir.path(), {{5, {}}, {5, {}}, {3, {1, 3}}});
  ExpectDiscoveryError(dir.path(), {"capture.json: camera 2 lost frame 1 during the recording"});
  testing::WriteFile(dir / "capture.json", "{\"cameras\": 3}");
  ExpectDiscoveryError(dir.path(), {"capture.json: expected cameras[] with frames and dropped_frames"});
}

TEST(FrameReader, DecodeFailureNamesFileCameraAndFrame) {
  testing::TempDir dir;
  WriteSmallExperiment(dir.path());
  const Experiment e = DiscoverExperiment(dir.path(), SmallRig());
  // Valid header, broken pixels: discovery passes, decoding does not.
  const std::string header(
      reinterpret_cast<const char*>("\xFF\xD8\xFF\xC0\x00\x0B\x08\x00\x20\x00\x40\x01\x01\x11\x00"), 15);
  testing::WriteFile(dir / "images" / "camera_1_img_4.jpg", header);
  FrameReader reader(e);
  try {
    reader.Read(1, 4);
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("camera_1_img_4.jpg (camera 1, frame 4): cannot decode"),
              std::string::npos)
        << error.what();
  }
}

// The real recording, as JPEG images and as one MP4 per camera.
TEST(RealSample, ImagesAndVideosGiveTheSameExperiment) {
  DF3D_REQUIRE_SAMPLE(sample);
  const Rig rig = LoadRigSetup("rig_deepfly3d.toml").rig;
  const Experiment images = DiscoverExperiment(sample, rig);
  EXPECT_EQ(images.source, FrameSourceKind::kImages);
  EXPECT_EQ(images.camera_ids.size(), 7u);
  EXPECT_EQ(images.num_frames, 15);
  EXPECT_EQ(images.width, 960);
  EXPECT_EQ(images.height, 480);

  testing::TempDir dir;
  fs::create_directories(dir / "images");
  for (int c = 0; c < 7; ++c) {
    const std::string name = fmt::format("camera_{}.mp4", c);
    fs::create_symlink(fs::absolute(sample / "videos" / name), dir / "images" / name);
  }
  const Experiment videos = DiscoverExperiment(dir.path(), rig);
  EXPECT_EQ(videos.source, FrameSourceKind::kVideos);
  EXPECT_EQ(videos.num_frames, 15);
  EXPECT_EQ(videos.width, 960);

  // The same frame decoded from the JPEG and the (re-encoded) video: close, not equal.
  FrameReader from_images(images), from_videos(videos);
  for (const int frame : {7, 0, 14, 8}) {  // random access, then sequential
    const cv::Mat a = from_images.Read(3, frame);
    const cv::Mat b = from_videos.Read(3, frame);
    ASSERT_EQ(a.size(), b.size());
    cv::Mat difference;
    cv::absdiff(a, b, difference);
    EXPECT_LT(cv::mean(difference)[0], 6.0) << "frame " << frame;
    EXPECT_GT(cv::mean(a)[0], 5.0) << "the image is not blank";
  }
}

}  // namespace
}  // namespace df3d
