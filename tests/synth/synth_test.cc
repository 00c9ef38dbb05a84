// df3d synth end to end: files in the experiment contract, and truth that is consistent.
#include "df3d/synth/synth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "df3d/io/calibration.h"
#include "df3d/io/config_files.h"
#include "df3d/io/csv.h"
#include "df3d/io/experiment.h"
#include "df3d/io/manifest.h"
#include "df3d/io/npy.h"
#include "df3d/io/points2d.h"
#include "df3d/io/points3d.h"
#include "df3d/synth/render.h"
#include "df3d/synth/scene.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/hash.h"
#include "testing.h"

namespace df3d::synth {
namespace {
namespace fs = std::filesystem;

const RigSetup& Fly() {
  static const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  return setup;
}

struct TruthRow {
  int frame, camera, joint;
  double x, y;
  bool visible;
};

std::vector<TruthRow> ReadTruth2D(const fs::path& path) {
  CsvReader csv(path);
  const int visible = csv.RequireColumn("visible");
  std::vector<TruthRow> rows;
  while (csv.Next()) {
    rows.push_back({static_cast<int>(csv.Int(0)), static_cast<int>(csv.Int(1)),
                    Fly().skeleton.JointIndex(csv.Field(2)), csv.Double(3, false), csv.Double(4, false),
                    csv.Int(visible) == 1});
  }
  return rows;
}

class SynthExperiment : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    SynthOptions options;
    options.out = dir_->path() / "exp";
    options.frames = 4;
    options.seed = 11;
    options.detections = "candidates";
    summary_ = RunSynth(options);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Exp() { return dir_->path() / "exp"; }

