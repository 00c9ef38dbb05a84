// Training examples: labels follow the image through resizing, flipping and augmentation; targets
// peak on the labels; visibility and the rig decide which maps are trained; PCK and RMSE.
#include "df3d/pose2d/training_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "df3d/pose2d/evaluate.h"
#include "df3d/pose2d/peaks.h"
#include "df3d/pose2d/train.h"
#include "df3d/util/error.h"
#include "testing.h"

namespace df3d {
namespace {

TrainingExample OneLabel(float x, float y, bool flipped) {
  TrainingExample ex;
  ex.flipped = flipped;
  ex.x.assign(19, NAN);
  ex.y.assign(19, NAN);
  ex.x[4] = x;
  ex.y[4] = y;
  return ex;
}

// Where the brightest pixel of `image` is, to the pixel.
cv::Point Brightest(const cv::Mat& image) {
  cv::Point where;
  cv::minMaxLoc(image, nullptr, nullptr, nullptr, &where);
  return where;
}

TEST(TrainingData, LabelsFollowTheImageThroughFlipsZoomsAndRotations) {
  const ModelInfo info;
  std::mt19937 rng(4);
  for (int trial = 0; trial < 40; ++trial) {
    const float x = 200 + 5.5f * trial * 2, y = 150 + 3.0f * trial;
    cv::Mat image(480, 960, CV_8UC1, cv::Scalar(0));
    cv::circle(image, cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y))), 6,
               cv::Scalar(255), -1);
    cv::GaussianBlur(image, image, cv::Size(0, 0), 3);
    const bool flipped = trial % 2 == 1;
    const PreparedExample p =
        PrepareExample(image, OneLabel(x, y, flipped), info, {}, trial < 4 ? nullptr : &rng);
    ASSERT_EQ(p.input.cols, 512);
    ASSERT_EQ(p.input.rows, 256);
    ASSERT_TRUE(std::isfinite(p.map_x[4]));
    EXPECT_TRUE(std::isnan(p.map_x[3]));
    // The dot's input pixel, in heatmap pixels, is where the label went (gamma keeps the maximum).
    const cv::Point dot = Brightest(p.input);
    EXPECT_NEAR(ImageToMap(dot.x, 512, 128), p.map_x[4], 0.6) << "trial " << trial;
    EXPECT_NEAR(ImageToMap(dot.y, 256, 64), p.map_y[4], 0.6) << "trial " << trial;
    if (trial < 4) {  // no augmentation: exactly the inference resize (and flip)
      const double expected = ImageToMap(x, 960, 128);
      EXPECT_NEAR(p.map_x[4], flipped ? 127 - expected : expected, 1e-4);
    }
  }
}

TEST(TrainingData, TargetsPeakOnTheLabelAndUnlabelledMapsAreNotTrained) {
  PreparedExample p;
  p.map_x.assign(19, NAN);
  p.map_y.assign(19, NAN);
  p.map_x[2] = 40.3f;
  p.map_y[2] = 20.6f;
  std::vector<float> targets(19 * 64 * 128, -1.0f), weights(19, -1.0f);
  GaussianTargets(p, 64, 128, 1.0, targets.data(), weights.data());
  EXPECT_EQ(weights[2], 1.0f);
  EXPECT_EQ(weights[0], 0.0f);
  EXPECT_EQ(*std::max_element(targets.begin(), targets.begin() + 64 * 128), 0.0f);
  const std::vector<Peak> peaks = FindPeaks(targets.data() + 2 * 64 * 128, 64, 128, {});
  ASSERT_EQ(peaks.size(), 1u);
  EXPECT_NEAR(peaks[0].x, 40.3, 0.01);
  EXPECT_NEAR(peaks[0].y, 20.6, 0.01);
  EXPECT_GT(peaks[0].value, 0.7f);
}

