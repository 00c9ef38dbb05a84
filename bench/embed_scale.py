#!/usr/bin/python3
"""Makes many experiments for the scale test of `df3d embed` from a few real ones.

  bench/embed_scale.py OUT FRAMES BASE_EXPERIMENT...

Each new experiment OUT/<group>/trial_<i>/df3d/angles/angles.csv is one of the base experiments'
angles.csv (round robin; the group is the base's parent folder), shifted in time by a random
number of frames (circularly), each angle scaled by a random gain of 0.95-1.05 and given 0.5
degree of noise, so that no two experiments are identical. Prints the experiment folders, one
per line, for `xargs df3d embed`.
"""
import os
import sys

import numpy as np
import pandas as pd


def main():
    out, frames, bases = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    rng = np.random.default_rng(1)
    tables = []
    for base in bases:
        table = pd.read_csv(os.path.join(base, "df3d", "angles", "angles.csv"))
        group = os.path.basename(os.path.dirname(os.path.abspath(base)))
        tables.append((group, table))
    written, i = 0, 0
    while written < frames:
        group, table = tables[i % len(tables)]
        values = table.drop(columns="fnum").to_numpy()
        shift = int(rng.integers(len(values)))
        values = np.roll(values, shift, axis=0)
        values = values * rng.uniform(0.95, 1.05, size=values.shape[1]) + rng.normal(0, 0.5, size=values.shape)
        n = min(len(values), frames - written)
        folder = os.path.join(out, group, f"trial_{i:05d}")
        os.makedirs(os.path.join(folder, "df3d", "angles"), exist_ok=True)
        new = pd.DataFrame(values[:n], columns=table.columns.drop("fnum"))
        new["fnum"] = np.arange(n)
        new.to_csv(os.path.join(folder, "df3d", "angles", "angles.csv"), index=False, float_format="%.6g")
        print(folder)
        written += n
        i += 1


if __name__ == "__main__":
    main()
