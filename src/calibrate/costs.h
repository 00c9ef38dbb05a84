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

// A camera's parameter block: rotation (Rodrigues), translation, distortion, then the intrinsics
// (fx, fy, cx, cy) when they are refined; without them the block is kIntrinsics long.
inline constexpr int kRotation = 0;
inline constexpr int kTranslation = 3;
inline constexpr int kDistortion = 6;
inline constexpr int kIntrinsics = kDistortion + kNumDistortionCoefficients;
inline constexpr int kCameraBlockSize = kIntrinsics + kNumIntrinsics;

// Each camera's rotation matrix and its derivatives with respect to the Rodrigues vector,
// computed once per evaluation point (Ceres calls PrepareForEvaluation after updating the
// parameters) instead of once per detection.
class RotationCache : public ceres::EvaluationCallback {
 public:
  struct Entry {
    Eigen::Matrix3d r;
    std::array<Eigen::Matrix3d, 3> dr;  // dR / dw_k
  };

  // `cameras[c]` points at camera c's parameter block (rotation first).
  explicit RotationCache(std::vector<const double*> cameras)
      : cameras_(std::move(cameras)), entries_(cameras_.size()) {
    Update();
  }
  void PrepareForEvaluation(bool /*evaluate_jacobians*/, bool new_evaluation_point) override {
    if (new_evaluation_point) Update();
  }
  const Entry& at(int camera) const { return entries_[camera]; }

 private:
  void Update() {
    using Jet = ceres::Jet<double, 3>;
    for (std::size_t c = 0; c < cameras_.size(); ++c) {
      const Jet w[3] = {Jet(cameras_[c][kRotation], 0), Jet(cameras_[c][kRotation + 1], 1),
                        Jet(cameras_[c][kRotation + 2], 2)};
      for (int column = 0; column < 3; ++column) {
        Jet e[3] = {Jet(0.0), Jet(0.0), Jet(0.0)};
        e[column] = Jet(1.0);
        Jet out[3];
        RotatePoint(w, e, out);
        for (int row = 0; row < 3; ++row) {
          entries_[c].r(row, column) = out[row].a;
          for (int k = 0; k < 3; ++k) entries_[c].dr[k](row, column) = out[row].v[k];
        }
      }
    }
  }
  std::vector<const double*> cameras_;
  std::vector<Entry> entries_;
};

// Reprojection residual (pixels) of one detection. Parameter blocks: the camera's (above) and the
// block of 3D points its joint belongs to (3 x joints of the block), the joint at `offset`.
// Analytic derivatives by the chain rule, with the rotation from the RotationCache.
template <bool kFreeIntrinsics>
class ReprojectionCost : public ceres::CostFunction {
 public:
  static constexpr int kCameraValues = kFreeIntrinsics ? kCameraBlockSize : kIntrinsics;

  ReprojectionCost(const RotationCache* cache, int camera, const Eigen::Vector2d& observed,
                   const Eigen::Vector4d& intrinsics, DistortionModel model, int block_size, int offset)
      : cache_(cache),
        camera_(camera),
        observed_(observed),
        intrinsics_(intrinsics),
        model_(model),
        offset_(offset) {
    set_num_residuals(2);
    *mutable_parameter_block_sizes() = {kCameraValues, block_size};
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* camera = parameters[0];
    const double* intrinsics = kFreeIntrinsics ? camera + kIntrinsics : intrinsics_.data();
    const Eigen::Map<const Eigen::Vector3d> point(parameters[1] + offset_);
    const RotationCache::Entry& rotation = cache_->at(camera_);
    const Eigen::Vector3d p = rotation.r * point + Eigen::Map<const Eigen::Vector3d>(camera + kTranslation);
    const double inverse_z = 1.0 / p.z();
    const double x = p.x() * inverse_z, y = p.y() * inverse_z;
    // Distortion, differentiated by 7 jets: x, y and the five coefficients.
    using Jet = ceres::Jet<double, 2 + kNumDistortionCoefficients>;
    const Jet jx(x, 0), jy(y, 1);
    Jet k[kNumDistortionCoefficients];
    for (int i = 0; i < kNumDistortionCoefficients; ++i) k[i] = Jet(camera[kDistortion + i], 2 + i);
    Jet xd, yd;
    Distort(model_, k, jx, jy, &xd, &yd);
    residuals[0] = intrinsics[0] * xd.a + intrinsics[2] - observed_.x();
    residuals[1] = intrinsics[1] * yd.a + intrinsics[3] - observed_.y();
    if (!(p.z() > 0.0) || !std::isfinite(residuals[0]) || !std::isfinite(residuals[1])) return false;
    if (jacobians == nullptr) return true;

    // d residual / d p = diag(f) * d(xd, yd)/d(x, y) * d(x, y)/d p
    Eigen::Matrix2d d_distorted;
    d_distorted << intrinsics[0] * xd.v[0], intrinsics[0] * xd.v[1], intrinsics[1] * yd.v[0],
        intrinsics[1] * yd.v[1];
    Eigen::Matrix<double, 2, 3> d_normalized;
    d_normalized << inverse_z, 0.0, -x * inverse_z, 0.0, inverse_z, -y * inverse_z;
    const Eigen::Matrix<double, 2, 3> d_p = d_distorted * d_normalized;
    if (jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, kCameraValues, Eigen::RowMajor>> j(jacobians[0]);
      for (int axis = 0; axis < 3; ++axis) j.col(kRotation + axis) = d_p * (rotation.dr[axis] * point);
      j.template middleCols<3>(kTranslation) = d_p;
      for (int i = 0; i < kNumDistortionCoefficients; ++i) {
        j(0, kDistortion + i) = intrinsics[0] * xd.v[2 + i];
        j(1, kDistortion + i) = intrinsics[1] * yd.v[2 + i];
      }
      if constexpr (kFreeIntrinsics) {
        j.template middleCols<kNumIntrinsics>(kIntrinsics) << xd.a, 0.0, 1.0, 0.0, 0.0, yd.a, 0.0, 1.0;
      }
    }
    if (double* j = jacobians[1]; j != nullptr) {
      const int size = parameter_block_sizes()[1];
      std::fill(j, j + 2 * size, 0.0);
      const Eigen::Matrix<double, 2, 3> d_point = d_p * rotation.r;
      for (int r = 0; r < 2; ++r) {
        for (int i = 0; i < 3; ++i) j[r * size + offset_ + i] = d_point(r, i);
      }
    }
    return true;
  }

 private:
  const RotationCache* cache_;
  int camera_;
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
// centre stays `distance`. Parameter blocks: the other cameras' (rotation and translation first).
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
