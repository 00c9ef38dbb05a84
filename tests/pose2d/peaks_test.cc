#include "df3d/pose2d/peaks.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace df3d {
namespace {

constexpr int kH = 64, kW = 128;

void AddGaussian(std::vector<float>& map, double cx, double cy, double amplitude, double sigma = 1.0) {
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      map[y * kW + x] += static_cast<float>(
          amplitude * std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (2 * sigma * sigma)));
    }
  }
}

TEST(Peaks, GaussianPeakIsFoundToAHundredthOfAPixel) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const double cx = 5 + 118 * u(rng), cy = 5 + 54 * u(rng);
    std::vector<float> map(kH * kW, 0.0f);
    AddGaussian(map, cx, cy, 0.9);
    const std::vector<Peak> peaks = FindPeaks(map.data(), kH, kW, {});
    ASSERT_EQ(peaks.size(), 1u);
    EXPECT_NEAR(peaks[0].x, cx, 0.01);
    EXPECT_NEAR(peaks[0].y, cy, 0.01);
    // The value is the map's at the peak pixel: at most half a pixel from the centre each way.
    EXPECT_LE(peaks[0].value, 0.9f);
    EXPECT_GE(peaks[0].value, 0.9 * std::exp(-0.25) - 1e-6);
  }
}

TEST(Peaks, StrongestFirstAtMostKAboveTheFloor) {
  std::vector<float> map(kH * kW, 0.0f);
  const double amplitudes[] = {0.3, 0.9, 0.5, 0.04, 0.7};
  for (int i = 0; i < 5; ++i) AddGaussian(map, 10 + 25 * i, 20 + 5 * i, amplitudes[i]);
  PeakOptions options;
  options.peaks = 3;
  std::vector<Peak> peaks = FindPeaks(map.data(), kH, kW, options);
  ASSERT_EQ(peaks.size(), 3u);
  EXPECT_NEAR(peaks[0].x, 35, 0.01);
  EXPECT_NEAR(peaks[1].x, 110, 0.01);
  EXPECT_NEAR(peaks[2].x, 60, 0.01);
  options.peaks = 10;
  peaks = FindPeaks(map.data(), kH, kW, options);
  EXPECT_EQ(peaks.size(), 4u) << "the 0.04 peak is below min_value";
}

TEST(Peaks, WeakMapStillHasItsArgmax) {
  std::vector<float> map(kH * kW, -0.01f);
  AddGaussian(map, 40, 30, 0.02);
  const std::vector<Peak> peaks = FindPeaks(map.data(), kH, kW, {});
  ASSERT_EQ(peaks.size(), 1u);
  EXPECT_NEAR(peaks[0].x, 40, 0.05);
  EXPECT_NEAR(peaks[0].y, 30, 0.05);
}

TEST(Peaks, FlatMapGivesOnePeakAndEdgesStayInside) {
  std::vector<float> flat(kH * kW, 0.5f);
  EXPECT_EQ(FindPeaks(flat.data(), kH, kW, {}).size(), 1u);
  std::vector<float> corner(kH * kW, 0.0f);
  AddGaussian(corner, 0, 0, 1.0);
  const std::vector<Peak> peaks = FindPeaks(corner.data(), kH, kW, {});
  ASSERT_EQ(peaks.size(), 1u);
  EXPECT_FLOAT_EQ(peaks[0].x, 0.0f);
  EXPECT_FLOAT_EQ(peaks[0].y, 0.0f);
}

TEST(Peaks, MapAndImageCoordinatesRoundTrip) {
  EXPECT_DOUBLE_EQ(MapToImage(0, 128, 960), 3.25);  // the first map pixel covers image pixels 0..7.5
  EXPECT_DOUBLE_EQ(MapToImage(127, 128, 960), 955.75);
  EXPECT_NEAR(ImageToMap(MapToImage(37.3, 128, 960), 960, 128), 37.3, 1e-12);
}

}  // namespace
}  // namespace df3d
