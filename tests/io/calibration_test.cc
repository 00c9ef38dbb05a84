#include "df3d/io/calibration.h"

#include <gtest/gtest.h>

#include "df3d/io/config_files.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "testing.h"

namespace df3d {
namespace {

// What aniposelib's CameraGroup.dump writes (python `toml`: trailing commas, letters as names).
constexpr const char* kAniposelibFile = R"([cam_0]
name = "A"
size = [ 1280, 1024,]
matrix = [ [ 1500.5, 0.0, 640.25,], [ 0.0, 1502.0, 511.75,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.2, 0.05, 0.001, -0.002, 0.0,]
rotation = [ 0.01, -0.02, 0.03,]
translation = [ 10.0, -20.0, 300.0,]

[cam_1]
name = "B"
size = [ 1280, 1024,]
matrix = [ [ 1490.0, 0.0, 630.0,], [ 0.0, 1491.0, 500.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.1, 0.0, 0.0, 0.0, 0.0,]
rotation = [ 0.5, 1.0, -0.25,]
translation = [ -5.0, 2.0, 310.0,]

[metadata]
adjusted = true
error = 0.4321
)";

void ExpectError(const std::string& text, const std::string& expected) {
  try {
    ParseCalibration(text, "calib.toml");
    FAIL() << "expected an InputError containing: " << expected;
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
  }
}

TEST(Calibration, ReadsAFileAniposelibWrote) {
  const CameraGroup group = ParseCalibration(kAniposelibFile, "anipose.toml");
  ASSERT_EQ(group.cameras.size(), 2u);
  const Camera& a = group.cameras[0];
  EXPECT_EQ(a.id, 0);
  EXPECT_EQ(a.name, "A");
  EXPECT_EQ(a.width, 1280);
  EXPECT_EQ(a.intrinsics, Eigen::Vector4d(1500.5, 1502.0, 640.25, 511.75));
  EXPECT_EQ(a.distortion_model, DistortionModel::kOpenCV);
  EXPECT_EQ(a.distortion[3], -0.002);
  EXPECT_EQ(group.cameras[1].rotation, Eigen::Vector3d(0.5, 1.0, -0.25));
  ASSERT_EQ(group.metadata.size(), 2u);
  EXPECT_EQ(group.metadata[0].first, "adjusted");
  EXPECT_EQ(group.metadata[0].second, "true");
}

TEST(Calibration, RoundTripIsExactForBothModels) {
  CameraGroup group = ParseCalibration(kAniposelibFile, "anipose.toml");
  group.cameras[1].distortion_model = DistortionModel::kRadialXY;
  group.cameras[1].distortion = {-0.125, 0.0625, -0.1, 1.0 / 3.0, 0.0};
  group.cameras[0].translation.x() = 0.1 + 0.2;  // not representable in short decimal
  group.metadata.push_back({"source", "\"df3d test\""});
  testing::TempDir dir;
  WriteCalibration(dir / "calibration.toml", group);
  const CameraGroup back = ReadCalibration(dir / "calibration.toml");
  ASSERT_EQ(back.cameras.size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    const Camera& x = group.cameras[c];
    const Camera& y = back.cameras[c];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.intrinsics, y.intrinsics);
    EXPECT_EQ(x.distortion_model, y.distortion_model);
    EXPECT_EQ(x.distortion, y.distortion);
    EXPECT_EQ(x.rotation, y.rotation);
    EXPECT_EQ(x.translation, y.translation);
  }
  // aniposelib sees the paper's model through its nearest OpenCV form.
  const std::string text = ReadTextFile(dir / "calibration.toml");
  EXPECT_NE(text.find("radial_xy = [ -0.125, 0.0625, -0.1, 0.3333333333333333 ]"), std::string::npos) << text;
  EXPECT_NE(text.find("distortions = [ -0.1125, 0.19791666666666666, 0.0, 0.0, 0.0 ]"), std::string::npos)
      << text;
  EXPECT_NE(text.find("source = \"df3d test\""), std::string::npos);
}

TEST(Calibration, ReadsTheSampleAndItCoversTheRig) {
  DF3D_REQUIRE_SAMPLE(sample);
  const CameraGroup group = ReadCalibration(sample / "calibration_initial.toml");
  ASSERT_EQ(group.cameras.size(), 7u);
  EXPECT_EQ(group.cameras[3].id, 3);
  EXPECT_NEAR(group.cameras[0].intrinsics[0], 16041.0, 1e-9);
  EXPECT_NEAR(group.cameras[0].Center().norm(), 118.4, 1.0) << "cameras sit ~118 mm from the fly";
  EXPECT_NO_THROW(CheckCalibrationCoversRig(group, LoadRigSetup("rig_deepfly3d.toml").rig, "sample"));
}

TEST(Calibration, MissingCameraOfTheRigIsNamed) {
  const Rig rig = LoadRigSetup("rig_deepfly3d.toml").rig;
  CameraGroup group;
  for (int id : {0, 1, 2, 4, 5, 6}) {
    Camera camera;
    camera.id = id;
    camera.width = 960;
    camera.height = 480;
    group.cameras.push_back(camera);
  }
  try {
    CheckCalibrationCoversRig(group, rig, "calib.toml");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("no [cam_3] for camera 3"), std::string::npos) << error.what();
  }
}

TEST(Calibration, MalformedFilesNameTheKey) {
  const std::string cam = "[cam_0]\nname = \"0\"\nsize = [960, 480]\n";
  const std::string rest =
      "distortions = [0.0, 0.0, 0.0, 0.0, 0.0]\nrotation = [0.0, 0.0, 0.0]\ntranslation = [0.0, 0.0, 1.0]\n";
  const std::string k = "matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n";
  ExpectError(cam + k + rest + "translation = 3", "calib.toml:8");  // bad TOML: key repeated
  ExpectError(cam + "matrix = [[1.0, 0.0], [0.0, 1.0]]\n" + rest,
              "key 'cam_0.matrix': expected a 3x3 matrix");
  ExpectError(cam + "matrix = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n" + rest, "no skew");
  ExpectError(
      cam + k +
          "distortions = [0.0, 0.0, 0.0, 0.0, 0.0]\nrotation = [0.0, 0.0]\ntranslation = [0.0, 0.0, 1.0]\n",
      "key 'cam_0.rotation': expected a list of 3 numbers");
  ExpectError(cam + k + rest + "fisheye = true\n", "fisheye cameras are not supported");
  ExpectError(cam + k, "key 'cam_0.distortions' is missing");
  ExpectError(cam + k + rest + "[cam_1]\nname = \"0\"\n" + "size = [960, 480]\n" + k + rest,
              "camera id 0 appears twice");
  ExpectError("[metadata]\n", "no [cam_N] tables");
  ExpectError(cam + k +
                  "distortions = [nan, 0.0, 0.0, 0.0, 0.0]\nrotation = [0.0, 0.0, 0.0]\ntranslation = [0.0, "
                  "0.0, 1.0]\n",
              "finite");
}

}  // namespace
}  // namespace df3d
