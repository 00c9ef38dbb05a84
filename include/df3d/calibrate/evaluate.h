// Accuracy of a calibration against ground truth (a synthetic fly): reprojection of the trusted
// detections, 3D error of the triangulated joints after a similarity fit (the gauge: a
// calibration from the fly alone is known up to rotation, translation and scale), and where the
// cameras ended up.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "df3d/calibrate/observations.h"
#include "df3d/geometry/skeleton.h"

namespace df3d {

struct Similarity {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d Apply(const Eigen::Vector3d& p) const { return scale * rotation * p + translation; }
};

// Least-squares similarity taking `from` onto `to` (Umeyama); needs 3 or more points.
Similarity FitSimilarity(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to);

struct CalibrationAccuracy {
  // RMSE (px) of the detections a consensus triangulation trusts.
  double inlier_rmse_px = 0.0;
  int inliers = 0;
  // Median 3D error (world units) of the triangulated joints: per side (right: joints whose mirror
  // image has a higher index, left: lower) after a similarity fit of that side alone, and of the
  // whole fly after one fit.
  double right_median = 0.0;
  double left_median = 0.0;
  double whole_median = 0.0;
  // After the whole-fly fit: largest camera-centre error (world units) and rotation error
  // (degrees) over the cameras with detections.
  double max_centre_error = 0.0;
  double max_rotation_error_deg = 0.0;
};

// `truth[frame][joint]` are the true positions; `true_cameras` in the same order as `cameras`.
CalibrationAccuracy EvaluateCalibration(const ObservationSet& set, const CameraGroup& cameras,
                                        const CameraGroup& true_cameras, const Skeleton& skeleton,
                                        const std::vector<std::vector<Eigen::Vector3d>>& truth,
                                        double outlier_px, int threads = 0);

}  // namespace df3d
