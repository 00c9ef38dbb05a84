#include "df3d/calibrate/evaluate.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "df3d/util/error.h"
#include "df3d/util/stats.h"

namespace df3d {
namespace {

double MedianErrorAfterFit(const std::vector<Eigen::Vector3d>& estimated,
                           const std::vector<Eigen::Vector3d>& truth) {
  if (estimated.size() < 3) return std::numeric_limits<double>::quiet_NaN();
  const Similarity s = FitSimilarity(estimated, truth);
  std::vector<double> errors;
  for (std::size_t i = 0; i < estimated.size(); ++i)
    errors.push_back((s.Apply(estimated[i]) - truth[i]).norm());
  return Median(errors);
}

}  // namespace

Similarity FitSimilarity(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to) {
  DF3D_CHECK(from.size() == to.size() && from.size() >= 3);
  Eigen::Matrix3Xd a(3, from.size()), b(3, to.size());
  for (std::size_t i = 0; i < from.size(); ++i) {
    a.col(i) = from[i];
    b.col(i) = to[i];
  }
  const Eigen::Matrix4d t = Eigen::umeyama(a, b, true);
  Similarity s;
  s.scale = t.block<3, 3>(0, 0).col(0).norm();
  s.rotation = t.block<3, 3>(0, 0) / s.scale;
  s.translation = t.block<3, 1>(0, 3);
  return s;
}

CalibrationAccuracy EvaluateCalibration(const ObservationSet& set, const CameraGroup& cameras,
                                        const CameraGroup& true_cameras, const Skeleton& skeleton,
                                        const std::vector<std::vector<Eigen::Vector3d>>& truth,
                                        double outlier_px, int threads) {
  DF3D_CHECK(cameras.cameras.size() == true_cameras.cameras.size());
  const Triangulator triangulator(cameras, {.subset_threshold_px = outlier_px});
  const std::vector<TriangulatedPoint> points = TriangulateTracks(set, triangulator, false, threads);

  CalibrationAccuracy accuracy;
  double sum2 = 0.0;
  std::vector<Eigen::Vector3d> est[3], tru[3];  // right, left, whole
  std::vector<char> seen(cameras.cameras.size(), 0);
  for (std::size_t t = 0; t < set.tracks.size(); ++t) {
    if (!points[t].ok) continue;
    const Track& track = set.tracks[t];
    for (int i = 0; i < track.count; ++i) {
      if (!(points[t].used >> i & 1u)) continue;
      const double e = triangulator.ReprojectionError(points[t].position, set.observations[track.begin + i]);
      sum2 += e * e;
      ++accuracy.inliers;
      seen[set.observations[track.begin + i].camera] = 1;
    }
    const Eigen::Vector3d& truth_point = truth.at(track.frame).at(track.joint);
    const int mirror = skeleton.mirror()[track.joint];
    if (mirror != track.joint) {
      const int side = mirror > track.joint ? 0 : 1;
      est[side].push_back(points[t].position);
      tru[side].push_back(truth_point);
    }
    est[2].push_back(points[t].position);
    tru[2].push_back(truth_point);
  }
  accuracy.inlier_rmse_px = accuracy.inliers > 0 ? std::sqrt(sum2 / accuracy.inliers) : 0.0;
  accuracy.right_median = MedianErrorAfterFit(est[0], tru[0]);
  accuracy.left_median = MedianErrorAfterFit(est[1], tru[1]);
  accuracy.whole_median = MedianErrorAfterFit(est[2], tru[2]);
  if (est[2].size() >= 3) {
    const Similarity s = FitSimilarity(est[2], tru[2]);
    for (std::size_t c = 0; c < cameras.cameras.size(); ++c) {
      if (!seen[c]) continue;
      const Camera& camera = cameras.cameras[c];
      const Camera& true_camera = true_cameras.cameras[c];
      accuracy.max_centre_error =
          std::max(accuracy.max_centre_error, (s.Apply(camera.Center()) - true_camera.Center()).norm());
      // Aligned world-to-camera rotation: R s.R^T.
      const Eigen::Matrix3d aligned = camera.RotationMatrix() * s.rotation.transpose();
      const Eigen::AngleAxisd difference(aligned * true_camera.RotationMatrix().transpose());
      accuracy.max_rotation_error_deg =
          std::max(accuracy.max_rotation_error_deg, std::abs(difference.angle()) * 180.0 / M_PI);
    }
  }
  return accuracy;
}

}  // namespace df3d
