#include "df3d/geometry/triangulation.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <stdexcept>
#include <string>

namespace df3d {
namespace {

// Below this ratio of det(A) to its scale the normal equations are singular: the rays are
// parallel to within ~0.01 degrees.
constexpr double kMinConditioning = 1e-12;

double Weight(const TriangulationOptions& options, double score) {
  if (!options.weight_by_score) return 1.0;
  return std::isfinite(score) && score > 1e-3 ? score : 1e-3;
}

}  // namespace

Triangulator::Triangulator(const CameraGroup& cameras, const TriangulationOptions& options)
    : cameras_(cameras), options_(options) {
  poses_.reserve(cameras_.cameras.size());
  for (const Camera& camera : cameras_.cameras) {
    bool distorted = false;
    for (const double k : camera.distortion) distorted |= (k != 0.0);
    poses_.push_back({camera.RotationMatrix(), camera.translation, distorted});
  }
}

Eigen::Vector2d Triangulator::Normalize(const PointObservation& observation) const {
  const Camera& camera = cameras_.cameras[observation.camera];
  if (poses_[observation.camera].distorted) return camera.PixelToNormalized(observation.pixel);
  return {(observation.pixel.x() - camera.intrinsics[2]) / camera.intrinsics[0],
          (observation.pixel.y() - camera.intrinsics[3]) / camera.intrinsics[1]};
}

double Triangulator::ReprojectionError(const Eigen::Vector3d& point,
                                       const PointObservation& observation) const {
  const Camera& camera = cameras_.cameras[observation.camera];
  const Pose& pose = poses_[observation.camera];
  const Eigen::Vector3d p = pose.rotation * point + pose.translation;
  Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
  if (pose.distorted) n = camera.DistortNormalized(n);
  const Eigen::Vector2d pixel(camera.intrinsics[0] * n.x() + camera.intrinsics[2],
                              camera.intrinsics[1] * n.y() + camera.intrinsics[3]);
  if (!(p.z() > 0.0)) return std::numeric_limits<double>::infinity();
  return (pixel - observation.pixel).norm();
}

bool Triangulator::Solve(std::span<const PointObservation> observations, const Eigen::Vector2d* normalized,
                         const double* weights, std::uint32_t mask, Eigen::Vector3d* point) const {
  // Linear: each camera gives u (r3.X + tz) = r1.X + tx and v (r3.X + tz) = r2.X + ty.
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  int used = 0;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    if (!(mask >> i & 1u)) continue;
    const Pose& pose = poses_[observations[i].camera];
    const Eigen::Vector2d& m = normalized[i];
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::RowVector3d a = m[axis] * pose.rotation.row(2) - pose.rotation.row(axis);
      const double b = pose.translation[axis] - m[axis] * pose.translation.z();
      ata.noalias() += weights[i] * a.transpose() * a;
      atb.noalias() += weights[i] * b * a.transpose();
    }
    ++used;
  }
  if (used < 2) return false;
  const double scale = ata.trace() / 3.0;
  if (!(ata.determinant() > kMinConditioning * scale * scale * scale)) return false;
  Eigen::Vector3d x = ata.llt().solve(atb);

  // Gauss-Newton on the (undistorted) reprojection error, in pixels.
  for (int iteration = 0; iteration < options_.refine_iterations; ++iteration) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < observations.size(); ++i) {
      if (!(mask >> i & 1u)) continue;
      const Pose& pose = poses_[observations[i].camera];
      const Camera& camera = cameras_.cameras[observations[i].camera];
      const double f = 0.5 * (camera.intrinsics[0] + camera.intrinsics[1]);
      const Eigen::Vector3d p = pose.rotation * x + pose.translation;
      if (!(p.z() > 0.0)) return false;
      const double inv_z = 1.0 / p.z();
      Eigen::Matrix<double, 2, 3> d_projection;
      d_projection << inv_z, 0.0, -p.x() * inv_z * inv_z, 0.0, inv_z, -p.y() * inv_z * inv_z;
      const Eigen::Matrix<double, 2, 3> j = f * d_projection * pose.rotation;
      const Eigen::Vector2d r = f * (Eigen::Vector2d(p.x() * inv_z, p.y() * inv_z) - normalized[i]);
      jtj.noalias() += weights[i] * j.transpose() * j;
      jtr.noalias() += weights[i] * j.transpose() * r;
    }
    const Eigen::Vector3d step = jtj.llt().solve(jtr);
    if (!step.allFinite()) break;
    x -= step;
    if (step.squaredNorm() < 1e-24 * (1.0 + x.squaredNorm())) break;
  }
  for (std::size_t i = 0; i < observations.size(); ++i) {
    if (!(mask >> i & 1u)) continue;
    const Pose& pose = poses_[observations[i].camera];
    if (!(pose.rotation.row(2).dot(x) + pose.translation.z() > 0.0)) return false;
  }
  *point = x;
  return x.allFinite();
}

