#include "kernel_sums.h"

#include <algorithm>
#include <cmath>

#include "df3d/util/error.h"
#include "df3d/util/parallel.h"

namespace df3d {
namespace {

// Whether n's only prime factors are 2, 3 and 5: FFTW is fastest there.
bool FftFriendly(int n) {
  {
    int r = n;
    for (const int p : {2, 3, 5}) {
      while (r % p == 0) r /= p;
    }
    return r == 1;
  }
}

// The fewest boxes >= `boxes` whose padded node count 2 * boxes * nodes is FFT-friendly.
int FriendlyBoxes(int boxes, int nodes) {
  while (!FftFriendly(2 * boxes * nodes)) ++boxes;
  return boxes;
}

// Lagrange weights at u in [0, 1] for nodes at (k + 0.5) / nodes.
void LagrangeWeights(double u, int nodes, std::array<double, 8>& w) {
  for (int k = 0; k < nodes; ++k) {
    const double tk = (k + 0.5) / nodes;
    double value = 1.0;
    for (int m = 0; m < nodes; ++m) {
      if (m == k) continue;
      const double tm = (m + 0.5) / nodes;
      value *= (u - tm) / (tk - tm);
    }
    w[k] = value;
  }
}

double Kernel2(double dx, double dy) {
  const double q = 1.0 / (1.0 + dx * dx + dy * dy);
  return q * q;
}

}  // namespace

KernelSums::KernelSums(const Points2& sources, const InterpolationOptions& options, int threads,
                       GridConvolutionCache* cache)
    : options_(options) {
  DF3D_CHECK(options.nodes >= 1 && options.nodes <= 8 && options.min_boxes >= 1 && options.box_width > 0);
  DF3D_CHECK(sources.rows() > 0 && sources.allFinite());
  const Eigen::Vector2d lo = sources.colwise().minCoeff().transpose();
  const Eigen::Vector2d hi = sources.colwise().maxCoeff().transpose();
  centre_ = 0.5 * (lo + hi);
  sources_ = sources.rowwise() - centre_.transpose();
  // One box size for both axes (the kernel depends on distance), at most box_width, and at
  // least min_boxes along the longer side.
  const Eigen::Vector2d extent = ((hi - lo).array() + 2.0 * options.margin).max(1e-6).matrix();
  box_ = std::min(options.box_width, extent.maxCoeff() / options.min_boxes);
  boxes_x_ = FriendlyBoxes(std::max(1, static_cast<int>(std::ceil(extent.x() / box_ - 1e-9))), options.nodes);
  boxes_y_ = FriendlyBoxes(std::max(1, static_cast<int>(std::ceil(extent.y() / box_ - 1e-9))), options.nodes);
  nx_ = boxes_x_ * options.nodes;
  ny_ = boxes_y_ * options.nodes;
  // The grid is centred on the sources.
  lo_x_ = -0.5 * boxes_x_ * box_;
  lo_y_ = -0.5 * boxes_y_ * box_;

  // Spread the four charges of every source onto the nodes.
  std::vector<std::vector<double>> charge(4, std::vector<double>(static_cast<std::size_t>(nx_) * ny_, 0.0));
  source_stencils_.resize(sources_.rows());
  const int nodes = options.nodes;
  for (Eigen::Index i = 0; i < sources_.rows(); ++i) {
    const double x = sources_(i, 0), y = sources_(i, 1);
    const Stencil s = StencilAt(x, y);
    source_stencils_[i] = s;
    const double q[4] = {1.0, x, y, x * x + y * y};
    for (int ky = 0; ky < nodes; ++ky) {
      const std::size_t row = static_cast<std::size_t>(s.box_y * nodes + ky) * nx_ + s.box_x * nodes;
      for (int kx = 0; kx < nodes; ++kx) {
        const double w = s.wx[kx] * s.wy[ky];
        for (int c = 0; c < 4; ++c) charge[c][row + kx] += w * q[c];
      }
    }
  }
  GridConvolutionCache local;
  GridConvolution& convolution = (cache ? *cache : local).Get(nx_, ny_, 4);
  const double h = box_ / nodes;
  convolution.SetKernel([h](int dx, int dy) { return Kernel2(h * dx, h * dy); });
  convolution.Convolve(charge, threads);
  potential_ = std::move(charge);
}

KernelSums::Stencil KernelSums::StencilAt(double x, double y) const {
  Stencil s;
  const double fx = (x - lo_x_) / box_, fy = (y - lo_y_) / box_;
  s.box_x = std::clamp(static_cast<int>(std::floor(fx)), 0, boxes_x_ - 1);
  s.box_y = std::clamp(static_cast<int>(std::floor(fy)), 0, boxes_y_ - 1);
  LagrangeWeights(fx - s.box_x, options_.nodes, s.wx);
  LagrangeWeights(fy - s.box_y, options_.nodes, s.wy);
  return s;
}

Sums4 KernelSums::AtSources() const {
  Sums4 sums(sources_.rows(), 4);
  const int nodes = options_.nodes;
  for (Eigen::Index i = 0; i < sources_.rows(); ++i) {
    const Stencil& s = source_stencils_[i];
    double acc[4] = {0, 0, 0, 0};
    for (int ky = 0; ky < nodes; ++ky) {
      const std::size_t row = static_cast<std::size_t>(s.box_y * nodes + ky) * nx_ + s.box_x * nodes;
      for (int kx = 0; kx < nodes; ++kx) {
        const double w = s.wx[kx] * s.wy[ky];
        for (int c = 0; c < 4; ++c) acc[c] += w * potential_[c][row + kx];
      }
    }
    sums.row(i) << acc[0], acc[1], acc[2], acc[3];
  }
  return sums;
}

bool KernelSums::Inside(double x, double y) const {
  const double u = x - centre_.x(), v = y - centre_.y();
  const double hi_x = lo_x_ + boxes_x_ * box_, hi_y = lo_y_ + boxes_y_ * box_;
  return u >= lo_x_ && u <= hi_x && v >= lo_y_ && v <= hi_y;
}

Eigen::Vector4d KernelSums::At(double x, double y) const {
  const double u = x - centre_.x(), v = y - centre_.y();
  Eigen::Vector4d acc = Eigen::Vector4d::Zero();
  if (!Inside(x, y)) {
    for (Eigen::Index j = 0; j < sources_.rows(); ++j) {
      const double bx = sources_(j, 0), by = sources_(j, 1);
      const double k2 = Kernel2(u - bx, v - by);
      acc += k2 * Eigen::Vector4d(1.0, bx, by, bx * bx + by * by);
    }
    return acc;
  }
  const Stencil s = StencilAt(u, v);
  const int nodes = options_.nodes;
  for (int ky = 0; ky < nodes; ++ky) {
    const std::size_t row = static_cast<std::size_t>(s.box_y * nodes + ky) * nx_ + s.box_x * nodes;
    for (int kx = 0; kx < nodes; ++kx) {
      const double w = s.wx[kx] * s.wy[ky];
      for (int c = 0; c < 4; ++c) acc[c] += w * potential_[c][row + kx];
    }
  }
  return acc;
}

}  // namespace df3d
