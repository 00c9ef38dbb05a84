// The bundle adjustment's analytic derivatives against central differences.
#include "costs.h"

#include <gtest/gtest.h>

#include <vector>

namespace df3d::internal {
namespace {

// d residual / d parameter, numerically; the rotation cache is refreshed for every evaluation.
template <typename Cost>
double Numeric(const Cost& cost, RotationCache& cache, std::vector<double*> blocks, int block, int index,
               int row) {
  const double h = 1e-6 * std::max(1.0, std::abs(blocks[block][index]));
  double plus[2], minus[2];
  const double saved = blocks[block][index];
  blocks[block][index] = saved + h;
  cache.PrepareForEvaluation(false, true);
  cost.Evaluate(blocks.data(), plus, nullptr);
  blocks[block][index] = saved - h;
  cache.PrepareForEvaluation(false, true);
  cost.Evaluate(blocks.data(), minus, nullptr);
  blocks[block][index] = saved;
  cache.PrepareForEvaluation(false, true);
  return (plus[row] - minus[row]) / (2.0 * h);
}

template <bool kFree>
void CheckReprojection(DistortionModel model) {
  std::array<double, kCameraBlockSize> camera = {0.02, -0.9, 0.03, 1.1,     -0.2,    118.0, 0.3,  -2.0,
                                                 0.2,  1.5,  0.0,  16000.0, 15950.0, 240.0, 480.0};
  if (model == DistortionModel::kOpenCV) camera[10] = 4.0;
  // A block of three joints; the detection is of the middle one.
  std::vector<double> points = {0.1, 0.2, 0.3, 0.5, -0.4, 0.2, -0.3, 0.1, 0.6};
  RotationCache cache({camera.data()});
  const ReprojectionCost<kFree> cost(&cache, 0, {420.0, 230.0}, {16000.0, 15950.0, 240.0, 480.0}, model, 9,
                                     3);
  std::vector<double*> blocks = {camera.data(), points.data()};
  const int camera_values = ReprojectionCost<kFree>::kCameraValues;
  std::vector<double> j_camera(2 * camera_values), j_points(2 * 9);
  double residuals[2];
  double* jacobians[2] = {j_camera.data(), j_points.data()};
  ASSERT_TRUE(cost.Evaluate(blocks.data(), residuals, jacobians));
  for (int row = 0; row < 2; ++row) {
    for (int i = 0; i < camera_values; ++i) {
      const double numeric = Numeric(cost, cache, blocks, 0, i, row);
      EXPECT_NEAR(j_camera[row * camera_values + i], numeric, 1e-4 * std::max(1.0, std::abs(numeric)))
          << "camera parameter " << i << ", row " << row;
    }
    for (int i = 0; i < 9; ++i) {
      const double numeric = Numeric(cost, cache, blocks, 1, i, row);
      EXPECT_NEAR(j_points[row * 9 + i], numeric, 1e-4 * std::max(1.0, std::abs(numeric)))
          << "point value " << i << ", row " << row;
    }
  }
}

TEST(Costs, ReprojectionJacobian) {
  CheckReprojection<false>(DistortionModel::kRadialXY);
  CheckReprojection<false>(DistortionModel::kOpenCV);
  CheckReprojection<true>(DistortionModel::kRadialXY);
}

TEST(Costs, BoneJacobian) {
  std::vector<double> a = {0.0, 0.0, 0.0, 1.0, 0.5, -0.2}, b = {0.3, 0.9, 0.1};
  double length = 0.8;
  const BoneCost same({6}, {0, 0}, {0, 3}, 0.02);
  const BoneCost apart({6, 3}, {0, 3}, {1, 0}, 0.02);
  double residual;
  std::vector<double> ja(6), jb(3), jl(1);
  {
    double const* blocks[] = {a.data(), &length};
    double* jacobians[] = {ja.data(), jl.data()};
    ASSERT_TRUE(same.Evaluate(blocks, &residual, jacobians));
    const double expected = (std::hypot(1.0, 0.5, -0.2) - 0.8) / 0.02;
    EXPECT_NEAR(residual, expected, 1e-12);
    EXPECT_NEAR(ja[0] + ja[3], 0.0, 1e-12);  // the two ends pull in opposite directions
    EXPECT_NEAR(jl[0], -50.0, 1e-12);
  }
  {
    double const* blocks[] = {a.data(), b.data(), &length};
    double* jacobians[] = {ja.data(), jb.data(), jl.data()};
    ASSERT_TRUE(apart.Evaluate(blocks, &residual, jacobians));
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(ja[i], 0.0);
      EXPECT_NEAR(ja[3 + i], -jb[i], 1e-12);
    }
    const Eigen::Vector3d d(1.0 - 0.3, 0.5 - 0.9, -0.2 - 0.1);
    EXPECT_NEAR(ja[3], d.x() / d.norm() / 0.02, 1e-9);
  }
}

}  // namespace
}  // namespace df3d::internal
