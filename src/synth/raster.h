// What the renderer's parts share: the rays through a camera's pixels, and value noise for the
// textures.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "df3d/geometry/camera.h"

namespace df3d::synth {

// The lattice point's 24-bit hash (as a double), from its coordinates' hashes summed.
inline double Hash(std::uint32_t h) {
  h = (h ^ (h >> 13)) * 1274126177u;
  return static_cast<double>((h ^ (h >> 16)) & 0xffffff);
}

// std::floor for values well inside int's range, without a library call.
inline int FloorToInt(double v) {
  const int i = static_cast<int>(v);
  return v < i ? i - 1 : i;
}

// Smooth value noise in [0, 1] on a lattice of unit spacing, from a hash of lattice points:
// the hashes interpolated with smoothstep weights, then scaled once (it is a tenth of a render).
inline double ValueNoise(const Eigen::Vector3d& p) {
  const int x = FloorToInt(p.x()), y = FloorToInt(p.y()), z = FloorToInt(p.z());
  const auto smooth = [](double w) { return w * w * (3.0 - 2.0 * w); };
  const double u = smooth(p.x() - x), v = smooth(p.y() - y), w = smooth(p.z() - z);
  const std::uint32_t hx0 = static_cast<std::uint32_t>(x) * 374761393u, hx1 = hx0 + 374761393u;
  const std::uint32_t hy0 = static_cast<std::uint32_t>(y) * 668265263u, hy1 = hy0 + 668265263u;
  const std::uint32_t hz0 = static_cast<std::uint32_t>(z) * 2147483647u, hz1 = hz0 + 2147483647u;
  const auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double x00 = lerp(Hash(hx0 + hy0 + hz0), Hash(hx1 + hy0 + hz0), u);
  const double x10 = lerp(Hash(hx0 + hy1 + hz0), Hash(hx1 + hy1 + hz0), u);
  const double x01 = lerp(Hash(hx0 + hy0 + hz1), Hash(hx1 + hy0 + hz1), u);
  const double x11 = lerp(Hash(hx0 + hy1 + hz1), Hash(hx1 + hy1 + hz1), u);
  return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w) * (1.0 / 0xffffff);
}

// v / |v| (v not zero), with one division where Eigen's normalized() takes one per coefficient.
[[gnu::always_inline]] inline Eigen::Vector3d Unit(const Eigen::Vector3d& v) {
  return v * (1.0 / std::sqrt(v.squaredNorm()));
}

// The rays through a camera's pixels, with z = 1 (synthetic cameras have no distortion); the
// focal lengths inverted once, as a division per pixel is a tenth of the time a pixel takes.
class PixelRays {
 public:
  explicit PixelRays(const Camera& camera)
      : cx_(camera.intrinsics[2]),
        cy_(camera.intrinsics[3]),
        inverse_fx_(1.0 / camera.intrinsics[0]),
        inverse_fy_(1.0 / camera.intrinsics[1]) {}
  Eigen::Vector3d operator()(int x, int y) const {
    return Eigen::Vector3d((x - cx_) * inverse_fx_, (y - cy_) * inverse_fy_, 1.0);
  }

 private:
  double cx_, cy_, inverse_fx_, inverse_fy_;
};

}  // namespace df3d::synth
