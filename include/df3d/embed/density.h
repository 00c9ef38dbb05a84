// The density of a 2D embedding on a square grid: each point spread by a Gaussian, as
// MotionMapper's behaviour maps.
#pragma once

#include <Eigen/Core>

namespace df3d {

struct DensityOptions {
  int grid = 1000;       // pixels per side of the square grid (at least 2)
  double sigma_px = 10;  // Gaussian standard deviation, in grid pixels (0: no smoothing)
  double margin = 0.05;  // extra room around the points, as a fraction of their extent
};

// Where the grid lies in embedding coordinates: pixel (row r, column c) has its centre at
// x = x0 + c * cell, y = y0 + r * cell.
struct GridFrame {
  double x0 = 0.0;
  double y0 = 0.0;
  double cell = 1.0;
  int size = 0;
  // The pixel a point falls in (the nearest pixel centre), clamped to the grid; NaN gives 0.
  int Column(double x) const;
  int Row(double y) const;
};

// A square grid frame covering `points` (N x 2, columns x and y) with the options' margin, the
// same extent in x and y, centred on the points' bounding box; the first and last pixel centres
// lie on the frame's edges. Points that all coincide get a frame 1 unit wide (wider for huge
// coordinates, so that the cell stays resolvable). Throws InputError for no points, non-finite
// coordinates, grid < 2 or a negative or non-finite margin.
GridFrame FrameFor(const Eigen::MatrixX2d& points, const DensityOptions& options);

// Density (rows = y, columns = x), summing to 1 over the grid: each point adds a Gaussian of
// sigma_px pixels at its position (bilinearly split between the four pixels around it; points
// outside the frame are clamped onto its edge), the Gaussian truncated at ceil(4 sigma) pixels
// along each axis, so that the density is exactly 0 at pixels more than ceil(4 sigma) + 1 pixels
// from every point in x or in y. The mass the Gaussians spread beyond the grid is dropped before
// normalising. The grid is frame.size pixels per side (options.grid is not used). Throws
// InputError for no points, non-finite coordinates, a bad frame or a negative sigma.
Eigen::ArrayXXd PointDensity(const Eigen::MatrixX2d& points, const GridFrame& frame,
                             const DensityOptions& options);

}  // namespace df3d
