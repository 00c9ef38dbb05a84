// `df3d calibrate` and `df3d triangulate` as a user runs them: on a synthetic experiment, on the
// real sample, and on bad input (exit code 2, a message naming the file and camera, nothing lost).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "df3d/io/calibration.h"
#include "df3d/io/config_files.h"
#include "df3d/io/manifest.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/hash.h"
#include "run_df3d.h"
#include "testing.h"

namespace df3d {
namespace {
namespace fs = std::filesystem;

using Result = testing::Df3dResult;
using testing::Contains;
using testing::RunDf3d;

// A synthetic experiment without images: truth, rough calibration, noisy detections.
fs::path MakeExperiment(const testing::TempDir& dir) {
  const fs::path exp = dir / "exp";
  const Result synth = RunDf3d({"-q", "synth", "--out", exp.string(), "--frames", "30", "--no-images",
                                "--detections", "noisy", "--seed", "4"});
  EXPECT_EQ(synth.code, 0) << synth.err;
  return exp;
}

TEST(CalibrateCli, CalibratesAndTriangulatesAnExperiment) {
  testing::TempDir dir;
  const fs::path exp = MakeExperiment(dir);
  const Result calibrate =
      RunDf3d({"-q", "calibrate", exp.string(), "--initial", (exp / "calibration_rough.toml").string()});
  ASSERT_EQ(calibrate.code, 0) << calibrate.err;
  EXPECT_TRUE(Contains(calibrate.out, "epipolar outliers")) << calibrate.out;
  const CameraGroup cameras = ReadCalibration(exp / "df3d" / "calibration" / "calibration.toml");
  EXPECT_EQ(cameras.cameras.size(), 7u);
  const nlohmann::json report =
      nlohmann::json::parse(ReadTextFile(exp / "df3d" / "calibration" / "report.json"));
  EXPECT_LT(report["reprojection"]["after"]["mean_px"].get<double>(),
            report["reprojection"]["before"]["mean_px"].get<double>());
  EXPECT_TRUE(fs::exists(exp / "df3d" / "config.toml"));
  const Manifest manifest = Manifest::Load(exp / "df3d" / "manifest.json");
  ASSERT_NE(manifest.Find("calibrate"), nullptr);
  EXPECT_EQ(CheckStage(manifest, "calibrate", exp).state, StageState::kDone);
  EXPECT_NE(manifest.Find("pose2d"), nullptr);  // what synth recorded is kept

  const Result triangulate = RunDf3d({"-q", "triangulate", exp.string()});
  ASSERT_EQ(triangulate.code, 0) << triangulate.err;
  EXPECT_TRUE(Contains(triangulate.out, "(30 frames)")) << triangulate.out;
  EXPECT_TRUE(fs::exists(exp / "df3d" / "pose3d" / "points3d.csv"));
  EXPECT_NE(Manifest::Load(exp / "df3d" / "manifest.json").Find("triangulate"), nullptr);

  // New detections make the calibration stale.
  testing::WriteFile(exp / "df3d" / "pose2d" / "points2d.csv",
                     ReadTextFile(exp / "df3d" / "pose2d" / "points2d.csv") + "29,3,LF_tarsus_tip,1,1,0.5\n");
  EXPECT_EQ(CheckStage(Manifest::Load(exp / "df3d" / "manifest.json"), "calibrate", exp).state,
            StageState::kStale);
}

TEST(CalibrateCli, StandaloneOnTheRealSample) {
  DF3D_REQUIRE_SAMPLE(sample);
  testing::TempDir dir;
  const Result result = RunDf3d({"-q", "calibrate", "--points2d", (sample / "points2d.csv").string(),
                                 "--initial", (sample / "calibration_initial.toml").string(), "--out",
                                 (dir / "c.toml").string(), "--report", (dir / "r.json").string()});
  ASSERT_EQ(result.code, 0) << result.err;
  const nlohmann::json report = nlohmann::json::parse(ReadTextFile(dir / "r.json"));
  EXPECT_LE(report["reprojection"]["after"]["mean_px"].get<double>(), 2.94);
  // The result loads back and triangulates the sample as well.
  const Result triangulate =
      RunDf3d({"-q", "triangulate", "--points2d", (sample / "points2d.csv").string(), "--calibration",
               (dir / "c.toml").string(), "--out", (dir / "p.csv").string(), "--subset-threshold", "0"});
  ASSERT_EQ(triangulate.code, 0) << triangulate.err;
  EXPECT_TRUE(Contains(triangulate.out, "570 of 570 points triangulated")) << triangulate.out;
}

TEST(CalibrateCli, BadInputExitsWithTwoAndKeepsWhatWasThere) {
  testing::TempDir dir;
  const fs::path exp = MakeExperiment(dir);
  ASSERT_EQ(RunDf3d({"-q", "calibrate", exp.string()}).code, 0);  // from the rig's nominal ring
  const fs::path calibration = exp / "df3d" / "calibration" / "calibration.toml";
  const std::string before = HashFile(calibration);

  // An initial calibration without camera 6.
  CameraGroup six = ReadCalibration(exp / "calibration_rough.toml");
  six.cameras.pop_back();
  WriteCalibration(dir / "six.toml", six);
  const Result missing_camera =
      RunDf3d({"calibrate", exp.string(), "--initial", (dir / "six.toml").string()});
  EXPECT_EQ(missing_camera.code, 2);
  EXPECT_TRUE(Contains(missing_camera.err, "six.toml")) << missing_camera.err;
  EXPECT_TRUE(Contains(missing_camera.err, "camera 6")) << missing_camera.err;
  const Result standalone =
      RunDf3d({"calibrate", "--points2d", (exp / "df3d/pose2d/points2d.csv").string(), "--initial",
               (dir / "six.toml").string(), "--out", (dir / "x.toml").string()});
  EXPECT_EQ(standalone.code, 2);
  EXPECT_TRUE(Contains(standalone.err, "camera 6 has detections (frame 0) but")) << standalone.err;
  EXPECT_FALSE(fs::exists(dir / "x.toml"));

  EXPECT_EQ(RunDf3d({"calibrate"}).code, 2);
  const Result no_file = RunDf3d({"calibrate", "--points2d", (dir / "none.csv").string(), "--out", "x.toml"});
  EXPECT_EQ(no_file.code, 2);
  EXPECT_TRUE(Contains(no_file.err, "none.csv: no such file")) << no_file.err;
  testing::WriteFile(dir / "nan.csv", "frame,camera,joint,x,y,score\n0,1,RF_coxa_femur,nan,3,1\n");
  const Result nan = RunDf3d({"calibrate", "--points2d", (dir / "nan.csv").string(), "--out", "x.toml"});
  EXPECT_EQ(nan.code, 2);
  EXPECT_TRUE(Contains(nan.err, "nan.csv:2")) << nan.err;
  const Result no_calibration =
      RunDf3d({"triangulate", "--points2d", (exp / "df3d/pose2d/points2d.csv").string(), "--calibration",
               (dir / "none.toml").string(), "--out", "p.csv"});
  EXPECT_EQ(no_calibration.code, 2);
  EXPECT_TRUE(Contains(no_calibration.err, "none.toml: no such file")) << no_calibration.err;

  EXPECT_EQ(HashFile(calibration), before);
}

TEST(CorrectCli, RecordsTheRigGivenWithRig) {
  // `--rig FILE` is the rig the stage ran on: the config it writes and the settings it records
  // name that rig, so that `df3d info` (and `df3d run`) judge the stage by it.
  testing::TempDir dir;
  const fs::path exp = dir / "exp";
  ASSERT_EQ(RunDf3d({"-q", "synth", "--out", exp.string(), "--frames", "3", "--detections", "candidates",
                     "--seed", "2"})
                .code,
            0);
  const fs::path rig = dir / "my_rig.toml";
  testing::WriteFile(rig, ResolveConfig("rig_deepfly3d.toml").text + "\n# the lab's own copy\n");
  const Result correct = RunDf3d({"-q", "correct", exp.string(), "--calibration",
                                  (exp / "truth" / "calibration.toml").string(), "--rig", rig.string()});
  ASSERT_EQ(correct.code, 0) << correct.err;
  EXPECT_TRUE(Contains(ReadTextFile(exp / "df3d" / "config.toml"), "my_rig.toml"));
  const Result with_rig = RunDf3d({"info", exp.string(), "--rig", rig.string()});
  ASSERT_EQ(with_rig.code, 0) << with_rig.err;
  EXPECT_TRUE(Contains(with_rig.out, "stages done: pose2d correct\n")) << with_rig.out;
  const Result default_rig = RunDf3d({"info", exp.string()});
  ASSERT_EQ(default_rig.code, 0) << default_rig.err;
  EXPECT_TRUE(Contains(default_rig.out, "correct (stale:")) << default_rig.out;
}

TEST(CorrectCli, CorrectsAnExperimentAfterCalibration) {
  testing::TempDir dir;
  const fs::path exp = dir / "exp";
  ASSERT_EQ(RunDf3d({"-q", "synth", "--out", exp.string(), "--frames", "20", "--no-images", "--detections",
                     "candidates", "--seed", "2"})
                .code,
            0);
  // Without a calibration: a clear error, nothing written.
  const Result early = RunDf3d({"correct", exp.string()});
  EXPECT_EQ(early.code, 2);
  EXPECT_TRUE(Contains(early.err, "calibration.toml: no such file")) << early.err;
  EXPECT_FALSE(fs::exists(exp / "df3d" / "pose3d"));

  const Result correct = RunDf3d(
      {"-q", "correct", exp.string(), "--calibration", (exp / "truth" / "calibration.toml").string()});
  ASSERT_EQ(correct.code, 0) << correct.err;
  EXPECT_TRUE(Contains(correct.out, "20 frames:")) << correct.out;
  for (const char* file : {"points3d.csv", "points2d_corrected.csv", "flagged_frames.csv", "report.json"}) {
    EXPECT_TRUE(fs::exists(exp / "df3d" / "pose3d" / file)) << file;
  }
  const nlohmann::json report = nlohmann::json::parse(ReadTextFile(exp / "df3d" / "pose3d" / "report.json"));
  EXPECT_GT(report["changed"].get<int>(), 0);
  EXPECT_EQ(report["joints"].size(), 38u);
  const Manifest manifest = Manifest::Load(exp / "df3d" / "manifest.json");
  EXPECT_EQ(CheckStage(manifest, "correct", exp).state, StageState::kDone);

  // A calibration outside the experiment is recorded by its absolute path, so the stage can still
  // tell whether it changed.
  fs::copy_file(exp / "truth" / "calibration.toml", dir / "outside.toml");
  ASSERT_EQ(RunDf3d({"-q", "correct", exp.string(), "--calibration", (dir / "outside.toml").string()}).code,
            0);
  const Manifest outside = Manifest::Load(exp / "df3d" / "manifest.json");
  EXPECT_EQ(outside.Find("correct")->inputs[1].path, fs::absolute(dir / "outside.toml").string());
  EXPECT_EQ(CheckStage(outside, "correct", exp).state, StageState::kDone);
  testing::WriteFile(dir / "outside.toml", ReadTextFile(dir / "outside.toml") + "\n");
  EXPECT_EQ(CheckStage(Manifest::Load(exp / "df3d" / "manifest.json"), "correct", exp).state,
            StageState::kStale);

  // A calibration without camera 2: named, exit 2, the outputs already there stay.
  const std::string before = HashFile(exp / "df3d" / "pose3d" / "points3d.csv");
  CameraGroup six = ReadCalibration(exp / "truth" / "calibration.toml");
  six.cameras.erase(six.cameras.begin() + 2);
  WriteCalibration(dir / "six.toml", six);
  const Result missing = RunDf3d({"correct", exp.string(), "--calibration", (dir / "six.toml").string()});
  EXPECT_EQ(missing.code, 2);
  EXPECT_TRUE(Contains(missing.err, "six.toml: no camera 2")) << missing.err;
  EXPECT_EQ(HashFile(exp / "df3d" / "pose3d" / "points3d.csv"), before);
}

}  // namespace
}  // namespace df3d
