// Peaks of a heatmap: the candidates `correct` chooses between, and the argmax of points2d.csv.
#pragma once

#include <vector>

namespace df3d {

struct PeakOptions {
  int peaks = 10;           // K: strongest local maxima kept per map
  float min_value = 0.05f;  // peaks after the first must reach this (the first is always kept)
  int radius = 2;           // a peak is the maximum of its (2r+1)^2 window, heatmap pixels
};

// In heatmap pixels (x = column, y = row, origin at the centre of the top-left pixel),
// sub-pixel: a parabola through the log of the 3 values around the maximum in each direction
// (exact for a Gaussian peak).
struct Peak {
  float x = 0, y = 0, value = 0;
};

// Strongest first; empty only for a map of non-finite values.
std::vector<Peak> FindPeaks(const float* map, int height, int width, const PeakOptions& options);

// Heatmap pixel -> image pixel for a map of `map_size` over an image of `image_size` pixels
// along one axis (both with pixel centres at integer coordinates).
inline double MapToImage(double v, int map_size, int image_size) {
  return (v + 0.5) * image_size / map_size - 0.5;
}
inline double ImageToMap(double v, int image_size, int map_size) {
  return (v + 0.5) * map_size / image_size - 0.5;
}

}  // namespace df3d