bool Triangulator::TriangulateNormalized(std::span<const PointObservation> observations,
                                         std::span<const Eigen::Vector2d> normalized,
                                         Eigen::Vector3d* point) const {
  const int n = static_cast<int>(observations.size());
  if (n > kMaxTriangulationCameras || normalized.size() != observations.size()) {
    throw std::invalid_argument("TriangulateNormalized: " + std::to_string(n) + " observations, " +
                                std::to_string(normalized.size()) + " normalised points");
  }
  double weights[kMaxTriangulationCameras];
  for (int i = 0; i < n; ++i) weights[i] = Weight(options_, observations[i].score);
  const std::uint32_t all = n == 32 ? ~0u : (1u << n) - 1u;
  return Solve(observations, normalized.data(), weights, all, point);
}

TriangulatedPoint Triangulator::Triangulate(std::span<const PointObservation> observations) const {
  const int n = static_cast<int>(observations.size());
  if (n > kMaxTriangulationCameras) {
    throw std::invalid_argument("Triangulate: " + std::to_string(n) + " observations, at most " +
                                std::to_string(kMaxTriangulationCameras));
  }
  Eigen::Vector2d normalized[kMaxTriangulationCameras];
  double weights[kMaxTriangulationCameras];
  for (int i = 0; i < n; ++i) {
    if (observations[i].camera < 0 || observations[i].camera >= static_cast<int>(poses_.size())) {
      throw std::invalid_argument("Triangulate: camera index " + std::to_string(observations[i].camera) +
                                  " out of range");
    }
    normalized[i] = Normalize(observations[i]);
    weights[i] = Weight(options_, observations[i].score);
  }

  TriangulatedPoint result;
  const std::uint32_t all = n == 32 ? ~0u : (1u << n) - 1u;
  Eigen::Vector3d x;
  bool ok = Solve(observations, normalized, weights, all, &x);
  std::uint32_t mask = all;

  const double threshold = options_.subset_threshold_px;
  auto worst_error = [&](const Eigen::Vector3d& point, std::uint32_t m) {
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
      if (m >> i & 1u) worst = std::max(worst, ReprojectionError(point, observations[i]));
    }
    return worst;
  };
  if (threshold > 0.0 && (!ok || worst_error(x, all) > threshold)) {
    // Consensus over pairs: the pair whose point most detections agree with.
    int best_count = 1;
    double best_sum = 0.0;
    std::uint32_t best_mask = 0;
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        Eigen::Vector3d candidate;
        if (!Solve(observations, normalized, weights, (1u << a) | (1u << b), &candidate)) continue;
        int count = 0;
        double sum = 0.0;
        std::uint32_t inliers = 0;
        for (int i = 0; i < n; ++i) {
          const double e = ReprojectionError(candidate, observations[i]);
          if (e <= threshold) {
            ++count;
            sum += e;
            inliers |= 1u << i;
          }
        }
        if (count > best_count || (count == best_count && count >= 2 && sum < best_sum)) {
          best_count = count;
          best_sum = sum;
          best_mask = inliers;
        }
      }
    }
    ok = best_count >= 2 && Solve(observations, normalized, weights, best_mask, &x);
    mask = best_mask;
  }
  if (!ok) return result;

  result.ok = true;
  result.position = x;
  result.used = mask;
  double error = 0.0, score = 0.0;
  for (int i = 0; i < n; ++i) {
    if (!(mask >> i & 1u)) continue;
    error += ReprojectionError(x, observations[i]);
    score += observations[i].score;
    ++result.num_used;
  }
  result.error_px = error / result.num_used;
  result.score = score / result.num_used;
  return result;
}

}  // namespace df3d
