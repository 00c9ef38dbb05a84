#include "hourglass.h"

#include <cmath>

namespace df3d::pose2d {
namespace {

namespace nn = torch::nn;

nn::Conv2d Conv(int in, int out, int kernel, int stride = 1) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel).stride(stride).padding(kernel / 2).bias(true));
}

// conv followed by bn becomes one convolution.
void FoldInto(nn::Conv2d& conv, const nn::BatchNorm2d& bn) {
  torch::NoGradGuard no_grad;
  const torch::Tensor inv = bn->weight / torch::sqrt(bn->running_var + bn->options.eps());
  conv->weight.mul_(inv.view({-1, 1, 1, 1}));
  conv->bias.copy_((conv->bias - bn->running_mean) * inv + bn->bias);
}

// A residual of `blocks` bottlenecks from `inplanes` to 2 x `planes` channels.
nn::Sequential Residual(int inplanes, int planes, int blocks) {
  nn::Sequential seq;
  seq->push_back(Bottleneck(inplanes, planes));
  for (int i = 1; i < blocks; ++i) seq->push_back(Bottleneck(2 * planes, planes));
  return seq;
}

void FoldResidual(const nn::Sequential& seq) {
  for (const auto& child : seq->children()) child->as<BottleneckImpl>()->FoldBatchNorm();
}

}  // namespace

BottleneckImpl::BottleneckImpl(int inplanes, int planes) {
  bn1_ = register_module("bn1", nn::BatchNorm2d(inplanes));
  conv1_ = register_module("conv1", Conv(inplanes, planes, 1));
  bn2_ = register_module("bn2", nn::BatchNorm2d(planes));
  conv2_ = register_module("conv2", Conv(planes, planes, 3));
  bn3_ = register_module("bn3", nn::BatchNorm2d(planes));
  conv3_ = register_module("conv3", Conv(planes, 2 * planes, 1));
  if (inplanes != 2 * planes) {
    downsample_ = register_module("downsample", nn::Sequential(Conv(inplanes, 2 * planes, 1)));
  }
}

torch::Tensor BottleneckImpl::forward(torch::Tensor x) {
  torch::Tensor out;
  if (folded_) {
    // x first, so that the result keeps x's memory layout (channels-last).
    out = conv1_(torch::relu_(x.mul(scale1_).add_(shift1_)));
    out = conv2_(torch::relu_(out));
    out = conv3_(torch::relu_(out));
  } else {
    out = conv1_(torch::relu(bn1_(x)));
    out = conv2_(torch::relu(bn2_(out)));
    out = conv3_(torch::relu(bn3_(out)));
  }
  return out.add_(downsample_ ? downsample_->forward(x) : x);
}

void BottleneckImpl::FoldBatchNorm() {
  if (folded_) return;
  torch::NoGradGuard no_grad;
  FoldInto(conv1_, bn2_);
  FoldInto(conv2_, bn3_);
  const torch::Tensor inv = bn1_->weight / torch::sqrt(bn1_->running_var + bn1_->options.eps());
  scale1_ = inv.view({1, -1, 1, 1}).clone();
  shift1_ = (bn1_->bias - bn1_->running_mean * inv).view({1, -1, 1, 1}).clone();
  folded_ = true;
}

HourglassImpl::HourglassImpl(int blocks, int planes, int depth) : depth_(depth) {
  nn::ModuleList levels;
  for (int i = 0; i < depth; ++i) {
    nn::ModuleList branches;
    branches_.emplace_back();
    for (int j = 0; j < (i == 0 ? 4 : 3); ++j) {
      branches_.back().push_back(Residual(2 * planes, planes, blocks));
      branches->push_back(branches_.back().back());
    }
    levels->push_back(branches);
  }
  register_module("hg", levels);
}

torch::Tensor HourglassImpl::Level(int n, const torch::Tensor& x) {
  auto& b = branches_[n - 1];
  torch::Tensor up1 = b[0]->forward(x);
  torch::Tensor low = b[1]->forward(torch::max_pool2d(x, 2, 2));
  low = n > 1 ? Level(n - 1, low) : b[3]->forward(low);
  low = b[2]->forward(low);
  return up1.add_(torch::upsample_nearest2d(low, {2 * low.size(2), 2 * low.size(3)}));
}

torch::Tensor HourglassImpl::forward(torch::Tensor x) { return Level(depth_, x); }

void HourglassImpl::FoldBatchNorm() {
  for (const auto& level : branches_) {
    for (const auto& branch : level) FoldResidual(branch);
  }
}

