// Sums of the squared Student-t kernel K2(a, b) = (1 + |a - b|^2)^-2 over a set of 2D source
// points, with four charges per source (1, b_x, b_y, |b|^2, coordinates taken from the grid's
// centre), evaluated by FFT-accelerated interpolation (Linderman et al. 2019): charges are spread
// onto a regular grid with Lagrange weights, convolved with the kernel by FFT, and interpolated
// back. O(N + G log G) instead of O(N^2).
//
// The kernel's sharp peak is what interpolation on a grid gets wrong, and what fixes t-SNE's
// local structure. So the kernel is split, as Ewald sums split the Coulomb potential: on the grid
// goes a smooth kernel, equal to K2 beyond a radius r (near_boxes boxes) and a quadratic in
// |a - b|^2 inside it (matching K2's value, slope and curvature at r), and the difference, nonzero
// only within r, is summed exactly (single precision, on offsets) over the neighbours found in a
// cell list. With the peak taken out, the grid can be coarse: what matters is the node spacing
// relative to r (1/6 by default). Private to the embed module.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "df3d/util/parallel.h"
#include "grid_convolution.h"
#include "vector_loops.h"

namespace df3d {

struct InterpolationOptions {
  double box_width = 3.0;   // boxes are at most this wide (embedding units)
  int min_boxes = 32;       // boxes per side at least
  int nodes = 3;            // Lagrange nodes per box and side
  double margin = 0.0;      // extra room around the sources (units), for queries off the sources
  double near_boxes = 2.0;  // the exact short-range part reaches this many boxes (0: grid only)
};

using Points2 = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
using Sums4 = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;

class KernelSums {
 public:
  // The sums over `sources`, on `threads` threads (0 = every core). `cache` keeps FFT plans
  // between calls; nullptr makes them for this call.
  KernelSums(const Points2& sources, const InterpolationOptions& options, int threads,
             GridConvolutionCache* cache = nullptr);
  // For sources that change from call to call (t-SNE's iterations): Build() before any sum.
  // The buffers, and the pool's threads, serve every Build.
  KernelSums(const InterpolationOptions& options, ThreadPool& pool);
  void Build(const Points2& sources, GridConvolutionCache* cache);

  // S0 = sum K2, S1 = sum K2 b (x, y), S3 = sum K2 |b|^2 at every source (itself included).
  Sums4 AtSources() const;
  void AtSources(Sums4& sums) const;  // into `sums`, resized if needed
  // The same sums at any point: interpolated inside the grid, summed directly outside it.
  Eigen::Vector4d At(double x, double y) const;
  // Where the charges' coordinates are taken from.
  Eigen::Vector2d centre() const { return centre_; }
  bool Inside(double x, double y) const;

 private:
  // Lagrange weights at u in [0, 1] for nodes at (k + 0.5) / nodes.
  struct Lagrange {
    explicit Lagrange(int nodes);
    void Weights(double u, std::array<double, 8>& w) const;
    int nodes;
    std::array<double, 8> at{};     // the nodes t_k
    std::array<double, 8> scale{};  // 1 / prod over m != k of (t_k - t_m)
  };
  struct Stencil {
    int box_x, box_y;
    std::array<double, 8> wx, wy;  // nodes <= 8
  };
  Stencil StencilAt(double x, double y) const;
  // The exact short-range part at (u, v) (grid coordinates), added to `acc`.
  void AddNear(double u, double v, double* acc) const;
  double Far(double d2) const;
  void BuildCells();
  void SpreadCharges();
  int CellIndex(double u, double v) const;  // the cell of (u, v), clamped to the grid
  static constexpr int kCellsPerRange = 2;  // cells of half the short range

  InterpolationOptions options_;
  Lagrange lagrange_;
  Points2 sources_;  // relative to centre_
  Eigen::Vector2d centre_;
  double lo_x_ = 0, lo_y_ = 0, box_ = 1;
  int boxes_x_ = 0, boxes_y_ = 0;
  int nx_ = 0, ny_ = 0;                         // nodes per row and per column
  std::vector<std::vector<double>> potential_;  // 4 grids of ny_ x nx_, row = y
  std::vector<Stencil> source_stencils_;
  std::unique_ptr<ThreadPool> own_pool_;  // with the first constructor
  ThreadPool* pool_ = nullptr;
  // The short-range split: radius, and sources sorted by cell.
  double near_ = 1.0;
  int cells_x_ = 0, cells_y_ = 0;
  std::vector<int> cell_start_;           // cells + 1 offsets into cell_x_, cell_y_
  std::vector<float> cell_x_, cell_y_;    // the sources' coordinates, cell by cell
  std::vector<int> cell_of_, cell_fill_;  // BuildCells' work space
  NearKernel near_kernel_;                // the short-range kernel's constants
};

}  // namespace df3d
