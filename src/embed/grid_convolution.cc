#include "grid_convolution.h"

#include <algorithm>
#include <mutex>

#include "df3d/util/error.h"
#include "df3d/util/parallel.h"
#include "fftw_planner.h"

namespace df3d {

GridConvolution::GridConvolution(int nx, int ny, int grids)
    : nx_(nx), ny_(ny), mx_(2 * nx), my_(2 * ny), hx_(nx + 1) {
  DF3D_CHECK(nx >= 1 && ny >= 1 && grids >= 1);
  std::lock_guard<std::mutex> lock(FftwPlannerMutex());
  buffers_.resize(grids);
  for (Buffers& b : buffers_) {
    b.real = fftwf_alloc_real(static_cast<std::size_t>(ny_) * mx_);
    b.hat = fftwf_alloc_complex(static_cast<std::size_t>(my_) * hx_);
  }
  const std::size_t quadrant = static_cast<std::size_t>(ny_ + 1) * (nx_ + 1);
  quadrant_ = fftwf_alloc_real(quadrant);
  quadrant_hat_ = fftwf_alloc_real(quadrant);
  // The DFT of an even sequence of length 2n is the type-I DCT of its first n + 1 values.
  kernel_plan_ = fftwf_plan_r2r_2d(ny_ + 1, nx_ + 1, quadrant_, quadrant_hat_, FFTW_REDFT00, FFTW_REDFT00,
                                   FFTW_ESTIMATE);
  // Rows ny..2ny-1 of a padded grid are zero: only the first ny rows need a row transform
  // forward, and only the first ny rows of the result are wanted backward.
  const int row_length[1] = {mx_};
  const int column_length[1] = {my_};
  Buffers& b = buffers_[0];
  rows_forward_ = fftwf_plan_many_dft_r2c(1, row_length, ny_, b.real, nullptr, 1, mx_, b.hat, nullptr, 1, hx_,
                                          FFTW_ESTIMATE);
  columns_forward_ = fftwf_plan_many_dft(1, column_length, hx_, b.hat, nullptr, hx_, 1, b.hat, nullptr, hx_,
                                         1, FFTW_FORWARD, FFTW_ESTIMATE);
  columns_backward_ = fftwf_plan_many_dft(1, column_length, hx_, b.hat, nullptr, hx_, 1, b.hat, nullptr, hx_,
                                          1, FFTW_BACKWARD, FFTW_ESTIMATE);
  rows_backward_ = fftwf_plan_many_dft_c2r(1, row_length, ny_, b.hat, nullptr, 1, hx_, b.real, nullptr, 1,
                                           mx_, FFTW_ESTIMATE);
  DF3D_CHECK(kernel_plan_ && rows_forward_ && columns_forward_ && columns_backward_ && rows_backward_);
}

GridConvolution::~GridConvolution() {
  std::lock_guard<std::mutex> lock(FftwPlannerMutex());
  for (fftwf_plan p : {kernel_plan_, rows_forward_, columns_forward_, columns_backward_, rows_backward_}) {
    if (p) fftwf_destroy_plan(p);
  }
  for (Buffers& b : buffers_) {
    fftwf_free(b.real);
    fftwf_free(b.hat);
  }
  fftwf_free(quadrant_);
  fftwf_free(quadrant_hat_);
}

void GridConvolution::SetKernel(const std::function<double(int, int)>& kernel,
                                const std::array<double, 2>& key) {
  if (kernel_key_ == key) return;
  kernel_key_ = key;
  // Offset n along an axis is never needed (offsets are at most n - 1): it is 0.
  for (int dy = 0; dy <= ny_; ++dy) {
    for (int dx = 0; dx <= nx_; ++dx) {
      quadrant_[static_cast<std::size_t>(dy) * (nx_ + 1) + dx] =
          (dx == nx_ || dy == ny_) ? 0.0f : static_cast<float>(kernel(dx, dy));
    }
  }
  fftwf_execute(kernel_plan_);
  // The unnormalised inverse FFT's 1 / (mx my) is folded in.
  kernel_spectrum_.resize(static_cast<std::size_t>(my_) * hx_);
  const float scale = 1.0f / (static_cast<float>(mx_) * static_cast<float>(my_));
  for (int ky = 0; ky < my_; ++ky) {
    const int qy = ky <= ny_ ? ky : my_ - ky;
    for (int kx = 0; kx < hx_; ++kx) {
      kernel_spectrum_[static_cast<std::size_t>(ky) * hx_ + kx] =
          quadrant_hat_[static_cast<std::size_t>(qy) * (nx_ + 1) + kx] * scale;
    }
  }
}

void GridConvolution::Convolve(std::vector<std::vector<double>>& grids, ThreadPool& pool) {
  DF3D_CHECK(grids.size() <= buffers_.size() && !kernel_spectrum_.empty());
  const std::size_t nx = nx_, ny = ny_, mx = mx_, my = my_, hx = hx_;
  pool.For(grids.size(), [&](std::size_t g) {
    Buffers& b = buffers_[g];
    std::vector<double>& grid = grids[g];
    DF3D_CHECK(grid.size() == nx * ny);
    for (std::size_t r = 0; r < ny; ++r) {
      float* row = b.real + r * mx;
      for (std::size_t c = 0; c < nx; ++c) row[c] = static_cast<float>(grid[r * nx + c]);
      std::fill(row + nx, row + mx, 0.0f);
    }
    fftwf_execute_dft_r2c(rows_forward_, b.real, b.hat);
    std::fill(&b.hat[ny * hx][0], &b.hat[my * hx][0], 0.0f);
    fftwf_execute_dft(columns_forward_, b.hat, b.hat);
    for (std::size_t k = 0; k < my * hx; ++k) {
      b.hat[k][0] *= kernel_spectrum_[k];
      b.hat[k][1] *= kernel_spectrum_[k];
    }
    fftwf_execute_dft(columns_backward_, b.hat, b.hat);
    fftwf_execute_dft_c2r(rows_backward_, b.hat, b.real);
    for (std::size_t r = 0; r < ny; ++r) {
      for (std::size_t c = 0; c < nx; ++c) grid[r * nx + c] = b.real[r * mx + c];
    }
  });
}

GridConvolution& GridConvolutionCache::Get(int nx, int ny, int grids) {
  const std::tuple<int, int, int> key{nx, ny, grids};
  auto it =
      std::find_if(recent_.begin(), recent_.end(), [&](const auto& entry) { return entry.first == key; });
  if (it == recent_.end()) {
    if (recent_.size() == kKept) recent_.erase(recent_.begin());
    recent_.emplace_back(key, std::make_unique<GridConvolution>(nx, ny, grids));
    return *recent_.back().second;
  }
  std::rotate(it, it + 1, recent_.end());  // now the newest
  return *recent_.back().second;
}

}  // namespace df3d
