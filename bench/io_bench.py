#!/usr/bin/python3
"""df3d's file readers and writers beside pandas/numpy on the same files, as a table.

    bench/io_bench.py [build/release/bench/df3d_io_bench]

Runs the C++ benchmark (which writes the files), then times the Python reference reading and
writing the very same files, and prints median seconds and the ratio reference / df3d.
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT.parent / "shared" / "data" / "deepfly3d-sample"


def median_seconds(work, repeats=5):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return sorted(times)[len(times) // 2]


def main():
    binary = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "build/release/bench/df3d_io_bench")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        args = [str(binary), str(tmp)] + ([str(SAMPLE)] if SAMPLE.is_dir() else [])
        lines = subprocess.run(args, check=True, capture_output=True, text=True).stdout.splitlines()
        ours = {name: (float(seconds), what) for name, seconds, what in (l.split("\t") for l in lines)}

        p2 = pd.read_csv(tmp / "points2d.csv")
        p3 = pd.read_csv(tmp / "points3d.csv")
        cand = np.load(tmp / "candidates.npy")
        reference = {
            "points2d_read": median_seconds(lambda: pd.read_csv(tmp / "points2d.csv")),
            "points2d_write": median_seconds(lambda: p2.to_csv(tmp / "ref2.csv", index=False)),
            "points3d_read": median_seconds(lambda: pd.read_csv(tmp / "points3d.csv")),
            "points3d_write": median_seconds(lambda: p3.to_csv(tmp / "ref3.csv", index=False)),
            "npy_read": median_seconds(lambda: np.load(tmp / "candidates.npy")),
            "npy_write": median_seconds(lambda: np.save(tmp / "ref.npy", cand)),
        }
        assert len(p2) > 100000 and cand.shape == (7, 900, 38, 10, 3)

    print(f"{'operation':<16} {'df3d s':>9} {'reference s':>12} {'ref/df3d':>9}  what (reference)")
    for name, (seconds, what) in ours.items():
        ref = reference.get(name)
        ref_text = f"{ref:12.4f}" if ref is not None else f"{'-':>12}"
        ratio = f"{ref / seconds:9.2f}" if ref is not None else f"{'-':>9}"
        tool = "numpy" if name.startswith("npy") else "pandas" if ref is not None else "none"
        print(f"{name:<16} {seconds:9.4f} {ref_text} {ratio}  {what} ({tool})")


if __name__ == "__main__":
    main()
