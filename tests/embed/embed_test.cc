// Behaviour maps of synthetic flies: behaviours land in regions of their own, whether every frame
// is in the t-SNE or most are re-embedded, and new flies placed on a saved map do too.
#include "df3d/embed/embed.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <map>

#include "df3d/embed/joint_angles.h"
#include "df3d/embed/map_files.h"
#include "df3d/io/config_files.h"
#include "df3d/synth/behaviour.h"
#include "df3d/synth/fly.h"
#include "df3d/util/error.h"
#include "testing.h"

namespace df3d {
namespace {

using synth::Behaviour;

struct LabelledStream {
  FeatureStream stream;
  Behaviour behaviour;
};

// Joint angles of one synthetic fly doing one behaviour for `frames` frames at 100 fps.
LabelledStream FlyDoing(Behaviour behaviour, int frames, std::uint64_t seed) {
  static const Skeleton skeleton = LoadRigSetup("rig_deepfly3d.toml").skeleton;
  const synth::FlyModel fly(seed);
  const auto poses = synth::GeneratePoses(synth::PlanBehaviour(behaviour, frames, 100.0, seed), 100.0, seed);
  Points3D points = Points3D::Unknown(frames, skeleton.num_joints());
  for (int f = 0; f < frames; ++f) {
    for (const auto& [name, p] : fly.Keypoints(poses[f])) points.SetPosition(f, skeleton.JointIndex(name), p);
  }
  LabelledStream s;
  s.behaviour = behaviour;
  s.stream.experiment = std::string(synth::BehaviourName(behaviour)) + "_" + std::to_string(seed);
  s.stream.group = synth::BehaviourName(behaviour);
  s.stream.fps = 100.0;
  const Angles angles = ComputeJointAngles(points, skeleton, 100.0);
  s.stream.fnum = angles.fnum;
  s.stream.traces = angles.values;
  return s;
}

std::vector<LabelledStream> Flies(std::uint64_t first_seed, int frames) {
  std::vector<LabelledStream> flies;
  for (const Behaviour b : {Behaviour::kForward, Behaviour::kBackward, Behaviour::kGroom}) {
    flies.push_back(FlyDoing(b, frames, first_seed++));
  }
  return flies;
}

std::vector<FeatureStream> Streams(const std::vector<LabelledStream>& flies) {
  std::vector<FeatureStream> streams;
  for (const auto& f : flies) streams.push_back(f.stream);
  return streams;
}

// The share of frames whose region's most common behaviour (over `reference`'s frames, or over
// the frames themselves) is their own.
double BehaviourPurity(const std::vector<LabelledStream>& flies, const EmbedResult& result,
                       const EmbedResult* reference = nullptr,
                       const std::vector<LabelledStream>* reference_flies = nullptr) {
  const EmbedResult& ref = reference ? *reference : result;
  const auto& ref_flies = reference_flies ? *reference_flies : flies;
  std::map<int, std::map<Behaviour, int>> counts;
  for (std::size_t s = 0; s < ref_flies.size(); ++s) {
    for (const int r : ref.placements[s].regions) counts[r][ref_flies[s].behaviour] += 1;
  }
  int right = 0, total = 0;
  for (std::size_t s = 0; s < flies.size(); ++s) {
    for (const int r : result.placements[s].regions) {
      ++total;
      const auto& c = counts[r];
      const auto best =
          std::max_element(c.begin(), c.end(), [](auto& a, auto& b) { return a.second < b.second; });
      right += best != c.end() && best->first == flies[s].behaviour;
    }
  }
  return static_cast<double>(right) / total;
}

// Every stream here is one fly doing one behaviour, so a region's behaviour could be right only
// because the region holds one fly. What must hold across flies: the nearest frame of *another*
// fly (every 5th frame checked) does the same behaviour.
double CrossFlyAgreement(const std::vector<LabelledStream>& flies, const EmbedResult& result) {
  int same = 0, total = 0;
  for (std::size_t s = 0; s < flies.size(); ++s) {
    const Embedding& mine = result.placements[s].positions;
    for (Eigen::Index r = 0; r < mine.rows(); r += 5, ++total) {
      double best = std::numeric_limits<double>::infinity();
      std::size_t nearest = s;
      for (std::size_t o = 0; o < flies.size(); ++o) {
        if (o == s) continue;
        const double d =
            (result.placements[o].positions.rowwise() - mine.row(r)).rowwise().squaredNorm().minCoeff();
        if (d < best) best = d, nearest = o;
      }
      same += flies[nearest].behaviour == flies[s].behaviour;
    }
  }
  return static_cast<double>(same) / total;
}

// Two flies per behaviour.
std::vector<LabelledStream> TwoFliesEach(int frames) {
  std::vector<LabelledStream> flies = Flies(1, frames);
  for (auto& f : Flies(11, frames)) flies.push_back(f);
  return flies;
}

EmbedOptions FastOptions() {
  EmbedOptions options;
  options.tsne.iterations = 350;
  options.density.grid = 400;
  options.density.sigma_px = 6.0;
  options.threads = 2;
  return options;
}

TEST(BuildMap, BehavioursFallInRegionsOfTheirOwn) {
  const auto flies = TwoFliesEach(300);
  const EmbedResult result = BuildMap(Streams(flies), FastOptions());
  EXPECT_EQ(result.report.frames, 1800);
  EXPECT_EQ(result.report.training_frames, 1800);  // fewer frames than training_size: all in
  EXPECT_GT(result.report.regions, 2);
  for (const auto& p : result.placements) {
    EXPECT_TRUE(p.positions.allFinite());
    for (const int r : p.regions) ASSERT_GE(r, 1);
  }
  EXPECT_GE(BehaviourPurity(flies, result), 0.9);
  // Chance is 0.2 (one other fly of five does the same); measured 0.58: the map keeps flies apart
  // within a behaviour (their step frequencies differ), see the note.
  EXPECT_GE(CrossFlyAgreement(flies, result), 0.4);
  EXPECT_LT(result.report.kl_divergence, 3.0);
}

TEST(BuildMap, ImportanceSampledTrainingSetAndReembeddingKeepBehavioursApart) {
  const auto flies = TwoFliesEach(250);
  EmbedOptions options = FastOptions();
  options.training_size = 450;
  options.pool_frames = 700;   // two pools of three flies
  options.pool_samples = 450;  // more than a pool's budget: sampled by behaviour
  const EmbedResult result = BuildMap(Streams(flies), options);
  EXPECT_EQ(result.report.frames, 1500);
  EXPECT_GE(result.report.training_frames, 300);
  EXPECT_LE(result.report.training_frames, 600);
  for (const auto& p : result.placements) EXPECT_TRUE(p.positions.allFinite());
  EXPECT_GE(BehaviourPurity(flies, result), 0.9);
  EXPECT_GE(CrossFlyAgreement(flies, result), 0.4);  // chance 0.2; measured 0.83
}

TEST(ApplyMap, NewFliesLandInTheirBehavioursRegions) {
  const auto flies = Flies(1, 500);
  const EmbedResult map = BuildMap(Streams(flies), FastOptions());
  // Through the files, as `df3d embed --apply` reads them.
  testing::TempDir dir;
  WriteBehaviourMap(dir.path() / "map", map.map, {"angles", JointAngleNames(), {}});
  MapFeatures features;
  const BehaviourMap loaded = ReadBehaviourMap(dir.path() / "map", &features);
  EXPECT_EQ(features.names, JointAngleNames());
  EXPECT_EQ(loaded.training, map.map.training);
  EXPECT_TRUE((loaded.regions == map.map.regions).all());
  const auto others = Flies(11, 300);
  const EmbedResult placed = ApplyMap(loaded, Streams(others), FastOptions());
  EXPECT_GE(BehaviourPurity(others, placed, &map, &flies), 0.85);
}

TEST(BuildMap, BadInputIsNamed) {
  const EmbedOptions options = FastOptions();
  EXPECT_THAT([&] { BuildMap({}, options); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("no recordings")));
  auto flies = Flies(1, 50);
  flies[1].stream.traces.conservativeResize(Eigen::NoChange, 30);
  EXPECT_THAT(
      [&] { BuildMap(Streams(flies), options); },
      ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("backward_2: 30 features per frame")));
  auto blank = Flies(1, 50);
  for (auto& f : blank) f.stream.traces.setConstant(std::nan(""));
  EXPECT_THAT([&] { BuildMap(Streams(blank), options); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("0 frames with data")));
  testing::TempDir dir;
  EXPECT_THAT([&] { ReadBehaviourMap(dir.path(), nullptr); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("no map.json")));
  std::ofstream(dir.path() / "map.json") << "{\"format\": \"something-else\", \"version\": 1}";
  EXPECT_THAT([&] { ReadBehaviourMap(dir.path(), nullptr); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("expected df3d-behaviour-map")));
}

}  // namespace
}  // namespace df3d
