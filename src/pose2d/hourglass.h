// The Stacked Hourglass network (Newell et al. 2016) as DeepFly3D adapts it, in libtorch, with the
// parameter names of pytorch-pose so that converted PyTorch checkpoints load one to one.
// Private to the pose2d module: this header includes libtorch.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "df3d/pose2d/model.h"

namespace df3d::pose2d {

// Pre-activation bottleneck: (BN, ReLU, conv) x 3 with 1x1, 3x3, 1x1 kernels and 2x expansion;
// a 1x1 convolution on the shortcut when the widths differ.
class BottleneckImpl : public torch::nn::Module {
 public:
  BottleneckImpl(int inplanes, int planes);
  torch::Tensor forward(torch::Tensor x);
  // For inference: bn2 and bn3 go into the convolutions before them, bn1 becomes a per-channel
  // scale and shift. The module computes the same function afterwards, in eval mode only.
  void FoldBatchNorm();

 private:
  torch::nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr}, bn3_{nullptr};
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr}, conv3_{nullptr};
  torch::nn::Sequential downsample_{nullptr};
  bool folded_ = false;
  torch::Tensor scale1_, shift1_;  // folded bn1, shaped (1, C, 1, 1)
};
TORCH_MODULE(Bottleneck);

// One hourglass of depth 4: at each level a residual branch at this resolution and one through
// max-pooling, the next level and nearest-neighbour upsampling.
class HourglassImpl : public torch::nn::Module {
 public:
  HourglassImpl(int blocks, int planes, int depth);
  torch::Tensor forward(torch::Tensor x);
  void FoldBatchNorm();

 private:
  torch::Tensor Level(int n, const torch::Tensor& x);
  int depth_;
  // branches_[level][0..2], plus [3] at the lowest level; pytorch-pose's hg[level][branch].
  std::vector<std::vector<torch::nn::Sequential>> branches_;
};
TORCH_MODULE(Hourglass);

class HourglassNetImpl : public torch::nn::Module {
 public:
  explicit HourglassNetImpl(const ModelShape& shape);
  // One heatmap tensor (N, joints, H/4, W/4) per stack; the last is the network's answer.
  std::vector<torch::Tensor> forward(torch::Tensor x);
  // Folds every batch norm into the convolution next to it (inference only, eval mode).
  void FoldBatchNorm();
  const ModelShape& shape() const { return shape_; }

 private:
  ModelShape shape_;
  torch::nn::Conv2d conv1_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr};
  torch::nn::Sequential layer1_{nullptr}, layer2_{nullptr}, layer3_{nullptr};
  std::vector<Hourglass> hg_;
  std::vector<torch::nn::Sequential> res_, fc_;
  std::vector<torch::nn::Conv2d> score_, fc2_, score2_;  // score.N, fc_.N, score_.N
  bool folded_ = false;
};
TORCH_MODULE(HourglassNet);

// Reads a model file written by tools/convert_checkpoint.py or `df3d train`. Throws InputError
// naming the file if it is not one, or if a tensor is missing, unexpected or of the wrong shape.
HourglassNet LoadModel(const std::filesystem::path& path, ModelInfo* info);

// Writes the network in the same format, atomically.
void SaveModel(const std::filesystem::path& path, HourglassNet& net, const ModelInfo& info);

// Multiply-adds x 2 of one forward pass at the given input size.
double ForwardFlops(const ModelShape& shape, int input_height, int input_width);

}  // namespace df3d::pose2d