  static testing::TempDir* dir_;
  static SynthSummary summary_;
};
testing::TempDir* SynthExperiment::dir_ = nullptr;
SynthSummary SynthExperiment::summary_;

TEST_F(SynthExperiment, IsAnExperimentFolderDf3dReads) {
  const Experiment e = DiscoverExperiment(Exp(), Fly().rig);
  EXPECT_EQ(e.num_frames, 4);
  EXPECT_EQ(e.camera_ids.size(), 7u);
  EXPECT_EQ(e.width, 960);
  EXPECT_EQ(e.height, 480);
  EXPECT_EQ(summary_.images_written, 28);
  for (const char* file : {"truth/points3d.csv", "truth/points2d.csv", "truth/calibration.toml",
                           "truth/behaviour.csv", "calibration_rough.toml", "df3d/pose2d/points2d.csv",
                           "df3d/pose2d/candidates.npy", "df3d/manifest.json"}) {
    EXPECT_TRUE(fs::exists(Exp() / file)) << file;
  }
  const Manifest manifest = Manifest::Load(Exp() / "df3d" / "manifest.json");
  EXPECT_EQ(CheckStage(manifest, "pose2d", Exp()).state, StageState::kDone);
}

TEST_F(SynthExperiment, TruthProjectsOntoTruth2DWithTheTrueCameras) {
  const CameraGroup cameras = ReadCalibration(Exp() / "truth" / "calibration.toml");
  CheckCalibrationCoversRig(cameras, Fly().rig, "truth");
  const Points3D points = ReadPoints3D(Exp() / "truth" / "points3d.csv", Fly().skeleton);
  const auto rows = ReadTruth2D(Exp() / "truth" / "points2d.csv");
  ASSERT_EQ(rows.size(), 4u * 7u * 38u) << "every camera x joint x frame";
  double worst = 0.0;
  for (const auto& row : rows) {
    const Eigen::Vector2d projected =
        cameras.Find(row.camera)->Project(points.Position(row.frame, row.joint));
    worst = std::max(worst, (projected - Eigen::Vector2d(row.x, row.y)).norm());
  }
  EXPECT_LT(worst, 0.5);
  EXPECT_LT(worst, 1e-6) << "the files hold the exact values";
}

TEST_F(SynthExperiment, VisibleJointsLandOnBrightLimbPixels) {
  const auto rows = ReadTruth2D(Exp() / "truth" / "points2d.csv");
  const Skeleton& skeleton = Fly().skeleton;
  std::vector<int> limbs, stripes;  // grey levels at the visible joints' pixels
  for (const auto& row : rows) {
    if (!row.visible) continue;
    const cv::Mat image =
        cv::imread((Exp() / "images" / fmt::format("camera_{}_img_{}.jpg", row.camera, row.frame)).string(),
                   cv::IMREAD_GRAYSCALE);
    const int value =
        image.at<unsigned char>(static_cast<int>(std::lround(row.y)), static_cast<int>(std::lround(row.x)));
    const bool stripe = skeleton.joint_names()[row.joint].find("stripe") != std::string::npos;
    (stripe ? stripes : limbs).push_back(value);
  }
  ASSERT_GT(limbs.size(), 200u);
  ASSERT_GT(stripes.size(), 20u);
  // The legs' and antennae's joints: far above the black background (grey < 20). In the real
  // sample 96 % of DeepFly3D's detections of them are above 70 (the thin tarsi are the rest).
  const auto above = std::count_if(limbs.begin(), limbs.end(), [](int v) { return v > 70; });
  EXPECT_GT(static_cast<double>(above) / limbs.size(), 0.95) << above << " of " << limbs.size();
  // The stripes lie on the abdomen's dark bands: darker than the limbs' joints, but on the fly.
  // (The sample's: median grey 78, its leg joints' 98-140.)
  const auto median = [](std::vector<int> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  EXPECT_LT(median(stripes), median(limbs) - 20);
  EXPECT_GT(median(stripes), 45);
}

TEST_F(SynthExperiment, TheHolderShinesToTheObliqueAndFrontCamerasOnly) {
  // In the sample the holder above the fly is grey 0.4-0.56 to cameras 0, 2, 3, 4 and 6 and
  // 0.08-0.2 to the side cameras 1 and 5 (top 40 rows of frame 0; here 0.18 and 0.16, before
  // the side cameras' plate was darkened 0.23 and 0.22).
  // The lights' highlights in it saturate the sensor in the oblique and front cameras: in the
  // sample 4.0 % of their top 120 rows, against 0.14 % in the side cameras.
  std::array<double, 7> top{}, saturated{};
  for (int c = 0; c < 7; ++c) {
    const cv::Mat image =
        cv::imread((Exp() / "images" / fmt::format("camera_{}_img_0.jpg", c)).string(), cv::IMREAD_GRAYSCALE);
    top[c] = cv::mean(image.rowRange(0, 40))[0] / 255.0;
    const cv::Mat upper = image.rowRange(0, 120);
    saturated[c] = static_cast<double>(cv::countNonZero(upper >= 250)) / upper.total();
  }
  for (int c : {1, 5}) EXPECT_LT(top[c], 0.20) << "camera " << c;
  for (int c : {0, 2, 3, 4, 6}) EXPECT_GT(top[c], 0.35) << "camera " << c;
  const double oblique = (saturated[0] + saturated[2] + saturated[3] + saturated[4] + saturated[6]) / 5.0;
  EXPECT_GT(oblique, 0.01);
  EXPECT_LT(oblique, 0.15);
  for (int c : {1, 5}) EXPECT_LT(saturated[c], 0.005) << "camera " << c;
}

TEST_F(SynthExperiment, VisibilityComesFromTheDepthTestAndMatchesTheRig) {
  // Cameras 0-2 see the right side, 4-6 the left; camera 3 the front legs of both sides.
  const auto rows = ReadTruth2D(Exp() / "truth" / "points2d.csv");
  std::array<std::array<int, 2>, 7> seen{}, total{};
  int front_left_in_3 = 0;
  for (const auto& row : rows) {
    const int side = row.joint < 19 ? 0 : 1;
    seen[row.camera][side] += row.visible;
    ++total[row.camera][side];
    front_left_in_3 += row.camera == 3 && row.joint >= 19 && row.joint < 24 && row.visible;
  }
  // The far side's legs show partly below the body, as in the real recordings.
  for (int c : {0, 1}) {
    EXPECT_GT(seen[c][0], 0.6 * total[c][0]) << "camera " << c;
    EXPECT_GT(seen[c][0], 2 * seen[c][1]) << "camera " << c;
  }
  for (int c : {5, 6}) {
    EXPECT_GT(seen[c][1], 0.6 * total[c][1]) << "camera " << c;
    EXPECT_GT(seen[c][1], 2 * seen[c][0]) << "camera " << c;
  }
  EXPECT_GT(front_left_in_3, 4 * 2) << "camera 3 sees the left front leg";
}

TEST_F(SynthExperiment, EveryBodyCoxaJointIsSeenFromItsSide) {
  // A joint is seen through 0.18 units of surface, its limb's own radius: a segment thicker
  // than that at a joint hides the joint from every camera (front coxae 0.115 of the body scale
  // at the body did, in all seven). Each body-coxa joint is seen in most frames by one of the
  // cameras of its side (0-2 for the right legs, 4-6 for the left; the thorax hides the middle
  // ones from the side cameras 1 and 5 in most frames).
  const auto rows = ReadTruth2D(Exp() / "truth" / "points2d.csv");
  for (const std::string leg : {"RF", "RM", "RH", "LF", "LM", "LH"}) {
    const int joint = Fly().skeleton.JointIndex(leg + "_body_coxa");
    const int first = leg[0] == 'R' ? 0 : 4;
    std::array<int, 3> seen{};
    for (const auto& row : rows) {
      if (row.joint == joint && row.camera >= first && row.camera < first + 3)
        seen[row.camera - first] += row.visible;
    }
    EXPECT_GE(*std::max_element(seen.begin(), seen.end()), 3) << leg << "_body_coxa, of 4 frames";
  }
}

TEST_F(SynthExperiment, CandidatesAreWhatPose2dWrites) {
  const NpyArray array = ReadNpy(Exp() / "df3d" / "pose2d" / "candidates.npy");
  ASSERT_EQ(array.shape, (std::vector<std::size_t>{7, 4, 38, 10, 3}));
  const float* v = array.data<float>();
  const auto at = [&](int c, int f, int j, int k, int e) {
    return v[((((c * 4) + f) * 38 + j) * 10 + k) * 3 + e];
  };
  const VisibilityMask& sees = Fly().visible;
  for (int c = 0; c < 7; ++c) {
    for (int j = 0; j < 38; ++j) {
      EXPECT_EQ(std::isnan(at(c, 0, j, 0, 0)), !sees(c, j)) << "camera " << c << " joint " << j;
      if (!sees(c, j)) continue;
      for (int k = 1; k < 10; ++k) {
        if (std::isnan(at(c, 0, j, k, 2))) break;
        EXPECT_LE(at(c, 0, j, k, 2), at(c, 0, j, k - 1, 2)) << "strongest first";
      }
    }
  }
  // points2d.csv is candidate 0 of every seen joint.
  const auto argmax = ReadPoints2D(Exp() / "df3d" / "pose2d" / "points2d.csv", Fly().skeleton);
  int expected = 0;
  for (int c = 0; c < 7; ++c) {
    for (int j = 0; j < 38; ++j) expected += sees(c, j);
  }
  EXPECT_EQ(argmax.size(), static_cast<std::size_t>(expected * 4));
  for (const auto& d : argmax) {
    const int c = Fly().rig.CameraIndex(d.camera);
    EXPECT_FLOAT_EQ(static_cast<float>(d.x), at(c, d.frame, d.joint, 0, 0));
    EXPECT_FLOAT_EQ(static_cast<float>(d.score), at(c, d.frame, d.joint, 0, 2));
  }
}

TEST(Synth, DistalArgmaxIsWrongTenToTwentyPercentOfTheTime) {
  testing::TempDir dir;
  SynthOptions options;
  options.out = dir / "exp";
  options.frames = 20;
  options.images = false;
  options.detections = "candidates";
  RunSynth(options);
  const auto rows = ReadTruth2D(dir / "exp" / "truth" / "points2d.csv");
  std::map<std::tuple<int, int, int>, Eigen::Vector2d> truth;
  for (const auto& r : rows) truth[{r.frame, r.camera, r.joint}] = {r.x, r.y};
  int distal = 0, wrong = 0, proximal = 0, proximal_wrong = 0;
  for (const auto& d : ReadPoints2D(dir / "exp" / "df3d" / "pose2d" / "points2d.csv", Fly().skeleton)) {
    const double error = (truth[{d.frame, d.camera, d.joint}] - Eigen::Vector2d(d.x, d.y)).norm();
    const int k = d.joint % 19;
    if (k < 15 && k % 5 >= 3) {
      ++distal;
      wrong += error > 35.0;
    } else if (k < 15 && k % 5 <= 1) {
      ++proximal;
      proximal_wrong += error > 35.0;
    }
  }
  const double rate = static_cast<double>(wrong) / distal;
  EXPECT_GT(rate, 0.08) << wrong << " of " << distal;
  EXPECT_LT(rate, 0.22) << wrong << " of " << distal;
  EXPECT_LT(static_cast<double>(proximal_wrong) / proximal, 0.05);
}

TEST(Synth, TruthWithoutImagesIsTheRenderedOnes) {
  // --no-images depth-tests the joints' pixels only; the visibility must be the rendered one.
  testing::TempDir dir;
  SynthOptions options;
  options.frames = 6;
  options.seed = 3;
  options.behaviour = "groom";  // front legs in front of the head: occlusion in most cameras
  options.out = dir / "rendered";
  RunSynth(options);
  options.out = dir / "truth_only";
  options.images = false;
  RunSynth(options);
  EXPECT_FALSE(fs::exists(dir / "truth_only" / "images"));
  for (const char* file : {"truth/points2d.csv", "truth/points3d.csv"}) {
    EXPECT_EQ(HashFile(dir / "rendered" / file), HashFile(dir / "truth_only" / file)) << file;
  }
  int hidden_in_image = 0;
  for (const auto& r : ReadTruth2D(dir / "truth_only" / "truth" / "points2d.csv")) {
    hidden_in_image += !r.visible && r.x >= 0 && r.y >= 0 && r.x < 960 && r.y < 480;
  }
  EXPECT_GT(hidden_in_image, 50);  // occluded, not merely outside the image
}

TEST(Synth, SameSeedSameExperimentAndVideosWork) {
  testing::TempDir dir;
  SynthOptions options;
  options.frames = 2;
  options.seed = 5;
  options.detections = "noisy";
  options.out = dir / "a";
  RunSynth(options);
  options.out = dir / "b";
  options.threads = 1;
  RunSynth(options);
  for (const char* file : {"images/camera_4_img_1.jpg", "truth/points3d.csv", "df3d/pose2d/points2d.csv"}) {
    EXPECT_EQ(HashFile(dir / "a" / file), HashFile(dir / "b" / file)) << file;
  }
  options.seed = 6;
  options.out = dir / "c";
  RunSynth(options);
  EXPECT_NE(HashFile(dir / "a" / "truth/points3d.csv"), HashFile(dir / "c" / "truth/points3d.csv"));

  options.out = dir / "video";
  options.video = true;
  RunSynth(options);
  const Experiment e = DiscoverExperiment(dir / "video", Fly().rig);
  EXPECT_EQ(e.source, FrameSourceKind::kVideos);
  EXPECT_EQ(e.num_frames, 2);
  FrameReader reader(e);
  EXPECT_EQ(reader.Read(6, 1).cols, 960);
}

TEST(Synth, BadOptionsAreErrorsAndAnExistingFolderIsKept) {
  testing::TempDir dir;
  testing::WriteFile(dir / "exp" / "keep.txt", "precious");
  SynthOptions options;
  options.out = dir / "exp";
  options.frames = 1;
  try {
    RunSynth(options);
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("exists and is not empty"), std::string::npos);
  }
  EXPECT_EQ(ReadTextFile(dir / "exp" / "keep.txt"), "precious");
  options.out = dir / "new";
  options.behaviour = "fly";
  EXPECT_THROW(RunSynth(options), InputError);
  options.behaviour = "trial";
  options.genotype = "wildtype";
  EXPECT_THROW(RunSynth(options), InputError);
  EXPECT_FALSE(fs::exists(dir / "new")) << "nothing half-written";
}

}  // namespace
}  // namespace df3d::synth
