// What a Stacked Hourglass model file holds, without libtorch: its shape and how it reads images.
#pragma once

#include <filesystem>
#include <string>

namespace df3d {

// The network's hyper-parameters (pytorch-pose's names in brackets).
struct ModelShape {
  int stacks = 2;      // hourglasses in sequence (num_stacks), 1-8
  int blocks = 1;      // bottlenecks per residual (num_blocks)
  int features = 128;  // bottleneck width (num_feats); the hourglass carries 2x this
  int inplanes = 64;   // width of the stem (inplanes)
  int joints = 19;     // heatmaps (num_classes): one side of the fly
};

struct ModelInfo {
  ModelShape shape;
  std::string name;          // free text stored in the file
  double input_mean = 0.22;  // subtracted from the [0, 1] grey value of each of 3 identical channels
  int input_width = 512;     // the image is resized to this before the network
  int input_height = 256;
};

}  // namespace df3d
