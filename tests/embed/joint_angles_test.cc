#include "df3d/embed/joint_angles.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "df3d/embed/one_euro.h"
#include "df3d/io/config_files.h"
#include "df3d/synth/behaviour.h"
#include "df3d/synth/fly.h"
#include "df3d/util/error.h"

namespace df3d {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kFps = 100.0;

Skeleton FlySkeleton() { return ParseSkeleton(ResolveConfig("skeleton_fly.toml")); }

// The synthetic fly's keypoints at every pose, moved into a world by `world`.
Points3D SyntheticPoints(const std::vector<synth::FlyPose>& poses, const Skeleton& skeleton,
                         const Eigen::Affine3d& world = Eigen::Affine3d::Identity()) {
  const synth::FlyModel fly(1);
  Points3D points = Points3D::Unknown(static_cast<int>(poses.size()), skeleton.num_joints());
  for (int f = 0; f < static_cast<int>(poses.size()); ++f) {
    for (const auto& [name, p] : fly.Keypoints(poses[f]))
      points.SetPosition(f, skeleton.JointIndex(name), world * p);
  }
  return points;
}

// Walking, then a transition into antennal grooming: one recording whose tarsus tips are on the
// ball in most frames.
std::vector<synth::FlyPose> WalkThenGroom() {
  const std::vector<synth::Bout> bouts = {{0, 150, synth::Behaviour::kForward, 10.0, false},
                                          {150, 90, synth::Behaviour::kGroom, 6.0, false}};
  return synth::GeneratePoses(bouts, kFps, 1);
}

std::vector<synth::FlyPose> Walking(int frames) {
  return synth::GeneratePoses(synth::PlanBehaviour(synth::Behaviour::kForward, frames, kFps, 1), kFps, 1);
}

int Column(const Angles& angles, const std::string& name) {
  for (int c = 0; c < static_cast<int>(angles.names.size()); ++c) {
    if (angles.names[c] == name) return c;
  }
  ADD_FAILURE() << "no angle " << name;
  return 0;
}

// The thorax frame of joint_angles.h in the generator's body frame: x from the hind to the front
// coxae, which fly.cc places 0.06 (times the scale) higher, so the frame is pitched nose up.
Eigen::Matrix3d ThoraxFrame(const synth::FlyModel& fly) {
  const auto& attachments = fly.dimensions().attachments;
  const Eigen::Vector3d forward = attachments[0] - attachments[2];
  const Eigen::Vector3d x = Eigen::Vector3d(forward.x(), 0.0, forward.z()).normalized();
  Eigen::Matrix3d rows;
  rows << x.transpose(), Eigen::RowVector3d::UnitY(), x.cross(Eigen::Vector3d::UnitY()).transpose();
  return rows;
}

// The largest difference between the leg angles and the generator's. The generator's coxa
// points along yaw = base_yaw + yaw (from lateral towards the head) at elevation = coxa in its
// own frame; that direction is re-expressed in the thorax frame. The leg being planar, each
// interior angle is 180 - |flexion|.
double MaxLegError(const Angles& angles, const std::vector<synth::FlyPose>& poses) {
  constexpr double kDegree = std::numbers::pi / 180.0;
  const synth::FlyModel fly(1);
  const Eigen::Matrix3d thorax = ThoraxFrame(fly);
  const char* legs[] = {"RF", "RM", "RH", "LF", "LM", "LH"};
  double worst = 0.0;
  for (int f = 0; f < static_cast<int>(poses.size()); ++f) {
    for (int leg = 0; leg < 6; ++leg) {
      const synth::LegAngles& a = poses[f].legs[leg];
      const double side = leg < 3 ? 1.0 : -1.0;
      const double yaw = (fly.dimensions().base_yaw[leg % 3] + a.yaw) * kDegree, pitch = a.coxa * kDegree;
      const Eigen::Vector3d coxa =
          thorax * Eigen::Vector3d(std::cos(pitch) * std::sin(yaw), std::cos(pitch) * side * std::cos(yaw),
                                   std::sin(pitch));
      const std::string l = legs[leg];
      const std::pair<const char*, double> truth[] = {
          {"_ThC_yaw", std::atan2(coxa.x(), side * coxa.y()) / kDegree},
          {"_ThC_pitch", std::asin(coxa.z()) / kDegree},
          {"_CTr_flexion", 180.0 - std::abs(a.femur)},
          {"_FTi_flexion", 180.0 - std::abs(a.tibia)},
          {"_TiTa_flexion", 180.0 - std::abs(a.tarsus)}};
      for (const auto& [suffix, expected] : truth) {
        worst = std::max(worst, std::abs(angles.values(f, Column(angles, l + suffix)) - expected));
      }
    }
  }
  return worst;
}

TEST(JointAnglesTest, ThoraxFrameIsPitchedByTheFrontCoxae) {
  const Eigen::Matrix3d thorax = ThoraxFrame(synth::FlyModel(1));
  // FlyDimensions: the front coxae sit 0.31 above and 0.71 ahead of the hind ones.
  EXPECT_NEAR(std::asin(thorax(0, 2)) * 180.0 / std::numbers::pi,
              std::atan2(0.31, 0.71) * 180.0 / std::numbers::pi, 0.01);
}

JointAngleOptions Unfiltered() {
  JointAngleOptions options;
  options.filter = false;
  return options;
}

TEST(JointAnglesTest, NamesAndLayout) {
  const std::vector<std::string> names = JointAngleNames();
  ASSERT_EQ(names.size(), 34u);
  EXPECT_EQ(names[0], "RF_ThC_yaw");
  EXPECT_EQ(names[4], "RF_TiTa_flexion");
  EXPECT_EQ(names[29], "LH_TiTa_flexion");
  EXPECT_EQ(names[33], "abdomen_yaw");
  const Skeleton skeleton = FlySkeleton();
  const auto poses = WalkThenGroom();
  Points3D points = SyntheticPoints(poses, skeleton);
  for (int& f : points.fnum) f += 1000;
  const Angles angles = ComputeJointAngles(points, skeleton, kFps, Unfiltered());
  EXPECT_EQ(angles.names, names);
  EXPECT_EQ(angles.fnum, points.fnum);
  EXPECT_EQ(angles.values.rows(), points.num_frames());
  EXPECT_EQ(angles.values.cols(), 34);
}

TEST(JointAnglesTest, RecoversTheGeneratorsLegAnglesInAnyWorld) {
  const Skeleton skeleton = FlySkeleton();
  const auto poses = WalkThenGroom();
  const Angles body = ComputeJointAngles(SyntheticPoints(poses, skeleton), skeleton, kFps, Unfiltered());
  EXPECT_LT(MaxLegError(body, poses), 1e-6);

  // The calibration's world is arbitrary: turned, moved, even mirrored.
  Eigen::Affine3d world = Eigen::Translation3d(12.0, -7.0, 30.0) *
                          Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized());
  const Angles turned =
      ComputeJointAngles(SyntheticPoints(poses, skeleton, world), skeleton, kFps, Unfiltered());
  EXPECT_LT(MaxLegError(turned, poses), 1e-6);
  EXPECT_LT((turned.values - body.values).abs().maxCoeff(), 1e-6);
  world = world * Eigen::Scaling(1.0, 1.0, -1.0);
  const Angles mirrored =
      ComputeJointAngles(SyntheticPoints(poses, skeleton, world), skeleton, kFps, Unfiltered());
  EXPECT_LT((mirrored.values - body.values).abs().maxCoeff(), 1e-6);

