#!/usr/bin/python3
"""The synthetic fly's legs and holder against the real recording's, in numbers.

  bench/synth_details.py SYNTH_EXPERIMENT [SAMPLE_DIR]

SYNTH_EXPERIMENT is a `df3d synth` output (images and truth; walking is the sample's). Two
tables, real (DeepFly3D's detections on the sample) against synthetic (the visible truth):

- legs: the width of each leg segment at half its peak grey above the background, across the
  segment at a quarter, half and three quarters of its length, where the leg lies over the dark
  background (both ends of the cross-section dark); medians over legs, frames and cameras;
- holder: per camera, the top 30 rows of frame 0 (the holder in every camera): mean and spread
  of the grey, how much faster it changes down the image than across it (horizontal streaks
  make this large), and the share of saturated pixels (the lights' highlights);
- sensor: the image's fine grain (the spread of what a 1 px Gaussian blur removes) over flat
  areas of each grey band, frames 0 and 7 of every camera, noise and fine texture together; and
  the black background (pixels never above 40 over frames 0-14): mean grey and spread over time;
  and the noise by grey: over frames 0-14, the spread over time of static pixels (the holder's
  top 40 rows, the background's 120 columns at either side of rows 150-300) by their mean grey,
  median per band.
"""
import collections
import pathlib
import sys

import numpy as np
from PIL import Image
from scipy import ndimage

import points2d_csv

SEGMENTS = [("body_coxa", "coxa_femur"), ("coxa_femur", "femur_tibia"), ("femur_tibia", "tibia_tarsus"),
            ("tibia_tarsus", "tarsus_tip")]
LEGS = ["RF", "RM", "RH", "LF", "LM", "LH"]


def detections(path, visible_only):
    """(frame, camera) -> joint -> (x, y)."""
    points = collections.defaultdict(dict)
    for frame, camera, joint, x, y in points2d_csv.rows(path, visible_only):
        points[(frame, camera)][joint] = np.array([x, y])
    return points


def image(images, camera, frame):
    paths = sorted(images.glob(f"camera_{camera}_img_{frame}.*")) + sorted(
        images.glob(f"camera_{camera}_img_{frame:06d}.*"))
    return np.asarray(Image.open(paths[0]).convert("L"), dtype=np.float64)


def half_max_width(grey, a, b, fraction):
    """The width (px) at half the peak above the background across segment a-b, or None."""
    length = np.linalg.norm(b - a)
    if length < 25:
        return None
    along = (b - a) / length
    normal = np.array([-along[1], along[0]])
    offsets = np.arange(-20, 20.5, 0.5)
    xy = (a + fraction * (b - a))[None, :] + offsets[:, None] * normal[None, :]
    profile = ndimage.map_coordinates(grey, [xy[:, 1], xy[:, 0]], order=1, mode="constant")
    if profile[:6].max() > 35 or profile[-6:].max() > 35:
        return None  # not over the background
    middle = len(offsets) // 2
    peak_at = middle - 8 + int(np.argmax(profile[middle - 8:middle + 9]))
    peak = profile[peak_at]
    if peak < 60:
        return None
    half = (peak + profile[[0, -1]].mean()) / 2
    low = high = peak_at
    while low > 0 and profile[low] > half:
        low -= 1
    while high < len(offsets) - 1 and profile[high] > half:
        high += 1
    return (high - low) * 0.5


def leg_widths(images, points, frames):
    widths = collections.defaultdict(list)
    for frame in frames:
        for camera in range(7):
            joints = points.get((frame, camera), {})
            if not joints:
                continue
            grey = image(images, camera, frame)
            for leg in LEGS:
                for s, (first, second) in enumerate(SEGMENTS):
                    if f"{leg}_{first}" not in joints or f"{leg}_{second}" not in joints:
                        continue
                    for k, fraction in enumerate((0.25, 0.5, 0.75)):
                        w = half_max_width(grey, joints[f"{leg}_{first}"], joints[f"{leg}_{second}"], fraction)
                        if w is not None:
                            widths[(s, k)].append(w)
    return widths


def holder(grey, rows=30):
    top = grey[:rows]
    smooth = ndimage.gaussian_filter(top, 2)
    down = np.abs(np.diff(smooth, axis=0)).mean()
    across = np.abs(np.diff(smooth, axis=1)).mean()
    return top.mean(), top.std(), down / across, (top > 230).mean()


GREY_BANDS = [(0, 10), (10, 40), (40, 65), (65, 90), (90, 115), (115, 140), (140, 165), (165, 205)]


def grain(grey):
    """Per grey band: the spread of the high-passed image over its flat pixels (None: < 200 of them)."""
    local = ndimage.uniform_filter(grey, 5)
    fine = grey - ndimage.gaussian_filter(grey, 1.0)
    gy, gx = np.gradient(ndimage.gaussian_filter(grey, 2.0))
    flat = np.hypot(gx, gy) < 1.0
    spreads = []
    for low, high in GREY_BANDS:
        pick = flat & (local >= low) & (local < high)
        spreads.append(fine[pick].std() if pick.sum() >= 200 else None)
    return spreads


