// Calibration with the fly as the target: on a synthetic fly against the truth, on DeepFly3D's
// real sample against DeepFly3D's own result, and on bad input.
#include "df3d/calibrate/calibrate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "df3d/calibrate/evaluate.h"
#include "df3d/calibrate/report.h"
#include "df3d/calibrate/triangulate.h"
#include "df3d/geometry/ring.h"
#include "df3d/io/calibration.h"
#include "df3d/synth/recording.h"
#include "df3d/util/error.h"
#include "fly_rig.h"
#include "testing.h"

namespace df3d {
namespace {

using testing::FlyRig;

struct Problem {
  synth::Recording recording;
  ObservationSet set;
};

// A fly walking forward; detections with 1 px noise and `outliers` of them 40-150 px off.
Problem MakeProblem(int frames, double outliers, std::uint64_t seed) {
  Problem p;
  p.recording = synth::MakeRecording(FlyRig(), synth::Behaviour::kForward, frames, seed);
  synth::NoisyOptions noise;
  noise.outlier_rate = outliers;
  noise.swap_rate = 0.0;
  const auto detections =
      synth::NoisyDetections(p.recording.truth, FlyRig().rig, FlyRig().skeleton, noise, seed);
  p.set = GroupObservations(detections, p.recording.rough_cameras, "points2d.csv", "rough.toml");
  return p;
}

// Accuracy of `cameras` on the problem's detections against its truth.
CalibrationAccuracy Accuracy(const Problem& p, const CameraGroup& cameras, double outlier_px) {
  return EvaluateCalibration(p.set, cameras, p.recording.true_cameras, FlyRig().skeleton,
                             p.recording.keypoints, outlier_px);
}

template <typename F>
void ExpectInputError(F&& f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "expected an InputError containing: " << part;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(Calibrate, FromTheRoughRigMatchesTheTrueCameras) {
  const Problem p = MakeProblem(100, 0.10, 7);
  const CalibrateOptions options =
      CalibrateOptionsFromConfig(Config(), FlyRig().skeleton, p.recording.rough_cameras);
  const CalibrationResult result = Calibrate(p.set, p.recording.rough_cameras, FlyRig().skeleton, options);
  const CalibrationAccuracy ours = Accuracy(p, result.cameras, options.outlier_px);
  const CalibrationAccuracy ideal = Accuracy(p, p.recording.true_cameras, options.outlier_px);
  const CalibrationAccuracy start = Accuracy(p, p.recording.rough_cameras, options.outlier_px);
  // The issue's targets: inlier RMSE within 5 % of the true cameras', per side and whole-fly
  // median 3D error within 1.5x.
  EXPECT_LT(ours.inlier_rmse_px, 1.05 * ideal.inlier_rmse_px);
  EXPECT_LT(ours.right_median, 1.5 * ideal.right_median);
  EXPECT_LT(ours.left_median, 1.5 * ideal.left_median);
  EXPECT_LT(ours.whole_median, 1.5 * ideal.whole_median);
  EXPECT_LT(ours.max_rotation_error_deg, 2.0);
  // ... from a start that is far off.
  EXPECT_GT(start.whole_median, 3.0 * ideal.whole_median);
  EXPECT_LT(result.after.overall_mean_px, result.before.overall_mean_px);
  EXPECT_EQ(result.rounds.size(), 3u);
}

TEST(Calibrate, WithoutThePriorsTheTwoHalvesDrift) {
  // Only camera 3 ties the left and right halves: without what is known of a tethered fly the
  // fit is as good per side but the halves are misplaced (why the priors are on by default).
  const Problem p = MakeProblem(100, 0.10, 7);
  Config config;
  config.Set("calibrate.static_joints=");
  config.Set("calibrate.symmetry_sigma=0");
  const CalibrateOptions options =
      CalibrateOptionsFromConfig(config, FlyRig().skeleton, p.recording.rough_cameras);
  const CalibrationResult result = Calibrate(p.set, p.recording.rough_cameras, FlyRig().skeleton, options);
  const CalibrationAccuracy ours = Accuracy(p, result.cameras, options.outlier_px);
  const CalibrationAccuracy ideal = Accuracy(p, p.recording.true_cameras, options.outlier_px);
  EXPECT_LT(ours.right_median, 1.5 * ideal.right_median);
  EXPECT_GT(ours.whole_median, 3.0 * ideal.whole_median);
}

TEST(Calibrate, FromTheNominalRingToo) {
  const Problem p = MakeProblem(60, 0.05, 11);
  const CameraGroup nominal = NominalCameras(FlyRig().rig);
  const ObservationSet& set = p.set;  // camera indices are the same: both in the rig's order
  const CalibrateOptions options = CalibrateOptionsFromConfig(Config(), FlyRig().skeleton, nominal);
  const CalibrationResult result = Calibrate(set, nominal, FlyRig().skeleton, options);
  const CalibrationAccuracy ours = Accuracy(p, result.cameras, options.outlier_px);
  const CalibrationAccuracy ideal = Accuracy(p, p.recording.true_cameras, options.outlier_px);
  EXPECT_LT(ours.inlier_rmse_px, 1.05 * ideal.inlier_rmse_px);
  EXPECT_LT(ours.whole_median, 1.5 * ideal.whole_median);
}

TEST(Calibrate, FreeFocalLengthsFitTheDetectionsButNotTheShape) {
  // Focal lengths 1 % off and refined: the detections are fitted as well as by the true cameras,
  // but on this telephoto rig focal length and distance trade off, and the 3D shape is off (why
  // they are held by default, and why a warning says so).
  const Problem p = MakeProblem(60, 0.05, 13);
  CameraGroup start = p.recording.true_cameras;
  for (auto& camera : start.cameras) camera.intrinsics.head<2>() *= 1.01;
  Config config;
  config.Set("calibrate.refine_intrinsics=true");
  const CalibrateOptions options = CalibrateOptionsFromConfig(config, FlyRig().skeleton, start);
  const CalibrationResult result = Calibrate(p.set, start, FlyRig().skeleton, options);
  const CalibrationAccuracy ours = Accuracy(p, result.cameras, options.outlier_px);
  const CalibrationAccuracy ideal = Accuracy(p, p.recording.true_cameras, options.outlier_px);
  EXPECT_LT(ours.inlier_rmse_px, 1.05 * ideal.inlier_rmse_px);
  EXPECT_NE(result.cameras.cameras[1].intrinsics[0], start.cameras[1].intrinsics[0]);
  EXPECT_EQ(result.cameras.cameras[1].intrinsics[2], start.cameras[1].intrinsics[2]);  // principal point held
  bool warned = false;
  for (const auto& w : result.warnings) warned |= w.find("focal length and distance") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Calibrate, EpipolarTestRejectsARowOutlier) {
  Problem p = MakeProblem(5, 0.0, 3);
  // Move one detection of a joint seen by three or more cameras 120 rows down.
  int moved = -1;
  for (const Track& track : p.set.tracks) {
    if (track.count >= 3) {
      moved = track.begin + 1;
      p.set.observations[moved].pixel.y() += 120.0;
      break;
    }
  }
  ASSERT_GE(moved, 0);
  const int rejected = RejectEpipolarOutliers(p.recording.true_cameras, {.threshold_px = 40.0}, &p.set);
  EXPECT_EQ(rejected, 1);
  EXPECT_EQ(p.set.inlier[moved], 0);
}

TEST(Calibrate, RealSampleBeatsDeepFly3D) {
  DF3D_REQUIRE_SAMPLE(sample);
  const CameraGroup initial = ReadCalibration(sample / "calibration_initial.toml");
  const auto detections = ReadPoints2D(sample / "points2d.csv", FlyRig().skeleton);
  const ObservationSet set =
      GroupObservations(detections, initial, "points2d.csv", "calibration_initial.toml");
  const CalibrationResult result = Calibrate(
      set, initial, FlyRig().skeleton, CalibrateOptionsFromConfig(Config(), FlyRig().skeleton, initial));
  // DeepFly3D's own calibration gives 2.94 px on these detections (linear triangulation of every
  // detection); the issue asks for no camera worse than 3.3 px.
  EXPECT_LE(result.after.overall_mean_px, 2.94);
  for (const auto& camera : result.per_camera) {
    if (camera.detections > 0) {
      EXPECT_LE(camera.mean_after_px, 3.3) << "camera " << camera.id;
    }
  }
  EXPECT_EQ(result.after.total, 1590);
  // Camera 3 has no detections: left as it was, with a warning.
  EXPECT_FALSE(result.per_camera[3].adjusted);
  EXPECT_EQ(result.cameras.cameras[3].rotation, initial.cameras[3].rotation);
  ASSERT_EQ(result.warnings.size(), 1u);
  EXPECT_NE(result.warnings[0].find("camera 3"), std::string::npos);

  const nlohmann::json report = nlohmann::json::parse(FormatCalibrationReport(result, {"p", "i", "o", {}}));
  EXPECT_EQ(report["cameras"].size(), 7u);
  EXPECT_TRUE(report["cameras"][3]["mean_after_px"].is_null());
  EXPECT_NEAR(report["reprojection"]["after"]["mean_px"].get<double>(), result.after.overall_mean_px, 1e-12);
  EXPECT_EQ(report["rounds"].size(), 3u);
}

TEST(Calibrate, RealSampleFromTheNominalRingGivesAFlyTheCamerasCanSee) {
  // On this telephoto ring a scene and its depth-reversed mirror image project almost alike.
  // DeepFly3D's calibration is the mirror one: in it, the legs a camera detects lie about 3 units
  // behind the legs of the other side. The rig's nominal ring is the physical one, and bundle
  // adjustment from it keeps the detected legs in front.
  DF3D_REQUIRE_SAMPLE(sample);
  const CameraGroup nominal = NominalCameras(FlyRig().rig);
  const auto detections = ReadPoints2D(sample / "points2d.csv", FlyRig().skeleton);
  const ObservationSet set = GroupObservations(detections, nominal, "points2d.csv", "rig");
  const CalibrationResult result = Calibrate(
      set, nominal, FlyRig().skeleton, CalibrateOptionsFromConfig(Config(), FlyRig().skeleton, nominal));
  EXPECT_LE(result.after.overall_mean_px, 2.94);  // DeepFly3D's own calibration: 2.94 px
  const Points3D points = TriangulateDetections(set, result.cameras, FlyRig().skeleton, {}).points;
  const Skeleton& skeleton = FlyRig().skeleton;
  // Each side camera (its `sees` has one side's hind leg) detects that side's legs: their tarsus
  // tips must be nearer to it than the other side's.
  const Rig& rig = FlyRig().rig;
  int side_cameras = 0;
  for (const RigCamera& rig_camera : rig.cameras) {
    const auto sees = [&](const char* limb) {
      return std::find(rig_camera.sees.begin(), rig_camera.sees.end(), limb) != rig_camera.sees.end();
    };
    if (sees("RH") == sees("LH")) continue;  // the front camera: both sides or neither
    ++side_cameras;
    const int id = rig_camera.id;
    const Camera& camera = result.cameras.cameras[rig.CameraIndex(id)];
    const bool sees_right = sees("RH");
    double nearer = 0.0;
    int count = 0;
    for (const char* leg : {"F", "M", "H"}) {
      const int seen = skeleton.JointIndex(std::string(sees_right ? "R" : "L") + leg + "_tarsus_tip");
      const int other = skeleton.JointIndex(std::string(sees_right ? "L" : "R") + leg + "_tarsus_tip");
      for (int row = 0; row < points.num_frames(); ++row) {
        const double a = camera.WorldToCamera(points.Position(row, seen)).z();
        const double b = camera.WorldToCamera(points.Position(row, other)).z();
        if (std::isfinite(a) && std::isfinite(b)) {
          nearer += b - a;
          ++count;
        }
      }
    }
    ASSERT_GT(count, 20) << "camera " << id;
    EXPECT_GT(nearer / count, 1.5) << "camera " << id << ": its legs are not in front";
  }
  EXPECT_EQ(side_cameras, 6);
}

TEST(Calibrate, BadInputIsNamed) {
  const CameraGroup nominal = NominalCameras(FlyRig().rig);
  CameraGroup six = nominal;
  six.cameras.pop_back();
  const std::vector<Detection2D> detections = {{0, 6, 0, 100.0, 100.0, 1.0}, {0, 5, 0, 100.0, 100.0, 1.0}};
  ExpectInputError([&] { GroupObservations(detections, six, "d.csv", "c.toml"); },
                   "d.csv: camera 6 has detections (frame 0) but c.toml has no camera 6");
  const std::vector<Detection2D> twice = {{0, 1, 0, 100.0, 100.0, 1.0}, {0, 1, 0, 101.0, 100.0, 1.0}};
  ExpectInputError([&] { GroupObservations(twice, nominal, "d.csv", "c.toml"); },
                   "frame 0, camera 1, joint 0 is detected twice");
  const std::vector<Detection2D> nan = {{2, 1, 4, std::nan(""), 100.0, 1.0}};
  ExpectInputError([&] { GroupObservations(nan, nominal, "d.csv", "c.toml"); }, "frame 2, camera 1, joint 4");

  // A joint seen by one camera only is named.
  {
    const Problem p = MakeProblem(10, 0.0, 3);
    std::vector<Detection2D> some;
    for (const auto& d : synth::NoisyDetections(p.recording.truth, FlyRig().rig, FlyRig().skeleton, {}, 3)) {
      if (d.joint != 4 || d.camera == 1) some.push_back(d);  // RF_tarsus_tip in camera 1 only
    }
    const ObservationSet set = GroupObservations(some, p.recording.true_cameras, "d.csv", "c.toml");
    const CalibrationResult result =
        Calibrate(set, p.recording.true_cameras, FlyRig().skeleton,
                  CalibrateOptionsFromConfig(Config(), FlyRig().skeleton, nominal));
    bool named = false;
    for (const auto& w : result.warnings)
      named |= w.find("joint RF_tarsus_tip is never seen by two cameras") == 0;
    EXPECT_TRUE(named);
  }
  // Every joint seen by one camera only: nothing to triangulate.
  const std::vector<Detection2D> single = {{0, 1, 0, 400.0, 200.0, 1.0}, {0, 2, 1, 400.0, 200.0, 1.0}};
  const ObservationSet set = GroupObservations(single, nominal, "d.csv", "c.toml");
  const CalibrateOptions options = CalibrateOptionsFromConfig(Config(), FlyRig().skeleton, nominal);
  ExpectInputError([&] { Calibrate(set, nominal, FlyRig().skeleton, options); },
                   "no joint can be triangulated");

  // All cameras in one place: degenerate.
  const Problem p = MakeProblem(5, 0.0, 3);
  CameraGroup collapsed = p.recording.true_cameras;
  for (auto& camera : collapsed.cameras) {
    camera.translation = collapsed.cameras[0].translation;
    camera.rotation = collapsed.cameras[0].rotation;
  }
  ExpectInputError([&] { Calibrate(p.set, collapsed, FlyRig().skeleton, options); },
                   "cameras 0 and 1 of the initial calibration are in the same place");

  Config bad;
  bad.Set("calibrate.static_joints=*_knee");
  ExpectInputError([&] { CalibrateOptionsFromConfig(bad, FlyRig().skeleton, nominal); },
                   "'*_knee' matches no joint");
  Config reference;
  reference.Set("calibrate.reference_camera=9");
  ExpectInputError([&] { CalibrateOptionsFromConfig(reference, FlyRig().skeleton, nominal); },
                   "calibrate.reference_camera = 9: no such camera");
}

TEST(Triangulate, PointsOfARecording) {
  const Problem p = MakeProblem(20, 0.0, 5);
  TriangulateOptions options;
  options.triangulation.subset_threshold_px = 30.0;
  options.frames = 20;
  const TriangulateResult result =
      TriangulateDetections(p.set, p.recording.true_cameras, FlyRig().skeleton, options);
  EXPECT_EQ(result.points.num_frames(), 20);
  EXPECT_GT(result.triangulated, 0.9 * result.tracks);
  EXPECT_LT(result.stats.overall_mean_px, 2.0);
  std::vector<double> errors;
  for (int f = 0; f < 20; ++f) {
    for (int j = 0; j < FlyRig().skeleton.num_joints(); ++j) {
      if (result.points.ncams(f, j) == 0) {
        EXPECT_TRUE(std::isnan(result.points.x(f, j)));
        continue;
      }
      errors.push_back((result.points.Position(f, j) - p.recording.keypoints[f][j]).norm());
      EXPECT_GE(result.points.ncams(f, j), 2);
    }
  }
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.05);
  ExpectInputError(
      [&] {
        TriangulateOptions short_options = options;
        short_options.frames = 10;
        TriangulateDetections(p.set, p.recording.true_cameras, FlyRig().skeleton, short_options);
      },
      "detections of frame 19, but the experiment has frames 0..9");
}

}  // namespace
}  // namespace df3d
