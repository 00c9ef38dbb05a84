#!/usr/bin/python3
"""The same Stacked Hourglass in Debian's python3-torch (tools/hourglass_reference.py), as
DeepFly3D runs it and in PyTorch's best CPU configuration, for bench/pose2d_bench.sh.

    pose2d_reference.py STACKS FEATURES [--images 8] [--threads 2] [--save MODEL_CHECKPOINT]

Prints one line per configuration: name, batch, layout, images_per_s (and writes the network
as a checkpoint with --save, so df3d converts and times the very same weights).
"""

import argparse
import os
import sys
import time

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
import hourglass_reference  # noqa: E402


def rate(net, batch, channels_last, images):
    x = torch.rand(batch, 3, 256, 512) - 0.22
    if channels_last:
        x = x.contiguous(memory_format=torch.channels_last)
    with torch.inference_mode():
        net(x)
        rounds = max(1, images // batch)
        start = time.perf_counter()
        for _ in range(rounds):
            net(x)
        return rounds * batch / (time.perf_counter() - start)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("stacks", type=int)
    p.add_argument("features", type=int)
    p.add_argument("--images", type=int, default=8)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--save", default="")
    p.add_argument("--configs", default="nchw8,cl1", help="comma-separated of nchw1, nchw8, cl1, cl8")
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    net = hourglass_reference.HourglassNet(a.stacks, 1, 19, a.features, 64).eval()
    if a.save:
        torch.save({"state_dict": net.state_dict()}, a.save)
    names = {"nchw1": (1, False), "nchw8": (8, False), "cl1": (1, True), "cl8": (8, True)}
    for name in a.configs.split(","):
        batch, cl = names[name]
        if cl:
            net = net.to(memory_format=torch.channels_last)
        print(f"{name} {batch} {'channels-last' if cl else 'NCHW'} {rate(net, batch, cl, a.images):.3f}", flush=True)


if __name__ == "__main__":
    main()