  // The abdomen never turns sideways. The head turns and pitches but never rolls: its
  // antenna-antenna line stays level in the generator's frame, at head_yaw (fly.cc turns it
  // by -head_yaw about z), and rises against the pitched thorax frame only when turned.
  EXPECT_LT(body.values.col(Column(body, "abdomen_yaw")).abs().maxCoeff(), 1e-6);
  const Eigen::Matrix3d thorax = ThoraxFrame(synth::FlyModel(1));
  for (int f = 0; f < static_cast<int>(poses.size()); ++f) {
    const double yaw = poses[f].head_yaw * std::numbers::pi / 180.0;
    const Eigen::Vector3d antennae = thorax * Eigen::Vector3d(std::sin(yaw), std::cos(yaw), 0.0);
    EXPECT_NEAR(body.values(f, Column(body, "head_roll")),
                -std::asin(antennae.z()) * 180.0 / std::numbers::pi, 1e-6);
  }
}

TEST(JointAnglesTest, HeadAndAbdomenPitchFollowThePose) {
  const Skeleton skeleton = FlySkeleton();
  std::vector<synth::FlyPose> poses(3, synth::StandingPose());
  poses[1].abdomen_pitch += 10.0;  // fly.cc turns the abdomen about +y: its tip goes up
  poses[2].head_pitch = 10.0;      // nose down
  const Angles angles = ComputeJointAngles(SyntheticPoints(poses, skeleton), skeleton, kFps, Unfiltered());
  const int abdomen = Column(angles, "abdomen_pitch"), head = Column(angles, "head_pitch");
  // The stripes turn rigidly with the abdomen, so their axis rises by the same 10 degrees.
  EXPECT_NEAR(angles.values(1, abdomen) - angles.values(0, abdomen), 10.0, 0.3);
  EXPECT_LT(angles.values(2, head), angles.values(0, head) - 2.0);
  EXPECT_NEAR(angles.values(2, abdomen), angles.values(0, abdomen), 1e-9);
}

