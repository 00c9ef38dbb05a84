#include "df3d/synth/sensor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <utility>

namespace df3d::synth {
namespace {

// The read-out of a flat field of grey `level` (0-255): its mean and spread over every pixel of
// the columns [first, end).
struct Spread {
  double mean, sigma;
};
Spread ReadFlat(const Sensor& sensor, cv::Size size, double level, int first, int end,
                std::uint64_t seed = 1) {
  const cv::Mat grey(size, CV_32FC1, cv::Scalar(level / 255.0));
  cv::Mat image;
  sensor.ReadOut(grey, seed, image);
  cv::Scalar mean, sigma;
  cv::meanStdDev(image.colRange(first, end), mean, sigma);
  return {mean[0], sigma[0]};
}

TEST(SynthSensor, ItsNoiseGrowsWithTheLightAndStopsAtItsMost) {
  // Defaults: read noise 1, shot noise 0.16 per level, at most 3.6 levels. 96 columns (whole
  // blocks of the SIMD loop, 16 or 32 pixels) and 5 more, so that both paths are measured.
  const cv::Size size(101, 600);
  const Sensor sensor(size, 3, SensorNoise{});
  for (const auto& [first, end] : {std::pair{0, 96}, std::pair{96, 101}}) {
    SCOPED_TRACE(::testing::Message() << "columns " << first << "-" << end);
    // In the black, only the read noise, clipped at 0: mean 0.4, spread 0.6 (as the sample's
    // black background has).
    const Spread black = ReadFlat(sensor, size, 0.0, first, end);
    EXPECT_LT(black.mean, 0.6);
    EXPECT_LT(black.sigma, 0.9);
    // Grey 20: sqrt(1 + 0.16 x 20) = 2.05.
    const Spread dim = ReadFlat(sensor, size, 20.0, first, end);
    EXPECT_NEAR(dim.mean, 20.0, 0.3);
    EXPECT_NEAR(dim.sigma, 2.05, 0.15);
    // Grey 128: sqrt(1 + 0.16 x 128) = 4.6, held to 3.6.
    const Spread bright = ReadFlat(sensor, size, 128.0, first, end);
    EXPECT_NEAR(bright.mean, 128.0, 0.3);
    EXPECT_NEAR(bright.sigma, 3.6, 0.2);
  }
}

TEST(SynthSensor, WithoutNoiseItRoundsAndSaturates) {
  // A ramp from below black to above white across 101 columns.
  const cv::Size size(101, 3);
  cv::Mat grey(size, CV_32FC1);
  for (int x = 0; x < size.width; ++x) grey.col(x).setTo(-0.2 + 1.4 * x / (size.width - 1));
  cv::Mat image;
  Sensor(size, 0, SensorNoise{.max_noise = 0.0}).ReadOut(grey, 7, image);
  for (int x = 0; x < size.width; ++x) {
    const double expected = std::clamp(std::round(255.0 * grey.at<float>(0, x)), 0.0, 255.0);
    EXPECT_EQ(image.at<std::uint8_t>(1, x), expected) << "column " << x;
  }
}

TEST(SynthSensor, ItsNoiseIsAFunctionOfTheSeedAndTheCamera) {
  const cv::Size size(64, 48);
  const cv::Mat grey(size, CV_32FC1, cv::Scalar(0.5));
  cv::Mat a, again, other_seed, other_camera;
  Sensor(size, 1, SensorNoise{}).ReadOut(grey, 5, a);
  Sensor(size, 1, SensorNoise{}).ReadOut(grey, 5, again);
  Sensor(size, 1, SensorNoise{}).ReadOut(grey, 6, other_seed);
  Sensor(size, 2, SensorNoise{}).ReadOut(grey, 5, other_camera);
  EXPECT_EQ(cv::norm(a, again, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, other_seed, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(a, other_camera, cv::NORM_L1), 0.0);
}

}  // namespace
}  // namespace df3d::synth
