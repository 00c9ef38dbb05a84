// Bundle adjustment of the cameras with the fly as the calibration target (paper, Eq. 6-7).
//
// Variables: per camera 3 rotations and 3 translations (+ its distortion, + optionally its
// intrinsics); one 3D point per (frame, joint) seen by two or more trusted detections, shared by
// every camera. What is known of a tethered fly can be added: joints that do not move (one point
// for the whole recording), bones of constant length (one length per bone, the same for left and
// right), and mirror symmetry of the static joints about a plane. The gauge is fixed by holding
// one camera's pose and the cameras' mean distance from it.
//
// Ceres, Levenberg-Marquardt with DENSE_SCHUR: the per-frame points are eliminated first (a
// frame's joints connected by bones form one block), leaving a small dense system in the cameras
// and the recording-wide variables.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "df3d/calibrate/observations.h"
#include "df3d/geometry/camera.h"
#include "df3d/geometry/skeleton.h"

namespace df3d {

struct BundleAdjustmentOptions {
  // Scale of the Huber loss on each detection's reprojection error, pixels.
  double huber_px = 20.0;
  // Refine each camera's distortion (the paper's radial model with separate x/y coefficients).
  bool refine_distortion = true;
  // Refine each camera's focal lengths (usually known; off by default). The principal point stays:
  // at f = 16,000 px moving it is indistinguishable from turning the camera.
  bool refine_intrinsics = false;
  // Zero-mean Gaussian prior on the distortion coefficients (their standard deviation): on a
  // telephoto rig distortion is barely observable, and this keeps it from absorbing noise.
  double distortion_sigma = 1.0;
  // Camera index whose pose is held (-1: the camera with the most trusted detections).
  int reference_camera = -1;
  // Joints that stay put for the whole recording (a tethered fly's body-coxa joints).
  std::vector<int> static_joints;
  // Bones keep their length: residual (|a - b| - L) / bone_sigma, one L per bone for the whole
  // recording (world units); 0 = no prior.
  double bone_sigma = 0.0;
  // Left and right are mirror images: bones and their mirror images share one length, and each
  // pair of mirrored static joints is mirrored by one plane (residuals / symmetry_sigma, world
  // units); 0 = no prior.
  double symmetry_sigma = 0.0;
  // Solver.
  int max_iterations = 50;
  double function_tolerance = 1e-6;
  int threads = 0;  // 0 = every core
};

struct BundleAdjustmentSummary {
  std::string termination;  // Ceres' termination type and message
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double seconds = 0.0;
  int residuals = 0;  // reprojection residual blocks
  int points = 0;     // 3D points adjusted (per-frame and static)
  int reference_camera = -1;
  std::vector<int> cameras_adjusted;  // camera indices with trusted detections
  bool usable = false;                // Ceres found a usable solution
};

// Adjusts `cameras` (in place) to the trusted observations of `set`, starting from `points`
// (one per track; tracks that are not ok are left out). Throws InputError if no camera has trusted
// detections of points seen twice, or if the trusted detections leave the geometry degenerate.
BundleAdjustmentSummary AdjustBundle(const ObservationSet& set, std::span<const TriangulatedPoint> points,
                                     const Skeleton& skeleton, const BundleAdjustmentOptions& options,
                                     CameraGroup* cameras);

// The distortion model bundle adjustment refines: OpenCV coefficients with only k1, k2 become the
// paper's radial model with the same coefficients for x and y (exactly the same projection);
// other cameras keep theirs.
void UseRadialModel(CameraGroup* cameras);

}  // namespace df3d
