#include "df3d/pose2d/peaks.h"

#include <algorithm>
#include <cmath>

namespace df3d {
namespace {

// Offset of the vertex of the parabola through (-1, a), (0, b), (1, c), b the largest, in [-0.5, 0.5].
float Vertex(float a, float b, float c) {
  if (a > 0 && b > 0 && c > 0) {
    a = std::log(a);
    b = std::log(b);
    c = std::log(c);
  }
  const float curvature = a - 2 * b + c;
  if (!(curvature < 0)) return 0;
  return std::clamp(0.5f * (a - c) / curvature, -0.5f, 0.5f);
}

}  // namespace

std::vector<Peak> FindPeaks(const float* map, int height, int width, const PeakOptions& options) {
  std::vector<Peak> peaks;
  const int r = std::max(1, options.radius);
  auto at = [&](int y, int x) { return map[static_cast<std::size_t>(y) * width + x]; };
  int best = -1;
  float best_value = -INFINITY;
  for (int i = 0; i < height * width; ++i) {
    if (map[i] > best_value) {
      best_value = map[i];
      best = i;
    }
  }
  if (best < 0) return peaks;
  std::vector<std::pair<float, int>> maxima;
  maxima.emplace_back(best_value, best);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float v = at(y, x);
      if (!(v >= options.min_value) || y * width + x == best) continue;
      bool is_max = true;
      for (int dy = -r; dy <= r && is_max; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const int yy = y + dy, xx = x + dx;
          if ((dy == 0 && dx == 0) || yy < 0 || yy >= height || xx < 0 || xx >= width) continue;
          // Ties go to the first in raster order, so a plateau gives one peak.
          const float u = at(yy, xx);
          if (u > v || (u == v && yy * width + xx < y * width + x)) {
            is_max = false;
            break;
          }
        }
      }
      if (is_max) maxima.emplace_back(v, y * width + x);
    }
  }
  std::sort(maxima.begin() + 1, maxima.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  if (static_cast<int>(maxima.size()) > options.peaks) maxima.resize(std::max(1, options.peaks));
  for (const auto& [value, index] : maxima) {
    const int y = index / width, x = index % width;
    Peak p;
    p.value = value;
    p.x = static_cast<float>(x);
    p.y = static_cast<float>(y);
    if (x > 0 && x + 1 < width) p.x += Vertex(at(y, x - 1), value, at(y, x + 1));
    if (y > 0 && y + 1 < height) p.y += Vertex(at(y - 1, x), value, at(y + 1, x));
    peaks.push_back(p);
  }
  return peaks;
}

}  // namespace df3d
