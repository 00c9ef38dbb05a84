#!/usr/bin/python3
"""The plain-scipy reference that df3d's calibrate benchmark is compared against.

    bench/calibrate_reference.py --points2d points2d.csv --calibration calibration.toml
                                 [--frames N] [--huber 20] [--json] [--write-points2d FILE]

What it does, the way aniposelib / DeepFly3D do it with numpy and scipy only (no OpenCV):
  1. reads points2d.csv (frame,camera,joint,x,y,score; x = column, y = row; score and any
     other column are ignored) and an aniposelib calibration.toml ([cam_N]: name = camera id,
     matrix, distortions, rotation, translation; x_cam = R X + t, OpenCV k1 k2 p1 p2 k3);
  2. --frames N keeps the first N frames; if N is larger than the file, the file's frames are
     repeated (frame ids offset past the last id) with +-0.5 px uniform noise (seed 0) on each
     copy after the first, so the problem has exactly N frames;
  3. triangulates every (frame, joint) seen by >= 2 cameras by DLT (SVD of the stacked
     x*P3 - P1, y*P3 - P2 rows on undistorted normalised coordinates, as aniposelib's
     triangulate_simple; the same as on undistorted pixels with each row scaled by f), once
     point by point in a Python loop (dlt_loop) and once as batched np.linalg.svd over
     (n, 2m, 4) stacks, m = cameras per point (dlt_batched); both timings include the
     undistortion; median of 3;
  4. bundle adjustment: least_squares(method='trf', tr_solver='lsmr', loss='huber',
     f_scale=--huber px, x_scale='jac', ftol=1e-4, max_nfev=1000, 2-point finite differences
     with the exact jac_sparsity), aniposelib's bundle_adjust settings except the loss. Free:
     rotation + translation of every observing camera but the first (the gauge; a camera
     without observations stays as it is) and one 3D point per (frame, joint), started at the
     DLT; intrinsics and distortion fixed. Residuals: x, y pixel errors. ba_nfev is scipy's
     nfev; the Jacobian's grouped finite-difference evaluations come on top (about 10 per
     Jacobian on the DeepFly3D sample);
  5. re-triangulates by DLT with the adjusted cameras; reports the mean and per-camera L2
     reprojection error (over observations) before and after.
"""
import argparse
import csv
import json
import time

import tomllib  # Python >= 3.11 (Debian 12)

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import coo_matrix


def load_calibration(path):
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    cams = [v for k, v in doc.items() if k.startswith("cam_") and isinstance(v, dict)]
    cams.sort(key=lambda c: int(c["name"]))
    ids = np.array([int(c["name"]) for c in cams])
    K = np.array([c["matrix"] for c in cams], float)
    dist = np.zeros((len(cams), 5))
    for i, c in enumerate(cams):
        d = np.ravel(c.get("distortions", []))[:5]
        dist[i, :len(d)] = d
    rvec = np.array([np.ravel(c["rotation"]) for c in cams], float)
    tvec = np.array([np.ravel(c["translation"]) for c in cams], float)
    return ids, K, dist, rvec, tvec


def load_points2d(path):
    with open(path, newline="") as f:
        rows = csv.reader(f)
        head = next(rows)
        col = {name.strip(): i for i, name in enumerate(head)}
        c = [col[n] for n in ("frame", "camera", "joint", "x", "y")]
        data = [(r[c[0]], r[c[1]], r[c[2]], r[c[3]], r[c[4]]) for r in rows if r]
    frame, cam, joint, x, y = zip(*data)
    joint_names, joint = np.unique(joint, return_inverse=True)
    xy = np.stack([np.array(x, float), np.array(y, float)], axis=1)
    return np.array(frame, int), np.array(cam, int), joint, xy, joint_names


