#include "df3d/geometry/camera.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace df3d {
namespace {

// A conventional lens (short focal length, strong distortion) so that the models matter.
Camera WideCamera(DistortionModel model) {
  Camera camera;
  camera.width = 960;
  camera.height = 480;
  camera.intrinsics = {600.0, 610.0, 480.0, 240.0};
  camera.distortion_model = model;
  if (model == DistortionModel::kOpenCV) {
    camera.distortion = {-0.25, 0.08, 0.001, -0.0015, -0.01};
  } else {
    camera.distortion = {-0.22, 0.05, -0.15, 0.02, 0.0};
  }
  camera.rotation = {0.1, -0.4, 0.05};
  camera.translation = {1.5, -0.5, 10.0};
  return camera;
}

TEST(RotatePoint, MatchesEigenAngleAxisIncludingTinyAngles) {
  std::mt19937 rng(1);
  std::normal_distribution<double> normal;
  for (const double scale : {2.0, 1e-3, 1e-9}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::Vector3d r = scale * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      const Eigen::Vector3d p(normal(rng), normal(rng), normal(rng));
      Eigen::Vector3d out;
      RotatePoint(r.data(), p.data(), out.data());
      EXPECT_LT((out - RodriguesToMatrix(r) * p).norm(), 1e-12) << "scale " << scale;
    }
  }
}

TEST(Rodrigues, MatrixRoundTrip) {
  const Eigen::Vector3d r(0.3, -1.2, 2.0);
  EXPECT_LT((MatrixToRodrigues(RodriguesToMatrix(r)) - r).norm(), 1e-12);
}

TEST(Camera, OpenCvModelMatchesTheFormula) {
  const Camera camera = WideCamera(DistortionModel::kOpenCV);
  const Eigen::Vector3d point(0.8, 0.6, 1.0);
  const Eigen::Vector3d pc = camera.RotationMatrix() * point + camera.translation;
  const double x = pc.x() / pc.z(), y = pc.y() / pc.z(), r2 = x * x + y * y;
  const auto& d = camera.distortion;
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  const Eigen::Vector2d expected(600.0 * xd + 480.0, 610.0 * yd + 240.0);
  EXPECT_LT((camera.Project(point) - expected).norm(), 1e-9);
}

TEST(Camera, RadialXYModelUsesSeparateCoefficients) {
  const Camera camera = WideCamera(DistortionModel::kRadialXY);
  const Eigen::Vector2d n(0.3, -0.2);
  const double r2 = n.squaredNorm();
  const Eigen::Vector2d d = camera.DistortNormalized(n);
  EXPECT_NEAR(d.x(), 0.3 * (1 - 0.22 * r2 + 0.05 * r2 * r2), 1e-15);
  EXPECT_NEAR(d.y(), -0.2 * (1 - 0.15 * r2 + 0.02 * r2 * r2), 1e-15);
}

class UndistortRoundTrip : public ::testing::TestWithParam<DistortionModel> {};

TEST_P(UndistortRoundTrip, EveryPixelOfTheImageComesBack) {
  const Camera camera = WideCamera(GetParam());
  double worst = 0.0;
  for (int row = 0; row < camera.height; row += 16) {
    for (int col = 0; col < camera.width; col += 16) {
      const Eigen::Vector2d pixel(col, row);
      const Eigen::Vector2d n = camera.PixelToNormalized(pixel);
      const Eigen::Vector2d d = camera.DistortNormalized(n);
      const Eigen::Vector2d back(600.0 * d.x() + 480.0, 610.0 * d.y() + 240.0);
      worst = std::max(worst, (back - pixel).norm());
    }
  }
  EXPECT_LT(worst, 1e-8);
}

TEST_P(UndistortRoundTrip, ProjectThenUndistortGivesThePinholeProjection) {
  const Camera camera = WideCamera(GetParam());
  Camera pinhole = camera;
  pinhole.distortion = {};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-2.0, 2.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d point(uniform(rng), uniform(rng), uniform(rng));
    const Eigen::Vector2d undistorted = camera.UndistortPixel(camera.Project(point));
    EXPECT_LT((undistorted - pinhole.Project(point)).norm(), 1e-7);
    // The projection matrix agrees with the pinhole projection.
    const Eigen::Vector3d h = camera.ProjectionMatrix() * point.homogeneous();
    EXPECT_LT((h.hnormalized() - pinhole.Project(point)).norm(), 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(BothModels, UndistortRoundTrip,
                         ::testing::Values(DistortionModel::kOpenCV, DistortionModel::kRadialXY));

TEST(Camera, CenterMapsToTheCameraOrigin) {
  const Camera camera = WideCamera(DistortionModel::kOpenCV);
  EXPECT_LT(camera.WorldToCamera(camera.Center()).norm(), 1e-12);
}

// A minimal dual number: the templated model must work with types other than double (Ceres'
// Jet), and its derivative must match finite differences.
struct Dual {
  double a = 0.0, v = 0.0;
  Dual() = default;
  explicit Dual(double value, double derivative = 0.0) : a(value), v(derivative) {}
};
Dual operator+(Dual x, Dual y) { return Dual(x.a + y.a, x.v + y.v); }
Dual operator-(Dual x, Dual y) { return Dual(x.a - y.a, x.v - y.v); }
Dual operator*(Dual x, Dual y) { return Dual(x.a * y.a, x.v * y.a + x.a * y.v); }
Dual operator/(Dual x, Dual y) { return Dual(x.a / y.a, (x.v * y.a - x.a * y.v) / (y.a * y.a)); }
Dual& operator+=(Dual& x, Dual y) { return x = x + y; }
bool operator>(Dual x, Dual y) { return x.a > y.a; }
Dual sqrt(Dual x) { return Dual(std::sqrt(x.a), x.v / (2.0 * std::sqrt(x.a))); }
Dual sin(Dual x) { return Dual(std::sin(x.a), x.v * std::cos(x.a)); }
Dual cos(Dual x) { return Dual(std::cos(x.a), -x.v * std::sin(x.a)); }

TEST(ProjectPoint, TemplatedFormDifferentiatesCorrectly) {
  const Camera camera = WideCamera(DistortionModel::kRadialXY);
  const Eigen::Vector3d point(0.5, -0.3, 0.8);
  // Derivative of the pixel with respect to rotation[1].
  Dual rotation[3], translation[3], intrinsics[4], distortion[5], x[3], pixel[2];
  for (int i = 0; i < 3; ++i) {
    rotation[i] = Dual(camera.rotation[i], i == 1 ? 1.0 : 0.0);
    translation[i] = Dual(camera.translation[i]);
    x[i] = Dual(point[i]);
  }
  for (int i = 0; i < 4; ++i) intrinsics[i] = Dual(camera.intrinsics[i]);
  for (int i = 0; i < 5; ++i) distortion[i] = Dual(camera.distortion[i]);
  ProjectPoint(rotation, translation, intrinsics, camera.distortion_model, distortion, x, pixel);

  const double h = 1e-6;
  Camera plus = camera, minus = camera;
  plus.rotation[1] += h;
  minus.rotation[1] -= h;
  const Eigen::Vector2d numeric = (plus.Project(point) - minus.Project(point)) / (2 * h);
  EXPECT_NEAR(pixel[0].a, camera.Project(point).x(), 1e-9);
  EXPECT_NEAR(pixel[0].v, numeric.x(), 1e-4 * std::abs(numeric.x()) + 1e-6);
  EXPECT_NEAR(pixel[1].v, numeric.y(), 1e-4 * std::abs(numeric.y()) + 1e-6);
}

}  // namespace
}  // namespace df3d