TEST(JointAnglesTest, UnknownPointsMaskOnlyTheirAngles) {
  const Skeleton skeleton = FlySkeleton();
  const auto poses = Walking(60);
  Points3D points = SyntheticPoints(poses, skeleton);
  const int femur_tibia = skeleton.JointIndex("RM_femur_tibia");
  for (int f = 20; f < 40; ++f) points.SetPosition(f, femur_tibia, Eigen::Vector3d::Constant(kNaN));
  JointAngleOptions options;
  options.max_gap = 5;
  const Angles angles = ComputeJointAngles(points, skeleton, kFps, options);
  for (const char* masked : {"RM_CTr_flexion", "RM_FTi_flexion", "RM_TiTa_flexion"}) {
    EXPECT_TRUE(angles.values.col(Column(angles, masked)).segment(20, 20).isNaN().all()) << masked;
    EXPECT_FALSE(angles.values.col(Column(angles, masked)).segment(0, 20).isNaN().any()) << masked;
  }
  EXPECT_FALSE(angles.values.col(Column(angles, "RM_ThC_pitch")).isNaN().any());
  EXPECT_FALSE(angles.values.col(Column(angles, "RF_FTi_flexion")).isNaN().any());
}

// With noise of 0.01 (mm) on every coordinate of a 10 steps/s walk at 100 fps, the 1-euro filter
// with its defaults brings the angles closer to the noise-free ones. Measured over all 34
// angles and 400 frames: RMS 2.13 degrees unfiltered, 1.87 filtered (see one_euro.h).
TEST(JointAnglesTest, FilterReducesTheNoiseOfWalkingAngles) {
  const Skeleton skeleton = FlySkeleton();
  const std::vector<synth::Bout> bouts = {{0, 400, synth::Behaviour::kForward, 10.0, false}};
  const auto poses = synth::GeneratePoses(bouts, kFps, 1);
  const Points3D exact = SyntheticPoints(poses, skeleton);
  Points3D noisy = exact;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (auto* a : {&noisy.x, &noisy.y, &noisy.z}) *a = a->unaryExpr([&](double v) { return v + noise(rng); });
  const Eigen::ArrayXXd truth = ComputeJointAngles(exact, skeleton, kFps, Unfiltered()).values;
  const auto rms = [&](const Eigen::ArrayXXd& values) { return std::sqrt((values - truth).square().mean()); };
  const double unfiltered = rms(ComputeJointAngles(noisy, skeleton, kFps, Unfiltered()).values);
  const double filtered = rms(ComputeJointAngles(noisy, skeleton, kFps).values);
  EXPECT_LT(filtered, 0.92 * unfiltered) << "unfiltered " << unfiltered << ", filtered " << filtered;
}

