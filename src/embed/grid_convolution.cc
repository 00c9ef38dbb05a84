#include "grid_convolution.h"

#include <algorithm>
#include <mutex>

#include "df3d/util/error.h"
#include "df3d/util/parallel.h"
#include "fftw_planner.h"

namespace df3d {

GridConvolution::GridConvolution(int n, int grids) : n_(n), m_(2 * n), h_(n + 1) {
  DF3D_CHECK(n >= 1 && grids >= 1);
  const std::size_t m = m_, h = h_;
  std::lock_guard<std::mutex> lock(FftwPlannerMutex());
  buffers_.resize(grids);
  for (Buffers& b : buffers_) {
    b.real = fftwf_alloc_real(static_cast<std::size_t>(n_) * m);
    b.hat = fftwf_alloc_complex(m * h);
  }
  kernel_real_ = fftwf_alloc_real(m * m);
  kernel_hat_ = fftwf_alloc_complex(m * h);
  kernel_plan_ = fftwf_plan_dft_r2c_2d(m_, m_, kernel_real_, kernel_hat_, FFTW_ESTIMATE);
  // The padded grid's rows n..2n-1 are zero: only the first n rows need a row transform forward,
  // and only the first n rows of the result are wanted backward.
  const int length[1] = {m_};
  Buffers& b = buffers_[0];
  rows_forward_ =
      fftwf_plan_many_dft_r2c(1, length, n_, b.real, nullptr, 1, m_, b.hat, nullptr, 1, h_, FFTW_ESTIMATE);
  columns_forward_ = fftwf_plan_many_dft(1, length, h_, b.hat, nullptr, h_, 1, b.hat, nullptr, h_, 1,
                                         FFTW_FORWARD, FFTW_ESTIMATE);
  columns_backward_ = fftwf_plan_many_dft(1, length, h_, b.hat, nullptr, h_, 1, b.hat, nullptr, h_, 1,
                                          FFTW_BACKWARD, FFTW_ESTIMATE);
  rows_backward_ =
      fftwf_plan_many_dft_c2r(1, length, n_, b.hat, nullptr, 1, h_, b.real, nullptr, 1, m_, FFTW_ESTIMATE);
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
  fftwf_free(kernel_real_);
  fftwf_free(kernel_hat_);
}

void GridConvolution::SetKernel(const std::function<double(int, int)>& kernel) {
  // Offsets 0..n-1 at the start of each axis, -(n-1)..-1 at its end; offset n is never needed.
  for (int r = 0; r < m_; ++r) {
    const int dy = r < n_ ? r : r - m_;
    for (int c = 0; c < m_; ++c) {
      const int dx = c < n_ ? c : c - m_;
      kernel_real_[static_cast<std::size_t>(r) * m_ + c] =
          (r == n_ || c == n_) ? 0.0f : static_cast<float>(kernel(dx, dy));
    }
  }
  fftwf_execute(kernel_plan_);
  // An even kernel has a real spectrum; the scale of the unnormalised inverse is folded in.
  kernel_spectrum_.resize(static_cast<std::size_t>(m_) * h_);
  const float scale = 1.0f / (static_cast<float>(m_) * static_cast<float>(m_));
  for (std::size_t k = 0; k < kernel_spectrum_.size(); ++k) kernel_spectrum_[k] = kernel_hat_[k][0] * scale;
}

void GridConvolution::Convolve(std::vector<std::vector<double>>& grids, int threads) {
  DF3D_CHECK(grids.size() <= buffers_.size() && !kernel_spectrum_.empty());
  const std::size_t n = n_, m = m_, h = h_;
  ParallelFor(grids.size(), threads, [&](std::size_t g) {
    Buffers& b = buffers_[g];
    std::vector<double>& grid = grids[g];
    DF3D_CHECK(grid.size() == n * n);
    for (std::size_t r = 0; r < n; ++r) {
      float* row = b.real + r * m;
      for (std::size_t c = 0; c < n; ++c) row[c] = static_cast<float>(grid[r * n + c]);
      std::fill(row + n, row + m, 0.0f);
    }
    fftwf_execute_dft_r2c(rows_forward_, b.real, b.hat);
    std::fill(&b.hat[n * h][0], &b.hat[m * h][0], 0.0f);
    fftwf_execute_dft(columns_forward_, b.hat, b.hat);
    for (std::size_t k = 0; k < m * h; ++k) {
      b.hat[k][0] *= kernel_spectrum_[k];
      b.hat[k][1] *= kernel_spectrum_[k];
    }
    fftwf_execute_dft(columns_backward_, b.hat, b.hat);
    fftwf_execute_dft_c2r(rows_backward_, b.hat, b.real);
    for (std::size_t r = 0; r < n; ++r) {
      for (std::size_t c = 0; c < n; ++c) grid[r * n + c] = b.real[r * m + c];
    }
  });
}

GridConvolution& GridConvolutionCache::Get(int n, int grids) {
  std::unique_ptr<GridConvolution>& slot = cache_[{n, grids}];
  if (!slot) slot = std::make_unique<GridConvolution>(n, grids);
  return *slot;
}

}  // namespace df3d
