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

TEST(SynthSensor, ItsNoiseIsLargestInTheDimGreysAndNoneInTheBlack) {
  // Defaults (SensorNoise): the spread at grey v is (1 / s1^4 + 1 / s2^4)^(-1/4), s1^2 = 160^2 /
  // v^2 + 3.4^2, s2^4 = 2.8^4 v^3. 96 columns (whole blocks of the SIMD loop, 16 or 32 pixels)
  // and 5 more, so that both paths are measured.
  const cv::Size size(101, 600);
  const Sensor sensor(size, 3, SensorNoise{});
  for (const auto& [first, end] : {std::pair{0, 96}, std::pair{96, 101}}) {
    SCOPED_TRACE(::testing::Message() << "columns " << first << "-" << end);
    // Black stays black (the sample's black background: mean grey 0.4-0.8, nearly all 0).
    const Spread black = ReadFlat(sensor, size, 0.0, first, end);
    EXPECT_LT(black.mean, 0.05);
    EXPECT_LT(black.sigma, 0.2);
    // Grey 16: 10.4, a little less where it clips at 0 (the sample's static pixels of mean grey
    // 14-18 vary by 9.5 over its frames).
    const Spread dim = ReadFlat(sensor, size, 16.0, first, end);
    EXPECT_NEAR(dim.mean, 16.0, 0.8);
    EXPECT_NEAR(dim.sigma, 10.0, 0.8);
    // Grey 40: 5.25 (the sample's 30-55: 4.8-5.8).
    const Spread middle = ReadFlat(sensor, size, 40.0, first, end);
    EXPECT_NEAR(middle.mean, 40.0, 0.5);
    EXPECT_NEAR(middle.sigma, 5.25, 0.35);
    // Grey 128: 3.6 (the sample's 90-160: 3.6-3.8).
    const Spread bright = ReadFlat(sensor, size, 128.0, first, end);
    EXPECT_NEAR(bright.mean, 128.0, 0.3);
    EXPECT_NEAR(bright.sigma, 3.62, 0.2);
  }
}

TEST(SynthSensor, WithoutNoiseItRoundsAndSaturates) {
  // A ramp from below black to above white across 101 columns.
  const cv::Size size(101, 3);
  cv::Mat grey(size, CV_32FC1);
  for (int x = 0; x < size.width; ++x) grey.col(x).setTo(-0.2 + 1.4 * x / (size.width - 1));
  cv::Mat image;
  Sensor(size, 0, SensorNoise{.amount = 0.0}).ReadOut(grey, 7, image);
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
