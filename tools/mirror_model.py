#!/usr/bin/python3
"""Turns a df3d network into its mirror image: every convolution kernel flipped left to right.

  tools/mirror_model.py IN.pt OUT.pt

The Stacked Hourglass is built of convolutions, batch norm, 2x2 max pooling and nearest
upsampling; with every kernel flipped it gives, on a mirrored image, the mirrored heat maps of
the original, all but exactly: the first convolution's stride-2 grid falls one input pixel off on
a mirrored image (an rms difference of 0.3 % of the maps', tests/pose2d/detector_test.cc). That is the start for a network whose training images were mirrored: the
synthetic fly's images before 2026-12-15 were the mirror images of the rig's (see
configs/rig_deepfly3d.toml), and models/synthetic-fly.pt was fine-tuned from the mirror of the
network trained on them. Maps keep their joints: the joints do not change sides, the image does.
"""
import sys

import torch


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    model = torch.load(sys.argv[1])
    if not isinstance(model, dict) or model.get("format") != "df3d-hourglass":
        sys.exit(f"{sys.argv[1]}: not a df3d network (no format 'df3d-hourglass')")
    flipped = 0
    for name, tensor in model["state"].items():
        if name.endswith(".weight") and tensor.dim() == 4:
            model["state"][name] = tensor.flip(-1).contiguous()
            flipped += 1
    torch.save(model, sys.argv[2])
    print(f"{sys.argv[2]}: {flipped} convolution kernels flipped")


if __name__ == "__main__":
    main()
