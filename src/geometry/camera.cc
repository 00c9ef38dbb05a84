#include "df3d/geometry/camera.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

namespace df3d {

Eigen::Matrix3d Camera::CalibrationMatrix() const {
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k(0, 0) = intrinsics[0];
  k(1, 1) = intrinsics[1];
  k(0, 2) = intrinsics[2];
  k(1, 2) = intrinsics[3];
  return k;
}

Eigen::Matrix3d Camera::RotationMatrix() const { return RodriguesToMatrix(rotation); }

Eigen::Vector3d Camera::Center() const { return -(RotationMatrix().transpose() * translation); }

Eigen::Matrix<double, 3, 4> Camera::ProjectionMatrix() const {
  Eigen::Matrix<double, 3, 4> rt;
  rt.leftCols<3>() = RotationMatrix();
  rt.col(3) = translation;
  return CalibrationMatrix() * rt;
}

Eigen::Vector3d Camera::WorldToCamera(const Eigen::Vector3d& point) const {
  Eigen::Vector3d out;
  RotatePoint(rotation.data(), point.data(), out.data());
  return out + translation;
}

Eigen::Vector2d Camera::Project(const Eigen::Vector3d& point) const {
  Eigen::Vector2d pixel;
  ProjectPoint(rotation.data(), translation.data(), intrinsics.data(), distortion_model, distortion.data(),
               point.data(), pixel.data());
  return pixel;
}

Eigen::Vector2d Camera::DistortNormalized(const Eigen::Vector2d& normalized) const {
  Eigen::Vector2d out;
  Distort(distortion_model, distortion.data(), normalized.x(), normalized.y(), &out.x(), &out.y());
  return out;
}

Eigen::Vector2d Camera::UndistortNormalized(const Eigen::Vector2d& distorted) const {
  Eigen::Vector2d estimate = distorted;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const Eigen::Vector2d residual = DistortNormalized(estimate) - distorted;
    if (residual.squaredNorm() < 1e-30) break;
    const Eigen::Vector2d step = DistortionJacobian(estimate).partialPivLu().solve(residual);
    estimate -= step;
    if (step.squaredNorm() < 1e-32) break;
  }
  return estimate;
}

Eigen::Matrix2d Camera::DistortionJacobian(const Eigen::Vector2d& normalized) const {
  const double x = normalized.x(), y = normalized.y();
  const double r2 = x * x + y * y;
  const auto& k = distortion;
  Eigen::Matrix2d j;
  if (distortion_model == DistortionModel::kRadialXY) {
    const double gx = k[0] + 2.0 * k[1] * r2, gy = k[2] + 2.0 * k[3] * r2;       // d(radial)/d(r2)
    j << 1.0 + k[0] * r2 + k[1] * r2 * r2 + 2.0 * x * x * gx, 2.0 * x * y * gx,  //
        2.0 * x * y * gy, 1.0 + k[2] * r2 + k[3] * r2 * r2 + 2.0 * y * y * gy;
    return j;
  }
  // OpenCV: k1, k2, p1, p2, k3.
  const double radial = 1.0 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2;
  const double g = k[0] + 2.0 * k[1] * r2 + 3.0 * k[4] * r2 * r2;  // d(radial)/d(r2)
  const double p1 = k[2], p2 = k[3];
  j << radial + 2.0 * x * x * g + 2.0 * p1 * y + 6.0 * p2 * x,
      2.0 * x * y * g + 2.0 * p1 * x + 2.0 * p2 * y,  //
      2.0 * x * y * g + 2.0 * p1 * x + 2.0 * p2 * y, radial + 2.0 * y * y * g + 6.0 * p1 * y + 2.0 * p2 * x;
  return j;
}

Eigen::Vector2d Camera::PixelToNormalized(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - intrinsics[2]) / intrinsics[0],
                                  (pixel.y() - intrinsics[3]) / intrinsics[1]);
  return UndistortNormalized(distorted);
}

Eigen::Vector2d Camera::UndistortPixel(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d n = PixelToNormalized(pixel);
  return {intrinsics[0] * n.x() + intrinsics[2], intrinsics[1] * n.y() + intrinsics[3]};
}

Eigen::Matrix3d RodriguesToMatrix(const Eigen::Vector3d& rotation) {
  const double theta = rotation.norm();
  if (theta < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(theta, rotation / theta).toRotationMatrix();
}

Eigen::Vector3d MatrixToRodrigues(const Eigen::Matrix3d& matrix) {
  const Eigen::AngleAxisd angle_axis(matrix);
  return angle_axis.angle() * angle_axis.axis();
}

const Camera* CameraGroup::Find(int id) const {
  for (const auto& camera : cameras) {
    if (camera.id == id) return &camera;
  }
  return nullptr;
}

}  // namespace df3d
