// `df3d train`, `df3d pose2d`, `df3d eval2d` and `df3d labels` as a user runs them, on tiny
// synthetic flies and a tiny network: what they write, resuming, and bad input (exit code 2).
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "df3d/io/manifest.h"
#include "df3d/io/npy.h"
#include "df3d/util/atomic_file.h"
#include "run_df3d.h"
#include "testing.h"

namespace df3d {
namespace {
namespace fs = std::filesystem;

using Result = testing::Df3dResult;
using testing::Contains;
using testing::RunDf3d;

fs::path Synth(const testing::TempDir& dir, const std::string& name, int frames, int seed) {
  const fs::path exp = dir / name;
  const Result r = RunDf3d({"-q", "synth", "--out", exp.string(), "--frames", std::to_string(frames),
                            "--seed", std::to_string(seed)});
  EXPECT_EQ(r.code, 0) << r.err;
  return exp;
}

int Lines(const fs::path& file) {
  std::ifstream in(file);
  int n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

std::vector<std::string> TinyTrain(const fs::path& train, const fs::path& val, const fs::path& out,
                                   int epochs) {
  return {"-q",
          "train",
          "--data",
          train.string(),
          "--val",
          val.string(),
          "--out",
          out.string(),
          "--stacks",
          "1",
          "--features",
          "8",
          "--inplanes",
          "8",
          "--batch",
          "2",
          "--epochs",
          std::to_string(epochs),
          "--epoch-examples",
          "4",
          "--threads",
          "2",
          "--name",
          "tiny"};
}

TEST(Pose2dCli, TrainsResumesDetectsAndScores) {
  testing::TempDir dir;
  const fs::path train = Synth(dir, "train", 2, 1), val = Synth(dir, "val", 1, 2);
  const fs::path out = dir / "model";
  Result r = RunDf3d(TinyTrain(train, val, out, 1));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Contains(r.out, "validating on")) << r.out;
  for (const char* f : {"model.pt", "last.pt", "optimizer.pt", "train_state.json", "training.csv"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  EXPECT_EQ(Lines(out / "training.csv"), 2);
  // Resuming continues at epoch 2 with the saved optimizer.
  std::vector<std::string> resume = TinyTrain(train, val, out, 2);
  resume.push_back("--resume");
  r = RunDf3d(resume);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Lines(out / "training.csv"), 3);
  const nlohmann::json state = nlohmann::json::parse(ReadTextFile(out / "train_state.json"));
  EXPECT_EQ(state["epoch"], 2);
  // model.pt is the last epoch marked best, and the state keeps its validation loss: the one a
  // later epoch of the same PCK must beat.
  std::ifstream csv(out / "training.csv");
  double best_loss = -1.0;
  for (std::string line; std::getline(csv, line);) {
    if (line.rfind("epoch", 0) == 0) continue;
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string field; std::getline(row, field, ',');) fields.push_back(field);
    ASSERT_EQ(fields.size(), 8u) << line;
    if (fields[7] == "1") best_loss = std::stod(fields[2]);
  }
  ASSERT_GT(best_loss, 0.0) << "an epoch is marked best";
  EXPECT_NEAR(state["best_pck_loss"].get<double>(), best_loss, 1e-5 * best_loss);

  r = RunDf3d({"-q", "pose2d", val.string(), "--model", (out / "last.pt").string(), "--threads", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Contains(r.out, "images/s")) << r.out;
  const NpyHeaderInfo header = ReadNpyHeader(val / "df3d" / "pose2d" / "candidates.npy");
  EXPECT_EQ(header.shape, (std::vector<std::size_t>{7, 1, 38, 10, 3}));
  const Manifest manifest = Manifest::Load(val / "df3d" / "manifest.json");
  ASSERT_NE(manifest.Find("pose2d"), nullptr);
  EXPECT_EQ(CheckStage(manifest, "pose2d", val).state, StageState::kDone);

  r = RunDf3d({"eval2d", val.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Contains(r.out, "PCK@50px")) << r.out;
  EXPECT_TRUE(Contains(r.out, "RF_tarsus_tip")) << r.out;
  EXPECT_FALSE(Contains(r.out, "RF_body_coxa")) << "inner joints are not scored";
}

TEST(Pose2dCli, BadInputExitsWithTwoAndNamesTheProblem) {
  testing::TempDir dir;
  const fs::path exp = Synth(dir, "exp", 1, 3);
  Result r = RunDf3d({"-q", "pose2d", exp.string(), "--model", "nope.pt"});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Contains(r.err, "nope.pt: no such model file")) << r.err;
  testing::WriteFile(dir / "bad.pt", "not a model");
  r = RunDf3d({"-q", "pose2d", exp.string(), "--model", (dir / "bad.pt").string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Contains(r.err, "bad.pt")) << r.err;
  EXPECT_FALSE(fs::exists(exp / "df3d" / "pose2d")) << "nothing written";
  r = RunDf3d({"-q", "train", "--data", exp.string(), "--out", (dir / "m").string(), "--resume"});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Contains(r.err, "nothing to resume")) << r.err;
  r = RunDf3d({"-q", "eval2d", exp.string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Contains(r.err, "run `df3d pose2d` first")) << r.err;
  r = RunDf3d({"-q", "labels", exp.string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Contains(r.err, "points3d.csv")) << r.err;
}

TEST(Pose2dCli, LabelsComeFromFramesThatReprojectWell) {
  testing::TempDir dir;
  const fs::path exp = dir / "exp";
  Result r = RunDf3d({"-q", "synth", "--out", exp.string(), "--frames", "3", "--no-images", "--seed", "5"});
  ASSERT_EQ(r.code, 0) << r.err;
  // The true 3D pose and cameras reproject exactly: every frame becomes labels.
  fs::create_directories(exp / "df3d" / "pose3d");
  fs::create_directories(exp / "df3d" / "calibration");
  {
    std::ifstream in(exp / "truth" / "points3d.csv");
    std::string header, text;
    std::getline(in, header);
    ASSERT_TRUE(Contains(header, "_error")) << "truth points3d has error columns: " << header;
  }
  r = RunDf3d({"-q", "labels", exp.string(), "--points3d", (exp / "truth" / "points3d.csv").string(),
               "--calibration", (exp / "truth" / "calibration.toml").string(), "--min-cameras", "0"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Contains(r.out, "3 of 3 frames")) << r.out;
  const fs::path labels = exp / "df3d" / "labels" / "labels.csv";
  ASSERT_TRUE(fs::exists(labels));
  // Labels equal the truth's 2D points of the joints each camera sees.
  r = RunDf3d({"eval2d", exp.string(), "--points2d", labels.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Contains(r.out, "PCK@50px 1.0000  RMSE 0.00 px")) << r.out;
}

}  // namespace
}  // namespace df3d