TEST(JointAnglesTest, RefusesBadInput) {
  const Skeleton skeleton = FlySkeleton();
  const auto poses = Walking(20);
  const Points3D points = SyntheticPoints(poses, skeleton);

  std::vector<std::string> joints = skeleton.joint_names();
  std::erase(joints, "RF_tarsus_tip");
  const Skeleton tipless("tipless", joints, {}, {}, {"R", "L"});
  Points3D fewer = Points3D::Unknown(points.num_frames(), tipless.num_joints());
  for (int j = 0; j < tipless.num_joints(); ++j) {
    const int from = skeleton.JointIndex(tipless.joint_name(j));
    for (int f = 0; f < points.num_frames(); ++f) fewer.SetPosition(f, j, points.Position(f, from));
  }
  EXPECT_THAT([&] { ComputeJointAngles(fewer, tipless, kFps); },
              ThrowsMessage<InputError>(HasSubstr("RF_tarsus_tip")));

  Points3D no_coxa = points;
  for (int f = 0; f < points.num_frames(); ++f) {  // never both, and too long a gap to fill
    const int joint = skeleton.JointIndex(f < 10 ? "LM_body_coxa" : "RH_body_coxa");
    no_coxa.SetPosition(f, joint, Eigen::Vector3d::Constant(kNaN));
  }
  EXPECT_THAT([&] { ComputeJointAngles(no_coxa, skeleton, kFps, Unfiltered()); },
              ThrowsMessage<InputError>(HasSubstr("body_coxa")));

  for (const double fps : {0.0, -100.0, kNaN}) {
    EXPECT_THAT([&] { ComputeJointAngles(points, skeleton, fps); },
                ThrowsMessage<InputError>(HasSubstr("fps")));
  }
  EXPECT_THAT([&] { ComputeJointAngles(points, tipless, kFps); },
              ThrowsMessage<InputError>(AllOf(HasSubstr("38"), HasSubstr("37"))));
}

// The filter itself.

// A 1 Hz sine of amplitude 1 with noise of 0.1: RMS error 0.102 before, 0.076 after. (A
// first-order filter cannot do much better without lagging; the defaults are for millimetres.)
TEST(OneEuroTest, SmoothsANoisySine) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.1);
  const int n = 500;
  Eigen::ArrayXd clean(n), noisy(n);
  for (int i = 0; i < n; ++i) {
    clean[i] = std::sin(2.0 * std::numbers::pi * i / kFps);
    noisy[i] = clean[i] + noise(rng);
  }
  Eigen::ArrayXd filtered = noisy;
  OneEuroFilter(filtered, kFps, {.min_cutoff = 5.0, .beta = 1.0, .d_cutoff = 10.0});
  const auto rms = [&](const Eigen::ArrayXd& x) { return std::sqrt((x - clean).square().mean()); };
  EXPECT_LT(rms(filtered), 0.8 * rms(noisy));
}

TEST(OneEuroTest, FollowsAStepQuicklyWithBeta) {
  Eigen::ArrayXd step = Eigen::ArrayXd::Zero(60);
  step.tail(30).setOnes();
  const auto settle = [&](double beta) {  // samples after the step until within 5%
    Eigen::ArrayXd x = step;
    OneEuroFilter(x, kFps, {.min_cutoff = 1.0, .beta = beta, .d_cutoff = 10.0});
    int i = 30;
    while (i < 60 && x[i] < 0.95) ++i;
    return i - 30;
  };
  EXPECT_LE(settle(1.0), 3);
  EXPECT_EQ(settle(0.0), 30);  // a plain 1 Hz low-pass needs about 50 samples: not within the 30
}

