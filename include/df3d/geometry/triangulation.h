// Triangulation of one 3D point from its 2D detections in several calibrated cameras.
//
// Linear (DLT) on undistorted normalised coordinates, optionally weighted (by detection score),
// then Gauss-Newton refinement of the reprojection error; optionally the best subset of cameras,
// chosen by consensus over every pair (for detections with outliers). Allocation-free: one
// Triangulator serves any number of points from any number of threads.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "df3d/geometry/camera.h"

namespace df3d {

inline constexpr int kMaxTriangulationCameras = 32;

struct TriangulationOptions {
  // Gauss-Newton steps on the reprojection error after the linear solution (0: linear only).
  int refine_iterations = 3;
  // Weight each detection's equations by its score (scores <= 0 count as a small weight).
  bool weight_by_score = true;
  // Best-subset triangulation: if > 0 and the point reprojects worse than this (pixels) in some
  // camera, every pair of cameras is tried and the one that most cameras agree with (error below
  // this) wins; the point is then triangulated from those cameras only.
  double subset_threshold_px = 0.0;
};

// One detection: which camera (index into the Triangulator's cameras), where, how sure.
struct PointObservation {
  int camera = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // distorted pixel, as detected
  double score = 1.0;
};

struct TriangulatedPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  // Mean reprojection error (pixels) over the cameras used.
  double error_px = std::numeric_limits<double>::quiet_NaN();
  // Mean score of the detections used.
  double score = std::numeric_limits<double>::quiet_NaN();
  // Cameras used (bit i: observation i of the input).
  std::uint32_t used = 0;
  int num_used = 0;
  // False when fewer than two cameras are usable, the rays are (nearly) parallel or the point lies
  // behind a camera; position is then NaN.
  bool ok = false;
};

class Triangulator {
 public:
  explicit Triangulator(const CameraGroup& cameras, const TriangulationOptions& options = {});

  // Throws std::invalid_argument for more than kMaxTriangulationCameras observations or an
  // unknown camera index.
  TriangulatedPoint Triangulate(std::span<const PointObservation> observations) const;

  // The same from detections whose undistorted normalised coordinates (Normalize) are known: no
  // undistortion, no best subset. False where Triangulate would not be ok.
  bool TriangulateNormalized(std::span<const PointObservation> observations,
                             std::span<const Eigen::Vector2d> normalized, Eigen::Vector3d* point) const;

  // Undistorted normalised coordinates of a detection.
  Eigen::Vector2d Normalize(const PointObservation& observation) const;
  // Reprojection error (pixels, with distortion) of `point` for one detection.
  double ReprojectionError(const Eigen::Vector3d& point, const PointObservation& observation) const;

  const CameraGroup& cameras() const { return cameras_; }
  const TriangulationOptions& options() const { return options_; }

 private:
  struct Pose {
    Eigen::Matrix3d rotation;
    Eigen::Vector3d translation;
    bool distorted = false;
  };
  // Linear + refined point from the observations whose bit is set in `mask`.
  bool Solve(std::span<const PointObservation> observations, const Eigen::Vector2d* normalized,
             const double* weights, std::uint32_t mask, Eigen::Vector3d* point) const;

  CameraGroup cameras_;
  std::vector<Pose> poses_;
  TriangulationOptions options_;
};

}  // namespace df3d
