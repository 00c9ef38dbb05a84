#include "kernel_sums.h"

#include <algorithm>
#include <cmath>

#include "df3d/util/error.h"
#include "df3d/util/parallel.h"
#include "vector_loops.h"

namespace df3d {
namespace {

// The fewest boxes >= `boxes` with no prime factor but 2 and 3. FFTW is fastest on such sizes, and
// the coarse ladder (steps of at most 1/8) means few distinct grids, hence few plans, as an
// embedding grows.
int FriendlyBoxes(int boxes) {
  for (int m = std::max(boxes, 1);; ++m) {
    int r = m;
    while (r % 2 == 0) r /= 2;
    while (r % 3 == 0) r /= 3;
    if (r == 1) return m;
  }
}

}  // namespace

KernelSums::Lagrange::Lagrange(int count) : nodes(count) {
  DF3D_CHECK(count >= 1 && count <= 8);
  for (int k = 0; k < nodes; ++k) at[k] = (k + 0.5) / nodes;
  for (int k = 0; k < nodes; ++k) {
    double denominator = 1.0;
    for (int m = 0; m < nodes; ++m) {
      if (m != k) denominator *= at[k] - at[m];
    }
    scale[k] = 1.0 / denominator;
  }
}

// w_k = prod over m != k of (u - t_m), times 1 / prod (t_k - t_m): products of the differences
// before and after k, no division.
void KernelSums::Lagrange::Weights(double u, std::array<double, 8>& w) const {
  std::array<double, 8> difference;
  for (int m = 0; m < nodes; ++m) difference[m] = u - at[m];
  double before = 1.0;
  for (int k = 0; k < nodes; ++k) {
    w[k] = before * scale[k];
    before *= difference[k];
  }
  double after = 1.0;
  for (int k = nodes - 1; k >= 0; --k) {
    w[k] *= after;
    after *= difference[k];
  }
}

namespace {

const InterpolationOptions& Checked(const InterpolationOptions& options) {
  DF3D_CHECK(options.nodes >= 1 && options.nodes <= 8 && options.min_boxes >= 1 && options.box_width > 0);
  return options;
}

double Kernel2(double dx, double dy) {
  const double q = 1.0 / (1.0 + dx * dx + dy * dy);
  return q * q;
}

}  // namespace

KernelSums::KernelSums(const Points2& sources, const InterpolationOptions& options, int threads,
                       GridConvolutionCache* cache)
    : options_(Checked(options)),
      lagrange_(options.nodes),
      own_pool_(std::make_unique<ThreadPool>(threads)),
      pool_(own_pool_.get()) {
  Build(sources, cache);
}

KernelSums::KernelSums(const InterpolationOptions& options, ThreadPool& pool)
    : options_(Checked(options)), lagrange_(options.nodes), pool_(&pool) {}

void KernelSums::Build(const Points2& sources, GridConvolutionCache* cache) {
  DF3D_CHECK(sources.rows() > 0 && sources.allFinite());
  const InterpolationOptions& options = options_;
  const Eigen::Vector2d lo = sources.colwise().minCoeff().transpose();
  const Eigen::Vector2d hi = sources.colwise().maxCoeff().transpose();
  centre_ = 0.5 * (lo + hi);
  sources_ = sources.rowwise() - centre_.transpose();
  // One box size for both axes (the kernel depends on distance), at most box_width, and at
  // least min_boxes along the longer side. Below box_width the size is rounded down to a power
  // of 2^(1/8): as t-SNE's embedding grows, the grid's kernel then changes every few iterations
  // rather than at every one, and is kept in between.
  const Eigen::Vector2d extent = ((hi - lo).array() + 2.0 * options.margin).max(1e-6).matrix();
  const double widest = extent.maxCoeff() / options.min_boxes;
  box_ =
      widest >= options.box_width ? options.box_width : std::exp2(std::floor(8.0 * std::log2(widest)) / 8.0);
  boxes_x_ = FriendlyBoxes(std::max(1, static_cast<int>(std::ceil(extent.x() / box_ - 1e-9))));
  boxes_y_ = FriendlyBoxes(std::max(1, static_cast<int>(std::ceil(extent.y() / box_ - 1e-9))));
  nx_ = boxes_x_ * options.nodes;
  ny_ = boxes_y_ * options.nodes;
  // The grid is centred on the sources.
  lo_x_ = -0.5 * boxes_x_ * box_;
  lo_y_ = -0.5 * boxes_y_ * box_;

  // The short-range part reaches near_boxes boxes; without it there is no cell list to build.
  near_ = std::max(options.near_boxes, 0.0) * box_;
  if (near_ > 0.0) BuildCells();

  SpreadCharges();
  GridConvolutionCache local;
  GridConvolution& convolution = (cache ? *cache : local).Get(nx_, ny_, 4);
  const double h = box_ / options.nodes;
  convolution.SetKernel([this, h](int dx, int dy) { return Far(h * h * (dx * dx + dy * dy)); }, {h, near_});
  convolution.Convolve(potential_, *pool_);
}

// The four charges of every source spread onto the nodes (into potential_, convolved next): the
// stencils in parallel, then one charge per task (each grid sums its sources in the same order
// whatever the threads).
void KernelSums::SpreadCharges() {
  source_stencils_.resize(sources_.rows());
  pool_->Range(static_cast<std::size_t>(sources_.rows()), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) source_stencils_[i] = StencilAt(sources_(i, 0), sources_(i, 1));
  });
  potential_.resize(4);
  const int nodes = options_.nodes;
  pool_->For(4, [&](std::size_t c) {
    std::vector<double>& grid = potential_[c];
    grid.assign(static_cast<std::size_t>(nx_) * ny_, 0.0);
    for (Eigen::Index i = 0; i < sources_.rows(); ++i) {
      const double x = sources_(i, 0), y = sources_(i, 1);
      const double q = c == 0 ? 1.0 : c == 1 ? x : c == 2 ? y : x * x + y * y;
      const Stencil& s = source_stencils_[i];
      for (int ky = 0; ky < nodes; ++ky) {
        const std::size_t row = static_cast<std::size_t>(s.box_y * nodes + ky) * nx_ + s.box_x * nodes;
        const double wq = s.wy[ky] * q;
        for (int kx = 0; kx < nodes; ++kx) grid[row + kx] += s.wx[kx] * wq;
      }
    }
  });
}

