// Inference speed of df3d's Stacked Hourglass: images/s and GFLOP/s per configuration, on random
// grey images of the network's input size (the speed does not depend on the content).
//   df3d_pose2d_bench MODEL [images=8] [threads=2]
// Prints one line per configuration: batch, fold, layout, images_per_s, gflop_per_s.
#include <fmt/core.h>

#include <chrono>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <string>

#include "df3d/pose2d/detector.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    fmt::print(stderr, "usage: df3d_pose2d_bench MODEL [images=8] [threads=2]\n");
    return 2;
  }
  const std::string model = argv[1];
  const int images = argc > 2 ? std::atoi(argv[2]) : 8;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 2;
  struct Config {
    int batch;
    bool fold, channels_last;
  };
  const Config configs[] = {{1, true, true}, {1, false, true}, {1, true, false},
                            {2, true, true}, {4, true, true},  {8, true, true}};
  fmt::print("{:<6} {:<5} {:<13} {:>12} {:>12}\n", "batch", "fold", "layout", "images_per_s", "gflop_per_s");
  for (const Config& c : configs) {
    df3d::DetectorOptions options;
    options.threads = threads;
    options.fold_batch_norm = c.fold;
    options.channels_last = c.channels_last;
    df3d::Detector detector(model, options);
    const auto& info = detector.info();
    cv::RNG rng(1);
    std::vector<cv::Mat> batch;
    for (int i = 0; i < c.batch; ++i) {
      cv::Mat image(info.input_height, info.input_width, CV_8UC1);
      rng.fill(image, cv::RNG::UNIFORM, 0, 255);
      batch.push_back(image);
    }
    detector.Run(batch);  // warm-up: oneDNN picks and caches its kernels
    const int rounds = std::max(1, images / c.batch);
    const auto start = std::chrono::steady_clock::now();
    for (int r = 0; r < rounds; ++r) detector.Run(batch);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double rate = rounds * c.batch / s;
    fmt::print("{:<6} {:<5} {:<13} {:>12.2f} {:>12.1f}\n", c.batch, c.fold ? "yes" : "no",
               c.channels_last ? "channels-last" : "NCHW", rate, rate * detector.flops_per_image() * 1e-9);
  }
  return 0;
}