def select_frames(frame, cam, joint, xy, n):
    """Keep the first n frames, or tile the file's frames (with +-0.5 px noise) up to n."""
    ids = np.unique(frame)
    if n is None or n == len(ids):
        return frame, cam, joint, xy
    if n < len(ids):
        keep = np.isin(frame, ids[:n])
        return frame[keep], cam[keep], joint[keep], xy[keep]
    rng = np.random.default_rng(0)
    out, span = [], ids.max() + 1
    for k in range(-(-n // len(ids))):
        keep = np.isin(frame, ids[:n - k * len(ids)])
        noise = rng.uniform(-0.5, 0.5, (keep.sum(), 2)) if k else 0.0
        out.append((frame[keep] + k * span, cam[keep], joint[keep], xy[keep] + noise))
    return tuple(np.concatenate(a) for a in zip(*out))


def rodrigues(r):
    """(n,3) rotation vectors -> (n,3,3) matrices."""
    theta = np.linalg.norm(r, axis=1)
    k = r / np.where(theta > 1e-12, theta, 1.0)[:, None]
    S = np.zeros((len(r), 3, 3))
    S[:, 0, 1], S[:, 0, 2], S[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    S -= S.transpose(0, 2, 1)
    s, c = np.sin(theta)[:, None, None], np.cos(theta)[:, None, None]
    return np.eye(3) + s * S + (1 - c) * S @ S


def project(X, R, t, K, dist):
    """World points X (n,3) through per-row camera (R, t, K, dist) to pixels (n,2)."""
    Xc = np.einsum("nij,nj->ni", R, X) + t
    x, y = Xc[:, 0] / Xc[:, 2], Xc[:, 1] / Xc[:, 2]
    k1, k2, p1, p2, k3 = dist.T
    r2 = x * x + y * y
    radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    u = K[:, 0, 0] * xd + K[:, 0, 1] * yd + K[:, 0, 2]
    return np.stack([u, K[:, 1, 1] * yd + K[:, 1, 2]], axis=1)


def undistort(xy, K, dist, iters=20):
    """Pixels (n,2) -> undistorted normalised coordinates (n,2), per-row K and dist."""
    y = (xy[:, 1] - K[:, 1, 2]) / K[:, 1, 1]
    x = (xy[:, 0] - K[:, 0, 2] - K[:, 0, 1] * y) / K[:, 0, 0]
    if not dist.any():
        return np.stack([x, y], 1)
    k1, k2, p1, p2, k3 = dist.T
    xd, yd = x, y
    for _ in range(iters):  # fixed-point inversion of the distortion, as cv2.undistortPoints
        r2 = x * x + y * y
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        x = (xd - 2 * p1 * x * y - p2 * (r2 + 2 * x * x)) / radial
        y = (yd - p1 * (r2 + 2 * y * y) - 2 * p2 * x * y) / radial
    return np.stack([x, y], 1)


def dlt_loop(obs, cams):
    xn = undistort(obs["xy"], cams["K"][obs["cam"]], cams["dist"][obs["cam"]])
    E = np.concatenate([rodrigues(cams["rvec"]), cams["tvec"][:, :, None]], axis=2)
    X = np.empty((len(obs["start"]) - 1, 3))
    for p in range(len(X)):
        lo, hi = obs["start"][p], obs["start"][p + 1]
        A = np.empty((2 * (hi - lo), 4))
        for j, o in enumerate(range(lo, hi)):
            P = E[obs["cam"][o]]
            A[2 * j] = xn[o, 0] * P[2] - P[0]
            A[2 * j + 1] = xn[o, 1] * P[2] - P[1]
        v = np.linalg.svd(A)[2][-1]
        X[p] = v[:3] / v[3]
    return X


def dlt_batched(obs, cams):
    xn = undistort(obs["xy"], cams["K"][obs["cam"]], cams["dist"][obs["cam"]])
    E = np.concatenate([rodrigues(cams["rvec"]), cams["tvec"][:, :, None]], axis=2)[obs["cam"]]
    rows = xn[:, :, None] * E[:, 2:3, :] - E[:, :2, :]  # (n_obs, 2, 4)
    counts = np.diff(obs["start"])
    X = np.empty((len(counts), 3))
    for m in np.unique(counts):  # stack the points seen by m cameras: (n, 2m, 4)
        pts = np.flatnonzero(counts == m)
        A = rows[obs["start"][pts, None] + np.arange(m)].reshape(len(pts), 2 * m, 4)
        v = np.linalg.svd(A)[2][:, -1]
        X[pts] = v[:, :3] / v[:, 3:]
    return X


def errors(X, obs, cams):
    c = obs["cam"]
    R = rodrigues(cams["rvec"])[c]
    pix = project(X[obs["pt"]], R, cams["tvec"][c], cams["K"][c], cams["dist"][c])
    e = np.linalg.norm(pix - obs["xy"], axis=1)
    per_cam = {int(cams["ids"][i]): float(e[c == i].mean()) for i in np.unique(c)}
    return float(e.mean()), per_cam


def median_time(fn, *args, repeats=3):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - t0)
    return out, sorted(times)[len(times) // 2]


def bundle_adjust(X0, obs, cams, huber):
    n_cam, n_pt, c, pt = len(cams["ids"]), len(X0), obs["cam"], obs["pt"]
    free = np.unique(c)[1:]  # observing cameras except the first (gauge)
    slot = np.full(n_cam, -1)
    slot[free] = np.arange(len(free))
    K, dist = cams["K"][c], cams["dist"][c]
    n_cp = 6 * len(free)

    def unpack(x):
        pose = np.concatenate([cams["rvec"], cams["tvec"]], axis=1)
        pose[free] = x[:n_cp].reshape(-1, 6)
        return pose, x[n_cp:].reshape(n_pt, 3)

    def residuals(x):
        pose, X = unpack(x)
        return (project(X[pt], rodrigues(pose[:, :3])[c], pose[c, 3:], K, dist) - obs["xy"]).ravel()

    # Sparsity: residual rows 2o, 2o+1 depend on the 6 pose columns of camera c[o] (if free)
    # and on the 3 columns of point pt[o].
    r = np.repeat(np.arange(2 * len(c)), 9).reshape(len(c), 2, 9)
    cols = np.concatenate([slot[c, None] * 6 + np.arange(6),
                           n_cp + 3 * pt[:, None] + np.arange(3)], axis=1)
    cols = np.broadcast_to(cols[:, None, :], r.shape)
    keep = np.broadcast_to((slot[c] >= 0)[:, None, None] | (np.arange(9) >= 6), r.shape)
    sparsity = coo_matrix((np.ones(keep.sum(), np.int8), (r[keep], cols[keep])),
                          shape=(2 * len(c), n_cp + 3 * n_pt)).tocsr()
    x0 = np.concatenate([np.concatenate([cams["rvec"], cams["tvec"]], 1)[free].ravel(), X0.ravel()])
    t0 = time.perf_counter()
    res = least_squares(residuals, x0, jac_sparsity=sparsity, method="trf", tr_solver="lsmr",
                        loss="huber", f_scale=huber, x_scale="jac", ftol=1e-4, max_nfev=1000)
    seconds = time.perf_counter() - t0
    pose, _ = unpack(res.x)
    return dict(cams, rvec=pose[:, :3], tvec=pose[:, 3:]), res, seconds


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points2d", required=True)
    ap.add_argument("--calibration", required=True)
    ap.add_argument("--frames", type=int, help="use N frames: the first N, or the file's frames "
                    "repeated (ids offset, +-0.5 px uniform noise, seed 0) if N exceeds them")
    ap.add_argument("--huber", type=float, default=20.0, help="Huber scale in px (default 20)")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    ap.add_argument("--write-points2d", metavar="FILE",
                    help="also write the problem (after --frames) as points2d.csv, for df3d to solve the same")
    a = ap.parse_args()
    if a.frames is not None and a.frames < 1:
        ap.error("--frames must be >= 1")

    ids, K, dist, rvec, tvec = load_calibration(a.calibration)
    cams = dict(ids=ids, K=K, dist=dist, rvec=rvec, tvec=tvec)
    frame, cam_id, joint, xy, joint_names = load_points2d(a.points2d)
    n_joints = len(joint_names)
    frame, cam_id, joint, xy = select_frames(frame, cam_id, joint, xy, a.frames)
    if a.write_points2d:
        with open(a.write_points2d, "w") as f:
            f.write("frame,camera,joint,x,y,score\n")
            for i in np.lexsort((joint, cam_id, frame)):
                f.write(f"{frame[i]},{cam_id[i]},{joint_names[joint[i]]},{xy[i, 0]!r},{xy[i, 1]!r},1\n")
    ok = np.isin(cam_id, ids) & np.isfinite(xy).all(1)
    frame, cam, joint, xy = frame[ok], np.searchsorted(ids, cam_id[ok]), joint[ok], xy[ok]

    # One point per (frame, joint) seen by >= 2 distinct cameras; observations sorted by point.
    key = frame * n_joints + joint
    order = np.lexsort((cam, key))
    key, cam, xy = key[order], cam[order], xy[order]
    _, pt = np.unique(key, return_inverse=True)
    n_cams_pt = np.bincount(pt, weights=np.r_[True, (pt[1:] != pt[:-1]) | (cam[1:] != cam[:-1])])
    keep = n_cams_pt[pt] >= 2
    _, pt = np.unique(pt[keep], return_inverse=True)
    obs = dict(cam=cam[keep], xy=xy[keep], pt=pt)
    obs["start"] = np.r_[0, np.cumsum(np.bincount(pt))]
    n_pt = len(obs["start"]) - 1

    _, t_loop = median_time(dlt_loop, obs, cams)
    X, t_batch = median_time(dlt_batched, obs, cams)
    before, before_cam = errors(X, obs, cams)
    cams_ba, res, ba_seconds = bundle_adjust(X, obs, cams, a.huber)
    after, after_cam = errors(dlt_batched(obs, cams_ba), obs, cams_ba)

    out = dict(frames=int(len(np.unique(frame))), points=n_pt, observations=int(len(pt)),
               dlt_loop_points_per_s=n_pt / t_loop, dlt_batched_points_per_s=n_pt / t_batch,
               ba_seconds=ba_seconds, ba_nfev=int(res.nfev), before_mean_px=before,
               after_mean_px=after, before_per_camera=before_cam, after_per_camera=after_cam)
    if a.json:
        print(json.dumps(out))
        return
    print(f"frames {out['frames']}  points {n_pt}  observations {out['observations']}")
    print(f"dlt_loop     {out['dlt_loop_points_per_s']:12.0f} points/s")
    print(f"dlt_batched  {out['dlt_batched_points_per_s']:12.0f} points/s")
    print(f"bundle adjustment  {ba_seconds:.3f} s  nfev {res.nfev}  njev {res.njev}  "
          f"status {res.status} ({res.message})")
    print(f"{'camera':>8} {'before px':>10} {'after px':>10}")
    for cid in before_cam:
        print(f"{cid:>8} {before_cam[cid]:10.3f} {after_cam[cid]:10.3f}")
    print(f"{'mean':>8} {before:10.3f} {after:10.3f}")


if __name__ == "__main__":
    main()
