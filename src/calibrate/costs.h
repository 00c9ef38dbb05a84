// Cost functions of the bundle adjustment (private to the calibrate module).
#pragma once

#include <ceres/ceres.h>
#include <ceres/jet.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <vector>

#include "df3d/geometry/projection.h"

namespace df3d::internal {

// Reprojection residual (pixels) of one detection. Parameter blocks: the camera's pose (rotation,
// translation: 6), its distortion (5), [its intrinsics (4) if kFreeIntrinsics], and the block of
// 3D points its joint belongs to (3 x joints of the block), the joint at `offset`. Derivatives by
// forward-mode automatic differentiation over the 14 (18) values that matter.
template <bool kFreeIntrinsics>
class ReprojectionCost : public ceres::CostFunction {
 public:
  static constexpr int kJets = 14 + (kFreeIntrinsics ? 4 : 0);

  ReprojectionCost(const Eigen::Vector2d& observed, const Eigen::Vector4d& intrinsics, DistortionModel model,
                   int block_size, int offset)
      : observed_(observed), intrinsics_(intrinsics), model_(model), offset_(offset) {
    set_num_residuals(2);
    auto& sizes = *mutable_parameter_block_sizes();
    sizes = {6, kNumDistortionCoefficients};
    if (kFreeIntrinsics) sizes.push_back(kNumIntrinsics);
    sizes.push_back(block_size);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* pose = parameters[0];
    const double* distortion = parameters[1];
    const double* intrinsics = kFreeIntrinsics ? parameters[2] : intrinsics_.data();
    const int point_block = kFreeIntrinsics ? 3 : 2;
    const double* point = parameters[point_block] + offset_;
    if (jacobians == nullptr) {
      double pixel[2];
      ProjectPoint(pose, pose + 3, intrinsics, model_, distortion, point, pixel);
      residuals[0] = pixel[0] - observed_.x();
      residuals[1] = pixel[1] - observed_.y();
      return std::isfinite(residuals[0]) && std::isfinite(residuals[1]);
    }
    using Jet = ceres::Jet<double, kJets>;
    Jet j_pose[6], j_distortion[kNumDistortionCoefficients], j_intrinsics[kNumIntrinsics], j_point[3];
    for (int i = 0; i < 6; ++i) j_pose[i] = Jet(pose[i], i);
    for (int i = 0; i < kNumDistortionCoefficients; ++i) j_distortion[i] = Jet(distortion[i], 6 + i);
    for (int i = 0; i < 3; ++i) j_point[i] = Jet(point[i], 11 + i);
    for (int i = 0; i < kNumIntrinsics; ++i) {
      j_intrinsics[i] = kFreeIntrinsics ? Jet(intrinsics[i], 14 + i) : Jet(intrinsics[i]);
    }
    Jet pixel[2];
    ProjectPoint(j_pose, j_pose + 3, j_intrinsics, model_, j_distortion, j_point, pixel);
    residuals[0] = pixel[0].a - observed_.x();
    residuals[1] = pixel[1].a - observed_.y();
    if (!std::isfinite(residuals[0]) || !std::isfinite(residuals[1])) return false;
    for (int r = 0; r < 2; ++r) {
      if (jacobians[0] != nullptr) {
        for (int i = 0; i < 6; ++i) jacobians[0][r * 6 + i] = pixel[r].v[i];
      }
      if (jacobians[1] != nullptr) {
        for (int i = 0; i < kNumDistortionCoefficients; ++i) {
          jacobians[1][r * kNumDistortionCoefficients + i] = pixel[r].v[6 + i];
        }
      }
      if (kFreeIntrinsics && jacobians[2] != nullptr) {
        for (int i = 0; i < kNumIntrinsics; ++i) jacobians[2][r * kNumIntrinsics + i] = pixel[r].v[14 + i];
      }
      if (double* j = jacobians[point_block]; j != nullptr) {
        const int size = parameter_block_sizes()[point_block];
        std::fill(j + r * size, j + (r + 1) * size, 0.0);
        for (int i = 0; i < 3; ++i) j[r * size + offset_ + i] = pixel[r].v[11 + i];
      }
    }
    return true;
  }

