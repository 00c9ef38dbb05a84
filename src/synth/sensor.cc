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
    : dim2_(static_cast<float>(noise.dim * noise.dim)),
      bright2_(static_cast<float>(noise.bright * noise.bright)),
      black4_(static_cast<float>(std::pow(noise.black_slope, 4.0))),
      amount_(static_cast<float>(noise.amount)) {
  unit_noise_.create(size.height + kNoiseShifts, size.width + kNoiseShifts, CV_32FC1);
  cv::RNG(0x6e015e + static_cast<std::uint64_t>(id)).fill(unit_noise_, cv::RNG::NORMAL, 0.0, 1.0);
}

void Sensor::ReadOut(const cv::Mat& grey, std::uint64_t seed, cv::Mat& image) const {
  cv::RNG rng(seed * 0x9E3779B97F4A7C15ULL + 1);
  const int dx = rng.uniform(0, kNoiseShifts), dy = rng.uniform(0, kNoiseShifts);
  const cv::Mat noise = unit_noise_(cv::Rect(dx, dy, grey.cols, grey.rows));
  image.create(grey.rows, grey.cols, CV_8UC1);
  // Per pixel, v = 255 grey (clamped to 0-255; at least kLeast in the spread): round(v + sigma n),
  // saturated to 0-255, sigma = amount (1 / s1^4 + 1 / s2^4)^(-1/4), s1^2 = dim^2 / v^2 +
  // bright^2, s2^4 = black^4 v^3 (SensorNoise). In SIMD lanes (the scalar form cost five times as
  // much), the same arithmetic in the tail.
  constexpr float kLeast = 1e-3f;
  using namespace cv;
  const v_float32 scale = vx_setall_f32(255.0f), zero = vx_setzero_f32(), one = vx_setall_f32(1.0f),
                  least = vx_setall_f32(kLeast), dim2 = vx_setall_f32(dim2_),
                  bright2 = vx_setall_f32(bright2_), black4 = vx_setall_f32(black4_),
                  amount = vx_setall_f32(amount_);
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
        const v_float32 u = v_max(v, least), u2 = u * u;
        const v_float32 s1_squared = v_fma(dim2, one / u2, bright2);
        const v_float32 inverse = one / (s1_squared * s1_squared) + one / (black4 * u2 * u);
        const v_float32 sigma = amount / v_sqrt(v_sqrt(inverse));
        level[k] = v_round(v_fma(sigma, vx_load(n + x + k * lanes), v));
      }
      v_pack_u_store(out + x, v_pack(level[0], level[1]));
      v_pack_u_store(out + x + 2 * lanes, v_pack(level[2], level[3]));
    }
    for (; x < grey.cols; ++x) {
      const float v = std::clamp(255.0f * g[x], 0.0f, 255.0f);
      const float u = std::max(v, kLeast), u2 = u * u;
      const float s1_squared = std::fma(dim2_, 1.0f / u2, bright2_);
      const float inverse = 1.0f / (s1_squared * s1_squared) + 1.0f / (black4_ * u2 * u);
      const float sigma = amount_ / std::sqrt(std::sqrt(inverse));
      out[x] = saturate_cast<std::uint8_t>(std::fma(sigma, n[x], v));
    }
  }
}

}  // namespace df3d::synth
