// df3d angles and df3d embed as a user runs them: files in the experiment folders, a map folder,
// --apply, and bad input that is named and destroys nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "df3d/io/angles.h"
#include "df3d/io/config_files.h"
#include "df3d/io/points2d.h"
#include "df3d/io/points3d.h"
#include "df3d/synth/behaviour.h"
#include "df3d/synth/fly.h"
#include "df3d/synth/recording.h"
#include "run_df3d.h"
#include "testing.h"

namespace df3d {
namespace {

namespace fs = std::filesystem;
using testing::Contains;
using testing::RunDf3d;

// An experiment folder with a 3D pose (df3d/pose3d/points3d.csv) of a fly doing `behaviour`.
fs::path MakeExperiment(const fs::path& dir, synth::Behaviour behaviour, int frames, std::uint64_t seed) {
  const Skeleton skeleton = LoadRigSetup("rig_deepfly3d.toml").skeleton;
  const synth::FlyModel fly(seed);
  const auto poses = synth::GeneratePoses(synth::PlanBehaviour(behaviour, frames, 100.0, seed), 100.0, seed);
  Points3D points = Points3D::Unknown(frames, skeleton.num_joints());
  for (int f = 0; f < frames; ++f) {
    for (const auto& [name, p] : fly.Keypoints(poses[f])) points.SetPosition(f, skeleton.JointIndex(name), p);
  }
  fs::create_directories(dir / "df3d" / "pose3d");
  WritePoints3D(dir / "df3d" / "pose3d" / "points3d.csv", points, skeleton);
  return dir;
}

int Lines(const fs::path& file) {
  std::ifstream in(file);
  int n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

const std::vector<std::string> kFast = {"--set", "embed.iterations=300", "--set", "embed.grid=300",
                                        "--set", "embed.sigma_px=5",     "-q"};

std::vector<std::string> Args(std::vector<std::string> args) {
  args.insert(args.begin(), kFast.begin(), kFast.end());
  return args;
}

TEST(AnglesAndEmbedCli, MapsExperimentsAndAppliesTheMap) {
  testing::TempDir dir;
  std::vector<std::string> experiments;
  int seed = 1;
  for (const auto b : {synth::Behaviour::kForward, synth::Behaviour::kBackward, synth::Behaviour::kGroom}) {
    const fs::path e = MakeExperiment(dir.path() / "flies" / synth::BehaviourName(b), b, 300, seed++);
    const auto angles = RunDf3d({"angles", e.string()});
    ASSERT_EQ(angles.code, 0) << angles.err;
    const Angles read = ReadAngles(e / "df3d" / "angles" / "angles.csv");
    EXPECT_EQ(read.names.size(), 34u);
    EXPECT_EQ(read.fnum.size(), 300u);
    EXPECT_TRUE(read.values.allFinite());
    EXPECT_TRUE(fs::exists(e / "df3d" / "manifest.json"));
    experiments.push_back(e.string());
  }
  const fs::path map = dir.path() / "map";
  std::vector<std::string> args = {"embed"};
  args.insert(args.end(), experiments.begin(), experiments.end());
  args.insert(args.end(), {"--out", map.string()});
  const auto embed = RunDf3d(Args(args));
  ASSERT_EQ(embed.code, 0) << embed.err;
  EXPECT_EQ(Lines(map / "labels.csv"), 901);
  for (const char* file : {"embedding.npy", "regions.csv", "density.png", "regions.png", "report.json",
                           "map/map.json", "map/training_spectra.npy", "map/regions.npy"}) {
    EXPECT_TRUE(fs::exists(map / file)) << file;
  }
  // Groups are the experiments' parent folder by default: all three are "flies".
  EXPECT_TRUE(fs::exists(map / "group_flies.png"));

  const fs::path placed = dir.path() / "placed";
  const auto apply =
      RunDf3d(Args({"embed", experiments[0], "--apply", map.string(), "--out", placed.string()}));
  ASSERT_EQ(apply.code, 0) << apply.err;
  EXPECT_EQ(Lines(placed / "labels.csv"), 301);
  EXPECT_FALSE(fs::exists(placed / "map"));
  // The map's features decide; asking for others is an error, not silently ignored.
  const auto mismatch = RunDf3d(Args({"embed", experiments[0], "--apply", map.string(), "--features", "2d",
                                      "--cameras", "1", "--out", (dir.path() / "placed2").string()}));
  EXPECT_EQ(mismatch.code, 2);
  EXPECT_TRUE(Contains(mismatch.err, "the map was made from angles features; --features 2d")) << mismatch.err;

  // Replacing an earlier map is fine; replacing a folder that is not one is refused, untouched.
  const fs::path other = dir.path() / "precious";
  fs::create_directories(other);
  std::ofstream(other / "keep.txt") << "data";
  const auto refused = RunDf3d(Args({"embed", experiments[0], "--out", other.string()}));
  EXPECT_EQ(refused.code, 2);
  EXPECT_TRUE(Contains(refused.err, "is not a df3d embed folder")) << refused.err;
  EXPECT_TRUE(fs::exists(other / "keep.txt"));
}

// An experiment with 2D detections (df3d/pose2d/points2d.csv): the true projections of a fly.
fs::path MakePoseExperiment(const fs::path& dir, synth::Behaviour behaviour, int frames, std::uint64_t seed) {
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  const synth::Recording recording = synth::MakeRecording(setup, behaviour, frames, seed);
  const synth::Truth2D& t = recording.truth;
  std::vector<Detection2D> detections;
  for (int f = 0; f < t.frames; ++f) {
    for (int c = 0; c < t.cameras; ++c) {
      for (int j = 0; j < t.joints; ++j) {
        const std::size_t i = t.Index(f, c, j);
        if (t.visible[i])
          detections.push_back({f, setup.rig.cameras[c].id, j, t.pixel[i].x(), t.pixel[i].y(), 1.0});
      }
    }
  }
  fs::create_directories(dir / "df3d" / "pose2d");
  WritePoints2D(dir / "df3d" / "pose2d" / "points2d.csv", detections, setup.skeleton);
  return dir;
}

TEST(AnglesAndEmbedCli, EmbedsTwoDimensionalPosesOneStreamPerCamera) {
  testing::TempDir dir;
  const fs::path walk = MakePoseExperiment(dir.path() / "walk", synth::Behaviour::kForward, 200, 1);
  const fs::path groom = MakePoseExperiment(dir.path() / "groom", synth::Behaviour::kGroom, 200, 2);
  const fs::path map = dir.path() / "map2d";
  const auto embed = RunDf3d(Args({"embed", walk.string(), groom.string(), "--features", "2d", "--cameras",
                                   "1,2,5", "--out", map.string()}));
  ASSERT_EQ(embed.code, 0) << embed.err;
  // 2 experiments x 3 cameras x 200 frames, with a camera column.
  EXPECT_EQ(Lines(map / "labels.csv"), 1201);
  std::ifstream labels(map / "labels.csv");
  std::string header;
  std::getline(labels, header);
  EXPECT_EQ(header, "experiment,frame,x,y,region,camera");
  const auto missing = RunDf3d(Args({"embed", walk.string(), "--features", "2d", "--out", map.string()}));
  EXPECT_EQ(missing.code, 2);
  EXPECT_TRUE(Contains(missing.err, "needs --cameras")) << missing.err;
  const auto unknown =
      RunDf3d(Args({"embed", walk.string(), "--features", "2d", "--cameras", "9", "--out", map.string()}));
  EXPECT_EQ(unknown.code, 2);
  EXPECT_TRUE(Contains(unknown.err, "camera 9 is not in rig")) << unknown.err;
  EXPECT_EQ(Lines(map / "labels.csv"), 1201);  // the earlier map is still there
}

TEST(AnglesAndEmbedCli, BadInputIsNamedAndNothingIsLeft) {
  testing::TempDir dir;
  const fs::path empty = dir.path() / "empty";
  fs::create_directories(empty);
  const auto no_points = RunDf3d({"angles", empty.string()});
  EXPECT_EQ(no_points.code, 2);
  EXPECT_TRUE(Contains(no_points.err, "points3d.csv")) << no_points.err;
  EXPECT_TRUE(Contains(no_points.err, "run df3d correct")) << no_points.err;

  const auto no_angles = RunDf3d(Args({"embed", empty.string(), "--out", (dir.path() / "m").string()}));
  EXPECT_EQ(no_angles.code, 2);
  EXPECT_TRUE(Contains(no_angles.err, "run df3d angles")) << no_angles.err;
  EXPECT_FALSE(fs::exists(dir.path() / "m"));

  // An experiment whose joints were never seen: every angle NaN.
  const fs::path blank = MakeExperiment(dir.path() / "blank", synth::Behaviour::kRest, 50, 3);
  ASSERT_EQ(RunDf3d({"angles", blank.string()}).code, 0);
  Angles angles = ReadAngles(blank / "df3d" / "angles" / "angles.csv");
  angles.values.setConstant(std::nan(""));
  WriteAngles(blank / "df3d" / "angles" / "angles.csv", angles);
  const auto nan_only = RunDf3d(Args({"embed", blank.string(), "--out", (dir.path() / "m").string()}));
  EXPECT_EQ(nan_only.code, 2);
  EXPECT_TRUE(Contains(nan_only.err, "0 frames with data")) << nan_only.err;
  EXPECT_FALSE(fs::exists(dir.path() / "m"));

  const auto bad_map = RunDf3d(
      Args({"embed", blank.string(), "--apply", empty.string(), "--out", (dir.path() / "m").string()}));
  EXPECT_EQ(bad_map.code, 2);
  EXPECT_TRUE(Contains(bad_map.err, "no map.json")) << bad_map.err;
  const auto bad_features =
      RunDf3d(Args({"embed", blank.string(), "--features", "3d", "--out", (dir.path() / "m").string()}));
  EXPECT_EQ(bad_features.code, 2);
  EXPECT_TRUE(Contains(bad_features.err, "expected angles or 2d")) << bad_features.err;
}

}  // namespace
}  // namespace df3d
