// The camera's sensor: the noise it adds, which depends on the grey a pixel reads, and the 8-bit
// grey it reads out.
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>

namespace df3d::synth {

// Gaussian noise whose spread depends on the grey v (0-255) as the sample's does: the cameras'
// tone curve is steep in the dim greys, where it amplifies the read noise (~dim / v levels:
// 9-10 at grey 10-20), flat over the bright ones, where the photon noise is about even
// (`bright`), and below the black level nothing varies: near black the spread falls to 0 (as
// black_slope v^0.75). The two combine as (s1^-4 + s2^-4)^(-1/4), s1 = sqrt((dim / v)^2 +
// bright^2), s2 = black_slope v^0.75. Measured on the sample's static pixels (the holder, the
// background), the spread over its 15 frames: 1.4 at mean grey ~1, 6.5 at 5, 9.5 at 16, 5.8 at
// 35, 4.4 at 62, 3.6 at 100-145 (bench/synth_details.py, "noise by grey").
struct SensorNoise {
  double dim = 160.0;        // grey levels times grey levels
  double bright = 3.4;       // grey levels
  double black_slope = 2.8;  // grey levels at grey 1
  double amount = 1.0;       // all of it is scaled by this (0: no noise)
};

class Sensor {
 public:
  // A sensor of `size`; its noise image is drawn once, from `id` (the camera's).
  Sensor(cv::Size size, int id, const SensorNoise& noise);
  // `grey` (CV_32FC1, 0-1, the sensor's size) with the noise added, as 8-bit grey into `image`;
  // the noise is a function of `seed` (and the sensor) only.
  void ReadOut(const cv::Mat& grey, std::uint64_t seed, cv::Mat& image) const;

 private:
  cv::Mat unit_noise_;                      // Gaussian, unit variance, a little larger than the image
  float dim2_, bright2_, black4_, amount_;  // dim^2, bright^2, black_slope^4 and amount
};

}  // namespace df3d::synth
