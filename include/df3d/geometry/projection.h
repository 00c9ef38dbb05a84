// The camera model of DeepFly3D (paper, Eq. 1-5), templated so that Ceres can differentiate it.
//
//   x_cam = R(rotation) * X + translation                    (rotation: Rodrigues vector)
//   (x, y) = (x_cam / z_cam, y_cam / z_cam)                   normalised image coordinates
//   (x_d, y_d) = distort(x, y)                                one of the two models below
//   pixel = (fx * x_d + cx, fy * y_d + cy)                    x = column, y = row
//
// Distortion models (five coefficients each, unused ones zero):
//   kOpenCV     OpenCV's k1, k2, p1, p2, k3 (what aniposelib stores as `distortions`).
//   kRadialXY   the paper's radial model with separate coefficients for x and y:
//               x_d = x (1 + k1x r^2 + k2x r^4),  y_d = y (1 + k1y r^2 + k2y r^4),
//               coefficients k1x, k2x, k1y, k2y, 0.
#pragma once

#include <cmath>
#include <limits>

namespace df3d {

enum class DistortionModel { kOpenCV = 0, kRadialXY = 1 };

inline constexpr int kNumDistortionCoefficients = 5;
inline constexpr int kNumIntrinsics = 4;  // fx, fy, cx, cy

// out = R(rotation) * point, with R the rotation of the Rodrigues vector `rotation`.
template <typename T>
void RotatePoint(const T* rotation, const T* point, T* out) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta2 = rotation[0] * rotation[0] + rotation[1] * rotation[1] + rotation[2] * rotation[2];
  if (theta2 > T(std::numeric_limits<double>::epsilon())) {
    // Rodrigues' formula: p cos(t) + (w x p) sin(t) + w (w . p)(1 - cos(t)), w the unit axis.
    const T theta = sqrt(theta2);
    const T c = cos(theta);
    const T s = sin(theta);
    const T w[3] = {rotation[0] / theta, rotation[1] / theta, rotation[2] / theta};
    const T w_cross_p[3] = {w[1] * point[2] - w[2] * point[1], w[2] * point[0] - w[0] * point[2],
                            w[0] * point[1] - w[1] * point[0]};
    const T w_dot_p = w[0] * point[0] + w[1] * point[1] + w[2] * point[2];
    const T k = (T(1.0) - c) * w_dot_p;
    for (int i = 0; i < 3; ++i) out[i] = point[i] * c + w_cross_p[i] * s + w[i] * k;
  } else {
    // First order near zero, where the formula above divides by ~0: p + r x p.
    const T r_cross_p[3] = {rotation[1] * point[2] - rotation[2] * point[1],
                            rotation[2] * point[0] - rotation[0] * point[2],
                            rotation[0] * point[1] - rotation[1] * point[0]};
    for (int i = 0; i < 3; ++i) out[i] = point[i] + r_cross_p[i];
  }
}

// Applies lens distortion to normalised coordinates (x, y).
template <typename T>
void Distort(DistortionModel model, const T* coefficients, const T& x, const T& y, T* x_d, T* y_d) {
  const T r2 = x * x + y * y;
  const T r4 = r2 * r2;
  if (model == DistortionModel::kRadialXY) {
    *x_d = x * (T(1.0) + coefficients[0] * r2 + coefficients[1] * r4);
    *y_d = y * (T(1.0) + coefficients[2] * r2 + coefficients[3] * r4);
    return;
  }
  const T& k1 = coefficients[0];
  const T& k2 = coefficients[1];
  const T& p1 = coefficients[2];
  const T& p2 = coefficients[3];
  const T& k3 = coefficients[4];
  const T radial = T(1.0) + k1 * r2 + k2 * r4 + k3 * r4 * r2;
  *x_d = x * radial + T(2.0) * p1 * x * y + p2 * (r2 + T(2.0) * x * x);
  *y_d = y * radial + p1 * (r2 + T(2.0) * y * y) + T(2.0) * p2 * x * y;
}

// Projects a world point to a (distorted) pixel. intrinsics = fx, fy, cx, cy.
template <typename T>
void ProjectPoint(const T* rotation, const T* translation, const T* intrinsics, DistortionModel model,
                  const T* distortion, const T* point, T* pixel) {
  T p[3];
  RotatePoint(rotation, point, p);
  for (int i = 0; i < 3; ++i) p[i] += translation[i];
  const T x = p[0] / p[2];
  const T y = p[1] / p[2];
  T x_d, y_d;
  Distort(model, distortion, x, y, &x_d, &y_d);
  pixel[0] = intrinsics[0] * x_d + intrinsics[2];
  pixel[1] = intrinsics[1] * y_d + intrinsics[3];
}

}  // namespace df3d
