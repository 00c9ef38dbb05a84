// The pose2d stage on a small experiment: which camera runs which side, how flipped passes map
// back to image pixels, what is written, and that a bad image changes nothing.
#include "df3d/pose2d/pose2d.h"

#include <gtest/gtest.h>

#include <fmt/core.h>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <fstream>
#include <random>

#include "df3d/io/npy.h"
#include "df3d/io/points2d.h"
#include "df3d/util/error.h"
#include "reference.h"
#include "testing.h"

namespace df3d {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 2, kK = 10, kJoints = 38;

cv::Mat Blobs(std::mt19937& rng, int width, int height) {
  cv::Mat image(height, width, CV_32F, cv::Scalar(10));
  std::uniform_real_distribution<float> u(0, 1);
  for (int i = 0; i < 15; ++i) {
    cv::circle(image, cv::Point(static_cast<int>(u(rng) * width), static_cast<int>(u(rng) * height)),
               3 + static_cast<int>(u(rng) * 20), cv::Scalar(80 + 150 * u(rng)), -1);
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 6);
  cv::Mat out;
  image.convertTo(out, CV_8U);
  return out;
}

class Pose2dTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { dir_ = new testing::TempDir(); }
  static void TearDownTestSuite() { delete dir_; }

  // Cameras 0 and 3 see the same image I, cameras 1 and 4 its mirror image; others their own.
  static fs::path MakeExperiment(const std::string& name, int width = 960, int height = 480) {
    const fs::path root = *dir_ / name;
    fs::create_directories(root / "images");
    std::mt19937 rng(11);
    for (int f = 0; f < kFrames; ++f) {
      const cv::Mat base = Blobs(rng, width, height);
      cv::Mat mirror;
      cv::flip(base, mirror, 1);
      for (int c = 0; c < 7; ++c) {
        const cv::Mat image = (c == 0 || c == 3)   ? base
                              : (c == 1 || c == 4) ? mirror
                                                   : Blobs(rng, width, height);
        cv::imwrite((root / "images" / fmt::format("camera_{}_img_{}.png", c, f)).string(), image);
      }
    }
    return root;
  }

  static Pose2dStats Run(const fs::path& root, const Pose2dOptions& options = Quiet()) {
    const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
    DiscoverOptions discover;
    discover.require_rig_size = false;
    const Experiment e = DiscoverExperiment(root, setup.rig, discover);
    Detector detector(testing::Pose2dReference("b") / "model.pt", {});
    return RunPose2d(e, setup, detector, options);
  }

  static Pose2dOptions Quiet() {
    Pose2dOptions o;
    o.progress.mode = ProgressOptions::Mode::kOff;
    return o;
  }

  static testing::TempDir* dir_;
};
testing::TempDir* Pose2dTest::dir_ = nullptr;

const float* Candidate(const NpyArray& a, int camera, int frame, int joint) {
  return a.data<float>() + ((static_cast<std::size_t>(camera) * kFrames + frame) * kJoints + joint) * kK * 3;
}

TEST_F(Pose2dTest, EachCameraRunsTheSidesItSees) {
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  EXPECT_EQ(CameraPasses(setup, 0, 19), std::vector<bool>{false});
  EXPECT_EQ(CameraPasses(setup, 3, 19), (std::vector<bool>{false, true}));
  EXPECT_EQ(CameraPasses(setup, 5, 19), std::vector<bool>{true});
}

TEST_F(Pose2dTest, FlippedPassesMapBackToImagePixels) {
  const fs::path root = MakeExperiment("flip");
  const Pose2dStats stats = Run(root);
  EXPECT_EQ(stats.images, kFrames * 8);  // camera 3 twice
  const NpyArray a = ReadNpy(root / "df3d" / "pose2d" / "candidates.npy");
  ASSERT_EQ(a.shape, (std::vector<std::size_t>{7, kFrames, kJoints, kK, 3}));
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  const std::vector<int>& mirror = setup.skeleton.mirror();
  int compared = 0;
  for (int f = 0; f < kFrames; ++f) {
    for (int m = 0; m < 19; ++m) {
      // Camera 4 (mirrored, image = flip(I)) sees I: its L joints are camera 0's R joints, x mirrored.
      if (setup.visible(0, m) && setup.visible(4, mirror[m])) {
        const float *r = Candidate(a, 0, f, m), *l = Candidate(a, 4, f, mirror[m]);
        EXPECT_NEAR(l[0], 959.0f - r[0], 1e-2);
        EXPECT_NEAR(l[1], r[1], 1e-2);
        EXPECT_NEAR(l[2], r[2], 1e-4);
        ++compared;
      }
      // Camera 3 (image I): R joints as camera 0, L joints as camera 1 (image flip(I)), mirrored.
      if (setup.visible(3, m)) {
        EXPECT_NEAR(Candidate(a, 3, f, m)[0], Candidate(a, 0, f, m)[0], 1e-2);
        ++compared;
      }
      if (setup.visible(3, mirror[m]) && setup.visible(1, m)) {
        EXPECT_NEAR(Candidate(a, 3, f, mirror[m])[0], 959.0f - Candidate(a, 1, f, m)[0], 1e-2);
        ++compared;
      }
    }
    // What a camera does not see is NaN: camera 4 has no R joints, camera 2 no antenna.
    EXPECT_TRUE(std::isnan(Candidate(a, 4, f, 0)[0]));
    EXPECT_TRUE(std::isnan(Candidate(a, 2, f, setup.skeleton.JointIndex("R_antenna"))[0]));
  }
  EXPECT_GT(compared, 40);
}

