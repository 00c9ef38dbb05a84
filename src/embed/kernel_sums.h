// Sums of the squared Student-t kernel K2(a, b) = (1 + |a - b|^2)^-2 over a set of 2D source
// points, with four charges per source (1, b_x, b_y, |b|^2, coordinates taken from the grid's
// centre), evaluated by FFT-accelerated interpolation (Linderman et al. 2019): charges are spread
// onto a regular grid with Lagrange weights, convolved with the kernel by FFT, and interpolated
// back. O(N + G log G) instead of O(N^2). Private to the embed module.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "grid_convolution.h"

namespace df3d {

struct InterpolationOptions {
  double box_width = 1.0;  // boxes are at most this wide (embedding units)
  int min_boxes = 50;      // boxes per side at least
  int nodes = 3;           // Lagrange nodes per box and side
  double margin = 0.0;     // extra room around the sources (units), for queries off the sources
};

using Points2 = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
using Sums4 = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;

class KernelSums {
 public:
  // `cache` keeps FFT plans between calls (t-SNE's iterations); nullptr makes them for this call.
  KernelSums(const Points2& sources, const InterpolationOptions& options, int threads,
             GridConvolutionCache* cache = nullptr);

  // S0 = sum K2, S1 = sum K2 b (x, y), S3 = sum K2 |b|^2 at every source (itself included).
  Sums4 AtSources() const;
  // The same sums at any point: interpolated inside the grid, summed directly outside it.
  Eigen::Vector4d At(double x, double y) const;
  // Where the charges' coordinates are taken from.
  Eigen::Vector2d centre() const { return centre_; }
  bool Inside(double x, double y) const;

 private:
  struct Stencil {
    int box_x, box_y;
    std::array<double, 8> wx, wy;  // nodes <= 8
  };
  Stencil StencilAt(double x, double y) const;

  InterpolationOptions options_;
  Points2 sources_;  // relative to centre_
  Eigen::Vector2d centre_;
  double lo_x_ = 0, lo_y_ = 0, box_ = 1;
  int boxes_x_ = 0, boxes_y_ = 0;
  int nx_ = 0, ny_ = 0;                         // nodes per row and per column
  std::vector<std::vector<double>> potential_;  // 4 grids of ny_ x nx_, row = y
  std::vector<Stencil> source_stencils_;
};

}  // namespace df3d
