#include "df3d/io/manifest.h"

#include <gtest/gtest.h>

#include "df3d/util/error.h"
#include "testing.h"

namespace df3d {
namespace {

TEST(Manifest, RecordSaveLoadAndDetectChangedInputs) {
  testing::TempDir exp;
  testing::WriteFile(exp / "images" / "camera_0_img_0.jpg", "jpeg bytes");
  testing::WriteFile(exp / "df3d" / "pose2d" / "points2d.csv", "frame,camera,joint,x,y,score\n");

  Manifest manifest = Manifest::Load(exp / "df3d" / "manifest.json");
  EXPECT_TRUE(manifest.stages().empty()) << "a missing manifest is an empty one";
  EXPECT_EQ(CheckStage(manifest, "pose2d", exp.path()).state, StageState::kNotDone);

  StageRecord record;
  record.inputs.push_back({"images", FingerprintInput(exp.path(), "images")});
  record.parameters["pose2d.batch"] = "1";
  record.outputs.push_back("df3d/pose2d/points2d.csv");
  record.df3d_version = "0.1.0";
  record.finished_at = "2026-12-13T09:00:00Z";
  record.seconds = 1.5;
  manifest.Record("pose2d", record);
  manifest.Save(exp / "df3d" / "manifest.json");

  const Manifest loaded = Manifest::Load(exp / "df3d" / "manifest.json");
  ASSERT_NE(loaded.Find("pose2d"), nullptr);
  EXPECT_EQ(loaded.Find("pose2d")->parameters.at("pose2d.batch"), "1");
  EXPECT_EQ(loaded.Find("pose2d")->seconds, 1.5);
  EXPECT_EQ(CheckStage(loaded, "pose2d", exp.path()).state, StageState::kDone);

  testing::WriteFile(exp / "images" / "camera_0_img_1.jpg", "another frame");
  const StageStatus changed = CheckStage(loaded, "pose2d", exp.path());
  EXPECT_EQ(changed.state, StageState::kStale);
  EXPECT_EQ(changed.reason, "images changed");

  std::filesystem::remove(exp / "images" / "camera_0_img_1.jpg");
  std::filesystem::remove(exp / "df3d" / "pose2d" / "points2d.csv");
  EXPECT_EQ(CheckStage(loaded, "pose2d", exp.path()).reason, "df3d/pose2d/points2d.csv is missing");
}

TEST(Manifest, MalformedManifestIsAnInputError) {
  testing::TempDir exp;
  testing::WriteFile(exp / "manifest.json", "{\"stages\": {\"pose2d\": {\"inputs\": 3}}}");
  try {
    Manifest::Load(exp / "manifest.json");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("manifest.json: malformed manifest"), std::string::npos);
  }
}

}  // namespace
}  // namespace df3d
