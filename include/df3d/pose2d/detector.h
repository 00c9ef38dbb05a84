// The 2D network behind a torch-free interface: grey images in, heatmaps out.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "df3d/pose2d/model.h"

namespace df3d {

struct DetectorOptions {
  std::string device = "cpu";   // "cpu" or "cuda" (CUDA needs a libtorch built with it)
  int threads = 0;              // intra-op threads on the CPU; 0: every core
  bool channels_last = true;    // NHWC tensors: oneDNN's fast path on CPUs
  bool fold_batch_norm = true;  // fold batch norms into the convolutions (same maps, fewer passes)
};

// Heatmaps of a batch, float32 (count, joints, height, width), C order.
struct Heatmaps {
  int count = 0, joints = 0, height = 0, width = 0;
  std::vector<float> values;
  const float* map(int image, int joint) const {
    return values.data() + (static_cast<std::size_t>(image) * joints + joint) * height * width;
  }
};

class Detector {
 public:
  // Throws InputError naming the model file if it cannot be read, or the device if it is not
  // available.
  Detector(const std::filesystem::path& model, const DetectorOptions& options);
  ~Detector();
  Detector(const Detector&) = delete;
  Detector& operator=(const Detector&) = delete;

  const ModelInfo& info() const;
  // Which device the network runs on, as libtorch names it ("cpu", "cuda:0").
  std::string device() const;
  // Operations x 2 of one forward pass.
  double flops_per_image() const;

  // `images`: 8-bit grey, each exactly input_width x input_height (see Preprocess). Returns the
  // last stack's heatmaps.
  Heatmaps Run(const std::vector<cv::Mat>& images);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace df3d