KernelSums::Stencil KernelSums::StencilAt(double x, double y) const {
  Stencil s;
  const double fx = (x - lo_x_) / box_, fy = (y - lo_y_) / box_;
  s.box_x = std::clamp(static_cast<int>(std::floor(fx)), 0, boxes_x_ - 1);
  s.box_y = std::clamp(static_cast<int>(std::floor(fy)), 0, boxes_y_ - 1);
  lagrange_.Weights(fx - s.box_x, s.wx);
  lagrange_.Weights(fy - s.box_y, s.wy);
  return s;
}

// Sources bucketed in square cells of half the short range, their coordinates stored cell by
// cell: the sources within the range of a point are in the 5 x 5 cells around its own.
void KernelSums::BuildCells() {
  const double r2 = near_ * near_, q = 1.0 / (1.0 + r2);  // K2's Taylor polynomial at r2, as Far()
  near_kernel_.r2 = static_cast<float>(r2);
  near_kernel_.f0 = static_cast<float>(q * q);
  near_kernel_.f1 = static_cast<float>(-2.0 * q * q * q);
  near_kernel_.f2 = static_cast<float>(3.0 * q * q * q * q);
  const double cell = near_ / kCellsPerRange;
  cells_x_ = std::max(1, static_cast<int>(std::ceil(boxes_x_ * box_ / cell)));
  cells_y_ = std::max(1, static_cast<int>(std::ceil(boxes_y_ * box_ / cell)));
  cell_start_.assign(static_cast<std::size_t>(cells_x_) * cells_y_ + 1, 0);
  cell_of_.resize(sources_.rows());
  for (Eigen::Index i = 0; i < sources_.rows(); ++i) {
    cell_of_[i] = CellIndex(sources_(i, 0), sources_(i, 1));
    ++cell_start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  cell_x_.resize(sources_.rows());
  cell_y_.resize(sources_.rows());
  for (Eigen::Index i = 0; i < sources_.rows(); ++i) {
    const int k = cell_fill_[cell_of_[i]]++;
    cell_x_[k] = static_cast<float>(sources_(i, 0));
    cell_y_[k] = static_cast<float>(sources_(i, 1));
  }
}

int KernelSums::CellIndex(double u, double v) const {
  const double cell = near_ / kCellsPerRange;
  const int cx = std::clamp(static_cast<int>(std::floor((u - lo_x_) / cell)), 0, cells_x_ - 1);
  const int cy = std::clamp(static_cast<int>(std::floor((v - lo_y_) / cell)), 0, cells_y_ - 1);
  return cy * cells_x_ + cx;
}

double KernelSums::Far(double d2) const {
  const double c = near_ * near_;
  if (d2 >= c || near_ <= 0.0) return 1.0 / ((1.0 + d2) * (1.0 + d2));
  // K2 as a function of s = d^2 is (1 + s)^-2; its Taylor polynomial of degree 2 at s = c.
  const double q = 1.0 / (1.0 + c), e = d2 - c;
  return q * q * (1.0 - 2.0 * q * e + 3.0 * q * q * e * e);
}

void KernelSums::AddNear(double u, double v, double* acc) const {
  if (near_ <= 0.0) return;
  const int cell = CellIndex(u, v);
  const int cx = cell % cells_x_, cy = cell / cells_x_;
  // Sums of w, w d, w |d|^2 over offsets d = b - (u, v), turned into sums of w, w b, w |b|^2.
  double local[4] = {0.0, 0.0, 0.0, 0.0};
  constexpr int kReach = kCellsPerRange;
  for (int y = std::max(0, cy - kReach); y <= std::min(cells_y_ - 1, cy + kReach); ++y) {
    // The cells of a row are contiguous in the sorted order.
    const int first = y * cells_x_ + std::max(0, cx - kReach),
              last = y * cells_x_ + std::min(cells_x_ - 1, cx + kReach);
    const int begin = cell_start_[first], count = cell_start_[last + 1] - begin;
    AddNearSums(&cell_x_[begin], &cell_y_[begin], count, static_cast<float>(u), static_cast<float>(v),
                near_kernel_, local);
  }
  acc[0] += local[0];
  acc[1] += u * local[0] + local[1];
  acc[2] += v * local[0] + local[2];
  acc[3] += (u * u + v * v) * local[0] + 2.0 * (u * local[1] + v * local[2]) + local[3];
}

Sums4 KernelSums::AtSources() const {
  Sums4 sums;
  AtSources(sums);
  return sums;
}

void KernelSums::AtSources(Sums4& sums) const {
  sums.resize(sources_.rows(), 4);
  const int nodes = options_.nodes;
  pool_->Range(static_cast<std::size_t>(sources_.rows()), [&](std::size_t begin, std::size_t end) {
    for (std::size_t row = begin; row < end; ++row) {
      const Eigen::Index i = static_cast<Eigen::Index>(row);
      const Stencil& s = source_stencils_[i];
      double acc[4] = {0, 0, 0, 0};
      for (int ky = 0; ky < nodes; ++ky) {
        const std::size_t grid_row = static_cast<std::size_t>(s.box_y * nodes + ky) * nx_ + s.box_x * nodes;
        for (int kx = 0; kx < nodes; ++kx) {
          const double w = s.wx[kx] * s.wy[ky];
          for (int c = 0; c < 4; ++c) acc[c] += w * potential_[c][grid_row + kx];
        }
      }
      AddNear(sources_(i, 0), sources_(i, 1), acc);
      sums.row(i) << acc[0], acc[1], acc[2], acc[3];
    }
  });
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
  AddNear(u, v, acc.data());
  return acc;
}

}  // namespace df3d
