#include "df3d/synth/sensor.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/core/hal/intrin.hpp>

namespace df3d::synth {
namespace {

// The noise is drawn once per sensor, over the image and this many more rows and columns; each
// read-out takes a window of it (4,096 places: drawing it anew cost a tenth of a render).
constexpr int kNoiseShifts = 64;

}  // namespace

Sensor::Sensor(cv::Size size, int id, const SensorNoise& noise)
    : read_variance_(static_cast<float>(noise.read_noise * noise.read_noise)),
      shot_noise_(static_cast<float>(noise.shot_noise)),
      max_noise_(static_cast<float>(noise.max_noise)) {
  unit_noise_.create(size.height + kNoiseShifts, size.width + kNoiseShifts, CV_32FC1);
  cv::RNG(0x6e015e + static_cast<std::uint64_t>(id)).fill(unit_noise_, cv::RNG::NORMAL, 0.0, 1.0);
}

void Sensor::ReadOut(const cv::Mat& grey, std::uint64_t seed, cv::Mat& image) const {
  cv::RNG rng(seed * 0x9E3779B97F4A7C15ULL + 1);
  const int dx = rng.uniform(0, kNoiseShifts), dy = rng.uniform(0, kNoiseShifts);
  const cv::Mat noise = unit_noise_(cv::Rect(dx, dy, grey.cols, grey.rows));
  image.create(grey.rows, grey.cols, CV_8UC1);
  // Per pixel, v = 255 grey (clamped to 0-255): round(v + min(max_noise, sqrt(read^2 + shot v))
  // n), saturated to 0-255. In SIMD lanes (the scalar form cost five times as much), the same
  // arithmetic in the tail.
  using namespace cv;
  const v_float32 scale = vx_setall_f32(255.0f), zero = vx_setzero_f32(),
                  read = vx_setall_f32(read_variance_), shot = vx_setall_f32(shot_noise_),
                  most = vx_setall_f32(max_noise_);
  const int lanes = v_float32::nlanes;
  for (int y = 0; y < grey.rows; ++y) {
    const float* g = grey.ptr<float>(y);
    const float* n = noise.ptr<float>(y);
    std::uint8_t* out = image.ptr<std::uint8_t>(y);
    int x = 0;
    for (; x + 4 * lanes <= grey.cols; x += 4 * lanes) {
      v_int32 level[4];
      for (int k = 0; k < 4; ++k) {
        const v_float32 v = v_min(v_max(vx_load(g + x + k * lanes) * scale, zero), scale);
        const v_float32 sigma = v_min(most, v_sqrt(v_fma(shot, v, read)));
        level[k] = v_round(v_fma(sigma, vx_load(n + x + k * lanes), v));
      }
      v_pack_u_store(out + x, v_pack(level[0], level[1]));
      v_pack_u_store(out + x + 2 * lanes, v_pack(level[2], level[3]));
    }
    for (; x < grey.cols; ++x) {
      const float v = std::clamp(255.0f * g[x], 0.0f, 255.0f);
      const float sigma = std::min(max_noise_, std::sqrt(shot_noise_ * v + read_variance_));
      out[x] = saturate_cast<std::uint8_t>(sigma * n[x] + v);
    }
  }
}

}  // namespace df3d::synth
