// Pictorial structures (paper, "3D pose correction", Eq. 8): per frame, the most probable 3D pose
// given every camera's heatmap candidates, by exact max-sum message passing on the skeleton.
//
//   1. 3D hypotheses per joint: the strongest candidates of every pair of cameras that see it,
//      triangulated; deduplicated and capped.
//   2. Unary term of a hypothesis X: over the cameras that see the joint, the log heatmap
//      likelihood at X's projection, from the nearest candidate: value * exp(-d^2 / 2 sigma^2),
//      floored (a camera that cannot see the joint contributes a constant).
//   3. Pairwise term of a bone: the log of its length prior (priors.h).
//   4. The skeleton's bones form a forest: leaves-to-root messages (O(k^2) per edge), then
//      backtracking gives the exact MAP pose.
//   5. Each chosen point snaps to the nearest candidate within snap_px in each camera (the
//      corrected 2D detections) and is triangulated again from them.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "df3d/correct/candidates.h"
#include "df3d/correct/priors.h"
#include "df3d/geometry/camera.h"
#include "df3d/geometry/rig.h"
#include "df3d/geometry/skeleton.h"
#include "df3d/geometry/triangulation.h"

namespace df3d {

struct PictorialOptions {
  int pair_candidates = 3;       // strongest candidates per camera combined into hypotheses
  int max_hypotheses = 16;       // per joint, after deduplication
  double dedup_distance = 0.01;  // world units: closer hypotheses are one
  double sigma_px = 4.0;         // spread of a heatmap peak
  double floor = 0.02;           // likelihood where no candidate is near
  double bone_weight = 1.0;      // weight of the pairwise terms
  double snap_px = 12.0;         // a camera's corrected detection: the candidate this close to the pose
};

// One frame's corrected pose.
struct CorrectedFrame {
  // Per joint: found, position, mean reprojection error over the snapped cameras, cameras used.
  std::vector<char> ok;
  std::vector<Eigen::Vector3d> position;
  std::vector<double> error_px;
  std::vector<double> score;
  std::vector<int> ncams;
  // Per (camera, joint), camera-major: the chosen candidate index (-1: none within snap_px,
  // -2: the camera does not see the joint or has no candidates) and the corrected pixel.
  std::vector<int> chosen;
  std::vector<Eigen::Vector2f> pixel;
};

class PictorialStructures {
 public:
  // `cameras` in the rig's order; `visible(c, j)`: camera c can see joint j.
  PictorialStructures(const CameraGroup& cameras, const VisibilityMask& visible, const Skeleton& skeleton,
                      std::vector<BonePrior> priors, const PictorialOptions& options);

  // Thread-safe.
  CorrectedFrame Solve(const CandidateArray& candidates, int frame) const;

 private:
  struct Edge {
    int parent, child;
    const BonePrior* prior;  // nullptr: no prior (the edge still orders the tree)
  };
  CameraGroup cameras_;
  VisibilityMask visible_;
  const Skeleton* skeleton_;
  std::vector<BonePrior> priors_;
  PictorialOptions options_;
  Triangulator triangulator_;  // linear, for the hypotheses
  Triangulator refiner_;       // refined, for the final points
  std::vector<Eigen::Matrix3d> rotation_;
  std::vector<char> distorted_;  // per camera: any non-zero distortion coefficient
  // Bones between joints, both directions, for building each frame's forest.
  std::vector<std::vector<std::pair<int, const BonePrior*>>> neighbours_;
};

}  // namespace df3d
