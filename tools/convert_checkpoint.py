#!/usr/bin/python3
"""Converts a PyTorch Stacked Hourglass checkpoint (pytorch-pose naming, as DeepFly3D publishes
them, with or without DataParallel's `module.` prefix) into the model file `df3d pose2d` loads.

    tools/convert_checkpoint.py CHECKPOINT.pth.tar OUT.pt [--name NAME]

The output is a plain `torch.save` of a dict of strings, numbers and tensors (no Python classes),
which libtorch's `torch::pickle_load` reads:
    format = "df3d-hourglass", version = 1, name, stacks, blocks, features, inplanes, joints,
    input_mean (subtracted from the [0, 1] grey value; DeepFly3D: 0.22),
    input_width, input_height (images are resized to this, DeepFly3D's 512 x 256),
    state = {parameter or buffer name: tensor}
The network's hyper-parameters are read from the tensors' shapes, so any depth and width converts.
"""

import argparse
import os
import re
import sys

import torch

FORMAT = "df3d-hourglass"
VERSION = 1


def state_dict_of(checkpoint):
    if isinstance(checkpoint, dict) and "state_dict" in checkpoint:
        checkpoint = checkpoint["state_dict"]
    if not isinstance(checkpoint, dict) or not checkpoint:
        raise ValueError("no state_dict (a dict of tensors) in the checkpoint")
    state = {}
    for key, value in checkpoint.items():
        if not torch.is_tensor(value):
            raise ValueError(f"entry {key!r} is not a tensor")
        if key.startswith("module."):
            key = key[len("module."):]
        state[key] = value.detach().to("cpu").contiguous().clone()
    return state


def hyper_parameters(state):
    def need(key):
        if key not in state:
            raise ValueError(f"missing {key!r}: not a pytorch-pose Stacked Hourglass")
        return state[key]

    stacks = len({m.group(1) for k in state if (m := re.match(r"score\.(\d+)\.weight$", k))})
    blocks = len({m.group(1) for k in state if (m := re.match(r"res\.0\.(\d+)\.conv1\.weight$", k))})
    if stacks == 0 or blocks == 0:
        raise ValueError("no score.N or res.0.N layers: not a pytorch-pose Stacked Hourglass")
    return {
        "stacks": stacks,
        "blocks": blocks,
        "features": int(need("layer3.0.conv1.weight").shape[0]),
        "inplanes": int(need("conv1.weight").shape[0]),
        "joints": int(need("score.0.weight").shape[0]),
    }


def convert(checkpoint, name="", input_mean=0.22):
    state = state_dict_of(checkpoint)
    model = {"format": FORMAT, "version": VERSION, "name": name, "input_mean": float(input_mean),
             "input_width": 512, "input_height": 256}
    model.update(hyper_parameters(state))
    model["state"] = state
    return model


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoint")
    parser.add_argument("out")
    parser.add_argument("--name", default="", help="a name stored in the model (default: none)")
    parser.add_argument("--input-mean", type=float, default=0.22, help="subtracted from [0,1] grey (0.22)")
    args = parser.parse_args()
    try:
        checkpoint = torch.load(args.checkpoint, map_location="cpu")
        model = convert(checkpoint, args.name, args.input_mean)
    except Exception as e:  # noqa: BLE001 -- any failure is the file's
        print(f"convert_checkpoint: {args.checkpoint}: {e}", file=sys.stderr)
        return 2
    tmp = args.out + ".tmp"
    torch.save(model, tmp)
    os.replace(tmp, args.out)
    print(f"{args.out}: {model['stacks']} stacks x {model['blocks']} blocks, {model['features']} features, "
          f"{model['joints']} joints, {len(model['state'])} tensors")
    return 0


if __name__ == "__main__":
    sys.exit(main())
