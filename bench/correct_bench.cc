// Pictorial structures on synthetic heatmap candidates with realistic distractors (the same
// joint of the other side, a neighbouring leg, a point along the leg): how many wrong argmax
// detections it corrects, how many right ones it breaks, the 3D error per joint type against
// plain triangulation of the argmax, and frames per second.
//
//   df3d_correct_bench [FRAMES [SEED [section.key=value ...]]]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "df3d/correct/correct.h"
#include "df3d/synth/recording.h"

namespace {

using namespace df3d;

// "RF_tibia_tarsus" -> "tibia_tarsus", "L_stripe_2" -> "stripe".
std::string JointType(const std::string& name) {
  const std::string type = name.substr(name.find('_') + 1);
  return type.rfind("stripe", 0) == 0 ? "stripe" : type;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 900;
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  const Skeleton& skeleton = setup.skeleton;
  const synth::Recording rec = synth::MakeRecording(setup, synth::Behaviour::kForward, frames, seed);
  const synth::Candidates made = synth::MakeCandidates(rec.truth, setup.rig, skeleton, {}, seed);
  const CandidateArray candidates(static_cast<int>(made.shape[0]), static_cast<int>(made.shape[1]),
                                  static_cast<int>(made.shape[2]), static_cast<int>(made.shape[3]),
                                  made.values);
  Config config;
  for (int i = 3; i < argc; ++i) config.Set(argv[i]);
  const CorrectOptions options = CorrectOptionsFromConfig(config);
  Correct(candidates, rec.true_cameras, setup, options);  // warm-up
  const auto start = std::chrono::steady_clock::now();
  const CorrectionResult result = Correct(candidates, rec.true_cameras, setup, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // 2D: argmax against truth, and what correct chose.
  std::map<std::tuple<int, int, int>, Eigen::Vector2d> chosen;
  for (const auto& d : result.corrected)
    chosen[{d.frame, setup.rig.CameraIndex(d.camera), d.joint}] = {d.x, d.y};
  long wrong = 0, fixed = 0, wrong_dropped = 0, right = 0, broken = 0, right_dropped = 0;
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < candidates.cameras(); ++c) {
      for (int j = 0; j < candidates.joints(); ++j) {
        if (candidates.Count(c, f, j) == 0) continue;
        const float* p = candidates.Peaks(c, f, j);
        const Eigen::Vector2d truth = rec.truth.pixel[rec.truth.Index(f, c, j)];
        const bool argmax_right = (Eigen::Vector2d(p[0], p[1]) - truth).norm() <= 35.0;
        const auto it = chosen.find({f, c, j});
        const bool dropped = it == chosen.end();
        const bool now_right = !dropped && (it->second - truth).norm() <= 35.0;
        if (argmax_right) {
          ++right;
          broken += !dropped && !now_right;
          right_dropped += dropped;
        } else {
          ++wrong;
          fixed += now_right;
          wrong_dropped += dropped;
        }
      }
    }
  }
  std::printf("synthetic fly, %d frames, seed %llu: %ld heatmaps, argmax wrong (> 35 px) in %ld (%.1f %%)\n",
              frames, static_cast<unsigned long long>(seed), wrong + right, wrong,
              100.0 * wrong / (wrong + right));
  std::printf("%-40s %10s\n", "measure", "value");
  std::printf("%-40s %9.2f%%\n", "wrong argmax corrected", 100.0 * fixed / std::max(1L, wrong));
  std::printf("%-40s %9.2f%%\n", "wrong argmax dropped (no row)",
              100.0 * wrong_dropped / std::max(1L, wrong));
  std::printf("%-40s %9.3f%%\n", "right argmax broken (now > 35 px)", 100.0 * broken / std::max(1L, right));
  std::printf("%-40s %9.3f%%\n", "right argmax dropped (no row)",
              100.0 * right_dropped / std::max(1L, right));
  std::printf("%-40s %10.0f\n", "frames per second", frames / seconds);
  std::printf("%-40s %10zu\n", "flagged frames", result.flagged.size());

  // 3D: per joint type, median error of plain triangulation of the argmax and of the correction.
  const Triangulator plain(rec.true_cameras);
  std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> errors;
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      std::vector<PointObservation> obs;
      for (int c = 0; c < candidates.cameras(); ++c) {
        if (!setup.visible(c, j) || candidates.Count(c, f, j) == 0) continue;
        const float* p = candidates.Peaks(c, f, j);
        obs.push_back({c, {p[0], p[1]}, p[2]});
      }
      const auto t = plain.Triangulate(obs);
      if (!t.ok || !result.points.ncams(f, j)) continue;
      const Eigen::Vector3d& truth = rec.keypoints[f][j];
      auto& e = errors[JointType(skeleton.joint_name(j))];
      e.first.push_back((t.position - truth).norm());
      e.second.push_back((result.points.Position(f, j) - truth).norm());
    }
  }
  std::printf("\n%-16s %14s %14s %14s %14s\n", "joint type", "argmax median", "correct median", "argmax mean",
              "correct mean");
  for (auto& [type, e] : errors) {
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    auto mean = [](const std::vector<double>& v) {
      double s = 0.0;
      for (const double x : v) s += x;
      return s / v.size();
    };
    std::printf("%-16s %14.4f %14.4f %14.4f %14.4f\n", type.c_str(), median(e.first), median(e.second),
                mean(e.first), mean(e.second));
  }
  return 0;
}
