// Linear convolution of several n x n grids with one symmetric kernel, by FFT on grids padded to
// 2n x 2n, in single precision. The plans of a size are made once and kept: t-SNE convolves at
// every iteration, and making an FFTW plan costs more than running it. Private to embed.
#pragma once

#include <fftw3.h>

#include <functional>
#include <map>
#include <memory>
#include <vector>

namespace df3d {

class GridConvolution {
 public:
  // n: nodes per side of the grids; grids: how many are convolved at once.
  GridConvolution(int n, int grids);
  ~GridConvolution();
  GridConvolution(const GridConvolution&) = delete;
  GridConvolution& operator=(const GridConvolution&) = delete;

  int n() const { return n_; }
  // The kernel as a function of the offset (dx, dy) in nodes, |dx|, |dy| < n; even in both.
  void SetKernel(const std::function<double(int, int)>& kernel);
  // grids[g] (n x n, row-major) is replaced by its convolution with the kernel; grids in parallel.
  void Convolve(std::vector<std::vector<double>>& grids, int threads);

 private:
  struct Buffers {
    float* real = nullptr;         // n rows x m
    fftwf_complex* hat = nullptr;  // m rows x (m/2 + 1)
  };
  int n_, m_, h_;
  std::vector<Buffers> buffers_;
  float* kernel_real_ = nullptr;  // m x m
  fftwf_complex* kernel_hat_ = nullptr;
  std::vector<float> kernel_spectrum_;  // real: the kernel is even
  fftwf_plan kernel_plan_ = nullptr;
  fftwf_plan rows_forward_ = nullptr, columns_forward_ = nullptr;
  fftwf_plan columns_backward_ = nullptr, rows_backward_ = nullptr;
};

// Convolutions by size, made on first use.
class GridConvolutionCache {
 public:
  GridConvolution& Get(int n, int grids);

 private:
  std::map<std::pair<int, int>, std::unique_ptr<GridConvolution>> cache_;
};

}  // namespace df3d
