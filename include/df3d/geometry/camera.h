// One calibrated camera: intrinsics, distortion and pose, with the model of projection.h.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "df3d/geometry/projection.h"

namespace df3d {

struct Camera {
  // Camera id (the c of cam_{c} and camera_{c}_img_{i}).
  int id = 0;
  // Name as a calibration file stores it.
  std::string name;
  // Image size in pixels.
  int width = 0;
  int height = 0;
  // fx, fy, cx, cy in pixels.
  Eigen::Vector4d intrinsics = Eigen::Vector4d(1.0, 1.0, 0.0, 0.0);
  DistortionModel distortion_model = DistortionModel::kOpenCV;
  // Coefficients of `distortion_model` (see projection.h); zeros = no distortion.
  std::array<double, kNumDistortionCoefficients> distortion{};
  // World-to-camera pose: x_cam = R(rotation) * X + translation; rotation is a Rodrigues vector.
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Matrix3d CalibrationMatrix() const;
  Eigen::Matrix3d RotationMatrix() const;
  // Centre of projection in world coordinates.
  Eigen::Vector3d Center() const;
  // K [R | t], for linear triangulation of undistorted pixels.
  Eigen::Matrix<double, 3, 4> ProjectionMatrix() const;

  Eigen::Vector3d WorldToCamera(const Eigen::Vector3d& point) const;
  // Distorted pixel of a world point.
  Eigen::Vector2d Project(const Eigen::Vector3d& point) const;

  Eigen::Vector2d DistortNormalized(const Eigen::Vector2d& normalized) const;
  // d DistortNormalized / d normalized.
  Eigen::Matrix2d DistortionJacobian(const Eigen::Vector2d& normalized) const;
  // Inverse of DistortNormalized, by Newton's method (exact to ~1e-12 inside the image).
  Eigen::Vector2d UndistortNormalized(const Eigen::Vector2d& distorted) const;
  // Undistorted normalised coordinates of a (distorted) pixel.
  Eigen::Vector2d PixelToNormalized(const Eigen::Vector2d& pixel) const;
  // Where the pixel would be without distortion.
  Eigen::Vector2d UndistortPixel(const Eigen::Vector2d& pixel) const;
};

// Rodrigues vector <-> rotation matrix.
Eigen::Matrix3d RodriguesToMatrix(const Eigen::Vector3d& rotation);
Eigen::Vector3d MatrixToRodrigues(const Eigen::Matrix3d& matrix);

// The cameras of one calibration, ids ascending.
struct CameraGroup {
  std::vector<Camera> cameras;
  // Free-form [metadata] of the calibration file, kept as "key = value" TOML lines.
  std::vector<std::pair<std::string, std::string>> metadata;

  // Camera with `id`, or nullptr.
  const Camera* Find(int id) const;
};

}  // namespace df3d