def black_background(images, camera, frames):
    """Mean grey and mean spread over time of the pixels never above 40 in `frames`."""
    stack = np.stack([image(images, camera, f) for f in frames])
    pick = stack.max(axis=0) < 40
    return stack.mean(axis=0)[pick].mean(), stack.std(axis=0, ddof=1)[pick].mean()


NOISE_BANDS = [(0.5, 2), (2, 4), (4, 6), (6, 8), (8, 11), (11, 14), (14, 18), (18, 24), (24, 30), (30, 40),
               (40, 55), (55, 70), (70, 90), (90, 110), (110, 130), (130, 160), (160, 200)]


def noise_by_grey(images, frames):
    """Per band of NOISE_BANDS, the median spread over `frames` of the static pixels of that mean grey
    (None: < 300 of them)."""
    means, spreads = [], []
    for camera in range(7):
        stack = np.stack([image(images, camera, f) for f in frames])
        for rows, columns in ((slice(0, 40), slice(None)), (slice(150, 300), slice(0, 120)),
                              (slice(150, 300), slice(-120, None))):
            region = stack[:, rows, columns]
            means.append(region.mean(axis=0).ravel())
            spreads.append(region.std(axis=0).ravel())
    mean, spread = np.concatenate(means), np.concatenate(spreads)
    medians = []
    for low, high in NOISE_BANDS:
        pick = (mean >= low) & (mean < high)
        medians.append(float(np.median(spread[pick])) if pick.sum() >= 300 else None)
    return medians


def mean_grain(images, frames):
    spreads = [grain(image(images, camera, f)) for camera in range(7) for f in frames]
    return [np.mean([s[b] for s in spreads if s[b] is not None]) if any(s[b] is not None for s in spreads)
            else float("nan") for b in range(len(GREY_BANDS))]


def main():
    synth = pathlib.Path(sys.argv[1])
    sample = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else "../shared/data/deepfly3d-sample")
    real_points = detections(sample / "points2d.csv", False)
    synth_points = detections(synth / "truth" / "points2d.csv", True)
    synth_frames = sorted({f for f, _ in synth_points})
    real = leg_widths(sample / "images", real_points, range(15))
    fake = leg_widths(synth / "images", synth_points, synth_frames[::3])
    print("legs: width at half the peak grey over the background, px, at 1/4, 1/2, 3/4 (real / synthetic)")
    for s, (first, second) in enumerate(SEGMENTS):
        cells = []
        for k in range(3):
            r, f = real.get((s, k), []), fake.get((s, k), [])
            cells.append(f"{np.median(r) if r else float('nan'):5.1f} / {np.median(f) if f else float('nan'):5.1f}"
                         f" (n {len(r)}/{len(f)})")
        print(f"  {first}-{second:<14} " + "   ".join(cells))
    print()
    print("holder: top 30 rows of frame 0, real / synthetic")
    print(f"{'camera':>6} {'mean':>13} {'spread':>13} {'down/across':>13} {'saturated':>15}")
    for camera in range(7):
        a = holder(image(sample / "images", camera, 0))
        b = holder(image(synth / "images", camera, synth_frames[0]))
        print(f"{camera:>6} {a[0]:>6.1f}/{b[0]:<6.1f} {a[1]:>6.1f}/{b[1]:<6.1f} {a[2]:>6.2f}/{b[2]:<6.2f} "
              f"{a[3]:>7.3f}/{b[3]:<7.3f}")
    print()
    print("sensor: fine grain over flat areas by grey band (frames 0 and 7, all cameras), real / synthetic")
    real_grain = mean_grain(sample / "images", (0, 7))
    fake_grain = mean_grain(synth / "images", (synth_frames[0], synth_frames[min(7, len(synth_frames) - 1)]))
    for (low, high), r, f in zip(GREY_BANDS, real_grain, fake_grain):
        print(f"  grey {low:>3}-{high:<3} {r:6.2f} / {f:<6.2f}")
    if len(synth_frames) >= 15:
        print("black background (never above 40 over frames 0-14): mean grey, spread over time, real / synthetic")
        for camera in range(7):
            a = black_background(sample / "images", camera, range(15))
            b = black_background(synth / "images", camera, synth_frames[:15])
            print(f"{camera:>6} {a[0]:>6.2f}/{b[0]:<6.2f} {a[1]:>6.2f}/{b[1]:<6.2f}")
        print("noise by grey: spread over frames 0-14 of static pixels (holder, background) by their mean grey,")
        print("median, real / synthetic")
        real_noise = noise_by_grey(sample / "images", range(15))
        fake_noise = noise_by_grey(synth / "images", synth_frames[:15])
        def cell(x):
            return "   -" if x is None else f"{x:4.1f}"
        for (low, high), r, f in zip(NOISE_BANDS, real_noise, fake_noise):
            print(f"  grey {low:>5}-{high:<4} {cell(r)} / {cell(f)}")


if __name__ == "__main__":
    main()
