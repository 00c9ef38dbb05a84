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
  (sharpness and texture) and the intersection of the two grey-level histograms (1: the same);
- where the gradient is: over the rows the fly fills in every camera (100-380), frames 0 and 7
  of each camera pooled, the mean gradient magnitude split by the size of the step (what the
  pixels with a gradient in each range add to the mean), and the grey of the bright pixels
  there (above 100 of 255: the fly, the ball's crest): 90th and 99th percentile per camera;
  the sharpness over the fly per camera (rows 140-380, frames 0 and 7: the gradient after a 1 px
  blur over the pixels above grey 60 and 4 px around them, its 90th and 99th percentile);
  and the outline's sharpness in the side and rear cameras: down each fifth column, from the
  first black pixel below the holder into the fly (a rise to above 90 of 255 within 15 px, at
  row 280 or above: lower down the columns meet the legs and the ball's crest), the steepest
  step per pixel, the rise and its 10-90 % width, medians over the columns;
- the body from back to belly: in the side and rear cameras, frames 0-7, down each fourth
  column over the fly's middle, the run of pixels above grey 40 that starts below the holder
  (row 95 or lower) and is 60-200 px long (the body, not a leg), resampled to 14 steps from
  its upper outline to its lower; the median of each step over the columns; and the abdomen's
  dark bands along the back: over the abdomen's columns, the grey a fifth of the way down each
  run, less its running median over 31 columns, its 10-90 % spread over the median grey
  (median over the frames), and the same half and four fifths of the way down;
- the holder: its rows 4-34 (above the fly in every camera), frame 0: mean grey, the share of
  saturated pixels, and its texture at 3-13 px (the mean absolute difference of a 3 px and a
  13 px box blur: the cracks and streaks in the lights' highlights);
- the coxae: per pair of legs, the 95th percentile of the grey in a 25 px box around each coxa's
  middle (half way from body_coxa to coxa_femur: DeepFly3D's detections on the sample, the truth
  on the synthetic fly), over frames 0-7 and every camera: median and 90th percentile;
- the thorax's side: per side and rear camera, the median grey of a 25 px box 0, 40 and 80 px
  above the middle leg's body-coxa joint (the detections; the truth), frames 0-7, median;
- the holder's lower edge in camera 1, frame 0: at eight columns away from the fly, the first
  row of 8 below grey 12 (median of 7 columns). (In camera 5 the sample's holder is too dark,
  grey ~18, for this.)
- along the tarsi: frames 0-14, every camera, each tarsus from tibia_tarsus to tarsus_tip at
  least 40 px long (DeepFly3D's detections; the visible truth), its middle 80 % sampled once a
  pixel, the brightest of 5 pixels across it (mean above grey 60: on the tarsus); how far that
  profile departs from its 15 px running mean (mean absolute, over its mean grey), median over
  the tarsi: the tarsomeres' joints and the mottle. (The sample's detections, a few px off,
  add to its figure.)
"""
import collections
import pathlib
import sys

import numpy as np
from PIL import Image
from scipy import ndimage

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


FLY_ROWS = slice(100, 380)
STEPS = [(0.0, 0.01), (0.01, 0.02), (0.02, 0.04), (0.04, 0.08), (0.08, np.inf)]
# The body's upper outline lies above this row in the side and rear cameras (sample and rig);
# below it a column down from the holder meets a leg or the ball's crest instead.
BODY_OUTLINE_LOWEST_ROW = 280


def frame(images, camera, index):
    """The camera's image of a frame, padded or not; None when there is none."""
    for name in (f"camera_{camera}_img_{index}.jpg", f"camera_{camera}_img_{index:06d}.jpg"):
        if (images / name).exists():
            return images / name
    return None


def fly_rows(images):
    """Per camera, the fly rows of frames 0 and 7 (those that exist)."""
    rows = {}
    for camera in range(7):
        found = [frame(images, camera, f) for f in (0, 7)]
        rows[camera] = [grey(p)[FLY_ROWS] for p in found if p is not None]
    return rows


def gradient_by_step(crops):
    magnitude = np.concatenate([np.hypot(*np.gradient(c)).ravel() for c in crops])
    return [float((magnitude * ((magnitude >= lo) & (magnitude < hi))).mean()) for lo, hi in STEPS], float(
        magnitude.mean())


# Below the holder's edge in every camera of the sample and the rig (the front camera's bright
# line lies above it).
SHARPNESS_ROWS = slice(140, 380)


def sharpness(crops):
    """The 90th and 99th percentile of the gradient (grey levels per px, after a 1 px blur) over the
    fly in `crops` (0-1 grey): pixels above grey 60 after the blur and 4 px around them."""
    values = []
    for c in crops:
        smooth = ndimage.gaussian_filter(c * 255.0, 1.0)
        fly = ndimage.binary_dilation(smooth > 60, iterations=4)
        values.append(np.hypot(*np.gradient(smooth))[fly])
    v = np.concatenate(values)
    return np.percentile(v, 90), np.percentile(v, 99)


def where_the_gradient_is(sample, synth):
    real, ours = fly_rows(sample / "images"), fly_rows(synth / "images")
    cameras = [c for c in range(7) if real[c] and ours[c]]
    if not cameras:
        return
    print()
    print("where the gradient is: rows 100-380, frames 0 and 7, real / synthetic")
    (a, a_mean), (b, b_mean) = (gradient_by_step([x for c in cameras for x in d[c]]) for d in (real, ours))
    print(f"  mean gradient {a_mean:.4f} / {b_mean:.4f}; what steps of each size add to it:")
    for (lo, hi), x, y in zip(STEPS, a, b):
        print(f"    {lo:.2f}-{hi:<4.2f} {x:.4f} / {y:.4f}")
    print("  bright pixels (grey > 100 of 255), 90th / 99th percentile:")
    for c in cameras:
        p = [np.percentile(v[v > 100 / 255], (90, 99)) * 255 for v in (np.concatenate([x.ravel() for x in d[c]])
                                                                      for d in (real, ours))]
        print(f"    camera {c}: {p[0][0]:.0f} / {p[1][0]:.0f}, {p[0][1]:.0f} / {p[1][1]:.0f}")
    print("  sharpness over the fly (rows 140-380): 90th / 99th percentile of the gradient after a 1 px")
    print("  blur, grey levels per px, real / synthetic:")
    for c in cameras:
        a, b = (sharpness([grey(p)[SHARPNESS_ROWS] for p in (frame(d / "images", c, f) for f in (0, 7))
                           if p is not None]) for d in (sample, synth))
        print(f"    camera {c}: {a[0]:4.1f} / {b[0]:4.1f}, {a[1]:4.1f} / {b[1]:4.1f}")
    print("  the fly's upper outline, frame 0: steepest step, rise (grey levels), 10-90 % width (px):")
    for c in (0, 1, 5, 6):
        r, o = (first_image(d / "images", c) for d in (sample, synth))
        if r is None or o is None:
            continue
        a, b = outline_profile(grey(r)), outline_profile(grey(o))
        if a is not None and b is not None:
            print(f"    camera {c}: {a[0]:.0f} / {b[0]:.0f}, {a[1]:.0f} / {b[1]:.0f}, {a[2]:.0f} / {b[2]:.0f}")


def outline_profile(image):
    """Medians over the columns of (steepest step, rise, 10-90 % width) at the fly's upper outline,
    grey levels of 255; None where no column crosses one."""
    found = []
    for x in range(150, image.shape[1] - 210, 5):
        column = image[:, x] * 255.0
        y = 100
        while y < 460 and column[y] >= 25:  # the holder
            y += 1
        while y < 460 and column[y] < 25:  # the black between it and the fly
            y += 1
        if y > BODY_OUTLINE_LOWEST_ROW or y + 15 >= image.shape[0]:
            continue
        profile = column[y - 6:y + 15]
        low, high = profile[0], profile[-1]
        if high < 90:
            continue
        width = np.argmax(profile > low + 0.9 * (high - low)) - np.argmax(profile > low + 0.1 * (high - low))
        found.append((np.diff(profile).max(), high - low, width))
    return np.median(np.array(found), axis=0) if found else None


# The fly's middle in the side and rear cameras (columns), where the body from back to belly is
# read; the same in the sample and the rig.
BODY_COLUMNS = {0: range(200, 460, 4), 1: range(150, 420, 4), 5: range(540, 810, 4), 6: range(500, 760, 4)}


def body_run(column):
    """The longest run above grey 40 below row 60 of a column (255 levels), as (start, end)."""
    on = column > 40
    best, y = (0, 0), 60
    while y < len(column):
        if not on[y]:
            y += 1
            continue
        end = y
        while end < len(column) and on[end]:
            end += 1
        if end - y > best[1] - best[0]:
            best = (y, end)
        y = end
    return best


# The abdomen's columns in the same cameras, where its bands along the back are read.
ABDOMEN_COLUMNS = {0: range(200, 400, 2), 1: range(150, 330, 2), 5: range(630, 810, 2), 6: range(560, 760, 2)}


def body_runs(images, camera, columns):
    """Per frame 0-7, the image (255 levels) and the body's run (start, end) in each column, or
    (None, None)."""
    for index in range(8):
        path = frame(images, camera, index)
        if path is None:
            continue
        image = grey(path) * 255.0
        runs = []
        for x in columns:
            start, end = body_run(image[:, x])
            runs.append((start, end) if start >= 95 and end <= 400 and 60 <= end - start <= 200 else (None, None))
        yield image, runs


def back_to_belly(images, camera):
    """The median profile of the body from its upper outline to its lower (14 steps), or None."""
    profiles = []
    for image, runs in body_runs(images, camera, BODY_COLUMNS[camera]):
        for x, (start, end) in zip(BODY_COLUMNS[camera], runs):
            if start is not None:
                values = image[start:end, x]
                profiles.append(np.interp(np.linspace(0, len(values) - 1, 16), np.arange(len(values)), values)[1:-1])
    return np.median(np.array(profiles), axis=0) if profiles else None


def band_contrast(images, camera, depths):
    """The abdomen's bands at each of `depths` of the way from its upper outline to its lower (0.2:
    along its back): detrended 10-90 % spread over the median grey, or None; the frames read once."""
    spreads = {depth: [] for depth in depths}
    for image, runs in body_runs(images, camera, ABDOMEN_COLUMNS[camera]):
        for depth in depths:
            at = [(start + int(depth * (end - start)), x)
                  for x, (start, end) in zip(ABDOMEN_COLUMNS[camera], runs) if start is not None]
            v = np.array([np.median(image[y - 2:y + 3, x]) for y, x in at])
            if len(v) <= 20:
                continue
            trend = np.array([np.median(v[max(0, i - 15):i + 16]) for i in range(len(v))])
            spreads[depth].append((np.percentile(v - trend, 90) - np.percentile(v - trend, 10)) / np.median(v))
    return [float(np.median(spreads[depth])) if spreads[depth] else None for depth in depths]


def the_body_from_back_to_belly(sample, synth):
    print()
    print("the body from back to belly: upper outline to lower in 14 steps, frames 0-7 (grey of 255)")
    for camera in BODY_COLUMNS:
        for name, d in (("real", sample), ("synthetic", synth)):
            profile = back_to_belly(d / "images", camera)
            if profile is not None:
                print(f"    camera {camera} {name:>9}: " + " ".join(f"{v:3.0f}" for v in profile))
    print("  the abdomen's bands a fifth, half and four fifths of the way down (0.2: along the back),")
    print("  spread over grey, real / synthetic:")
    for camera in ABDOMEN_COLUMNS:
        real, ours = (band_contrast(d / "images", camera, (0.2, 0.5, 0.8)) for d in (sample, synth))
        cells = [f"{a:.2f} / {b:.2f}" if a is not None and b is not None else "-" for a, b in zip(real, ours)]
        print(f"    camera {camera}: " + ", ".join(cells))


def holder_band(image):
    """Rows 4-34 of an image (0-1): mean grey and saturated share (255 levels), and the texture
    at 3-13 px (mean absolute difference of a 3 px and a 13 px box blur)."""
    band = image[4:34] * 255.0
    texture = ndimage.uniform_filter(band, 3, mode="nearest") - ndimage.uniform_filter(band, 13, mode="nearest")
    return band.mean(), (band >= 250).mean(), np.abs(texture)[2:-2, 2:-2].mean()


def the_holder(sample, synth):
    print()
    print("the holder, rows 4-34 of frame 0, real / synthetic: mean grey, saturated share, texture at 3-13 px")
    for camera in range(7):
        r, o = (first_image(d / "images", camera) for d in (sample, synth))
        if r is None or o is None:
            continue
        (m0, s0, t0), (m1, s1, t1) = (holder_band(grey(p)) for p in (r, o))
        print(f"    camera {camera}: {m0:5.1f} / {m1:<5.1f} {s0:.3f} / {s1:.3f} {t0:4.2f} / {t1:.2f}")


def images_and_joints(experiment, points, visible_only, frames):
    """Per camera's image of frames 0..frames-1 that exists: the image (255 levels), its
    joints' positions by name and the camera."""
    joints = collections.defaultdict(dict)
    for frame_index, camera, joint, x, y in points2d_csv.rows(points, visible_only):
        if frame_index < frames:
            joints[(frame_index, camera)][joint] = np.array((x, y))
    for (frame_index, camera), at in joints.items():
        path = frame(experiment / "images", camera, frame_index)
        if path is not None:
            yield grey(path) * 255.0, at, camera


def coxa_brightness(experiment, points):
    """Per pair of legs (F, M, H), the 95th percentiles of the grey (255 levels) in 25 px boxes
    around the coxae's middles, frames 0-7."""
    found = collections.defaultdict(list)
    for image, at, _ in images_and_joints(experiment, points, False, 8):
        for leg in ("RF", "RM", "RH", "LF", "LM", "LH"):
            if f"{leg}_body_coxa" in at and f"{leg}_coxa_femur" in at:
                x, y = ((at[f"{leg}_body_coxa"] + at[f"{leg}_coxa_femur"]) / 2).astype(int)
                box = image[max(0, y - 12):y + 13, max(0, x - 12):x + 13]
                if box.size:
                    found[leg[1]].append(np.percentile(box, 95))
    return found


def the_coxae(sample, synth):
    print()
    print("the coxae: 95th percentile of the grey around each, median (90th percentile), real / synthetic")
    real = coxa_brightness(sample, sample / "points2d.csv")
    ours = coxa_brightness(synth, synth / "truth" / "points2d.csv")
    for pair, name in (("F", "front"), ("M", "middle"), ("H", "hind")):
        if real[pair] and ours[pair]:
            a, b = (f"{np.median(v):.0f} ({np.percentile(v, 90):.0f})" for v in (real[pair], ours[pair]))
            print(f"    {name:>6}: {a} / {b}")


# Heights above the middle leg's body-coxa joint, px: the thorax's side from the coxa up.
THORAX_HEIGHTS = (0, 40, 80)


def thorax_side(experiment, points):
    """Per (camera, height of THORAX_HEIGHTS), the median greys (255 levels) of 25 px boxes that
    far above the middle leg's body-coxa joint of the camera's side (R in cameras 0-2, L in 4-6),
    frames 0-7."""
    found = collections.defaultdict(list)
    for image, at, camera in images_and_joints(experiment, points, False, 8):
        joint = ("R" if camera < 3 else "L") + "M_body_coxa"
        if camera == 3 or joint not in at:
            continue
        x, y = at[joint].astype(int)
        for height in THORAX_HEIGHTS:
            top = y - height - 12
            if top >= 0 and x >= 12:
                found[(camera, height)].append(np.median(image[top:top + 25, x - 12:x + 13]))
    return found


def the_thorax_side(sample, synth):
    print()
    print("the thorax's side: median grey of a 25 px box 0, 40 and 80 px above the middle coxa's body")
    print("joint, frames 0-7, median over them, real / synthetic")
    real = thorax_side(sample, sample / "points2d.csv")
    ours = thorax_side(synth, synth / "truth" / "points2d.csv")
    for camera in (0, 1, 2, 4, 5, 6):
        cells = [f"{np.median(real[(camera, h)]):3.0f} / {np.median(ours[(camera, h)]):3.0f}"
                 for h in THORAX_HEIGHTS if real[(camera, h)] and ours[(camera, h)]]
        if cells:
            print(f"    camera {camera}: " + ",   ".join(cells))


HOLDER_EDGE_COLUMNS = (40, 120, 200, 280, 680, 760, 840, 920)


def holder_edge_row(image, x):
    """The first row of 8 below grey 12 (255 levels) down column x (median of 7), or -1."""
    column = np.median(image[:, x - 3:x + 4], axis=1) * 255.0
    dark = column < 12
    for y in range(len(column) - 8):
        if dark[y:y + 8].all():
            return y
    return -1


def the_holders_edge(sample, synth):
    r, o = (first_image(d / "images", 1) for d in (sample, synth))
    if r is None or o is None:
        return
    print()
    print("the holder's lower edge, camera 1, frame 0 (row at columns " +
          ", ".join(str(x) for x in HOLDER_EDGE_COLUMNS) + "):")
    for name, path in (("real", r), ("synthetic", o)):
        image = grey(path)
        print(f"    {name:>9}: " + " ".join(f"{holder_edge_row(image, x):3d}" for x in HOLDER_EDGE_COLUMNS))


def tarsus_departures(experiment, points, visible_only):
    """Per tarsus of frames 0-14 (long enough, on the tarsus), the departure of its grey profile
    from the profile's 15 px running mean, over its mean grey."""
    departures = []
    for image, at, _ in images_and_joints(experiment, points, visible_only, 15):
        for leg in ("RF", "RM", "RH", "LF", "LM", "LH"):
            a, b = at.get(f"{leg}_tibia_tarsus"), at.get(f"{leg}_tarsus_tip")
            if a is None or b is None:
                continue
            length = np.linalg.norm(b - a)
            if length < 40:
                continue
            across = np.array((-(b - a)[1], (b - a)[0])) / length
            t = np.linspace(0.1, 0.9, int(0.8 * length))
            centre = a + t[:, None] * (b - a)
            samples = [ndimage.map_coordinates(image, [(centre + k * across)[:, 1], (centre + k * across)[:, 0]],
                                               order=1) for k in (-2, -1, 0, 1, 2)]
            profile = np.max(samples, axis=0)
            if profile.mean() < 60:
                continue
            smooth = ndimage.uniform_filter1d(profile, 15)
            departures.append(np.abs(profile - smooth).mean() / profile.mean())
    return departures


def the_tarsi(sample, synth):
    real = tarsus_departures(sample, sample / "points2d.csv", visible_only=False)
    ours = tarsus_departures(synth, synth / "truth" / "points2d.csv", visible_only=True)
    if real and ours:
        print()
        print("along the tarsi, frames 0-14: departure from a 15 px running mean, over the grey, median (tarsi)")
        print(f"    real {np.median(real):.4f} ({len(real)}) / synthetic {np.median(ours):.4f} ({len(ours)})")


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
    where_the_gradient_is(sample, synth)
    the_body_from_back_to_belly(sample, synth)
    the_holder(sample, synth)
    the_coxae(sample, synth)
    the_thorax_side(sample, synth)
    the_holders_edge(sample, synth)
    the_tarsi(sample, synth)


if __name__ == "__main__":
    main()
