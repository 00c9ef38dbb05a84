// The df3d command line, called in-process: output, exit codes and error messages.
#include "df3d/cli/cli.h"

#include <gtest/gtest.h>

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

// A copy of the sample's images/ as symlinks (fast, and the sample stays untouched).
fs::path LinkSample(const fs::path& sample, const fs::path& into, const std::string& from = "images") {
  fs::create_directories(into / "images");
  for (const auto& entry : fs::directory_iterator(sample / from)) {
    fs::create_symlink(fs::absolute(entry.path()), into / "images" / entry.path().filename());
  }
  return into;
}

TEST(Cli, VersionAndHelp) {
  const Result version = RunDf3d({"--version"});
  EXPECT_EQ(version.code, 0);
  EXPECT_TRUE(Contains(version.out, "df3d 0.")) << version.out;
  EXPECT_TRUE(Contains(version.out, "OpenCV")) << version.out;
  const Result help = RunDf3d({"--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_TRUE(Contains(help.out, "info")) << help.out;
  const Result info_help = RunDf3d({"info", "--help"});
  EXPECT_EQ(info_help.code, 0);
  EXPECT_TRUE(Contains(info_help.out, "--rig")) << info_help.out;
}

TEST(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(RunDf3d({}).code, 2);
  EXPECT_EQ(RunDf3d({"no-such-command"}).code, 2);
  EXPECT_EQ(RunDf3d({"info"}).code, 2) << "the experiment is required";
  const Result bad_set = RunDf3d({"--set", "log.levle=debug", "config"});
  EXPECT_EQ(bad_set.code, 2);
  EXPECT_TRUE(Contains(bad_set.err, "unknown key 'log.levle'")) << bad_set.err;
}

TEST(Cli, ConfigPrintsTheEffectiveConfiguration) {
  const Result result = RunDf3d({"--set", "progress.line_interval_s=2.5", "config"});
  EXPECT_EQ(result.code, 0) << result.err;
  EXPECT_TRUE(Contains(result.out, "line_interval_s = 2.5")) << result.out;
  EXPECT_TRUE(Contains(result.out, "rig = 'rig_deepfly3d.toml'") ||
              Contains(result.out, "rig = \"rig_deepfly3d.toml\""))
      << result.out;
}

TEST(Cli, InfoOnTheRealSample) {
  DF3D_REQUIRE_SAMPLE(sample);
  const Result result = RunDf3d({"info", sample.string()});
  ASSERT_EQ(result.code, 0) << result.err;
  EXPECT_TRUE(Contains(result.out, "cameras: 7 (0 1 2 3 4 5 6)\n")) << result.out;
  EXPECT_TRUE(Contains(result.out, "frames: 15\n")) << result.out;
  EXPECT_TRUE(Contains(result.out, "image size: 960x480\n")) << result.out;
  EXPECT_TRUE(Contains(result.out, "source: images")) << result.out;
  EXPECT_TRUE(Contains(result.out, "stages done: none\n")) << result.out;
}

TEST(Cli, InfoOnTheSamplesVideos) {
  DF3D_REQUIRE_SAMPLE(sample);
  testing::TempDir dir;
  LinkSample(sample, dir.path(), "videos");
  const Result result = RunDf3d({"info", dir.path().string()});
  ASSERT_EQ(result.code, 0) << result.err;
  EXPECT_TRUE(Contains(result.out, "cameras: 7 (0 1 2 3 4 5 6)\n")) << result.out;
  EXPECT_TRUE(Contains(result.out, "frames: 15\n")) << result.out;
  EXPECT_TRUE(Contains(result.out, "image size: 960x480\n")) << result.out;
  EXPECT_TRUE(Contains(result.out, "source: videos (7 files)")) << result.out;
}

TEST(Cli, InfoWithAMissingFrameNamesCameraAndFrameAndTouchesNothing) {
  DF3D_REQUIRE_SAMPLE(sample);
  testing::TempDir dir;
  LinkSample(sample, dir.path());
  fs::remove(dir / "images" / "camera_3_img_7.jpg");
  const std::string before = HashDirectoryListing(dir.path());
  const Result result = RunDf3d({"info", dir.path().string()});
  EXPECT_EQ(result.code, 2);
  EXPECT_TRUE(Contains(result.err, "camera 3 has no frame 7")) << result.err;
  EXPECT_EQ(HashDirectoryListing(dir.path()), before) << "info writes nothing";
}

TEST(Cli, InfoReportsDoneAndStaleStages) {
  DF3D_REQUIRE_SAMPLE(sample);
  testing::TempDir dir;
  LinkSample(sample, dir.path());
  testing::WriteFile(dir / "df3d" / "manifest.json", R"({"format": "df3d-manifest", "version": 1, "stages": {
    "pose2d": {"inputs": [], "parameters": {}, "outputs": ["images"], "df3d_version": "0.1.0",
               "finished_at": "2026-12-13T09:00:00Z", "seconds": 1.0},
    "calibrate": {"inputs": [{"path": "images", "fingerprint": "dir:0000000000000000"}], "parameters": {},
                  "outputs": [], "df3d_version": "0.1.0", "finished_at": "2026-12-13T09:00:00Z", "seconds": 1.0}}})");
  const Result result = RunDf3d({"info", dir.path().string()});
  ASSERT_EQ(result.code, 0) << result.err;
  EXPECT_TRUE(Contains(result.out, "stages done: pose2d\n")) << result.out;
  EXPECT_TRUE(Contains(result.out, "calibrate (stale: images changed)")) << result.out;
}

TEST(Cli, InfoOnAMissingFolderOrWithABadRig) {
  const Result missing = RunDf3d({"info", "/nonexistent/experiment"});
  EXPECT_EQ(missing.code, 2);
  EXPECT_TRUE(Contains(missing.err, "/nonexistent/experiment: no such experiment folder")) << missing.err;
  testing::TempDir dir;
  testing::WriteFile(dir / "rig.toml", "name = [\n");
  const Result bad_rig = RunDf3d({"info", dir.path().string(), "--rig", (dir / "rig.toml").string()});
  EXPECT_EQ(bad_rig.code, 2);
  EXPECT_TRUE(Contains(bad_rig.err, "rig.toml:")) << bad_rig.err;
}

}  // namespace
}  // namespace df3d
