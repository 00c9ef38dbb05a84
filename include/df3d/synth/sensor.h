// The camera's sensor: the noise it adds, which grows with the light a pixel gets, and the 8-bit
// grey it reads out.
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>

namespace df3d::synth {

// Gaussian noise of variance read_noise^2 + shot_noise * v at a pixel of grey v (0-255), as a
// camera's read and photon noise add, and at most max_noise. Measured on the sample's
// recordings: nearly none in their black background (a temporal spread of ~0.6 levels), ~3.5
// where grey 100-160 (temporally on the holder; spatially, high-passed, on flat bright areas).
struct SensorNoise {
  double read_noise = 1.0;   // grey levels
  double shot_noise = 0.16;  // grey levels^2 per grey level
  double max_noise = 3.6;    // grey levels (0: no noise)
};

class Sensor {
 public:
  // A sensor of `size`; its noise image is drawn once, from `id` (the camera's).
  Sensor(cv::Size size, int id, const SensorNoise& noise);
  // `grey` (CV_32FC1, 0-1, the sensor's size) with the noise added, as 8-bit grey into `image`;
  // the noise is a function of `seed` (and the sensor) only.
  void ReadOut(const cv::Mat& grey, std::uint64_t seed, cv::Mat& image) const;

 private:
  cv::Mat unit_noise_;                            // Gaussian, unit variance, a little larger than the image
  float read_variance_, shot_noise_, max_noise_;  // as SensorNoise's
};

}  // namespace df3d::synth
