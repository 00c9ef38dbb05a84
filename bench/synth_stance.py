#!/usr/bin/python3
"""The synthetic fly's stance against a real fly's, in 3D.

  bench/synth_stance.py REAL_POINTS3D SYNTH_POINTS3D
  bench/synth_stance.py --fit REAL_POINTS3D [MIDDLE_COXA_DEGREES]

Both files are points3d.csv (Anipose's layout): REAL_POINTS3D triangulated from the sample
(`df3d calibrate` then `df3d triangulate` on DeepFly3D's detections, as tools/demo.sh does);
SYNTH_POINTS3D a `df3d synth` experiment's truth/points3d.csv. Each frame is put in a body frame
made from its six body-coxa points: origin at their mean, forward from the hind to the front
coxae, lateral from the left to the right coxae (made orthogonal), up perpendicular to both
(the side the tarsus tips are not on). Prints, per leg pair and joint (then the antennae and the
abdomen's stripes), the median over frames and over the left and right sides of (forward,
|lateral|, up), real against synthetic, in the units of the calibration, and the difference; then
the mean and largest 3D distance over the legs' joints.

--fit prints the standing pose of src/synth/fly.cc that comes nearest to REAL_POINTS3D: per leg
pair, the leg of FlyModel::LegJoints (a planar chain in a vertical plane, the average fly's
segment lengths and attachments below, copied from include/df3d/synth/fly.h) whose joints are
nearest to the real ones in least squares, the real ones put in the synthetic body frame through
the two flies' coxa frames (the same forward and up; lateral as measured). The middle coxa's
angle is held (default -100: nearer the sample's -90..-146 the coxa-femur joint lies inside the
synthetic thorax).
"""
import csv
import sys

import numpy as np

PAIRS = ["F", "M", "H"]
JOINTS = ["body_coxa", "coxa_femur", "femur_tibia", "tibia_tarsus", "tarsus_tip"]
# Per side, one of each: where the head and the abdomen are in the coxae's frame.
BODY = ["antenna", "stripe_1", "stripe_2", "stripe_3"]


def read(path):
    """{joint: (frames, 3) array}, NaN where missing."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    names = sorted({k[:-2] for k in rows[0] if k.endswith("_x")})
    return {n: np.array([[float(r[f"{n}_{a}"]) for a in "xyz"] for r in rows]) for n in names}


def body_frames(points):
    """Per frame: origin (3,) and rotation rows (forward, right, up)."""
    coxa = {f"{s}{p}": points[f"{s}{p}_body_coxa"] for s in "RL" for p in PAIRS}
    origin = np.mean(list(coxa.values()), axis=0)
    forward = (coxa["RF"] + coxa["LF"]) - (coxa["RH"] + coxa["LH"])
    forward /= np.linalg.norm(forward, axis=1, keepdims=True)
    right = sum(coxa[f"R{p}"] - coxa[f"L{p}"] for p in PAIRS)
    right -= np.sum(right * forward, axis=1, keepdims=True) * forward
    right /= np.linalg.norm(right, axis=1, keepdims=True)
    up = np.cross(right, forward)
    tips = np.mean([points[f"{s}{p}_tarsus_tip"] for s in "RL" for p in PAIRS], axis=0) - origin
    if np.nanmedian(np.sum(tips * up, axis=1)) > 0:
        up = -up
    return origin, np.stack([forward, right, up], axis=1)


def stance(points):
    """{name: (forward, |lateral|, up)} medians over frames and sides; name without the side."""
    origin, rotation = body_frames(points)
    names = [f"{p}_{j}" for p in PAIRS for j in JOINTS] + [f"_{b}" for b in BODY]
    result = {}
    for name in names:
        local = []
        for side in "RL":
            v = np.einsum("fij,fj->fi", rotation, points[side + name] - origin)
            v[:, 1] = np.abs(v[:, 1])
            local.append(v)
        result[name.lstrip("_")] = np.nanmedian(np.concatenate(local), axis=0)
    return result


# The average fly of include/df3d/synth/fly.h: per pair F, M, H, segment lengths and attachments.
SEGMENTS = [[0.52, 0.95, 0.77, 0.86], [0.39, 1.12, 1.03, 1.13], [0.38, 1.12, 1.06, 1.17]]
ATTACHMENTS = np.array([[0.51, 0.565, 0.06], [0.14, 0.59, -0.14], [-0.20, 0.51, -0.25]])


def planar_leg(pair, attachment, yaw, flex):
    """FlyModel::LegJoints for a right leg: yaw in degrees from lateral, flex the four angles."""
    out = np.array([np.sin(np.radians(yaw)), np.cos(np.radians(yaw)), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    joints, elevation = [attachment], 0.0
    for length, angle in zip(SEGMENTS[pair], flex):
        elevation += np.radians(angle)
        joints.append(joints[-1] + length * (np.cos(elevation) * out + np.sin(elevation) * up))
    return np.array(joints)


def fit(real, middle_coxa):
    from scipy.optimize import least_squares

    # The synthetic coxa frame in the body frame: the real joints' (forward, lateral, up) go there.
    origin = np.array([ATTACHMENTS[:, 0].mean(), 0.0, ATTACHMENTS[:, 2].mean()])
    forward = (ATTACHMENTS[0] - ATTACHMENTS[2]) * [1, 0, 1]
    forward /= np.linalg.norm(forward)
    up = np.array([-forward[2], 0.0, forward[0]])
    print("pair  base_yaw   coxa  femur  tibia tarsus   rms")
    for p, pair in enumerate(PAIRS):
        target = np.array([origin + v[0] * forward + [0, v[1], 0] + v[2] * up
                           for v in (real[f"{pair}_{j}"] for j in JOINTS)])
        held = middle_coxa if pair == "M" else None
        def angles(x):
            return [held, *x[1:]] if held is not None else list(x[1:])
        def residuals(x):
            joints = planar_leg(p, ATTACHMENTS[p], x[0], angles(x))
            return ((joints[1:] - target[1:]) * [[0.3], [1], [1], [1]]).ravel()  # coxa-femur: weak
        x0 = [10.0, -60.0, 80.0, -95.0, 40.0] if held is None else [10.0, 80.0, -95.0, 40.0]
        x = least_squares(residuals, x0).x
        r = residuals(x)
        print(f"{pair:>4} {x[0]:9.1f} " + " ".join(f"{a:6.1f}" for a in angles(x)) +
              f" {np.sqrt(np.mean(r ** 2)):6.3f}")


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__.split("\n\n")[1])
    if sys.argv[1] == "--fit":
        fit(stance(read(sys.argv[2])), float(sys.argv[3]) if len(sys.argv) > 3 else -100.0)
        return
    real, synth = (stance(read(path)) for path in sys.argv[1:3])
    print(f"{'joint':<16} {'real fwd':>8} {'lat':>6} {'up':>6}   {'synth fwd':>9} {'lat':>6} "
          f"{'up':>6}   {'diff fwd':>8} {'lat':>6} {'up':>6}")
    legs = []
    for key in real:
        r, s = real[key], synth[key]
        d = s - r
        if key[0] in PAIRS and key[1] == "_":
            legs.append(np.linalg.norm(d))
        print(f"{key:<16} {r[0]:8.2f} {r[1]:6.2f} {r[2]:6.2f}   {s[0]:9.2f} {s[1]:6.2f} "
              f"{s[2]:6.2f}   {d[0]:8.2f} {d[1]:6.2f} {d[2]:6.2f}")
    print(f"legs' joints: mean distance {np.mean(legs):.2f}, largest {np.max(legs):.2f}")


if __name__ == "__main__":
    main()
