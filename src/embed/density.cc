#include "df3d/embed/density.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "df3d/util/error.h"

namespace df3d {
namespace {

// Throws InputError naming the first point with a non-finite coordinate.
void CheckPoints(const Eigen::MatrixX2d& points, const char* what) {
  if (points.rows() == 0) ThrowInputError("{}: no points", what);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    if (!std::isfinite(points(i, 0)) || !std::isfinite(points(i, 1))) {
      ThrowInputError("{}: point {} has non-finite coordinates ({}, {})", what, i, points(i, 0),
                      points(i, 1));
    }
  }
}

// A pixel index for grid coordinate t (in cells from the first pixel centre), rounded to the
// nearest pixel centre and clamped to [0, size - 1].
int NearestPixel(double t, int size) {
  if (!(t > 0.0)) return 0;  // also NaN
  if (t >= size - 1) return size - 1;
  return static_cast<int>(std::floor(t + 0.5));
}

// The Gaussian's taps for offsets -radius..radius, normalised to sum 1.
std::vector<double> GaussianKernel(double sigma_px, int radius) {
  std::vector<double> kernel(2 * radius + 1, 1.0);
  if (sigma_px > 0.0) {
    for (int j = -radius; j <= radius; ++j) {
      kernel[j + radius] = std::exp(-0.5 * (j / sigma_px) * (j / sigma_px));
    }
  }
  double sum = 0.0;
  for (const double w : kernel) sum += w;
  for (double& w : kernel) w /= sum;
  return kernel;
}

}  // namespace

int GridFrame::Column(double x) const { return NearestPixel((x - x0) / cell, size); }
int GridFrame::Row(double y) const { return NearestPixel((y - y0) / cell, size); }

GridFrame FrameFor(const Eigen::MatrixX2d& points, const DensityOptions& options) {
  CheckPoints(points, "density frame");
  if (options.grid < 2)
    ThrowInputError("density frame: grid must be at least 2 pixels, got {}", options.grid);
  if (!std::isfinite(options.margin) || options.margin < 0.0) {
    ThrowInputError("density frame: margin must be a finite fraction >= 0, got {}", options.margin);
  }
  const double x_min = points.col(0).minCoeff(), x_max = points.col(0).maxCoeff();
  const double y_min = points.col(1).minCoeff(), y_max = points.col(1).maxCoeff();
  const double cx = 0.5 * x_min + 0.5 * x_max;  // halves first: no overflow for huge coordinates
  const double cy = 0.5 * y_min + 0.5 * y_max;
  const double extent = std::max(x_max - x_min, y_max - y_min);
  double span = extent * (1.0 + 2.0 * options.margin);
  if (!std::isfinite(span)) ThrowInputError("density frame: the points' extent {} is too large", extent);
  if (span == 0.0) {
    // All points coincide: any frame around them will do, as long as its cells are not lost in
    // the rounding of the coordinates themselves.
    span = std::max(1.0, 1e-6 * std::max(std::abs(cx), std::abs(cy)));
  }
  GridFrame frame;
  frame.size = options.grid;
  frame.cell = span / (options.grid - 1);
  frame.x0 = cx - 0.5 * span;
  frame.y0 = cy - 0.5 * span;
  return frame;
}

Eigen::ArrayXXd PointDensity(const Eigen::MatrixX2d& points, const GridFrame& frame,
                             const DensityOptions& options) {
  CheckPoints(points, "density");
  if (frame.size < 1 || !(frame.cell > 0.0) || !std::isfinite(frame.cell) || !std::isfinite(frame.x0) ||
      !std::isfinite(frame.y0)) {
    ThrowInputError("density: bad grid frame (size {}, cell {}, origin ({}, {}))", frame.size, frame.cell,
                    frame.x0, frame.y0);
  }
  if (!std::isfinite(options.sigma_px) || options.sigma_px < 0.0) {
    ThrowInputError("density: sigma_px must be finite and >= 0, got {}", options.sigma_px);
  }
  const int n = frame.size;

  // Each point's unit mass, split bilinearly between the four pixel centres around it.
  Eigen::ArrayXXd splat = Eigen::ArrayXXd::Zero(n, n);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    if (n == 1) {
      splat(0, 0) += 1.0;
      continue;
    }
    const double u = std::clamp((points(i, 0) - frame.x0) / frame.cell, 0.0, n - 1.0);
    const double v = std::clamp((points(i, 1) - frame.y0) / frame.cell, 0.0, n - 1.0);
    const int c = std::min(static_cast<int>(u), n - 2);
    const int r = std::min(static_cast<int>(v), n - 2);
    const double fu = u - c, fv = v - r;
    splat(r, c) += (1.0 - fu) * (1.0 - fv);
    splat(r, c + 1) += fu * (1.0 - fv);
    splat(r + 1, c) += (1.0 - fu) * fv;
    splat(r + 1, c + 1) += fu * fv;
  }

  // Taps beyond n - 1 pixels never land on the grid; capping the radius keeps a huge sigma cheap.
  const int radius = static_cast<int>(std::min(std::ceil(4.0 * options.sigma_px), n - 1.0));
  const std::vector<double> kernel = GaussianKernel(options.sigma_px, radius);

  // Separable convolution, done directly and only from nonzero pixels, so that every pixel out
  // of reach of all points stays exactly 0 (an FFT would leave round-off there). Eigen arrays are
  // column-major: the first pass runs down each column (along y), scattering each nonzero pixel.
  Eigen::ArrayXXd along_y = Eigen::ArrayXXd::Zero(n, n);
  std::vector<int> first(n, n), last(n, -1);  // rows of along_y's nonzero span, per column
  for (int c = 0; c < n; ++c) {
    for (int r = 0; r < n; ++r) {
      const double mass = splat(r, c);
      if (mass == 0.0) continue;
      const int lo = std::max(r - radius, 0), hi = std::min(r + radius, n - 1);
      for (int t = lo; t <= hi; ++t) along_y(t, c) += mass * kernel[t - r + radius];
      first[c] = std::min(first[c], lo);
      last[c] = hi;
    }
  }
  // The second pass spreads each nonzero column across its neighbours (along x).
  Eigen::ArrayXXd density = Eigen::ArrayXXd::Zero(n, n);
  for (int c = 0; c < n; ++c) {
    if (last[c] < 0) continue;
    const int rows = last[c] - first[c] + 1;
    const auto source = along_y.col(c).segment(first[c], rows);
    const int lo = std::max(c - radius, 0), hi = std::min(c + radius, n - 1);
    for (int t = lo; t <= hi; ++t) density.col(t).segment(first[c], rows) += kernel[t - c + radius] * source;
  }
  density /= density.sum();
  return density;
}

}  // namespace df3d
