// Speed of WaveletSpectra on a MotionMapper-sized input: 34 joint-angle features of 100,000
// frames at 100 fps, the 25 default frequencies (5..50 Hz).
//
//   df3d_wavelet_bench [FRAMES [FEATURES [THREADS]]]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>

#include "df3d/embed/wavelet.h"

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 100000;
  const int features = argc > 2 ? std::atoi(argv[2]) : 34;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 2;
  const double fps = 100;

  // Angles that oscillate at a few gait-like frequencies, plus noise and a few tracking gaps.
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 0.1);
  Eigen::ArrayXXd traces(frames, features);
  for (int c = 0; c < features; ++c) {
    const double hz = 6 + 0.7 * c;
    for (int t = 0; t < frames; ++t) {
      traces(t, c) = 1.5 + std::sin(2 * std::numbers::pi * hz * t / fps + c) + noise(rng);
    }
    for (int t = 1000 + 37 * c; t < frames; t += 5000) traces(t, c) = std::nan("");
  }

  const df3d::WaveletOptions options;
  const auto start = std::chrono::steady_clock::now();
  const Eigen::MatrixXf spectra = df3d::WaveletSpectra(traces, fps, options, threads);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::printf("| samples | features | frequencies | threads | seconds | Msamples/s |\n");
  std::printf("|--------:|---------:|------------:|--------:|--------:|-----------:|\n");
  std::printf("| %d | %d | %d | %d | %.2f | %.2f |\n", frames, features, options.num_frequencies, threads,
              seconds, static_cast<double>(frames) * features / seconds / 1e6);
  // Keeps the result alive and shows it is not degenerate.
  std::printf("mean amplitude %.4f\n", spectra.mean());
  return 0;
}
