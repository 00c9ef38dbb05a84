#include "df3d/pose2d/detector.h"

#include <ATen/Parallel.h>
#include <torch/cuda.h>

#include <cstring>
#include <thread>

#include "df3d/util/error.h"
#include "hourglass.h"
#include "input_plane.h"

namespace df3d {

struct Detector::Impl {
  pose2d::HourglassNet net{nullptr};
  ModelInfo info;
  torch::Device device{torch::kCPU};
  DetectorOptions options;
};

Detector::Detector(const std::filesystem::path& model, const DetectorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  if (options.device == "cuda") {
    if (!torch::cuda::is_available()) {
      ThrowInputError("--device cuda: this libtorch has no CUDA or sees no GPU (use --device cpu)");
    }
    impl_->device = torch::Device(torch::kCUDA);
  } else if (options.device != "cpu") {
    ThrowInputError("device '{}' (expected cpu or cuda)", options.device);
  }
  const int threads =
      options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  at::set_num_threads(std::max(1, threads));
  impl_->net = pose2d::LoadModel(model, &impl_->info);
  impl_->net->eval();
  if (options.fold_batch_norm) impl_->net->FoldBatchNorm();
  impl_->net->to(impl_->device);
  if (options.channels_last) {
    torch::NoGradGuard no_grad;
    for (auto& p : impl_->net->parameters()) {
      if (p.dim() == 4) p.set_data(p.contiguous(torch::MemoryFormat::ChannelsLast));
    }
  }
}

Detector::~Detector() = default;

const ModelInfo& Detector::info() const { return impl_->info; }

std::string Detector::device() const { return impl_->device.str(); }

double Detector::flops_per_image() const {
  return pose2d::ForwardFlops(impl_->info.shape, impl_->info.input_height, impl_->info.input_width);
}

Heatmaps Detector::Run(const std::vector<cv::Mat>& images) {
  const int n = static_cast<int>(images.size());
  const int h = impl_->info.input_height, w = impl_->info.input_width;
  Heatmaps out;
  if (n == 0) return out;
  torch::InferenceMode guard;
  // (N, 1, H, W) grey in [0, 1] minus the mean, then 3 identical channels.
  torch::Tensor grey = torch::empty({n, 1, h, w}, torch::kFloat32);
  float* dst = grey.data_ptr<float>();
  const float mean = static_cast<float>(impl_->info.input_mean);
  for (int i = 0; i < n; ++i) {
    const cv::Mat& image = images[i];
    if (image.type() != CV_8UC1 || image.rows != h || image.cols != w) {
      ThrowInputError("detector: image {} of the batch is {}x{} type {} (expected {}x{} 8-bit grey)", i,
                      image.cols, image.rows, image.type(), w, h);
    }
    pose2d::WriteInputPlane(image, mean, dst + static_cast<std::size_t>(i) * h * w);
  }
  torch::Tensor input = grey.expand({n, 3, h, w}).to(impl_->device);
  input =
      impl_->options.channels_last ? input.contiguous(torch::MemoryFormat::ChannelsLast) : input.contiguous();
  torch::Tensor maps = impl_->net->forward(input).back();
  maps = maps.to(torch::kCPU, torch::kFloat32).contiguous();
  out.count = n;
  out.joints = static_cast<int>(maps.size(1));
  out.height = static_cast<int>(maps.size(2));
  out.width = static_cast<int>(maps.size(3));
  out.values.resize(maps.numel());
  std::memcpy(out.values.data(), maps.data_ptr<float>(), out.values.size() * sizeof(float));
  return out;
}

}  // namespace df3d