TEST_F(Pose2dTest, Points2dHoldsCandidateZeroOfEverySeenJoint) {
  const fs::path root = MakeExperiment("argmax");
  Run(root);
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  const NpyArray a = ReadNpy(root / "df3d" / "pose2d" / "candidates.npy");
  const std::vector<Detection2D> points =
      ReadPoints2D(root / "df3d" / "pose2d" / "points2d.csv", setup.skeleton);
  int seen = 0;
  for (int c = 0; c < 7; ++c) {
    for (int j = 0; j < kJoints; ++j) seen += setup.visible(c, j) ? kFrames : 0;
  }
  ASSERT_EQ(static_cast<int>(points.size()), seen);
  for (const Detection2D& d : points) {
    const float* p = Candidate(a, d.camera, d.frame, d.joint);  // camera ids are indices in this rig
    EXPECT_NEAR(d.x, p[0], 1e-3);
    EXPECT_NEAR(d.y, p[1], 1e-3);
    EXPECT_NEAR(d.score, p[2], 1e-5);
    EXPECT_GE(d.x, -0.5);
    EXPECT_LE(d.x, 959.5);
  }
}

TEST_F(Pose2dTest, HeatmapsAreWrittenOnRequestInImageOrientation) {
  const fs::path root = MakeExperiment("heatmaps");
  Pose2dOptions options = Quiet();
  options.heatmaps = true;
  Run(root, options);
  const NpyArray h = ReadNpy(root / "df3d" / "pose2d" / "heatmaps.npy");
  ASSERT_EQ(h.shape, (std::vector<std::size_t>{7, kFrames, kJoints, 64, 128}));
  const auto map = [&](int camera, int frame, int joint) {
    return h.data<std::uint8_t>() + ((camera * kFrames + frame) * kJoints + joint) * 64 * 128;
  };
  // Camera 4 (mirrored, image flip(I)) runs the network on I, as camera 0 does: its L maps, in
  // its image's orientation, are camera 0's R maps flipped left to right, value for value.
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  const std::vector<int>& mirror = setup.skeleton.mirror();
  int compared = 0, brightest = 0;
  for (int f = 0; f < kFrames; ++f) {
    for (int m = 0; m < 19; ++m) {
      if (!setup.visible(0, m) || !setup.visible(4, mirror[m])) continue;
      const std::uint8_t *right = map(0, f, m), *left = map(4, f, mirror[m]);
      for (int y = 0; y < 64; ++y) {
        for (int x = 0; x < 128; ++x) {
          ASSERT_EQ(left[y * 128 + x], right[y * 128 + 127 - x]) << "frame " << f << " joint " << m;
        }
      }
      brightest = std::max<int>(brightest, *std::max_element(right, right + 64 * 128));
      ++compared;
    }
  }
  EXPECT_GT(compared, 20);
  EXPECT_GT(brightest, 0) << "every map is empty: nothing was compared";
  // And a map's brightest pixel is where the joint's candidate 0 is (camera 0, the unflipped
  // pass): heatmap pixel centres are 7.5 image pixels apart.
  const NpyArray a = ReadNpy(root / "df3d" / "pose2d" / "candidates.npy");
  int located = 0;
  for (int m = 0; m < 19; ++m) {
    if (!setup.visible(0, m)) continue;
    const std::uint8_t* m0 = map(0, 0, m);
    const auto best = std::max_element(m0, m0 + 64 * 128) - m0;
    // A flat or saturated map has no single brightest place.
    if (m0[best] < 20 || std::count(m0, m0 + 64 * 128, m0[best]) > 1) continue;
    const float* p = Candidate(a, 0, 0, m);
    EXPECT_NEAR((best % 128 + 0.5) * 7.5 - 0.5, p[0], 8.0) << m;
    EXPECT_NEAR((best / 128 + 0.5) * 7.5 - 0.5, p[1], 8.0) << m;
    ++located;
  }
  EXPECT_GT(located, 0);
}

TEST_F(Pose2dTest, ImagesOfAnotherSizeAreResizedWithAWarning) {
  const fs::path root = MakeExperiment("small", 480, 240);
  const Pose2dStats stats = Run(root);
  ASSERT_EQ(stats.warnings.size(), 1u);
  EXPECT_NE(stats.warnings[0].find("480x240"), std::string::npos) << stats.warnings[0];
  const std::vector<Detection2D> points =
      ReadPoints2D(root / "df3d" / "pose2d" / "points2d.csv", LoadRigSetup("rig_deepfly3d.toml").skeleton);
  double max_x = 0;
  for (const Detection2D& d : points) max_x = std::max(max_x, d.x);
  EXPECT_GT(max_x, 480) << "points are in the rig's 960x480 pixels";
}

TEST_F(Pose2dTest, CorruptImageNamesItAndKeepsTheEarlierOutput) {
  const fs::path root = MakeExperiment("corrupt");
  testing::WriteFile(root / "df3d" / "pose2d" / "points2d.csv", "earlier\n");
  testing::WriteFile(root / "images" / "camera_5_img_1.png", "\x89PNG\r\n\x1a\n but cut short");
  try {
    Run(root);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("camera_5_img_1.png"), std::string::npos) << message;
  }
  std::ifstream in(root / "df3d" / "pose2d" / "points2d.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "earlier");
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(root / "df3d")) ++entries;
  EXPECT_EQ(entries, 1) << "no temporary folder left behind";
}

}  // namespace
}  // namespace df3d
