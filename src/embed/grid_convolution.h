// Linear convolution of several grids (ny rows x nx columns) with one kernel that is even in
// both axes, by FFT on grids padded to twice the size, in single precision. The plans of a size
// are made once and kept: t-SNE convolves at every iteration, and making an FFTW plan costs more
// than running it. Private to the embed module.
#pragma once

#include <fftw3.h>

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <tuple>
#include <vector>

#include "df3d/util/parallel.h"

namespace df3d {

class GridConvolution {
 public:
  GridConvolution(int nx, int ny, int grids);
  ~GridConvolution();
  GridConvolution(const GridConvolution&) = delete;
  GridConvolution& operator=(const GridConvolution&) = delete;

  // The kernel at offset (dx, dy) in nodes, 0 <= dx < nx, 0 <= dy < ny; even in both axes.
  // `key` names it (the parameters it depends on): a call with the kernel already set keeps it.
  void SetKernel(const std::function<double(int, int)>& kernel, const std::array<double, 2>& key);
  // Each grid (ny x nx, row-major) is replaced by its convolution with the kernel; the grids are
  // done in parallel on the pool's threads.
  void Convolve(std::vector<std::vector<double>>& grids, ThreadPool& pool);

 private:
  struct Buffers {
    float* real = nullptr;         // ny rows x mx
    fftwf_complex* hat = nullptr;  // my rows x hx
  };
  int nx_, ny_, mx_, my_, hx_;
  std::vector<Buffers> buffers_;
  float* quadrant_ = nullptr;           // (ny+1) x (nx+1): the kernel for offsets 0..n
  float* quadrant_hat_ = nullptr;       // its 2D type-I DCT
  std::vector<float> kernel_spectrum_;  // my x hx, real since the kernel is even
  std::optional<std::array<double, 2>> kernel_key_;
  fftwf_plan kernel_plan_ = nullptr;
  fftwf_plan rows_forward_ = nullptr, columns_forward_ = nullptr;
  fftwf_plan columns_backward_ = nullptr, rows_backward_ = nullptr;
};

// The convolutions of the last few sizes used, made on first use (each holds plans and buffers
// of tens of MB: an embedding that grows through many sizes must not keep them all).
class GridConvolutionCache {
 public:
  GridConvolution& Get(int nx, int ny, int grids);

 private:
  static constexpr std::size_t kKept = 2;
  std::vector<std::pair<std::tuple<int, int, int>, std::unique_ptr<GridConvolution>>> recent_;  // newest last
};

}  // namespace df3d