HourglassNetImpl::HourglassNetImpl(const ModelShape& shape) : shape_(shape) {
  const int ch = 2 * shape.features;
  conv1_ = register_module("conv1", Conv(3, shape.inplanes, 7, 2));
  bn1_ = register_module("bn1", nn::BatchNorm2d(shape.inplanes));
  layer1_ = register_module("layer1", Residual(shape.inplanes, shape.inplanes, 1));
  layer2_ = register_module("layer2", Residual(2 * shape.inplanes, shape.inplanes, 1));
  layer3_ = register_module("layer3", Residual(2 * shape.inplanes, shape.features, 1));
  nn::ModuleList hg, res, fc, score, fc2, score2;
  for (int i = 0; i < shape.stacks; ++i) {
    hg_.push_back(Hourglass(shape.blocks, shape.features, 4));
    hg->push_back(hg_.back());
    res_.push_back(Residual(ch, shape.features, shape.blocks));
    res->push_back(res_.back());
    fc_.push_back(nn::Sequential(Conv(ch, ch, 1), nn::BatchNorm2d(ch), nn::ReLU()));
    fc->push_back(fc_.back());
    score_.push_back(Conv(ch, shape.joints, 1));
    score->push_back(score_.back());
    if (i + 1 < shape.stacks) {
      fc2_.push_back(Conv(ch, ch, 1));
      fc2->push_back(fc2_.back());
      score2_.push_back(Conv(shape.joints, ch, 1));
      score2->push_back(score2_.back());
    }
  }
  register_module("hg", hg);
  register_module("res", res);
  register_module("fc", fc);
  register_module("score", score);
  register_module("fc_", fc2);
  register_module("score_", score2);
}

std::vector<torch::Tensor> HourglassNetImpl::forward(torch::Tensor x) {
  x = conv1_(x);
  if (!folded_) x = bn1_(x);
  x = layer1_->forward(torch::relu_(x));
  x = layer3_->forward(layer2_->forward(torch::max_pool2d(x, 2, 2)));
  std::vector<torch::Tensor> out;
  for (int i = 0; i < shape_.stacks; ++i) {
    torch::Tensor y = res_[i]->forward(hg_[i]->forward(x));
    y = fc_[i]->forward(y);
    out.push_back(score_[i]->forward(y));
    if (i + 1 < shape_.stacks) x = x + fc2_[i]->forward(y) + score2_[i]->forward(out.back());
  }
  return out;
}

void HourglassNetImpl::FoldBatchNorm() {
  if (folded_) return;
  torch::NoGradGuard no_grad;
  FoldInto(conv1_, bn1_);
  FoldResidual(layer1_);
  FoldResidual(layer2_);
  FoldResidual(layer3_);
  for (int i = 0; i < shape_.stacks; ++i) {
    hg_[i]->FoldBatchNorm();
    FoldResidual(res_[i]);
    // fc = conv, bn, relu: keep the conv (folded) and the relu.
    nn::Conv2d conv(std::dynamic_pointer_cast<nn::Conv2dImpl>(fc_[i]->ptr(0)));
    FoldInto(conv, nn::BatchNorm2d(std::dynamic_pointer_cast<nn::BatchNorm2dImpl>(fc_[i]->ptr(1))));
    fc_[i] = nn::Sequential(conv, nn::ReLU());
  }
  folded_ = true;
}

double ForwardFlops(const ModelShape& s, int height, int width) {
  auto bottleneck = [](double in, double planes, double pixels) {
    double f = in * planes + planes * planes * 9 + planes * 2 * planes;
    if (in != 2 * planes) f += in * 2 * planes;
    return 2.0 * f * pixels;
  };
  const double ch = 2.0 * s.features;
  const double p2 = (height / 2.0) * (width / 2.0), p4 = p2 / 4;
  double flops = 2.0 * 3 * s.inplanes * 49 * p2;
  flops += bottleneck(s.inplanes, s.inplanes, p2);
  flops += bottleneck(2.0 * s.inplanes, s.inplanes, p4);
  flops += bottleneck(2.0 * s.inplanes, s.features, p4);
  const double residual4 = s.blocks * bottleneck(ch, s.features, p4);
  // One hourglass: at level n (resolution p), up1 at p, two branches at p/4; three at the bottom.
  double hourglass = 0, pixels = p4;
  for (int level = 4; level >= 1; --level) {
    hourglass += residual4 * (pixels / p4) + 2 * residual4 * (pixels / 4 / p4);
    if (level == 1) hourglass += residual4 * (pixels / 4 / p4);
    pixels /= 4;
  }
  const double heads = 2.0 * (ch * ch + ch * s.joints) * p4;
  const double between = 2.0 * (ch * ch + s.joints * ch) * p4;
  flops += s.stacks * (hourglass + residual4 + heads) + (s.stacks - 1) * between;
  return flops;
}

}  // namespace df3d::pose2d
