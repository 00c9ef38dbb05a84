#!/usr/bin/python3
"""How far the synthetic fly is from the real recording, in numbers.

  bench/synth_realism.py SYNTH_EXPERIMENT [SAMPLE_DIR]

SYNTH_EXPERIMENT is a `df3d synth` output (images and truth, any behaviour; walking is the
sample's). Two tables:

- geometry: per camera, the median image position of each joint over the frames, real
  (DeepFly3D's detections on the sample) against synthetic (the truth, visible joints only);
  the mean and largest distance in pixels over the joints both have;
- appearance: per camera, statistics of the grey levels of whole frames (frame 0 of each):
  mean, the share of bright pixels (> 0.25, the fly and the ball), the mean gradient magnitude
  (sharpness and texture) and the intersection of the two grey-level histograms (1: the same).
"""
import collections
import pathlib
import sys

import numpy as np
from PIL import Image

import points2d_csv


def median_positions(path, visible_only):
    positions = collections.defaultdict(list)
    for _, camera, joint, x, y in points2d_csv.rows(path, visible_only):
        positions[(camera, joint)].append((x, y))
    return {key: np.median(np.array(v), axis=0) for key, v in positions.items()}


def grey(path):
    return np.asarray(Image.open(path).convert("L"), dtype=np.float64) / 255.0


def first_image(images, camera):
    """The camera's frame 0, padded or not (img_0 and img_000000 both sort first)."""
    found = sorted(images.glob(f"camera_{camera}_img_*"))
    return found[0] if found else None


def appearance(image):
    gy, gx = np.gradient(image)
    histogram, _ = np.histogram(image, bins=64, range=(0.0, 1.0))
    return image.mean(), (image > 0.25).mean(), np.hypot(gx, gy).mean(), histogram / histogram.sum()


def main():
    synth = pathlib.Path(sys.argv[1])
    sample = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else "../shared/data/deepfly3d-sample")
    real = median_positions(sample / "points2d.csv", visible_only=False)
    truth = median_positions(synth / "truth" / "points2d.csv", visible_only=True)

    print("geometry: median joint positions, synthetic truth against DeepFly3D's detections (px)")
    print(f"{'camera':>6} {'joints':>6} {'mean':>7} {'max':>7}  worst joint")
    distances = []
    for camera in range(7):
        keys = [k for k in real if k[0] == camera and k in truth]
        if not keys:
            continue
        d = {k[1]: float(np.linalg.norm(truth[k] - real[k])) for k in keys}
        worst = max(d, key=d.get)
        distances += d.values()
        print(f"{camera:>6} {len(keys):>6} {np.mean(list(d.values())):>7.1f} {d[worst]:>7.1f}  {worst}")
    print(f"{'all':>6} {len(distances):>6} {np.mean(distances):>7.1f} {np.max(distances):>7.1f}")

    print()
    print("appearance: frame 0 of each camera, real / synthetic")
    print(f"{'camera':>6} {'mean grey':>15} {'bright share':>15} {'mean gradient':>17} {'histogram overlap':>18}")
    overlaps = []
    for camera in range(7):
        r, s = first_image(sample / "images", camera), first_image(synth / "images", camera)
        if r is None or s is None:
            continue
        a, b = appearance(grey(r)), appearance(grey(s))
        overlap = np.minimum(a[3], b[3]).sum()
        overlaps.append(overlap)
        print(f"{camera:>6} {a[0]:>7.3f}/{b[0]:<7.3f} {a[1]:>7.3f}/{b[1]:<7.3f} "
              f"{a[2]:>8.4f}/{b[2]:<8.4f} {overlap:>18.3f}")
    if overlaps:
        print(f"{'all':>6} {'':>15} {'':>15} {'':>17} {np.mean(overlaps):>18.3f}")


if __name__ == "__main__":
    main()