TEST(TrainingData, VisibleColumnAndTheRigDecideWhatIsLabelled) {
  testing::TempDir dir;
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  testing::WriteFile(dir / "labels.csv",
                     "frame,camera,joint,x,y,score,visible\n"
                     "0,0,RF_femur_tibia,100,100,1,1\n"
                     "0,0,RF_tibia_tarsus,110,100,1,0\n"
                     "0,3,RF_femur_tibia,120,100,1,1\n"
                     "0,3,LF_femur_tibia,800,100,1,1\n"
                     "0,4,LF_femur_tibia,500,100,1,1\n"
                     "0,4,RF_femur_tibia,520,100,1,1\n");
  const std::vector<Detection2D> labels = ReadLabels(dir / "labels.csv", setup);
  EXPECT_EQ(labels.size(), 4u) << "the invisible row, and camera 4's R joint, are dropped";
  Experiment e;
  e.camera_ids = {0, 1, 2, 3, 4, 5, 6};
  e.num_frames = 1;
  e.width = 960;
  e.height = 480;
  TrainingSet set;
  AddExamples(set, e, labels, setup, 19);
  const int femur_tibia = setup.skeleton.JointIndex("RF_femur_tibia");
  // Camera 0 as it is; camera 3 as it is (R) and flipped (L); camera 4 flipped only.
  ASSERT_EQ(set.examples.size(), 4u);
  int flipped = 0;
  for (const TrainingExample& ex : set.examples) {
    flipped += ex.flipped ? 1 : 0;
    int labelled = 0;
    for (const float x : ex.x) labelled += std::isfinite(x) ? 1 : 0;
    EXPECT_EQ(labelled, 1);
    EXPECT_TRUE(std::isfinite(ex.x[femur_tibia]));
    if (ex.camera == 4) {
      EXPECT_EQ(ex.x[femur_tibia], 500.0f);
    }
    if (ex.camera == 3) {
      EXPECT_EQ(ex.x[femur_tibia], ex.flipped ? 800.0f : 120.0f);
    }
  }
  EXPECT_EQ(flipped, 2);
}

TEST(TrainingData, MissingLabelsAreAClearError) {
  testing::TempDir dir;
  try {
    FindLabels(dir.path());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("truth/points2d.csv"), std::string::npos) << e.what();
  }
  EXPECT_THROW(FindLabels(dir.path(), dir / "nope.csv"), InputError);
}

TEST(Evaluate2D, PckAndRmseSkipInnerJointsAndCountMissedOnes) {
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  const Skeleton& s = setup.skeleton;
  const int tip = s.JointIndex("RF_tarsus_tip"), tibia = s.JointIndex("RF_femur_tibia"),
            coxa = s.JointIndex("RF_body_coxa"), femur = s.JointIndex("RF_coxa_femur");
  const std::vector<Detection2D> labels = {{0, 0, tip, 100, 100, 1},
                                           {0, 0, tibia, 100, 100, 1},
                                           {0, 1, tip, 100, 100, 1},
                                           {0, 0, coxa, 100, 100, 1},
                                           {0, 0, femur, 100, 100, 1}};
  const std::vector<Detection2D> detections = {{0, 0, tip, 103, 104, 1},
                                               {0, 0, tibia, 160, 100, 1},
                                               {0, 0, coxa, 500, 100, 1},
                                               {0, 0, femur, 900, 1, 1}};
  const Evaluation2D eval = Evaluate2D(detections, labels, s);
  EXPECT_EQ(eval.labels, 3);
  EXPECT_EQ(eval.missing, 1);
  EXPECT_NEAR(eval.errors.Pck(50), 1.0 / 3, 1e-12);
  EXPECT_NEAR(eval.errors.Pck(60), 2.0 / 3, 1e-12);
  EXPECT_NEAR(eval.errors.Rmse(), std::sqrt((25.0 + 3600.0) / 2), 1e-9);
  EXPECT_EQ(eval.errors.OfJoint(tip).count(), 2u);
  EXPECT_FALSE(EvaluatedJoint("LH_body_coxa"));
  EXPECT_TRUE(EvaluatedJoint("L_antenna"));
}

TEST(Train, ModelPtIsTheBestPckThenTheLowerLoss) {
  EXPECT_TRUE(IsBetterEpoch(0.5, 1.0, -1.0, 1e300)) << "the first epoch";
  EXPECT_TRUE(IsBetterEpoch(0.999, 2e-5, 0.998, 1e-5)) << "a higher PCK wins whatever the loss";
  EXPECT_FALSE(IsBetterEpoch(0.998, 1e-6, 0.999, 1e-5)) << "a lower PCK loses whatever the loss";
  EXPECT_TRUE(IsBetterEpoch(0.999, 9.4e-6, 0.999, 9.9e-6)) << "a tie goes to the lower loss";
  EXPECT_FALSE(IsBetterEpoch(0.999, 9.6e-6, 0.999, 9.4e-6)) << "not to the later epoch";
}

}  // namespace
}  // namespace df3d