 private:
  Eigen::Vector2d observed_;
  Eigen::Vector4d intrinsics_;
  DistortionModel model_;
  int offset_;
};

// Where a 3D point lives: parameter block `block` of the cost, at `offset`.
struct PointRef {
  int block = 0;
  int offset = 0;
};

// Bone length residual (|a - b| - L) / sigma, analytic. `block_sizes` are the sizes of the
// point blocks (one or two); the length L is the last parameter block.
class BoneCost : public ceres::CostFunction {
 public:
  BoneCost(const std::vector<int>& block_sizes, PointRef a, PointRef b, double sigma)
      : a_(a), b_(b), inverse_sigma_(1.0 / sigma) {
    set_num_residuals(1);
    *mutable_parameter_block_sizes() = block_sizes;
    mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int length_block = static_cast<int>(parameter_block_sizes().size()) - 1;
    const Eigen::Map<const Eigen::Vector3d> a(parameters[a_.block] + a_.offset);
    const Eigen::Map<const Eigen::Vector3d> b(parameters[b_.block] + b_.offset);
    const Eigen::Vector3d d = a - b;
    const double norm = d.norm();
    residuals[0] = (norm - parameters[length_block][0]) * inverse_sigma_;
    if (jacobians == nullptr) return std::isfinite(residuals[0]);
    if (!(norm > 0.0)) return false;
    const Eigen::Vector3d g = d / norm * inverse_sigma_;
    for (int block = 0; block < length_block; ++block) {
      if (jacobians[block] == nullptr) continue;
      std::fill(jacobians[block], jacobians[block] + parameter_block_sizes()[block], 0.0);
    }
    if (jacobians[a_.block] != nullptr) {
      for (int i = 0; i < 3; ++i) jacobians[a_.block][a_.offset + i] += g[i];
    }
    if (jacobians[b_.block] != nullptr) {
      for (int i = 0; i < 3; ++i) jacobians[b_.block][b_.offset + i] -= g[i];
    }
    if (jacobians[length_block] != nullptr) jacobians[length_block][0] = -inverse_sigma_;
    return true;
  }

 private:
  PointRef a_, b_;
  double inverse_sigma_;
};

// A pair of mirrored points (a, b) and the mirror plane {x : n.x = d}, |n| = 1: the midpoint lies
// on the plane and a - b is along n. Residuals / sigma.
struct SymmetryResidual {
  explicit SymmetryResidual(double sigma) : inverse_sigma(1.0 / sigma) {}
  template <typename T>
  bool operator()(const T* normal, const T* offset, const T* a, const T* b, T* residuals) const {
    T along = T(0.0), midpoint = T(0.0);
    for (int i = 0; i < 3; ++i) {
      along += normal[i] * (a[i] - b[i]);
      midpoint += normal[i] * T(0.5) * (a[i] + b[i]);
    }
    residuals[0] = (midpoint - offset[0]) * inverse_sigma;
    for (int i = 0; i < 3; ++i) residuals[1 + i] = (a[i] - b[i] - along * normal[i]) * inverse_sigma;
    return true;
  }
  double inverse_sigma;
};

// The gauge's scale: the mean distance of the cameras' centres from the reference camera's
// centre stays `distance`. Parameter blocks: the poses (6 each) of the other cameras.
struct ScaleResidual {
  ScaleResidual(const Eigen::Vector3d& reference_centre, double mean_distance, int num_cameras)
      : reference(reference_centre), distance(mean_distance), cameras(num_cameras) {}
  template <typename T>
  bool operator()(T const* const* poses, T* residual) const {
    using std::sqrt;
    T sum = T(0.0);
    for (int c = 0; c < cameras; ++c) {
      // centre = -R^T t = -R(-w) t
      const T minus_w[3] = {-poses[c][0], -poses[c][1], -poses[c][2]};
      T centre[3];
      RotatePoint(minus_w, poses[c] + 3, centre);
      T d2 = T(0.0);
      for (int i = 0; i < 3; ++i) {
        const T d = -centre[i] - T(reference[i]);
        d2 += d * d;
      }
      sum += sqrt(d2);
    }
    residual[0] = T(1e3) * (sum / T(cameras) - T(distance)) / T(distance);
    return true;
  }
  Eigen::Vector3d reference;
  double distance;
  int cameras;
};

}  // namespace df3d::internal
