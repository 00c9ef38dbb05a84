#include "df3d/calibrate/prune.h"

#include <Eigen/Geometry>
#include <cmath>

namespace df3d {
namespace {

// Distance (in normalised coordinates) of m_b from the epipolar line of m_a in camera b.
double LineDistance(const Eigen::Matrix3d& essential, const Eigen::Vector2d& m_a,
                    const Eigen::Vector2d& m_b) {
  const Eigen::Vector3d line = essential * m_a.homogeneous();
  return std::abs(line.dot(m_b.homogeneous())) / line.head<2>().norm();
}

// E with m_b^T E m_a = 0 for the relative pose of camera b with respect to camera a.
Eigen::Matrix3d Essential(const Camera& a, const Camera& b) {
  const Eigen::Matrix3d r = b.RotationMatrix() * a.RotationMatrix().transpose();
  const Eigen::Vector3d t = b.translation - r * a.translation;
  Eigen::Matrix3d t_cross;
  t_cross << 0.0, -t.z(), t.y(), t.z(), 0.0, -t.x(), -t.y(), t.x(), 0.0;
  return t_cross * r;
}

double Focal(const Camera& camera) { return 0.5 * (camera.intrinsics[0] + camera.intrinsics[1]); }

}  // namespace

double EpipolarDistance(const Triangulator& triangulator, const PointObservation& a,
                        const PointObservation& b) {
  const Camera& ca = triangulator.cameras().cameras[a.camera];
  const Camera& cb = triangulator.cameras().cameras[b.camera];
  const Eigen::Vector2d ma = triangulator.Normalize(a), mb = triangulator.Normalize(b);
  const double in_b = LineDistance(Essential(ca, cb), ma, mb) * Focal(cb);
  const double in_a = LineDistance(Essential(cb, ca), mb, ma) * Focal(ca);
  return 0.5 * (in_a + in_b);
}

int RejectEpipolarOutliers(const CameraGroup& cameras, const EpipolarTestOptions& options,
                           ObservationSet* set) {
  const int n = static_cast<int>(cameras.cameras.size());
  std::vector<Eigen::Matrix3d> essential(n * n);
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      if (a != b) essential[a * n + b] = Essential(cameras.cameras[a], cameras.cameras[b]);
    }
  }
  const Triangulator triangulator(cameras);
  int rejected = 0;
  std::vector<Eigen::Vector2d> normalized;
  std::vector<int> disagreements;
  for (const Track& track : set->tracks) {
    if (track.count < 2) continue;
    normalized.resize(track.count);
    disagreements.assign(track.count, 0);
    for (int i = 0; i < track.count; ++i)
      normalized[i] = triangulator.Normalize(set->observations[track.begin + i]);
    for (int i = 0; i < track.count; ++i) {
      for (int j = i + 1; j < track.count; ++j) {
        const int a = set->observations[track.begin + i].camera;
        const int b = set->observations[track.begin + j].camera;
        const double d =
            0.5 *
            (LineDistance(essential[a * n + b], normalized[i], normalized[j]) * Focal(cameras.cameras[b]) +
             LineDistance(essential[b * n + a], normalized[j], normalized[i]) * Focal(cameras.cameras[a]));
        if (!(d <= options.threshold_px)) {
          ++disagreements[i];
          ++disagreements[j];
        }
      }
    }
    const int partners = track.count - 1;
    for (int i = 0; i < track.count; ++i) {
      const bool reject = partners == 1 ? disagreements[i] > 0 : 2 * disagreements[i] > partners;
      if (reject && set->inlier[track.begin + i]) {
        set->inlier[track.begin + i] = 0;
        ++rejected;
      }
    }
  }
  return rejected;
}

}  // namespace df3d
