// Triangulation: exact on exact data, the best subset drops an outlier, degenerate cases fail.
#include "df3d/geometry/triangulation.h"

#include <gtest/gtest.h>

#include <random>

#include "df3d/geometry/ring.h"

namespace df3d {
namespace {

// Five cameras on a ring around the origin, like the DeepFly3D rig, with a little distortion.
CameraGroup Ring(bool distorted) {
  CameraGroup group;
  const double yaws[] = {-25.0, -54.0, -97.0, -141.0, 174.0};
  for (int c = 0; c < 5; ++c) {
    Camera camera =
        RingCamera(c, 960, 480, 16000.0, {240.0, 480.0}, yaws[c], 118.0, 0.5 * c, -0.3 * c, {480.0, 200.0});
    if (distorted) {
      camera.distortion_model = c % 2 ? DistortionModel::kRadialXY : DistortionModel::kOpenCV;
      camera.distortion = c % 2 ? std::array<double, 5>{0.3, -2.0, -0.2, 1.0, 0.0}
                                : std::array<double, 5>{0.2, 1.0, 0.001, -0.002, 3.0};
    }
    group.cameras.push_back(camera);
  }
  return group;
}

std::vector<PointObservation> Observe(const CameraGroup& group, const Eigen::Vector3d& point) {
  std::vector<PointObservation> observations;
  for (int c = 0; c < static_cast<int>(group.cameras.size()); ++c) {
    observations.push_back({c, group.cameras[c].Project(point), 0.9});
  }
  return observations;
}

TEST(Triangulation, ExactDataGivesThePointBack) {
  for (const bool distorted : {false, true}) {
    const CameraGroup group = Ring(distorted);
    const Triangulator triangulator(group);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> unit(-1.5, 1.5);
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d point(unit(rng), unit(rng), unit(rng));
      const auto observations = Observe(group, point);
      for (const std::size_t n : {2u, 3u, 5u}) {
        const TriangulatedPoint p = triangulator.Triangulate({observations.data(), n});
        ASSERT_TRUE(p.ok);
        EXPECT_LT((p.position - point).norm(), 1e-8) << "distorted " << distorted << ", " << n << " cameras";
        EXPECT_LT(p.error_px, 1e-6);
        EXPECT_EQ(p.num_used, static_cast<int>(n));
        EXPECT_NEAR(p.score, 0.9, 1e-12);
      }
    }
  }
}

TEST(Triangulation, RefinementReachesTheReprojectionOptimum) {
  const CameraGroup group = Ring(false);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 2.0);
  const Eigen::Vector3d point(0.3, -0.8, 0.5);
  auto observations = Observe(group, point);
  for (auto& o : observations) o.pixel += Eigen::Vector2d(noise(rng), noise(rng));
  const Triangulator linear(group, {.refine_iterations = 0});
  const Triangulator refined(group, {.refine_iterations = 5});
  const TriangulatedPoint a = linear.Triangulate(observations), b = refined.Triangulate(observations);
  ASSERT_TRUE(a.ok && b.ok);
  // The weighted sum of squared reprojection errors: lower than the linear solution's, and no
  // small move in any direction lowers it.
  auto cost = [&](const Eigen::Vector3d& x) {
    double sum = 0.0;
    for (const auto& o : observations) sum += std::pow(refined.ReprojectionError(x, o), 2) * o.score;
    return sum;
  };
  EXPECT_LT(cost(b.position), cost(a.position));
  for (int axis = 0; axis < 3; ++axis) {
    for (const double step : {-1e-4, 1e-4}) {
      EXPECT_GE(cost(b.position + step * Eigen::Vector3d::Unit(axis)), cost(b.position) - 1e-9);
    }
  }
}

TEST(Triangulation, BestSubsetDropsTheOutlier) {
  const CameraGroup group = Ring(false);
  const Eigen::Vector3d point(0.2, 0.4, -0.3);
  auto observations = Observe(group, point);
  observations[2].pixel += Eigen::Vector2d(20.0, 90.0);
  const Triangulator plain(group);
  const Triangulator subset(group, {.subset_threshold_px = 10.0});
  const TriangulatedPoint all = plain.Triangulate(observations);
  const TriangulatedPoint best = subset.Triangulate(observations);
  ASSERT_TRUE(all.ok && best.ok);
  EXPECT_GT((all.position - point).norm(), 0.05);
  EXPECT_LT((best.position - point).norm(), 1e-8);
  EXPECT_EQ(best.num_used, 4);
  EXPECT_EQ(best.used, 0b11011u);
}

TEST(Triangulation, DegenerateCasesAreNotOk) {
  const CameraGroup group = Ring(false);
  const Triangulator triangulator(group);
  const auto observations = Observe(group, Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_FALSE(triangulator.Triangulate({observations.data(), 1}).ok);
  // The same camera twice: parallel rays.
  const std::vector<PointObservation> twice = {observations[1], observations[1]};
  const TriangulatedPoint p = triangulator.Triangulate(twice);
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(std::isnan(p.position.x()));
  // Two cameras that disagree by far more than the threshold: no pair agrees.
  std::vector<PointObservation> far = {observations[0], observations[1]};
  far[1].pixel.y() += 200.0;
  EXPECT_FALSE(Triangulator(group, {.subset_threshold_px = 10.0}).Triangulate(far).ok);
  std::vector<PointObservation> too_many(kMaxTriangulationCameras + 1, observations[0]);
  EXPECT_THROW(triangulator.Triangulate(too_many), std::invalid_argument);
  std::vector<PointObservation> unknown = {observations[0], {9, {1.0, 1.0}, 1.0}};
  EXPECT_THROW(triangulator.Triangulate(unknown), std::invalid_argument);
}

TEST(Camera, DistortionJacobianMatchesFiniteDifferences) {
  for (const Camera& camera : Ring(true).cameras) {
    const Eigen::Vector2d n(0.021, -0.013);
    const Eigen::Matrix2d j = camera.DistortionJacobian(n);
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::Vector2d h = 1e-7 * Eigen::Vector2d::Unit(axis);
      const Eigen::Vector2d numeric =
          (camera.DistortNormalized(n + h) - camera.DistortNormalized(n - h)) / 2e-7;
      EXPECT_LT((j.col(axis) - numeric).norm(), 1e-7);
    }
    EXPECT_LT((camera.DistortNormalized(camera.UndistortNormalized(n)) - n).norm(), 1e-14);
  }
}

}  // namespace
}  // namespace df3d