TEST(OneEuroTest, MatchesCasiezOnTheFirstSamples) {
  // Hand-computed: rate 10 Hz, min_cutoff 1 Hz, beta 0.5, d_cutoff 1 Hz.
  Eigen::ArrayXd x(3);
  x << 1.0, 2.0, 2.0;
  OneEuroFilter(x, 10.0, {.min_cutoff = 1.0, .beta = 0.5, .d_cutoff = 1.0});
  const auto alpha = [](double cutoff) { return 1.0 / (1.0 + 10.0 / (2.0 * std::numbers::pi * cutoff)); };
  const double a_d = alpha(1.0);
  const double d1 = a_d * (2.0 - 1.0) * 10.0;  // derivative of the filtered signal, low-passed
  const double x1 = 1.0 + alpha(1.0 + 0.5 * d1) * (2.0 - 1.0);
  const double d2 = d1 + a_d * ((2.0 - x1) * 10.0 - d1);
  const double x2 = x1 + alpha(1.0 + 0.5 * d2) * (2.0 - x1);
  EXPECT_DOUBLE_EQ(x[0], 1.0);
  EXPECT_DOUBLE_EQ(x[1], x1);
  EXPECT_DOUBLE_EQ(x[2], x2);
}

TEST(OneEuroTest, NaNRestartsTheFilter) {
  const int n = 40;
  Eigen::ArrayXd x(n);
  for (int i = 0; i < n; ++i) x[i] = std::cos(0.3 * i) + 0.1 * i;
  x.segment(15, 3).setConstant(kNaN);
  const OneEuroOptions options;
  Eigen::ArrayXd filtered = x;
  OneEuroFilter(filtered, kFps, options);
  EXPECT_TRUE(filtered.segment(15, 3).isNaN().all());
  Eigen::ArrayXd before = x.head(15), after = x.tail(n - 18);
  OneEuroFilter(before, kFps, options);
  OneEuroFilter(after, kFps, options);
  EXPECT_TRUE((filtered.head(15) == before).all());
  EXPECT_TRUE((filtered.tail(n - 18) == after).all());
  EXPECT_EQ(filtered[18], x[18]);  // a restart passes its first sample through
}

TEST(OneEuroTest, RefusesBadRatesAndOptions) {
  Eigen::ArrayXd x = Eigen::ArrayXd::Ones(5);
  EXPECT_THAT([&] { OneEuroFilter(x, 0.0, {}); }, ThrowsMessage<InputError>(HasSubstr("rate")));
  EXPECT_THAT([&] { OneEuroFilter(x, kFps, {.min_cutoff = 0.0}); },
              ThrowsMessage<InputError>(HasSubstr("min_cutoff")));
  EXPECT_THAT([&] { OneEuroFilter(x, kFps, {.beta = -1.0}); }, ThrowsMessage<InputError>(HasSubstr("beta")));
  EXPECT_THAT([&] { OneEuroFilter(x, kFps, {.d_cutoff = -1.0}); },
              ThrowsMessage<InputError>(HasSubstr("d_cutoff")));
  EXPECT_NO_THROW(OneEuroFilter(x, kFps, {.beta = 0.0}));
}

TEST(FillGapsTest, InterpolatesShortInteriorGapsOnly) {
  const int n = 40;
  Eigen::ArrayXd line(n);
  for (int i = 0; i < n; ++i) line[i] = 2.0 + 0.5 * i;
  Eigen::ArrayXd x = line;
  x.segment(0, 2).setConstant(kNaN);    // leading edge
  x.segment(5, 3).setConstant(kNaN);    // 3 samples: filled
  x.segment(12, 11).setConstant(kNaN);  // 11 samples: longer than max_gap 10
  x.segment(25, 10).setConstant(kNaN);  // exactly max_gap: filled
  x.tail(2).setConstant(kNaN);          // trailing edge
  FillGaps(x, 10);
  EXPECT_TRUE(x.head(2).isNaN().all());
  EXPECT_TRUE(x.tail(2).isNaN().all());
  EXPECT_TRUE(x.segment(12, 11).isNaN().all());
  for (const int i : {5, 6, 7, 25, 30, 34}) EXPECT_NEAR(x[i], line[i], 1e-12) << i;
  EXPECT_TRUE((x.segment(2, 10) - line.segment(2, 10)).abs().maxCoeff() < 1e-12);
  EXPECT_THAT([&] { FillGaps(x, -1); }, ThrowsMessage<InputError>(HasSubstr("max_gap")));
}

}  // namespace
}  // namespace df3d
