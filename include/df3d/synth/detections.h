// 2D detections of the synthetic fly without a network, for testing the later stages alone:
// noisy points, or heatmap candidates with realistic distractors, exactly as pose2d writes them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "df3d/geometry/rig.h"
#include "df3d/geometry/skeleton.h"
#include "df3d/io/points2d.h"

namespace df3d::synth {

// Ground truth in 2D: every frame x camera (rig order) x joint.
struct Truth2D {
  int frames = 0;
  int cameras = 0;
  int joints = 0;
  std::vector<Eigen::Vector2d> pixel;
  std::vector<std::uint8_t> visible;

  std::size_t Index(int frame, int camera, int joint) const {
    return (static_cast<std::size_t>(frame) * cameras + camera) * joints + joint;
  }
};

struct NoisyOptions {
  double noise_px = 1.0;       // Gaussian pixel noise of a good detection
  double outlier_rate = 0.05;  // detections 40-150 px off
  double swap_rate = 0.02;     // detections of the mirror-image joint (left/right swaps)
  double missing_rate = 0.03;  // visible joints not reported
};

// Rows only where the joint is visible; camera = rig camera id.
std::vector<Detection2D> NoisyDetections(const Truth2D& truth, const Rig& rig, const Skeleton& skeleton,
                                         const NoisyOptions& options, std::uint64_t seed);

struct CandidateOptions {
  int peaks = 10;                   // K, peaks kept per heatmap
  double noise_px = 1.0;            // localisation noise of the true peak (4x when occluded)
  double distal_wrong_rate = 0.15;  // tibia_tarsus and tarsus_tip: a distractor wins the argmax
  double middle_wrong_rate = 0.05;  // femur_tibia
  double proximal_wrong_rate = 0.01;
};

// float32 (cameras, frames, joints, K, 3): x, y, value, strongest first; NaN where the camera
// does not see the joint (rig's `sees`) or past the last peak. Cameras in rig order.
struct Candidates {
  std::vector<std::size_t> shape;
  std::vector<float> values;
};

Candidates MakeCandidates(const Truth2D& truth, const Rig& rig, const Skeleton& skeleton,
                          const CandidateOptions& options, std::uint64_t seed);

// Candidate 0 of every heatmap: what pose2d writes as points2d.csv.
std::vector<Detection2D> ArgmaxDetections(const Candidates& candidates, const Rig& rig);

}  // namespace df3d::synth
