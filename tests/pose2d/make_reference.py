#!/usr/bin/python3
"""Writes what the pose2d tests compare df3d against, with Debian's python3-torch:

    make_reference.py OUT_DIR

Two small random networks (a: 2 stacks x 2 blocks, b: 1 stack x 1 block; 32 features), each in
OUT_DIR/a/ and OUT_DIR/b/:
  checkpoint.pth.tar  a pytorch-pose checkpoint as DeepFly3D saves them ('state_dict' with
                      DataParallel's `module.` prefix, plus epoch and optimizer entries)
  input.npy           uint8 (2, 256, 512): two grey images
  expected.npy        float32 (2, 19, 64, 128): the last stack's heatmaps of the images,
                      preprocessed as DeepFly3D does (grey / 255 - 0.22 on 3 channels)
  model.pt            the checkpoint converted by tools/convert_checkpoint.py --name test
  mirrored.pt         model.pt turned into its mirror image by tools/mirror_model.py
"""

import os
import subprocess
import sys

import numpy as np
import torch

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools")
sys.path.insert(0, TOOLS)
import hourglass_reference  # noqa: E402


def make(out, stacks, blocks, features, inplanes, seed):
    os.makedirs(out, exist_ok=True)
    torch.manual_seed(seed)
    generator = torch.Generator().manual_seed(seed)
    net = hourglass_reference.HourglassNet(stacks, blocks, 19, features, inplanes)
    hourglass_reference.randomize_batch_norm(net, generator)
    net.eval()
    # Smooth images with structure, not white noise: bright blobs on a dark background.
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:256, 0:512]
    images = np.zeros((2, 256, 512))
    for i in range(2):
        for _ in range(12):
            cx, cy, s = rng.uniform(0, 512), rng.uniform(0, 256), rng.uniform(4, 30)
            images[i] += rng.uniform(60, 200) * np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * s * s))
    images = np.clip(images + rng.normal(0, 4, images.shape), 0, 255).astype(np.uint8)
    x = torch.from_numpy(images.astype(np.float32) / 255.0 - 0.22).unsqueeze(1).expand(-1, 3, -1, -1)
    with torch.no_grad():
        expected = net(x.contiguous())[-1].numpy().astype(np.float32)
    state = {"module." + k: v for k, v in net.state_dict().items()}
    torch.save({"epoch": 7, "state_dict": state, "best_acc": 0.5, "optimizer": {"lr": 1e-4}},
               os.path.join(out, "checkpoint.pth.tar"))
    np.save(os.path.join(out, "input.npy"), images)
    np.save(os.path.join(out, "expected.npy"), expected)
    subprocess.run([sys.executable, os.path.join(TOOLS, "convert_checkpoint.py"),
                    os.path.join(out, "checkpoint.pth.tar"), os.path.join(out, "model.pt"), "--name", "test"],
                   check=True, stdout=subprocess.DEVNULL)
    subprocess.run([sys.executable, os.path.join(TOOLS, "mirror_model.py"), os.path.join(out, "model.pt"),
                    os.path.join(out, "mirrored.pt")], check=True, stdout=subprocess.DEVNULL)


def main():
    make(os.path.join(sys.argv[1], "a"), 2, 2, 32, 16, 5)
    make(os.path.join(sys.argv[1], "b"), 1, 1, 32, 16, 9)


if __name__ == "__main__":
    main()
