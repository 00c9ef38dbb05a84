#!/usr/bin/env python3
"""sklearn's Barnes-Hut t-SNE on the very kNN distances df3d_embed_bench wrote, and the exact
KL(P || Q) of both embeddings under the same P.

    /usr/bin/python3 bench/embed_reference.py OUT_DIR

OUT_DIR holds knn_{indptr,indices,sqdist}.npy (the squared KL divergences of each frame's 106
nearest neighbours), p_{indptr,indices,values}.npy (df3d's joint P), df3d_embedding.npy and
df3d_times.json.
"""
import inspect
import json
import sys
import time

import numpy as np
import scipy.sparse as sp
from sklearn.manifold import TSNE
from sklearn.manifold._t_sne import _joint_probabilities_nn


def load_csr(out, prefix, values, n):
    """A CSR matrix from OUT/{prefix}_indptr.npy, _indices.npy and _{values}.npy."""
    return sp.csr_matrix(
        (np.load(f"{out}/{prefix}_{values}.npy"), np.load(f"{out}/{prefix}_indices.npy"),
         np.load(f"{out}/{prefix}_indptr.npy")), shape=(n, n))


def sklearn_input(sqdist):
    """sklearn's precomputed graph: it asks for k + 1 neighbours per row (the frame itself among
    them, dropped afterwards) and squares the distances it is given, so each row gets its own
    frame at an explicit 0 and the KL divergences themselves, sorted by distance."""
    n = sqdist.shape[0]
    k = np.diff(sqdist.indptr)[0]
    dist = np.sqrt(sqdist.data.reshape(n, k))
    cols = sqdist.indices.reshape(n, k)
    dist = np.hstack([np.zeros((n, 1)), dist])
    cols = np.hstack([np.arange(n)[:, None], cols])
    order = np.argsort(dist, axis=1, kind="stable")
    dist = np.take_along_axis(dist, order, axis=1)
    cols = np.take_along_axis(cols, order, axis=1)
    indptr = np.arange(0, n * (k + 1) + 1, k + 1)
    return sp.csr_matrix((dist.ravel(), cols.ravel().astype(np.int32), indptr), shape=(n, n))


def exact_kl(p, y, chunk=1000):
    """KL(P || Q), Q = (1 + |y_i - y_j|^2)^-1 / Z normalised over all pairs i != j (float64)."""
    n = y.shape[0]
    z = 0.0
    for start in range(0, n, chunk):
        block = y[start:start + chunk]
        d2 = ((block[:, None, :] - y[None, :, :]) ** 2).sum(axis=2)
        z += (1.0 / (1.0 + d2)).sum()
    z -= n  # the diagonal's w_ii = 1
    coo = p.tocoo()
    keep = coo.data > 0
    i, j, pij = coo.row[keep], coo.col[keep], coo.data[keep]
    d2 = ((y[i] - y[j]) ** 2).sum(axis=1)
    return float(np.sum(pij * (np.log(pij) + np.log1p(d2) + np.log(z))))


def main():
    out = sys.argv[1]
    y_df3d = np.load(f"{out}/df3d_embedding.npy")
    n = y_df3d.shape[0]
    times = json.load(open(f"{out}/df3d_times.json"))
    sqdist = load_csr(out, "knn", "sqdist", n)
    p_df3d = load_csr(out, "p", "values", n)
    p_df3d.sum_duplicates()

    # sklearn's own P from the same squared distances, and how far it is from df3d's.
    p_sklearn = _joint_probabilities_nn(sqdist.copy(), 35.0, 0)
    p_max_diff = abs(p_df3d - p_sklearn).max()

    kwargs = dict(n_components=2, perplexity=35.0, metric="precomputed", init="random",
                  method="barnes_hut", learning_rate="auto", n_iter=1000, random_state=0)
    if "n_jobs" in inspect.signature(TSNE).parameters:
        kwargs["n_jobs"] = 2  # nearest neighbours only; the gradient uses OpenMP's threads
    x = sklearn_input(sqdist)
    start = time.perf_counter()
    tsne = TSNE(**kwargs)
    y_sklearn = tsne.fit_transform(x)
    seconds_sklearn = time.perf_counter() - start

    kl_df3d = exact_kl(p_df3d, y_df3d)
    kl_sklearn = exact_kl(p_df3d, y_sklearn.astype(np.float64))
    kl_sklearn_own = exact_kl(p_sklearn, y_sklearn.astype(np.float64))
    kl_df3d_sklearn_p = exact_kl(p_sklearn, y_df3d)

    t_df3d, t_total = times["seconds_tsne"], times["seconds_total"]
    rows = [
        ("t-SNE alone, seconds", seconds_sklearn, t_df3d, seconds_sklearn / t_df3d, ""),
        ("end to end, seconds (sklearn: t-SNE alone)", seconds_sklearn, t_total, seconds_sklearn / t_total,
         "target >= 5x"),
        ("KL as reported", tsne.kl_divergence_, times["kl_reported"], times["kl_reported"] / tsne.kl_divergence_,
         ""),
        ("exact KL under df3d's P", kl_sklearn, kl_df3d, kl_df3d / kl_sklearn, "target df3d <= sklearn"),
        ("exact KL under sklearn's P", kl_sklearn_own, kl_df3d_sklearn_p, kl_df3d_sklearn_p / kl_sklearn_own, ""),
    ]
    print(f"## sklearn {__import__('sklearn').__version__} Barnes-Hut t-SNE vs df3d, {n} frames, "
          f"same kNN (k = {np.diff(sqdist.indptr)[0]}), {times['threads']} threads")
    print(f"| {'measure':<44} | {'sklearn':>9} | {'df3d':>9} | {'ratio':>8} | {'':<22} |")
    for name, a, b, ratio, note in rows:
        print(f"| {name:<44} | {a:9.4f} | {b:9.4f} | {ratio:8.3f} | {note:<22} |")
    print("(ratio: sklearn / df3d for times, df3d / sklearn for KL)")
    print(f"max |P_df3d - P_sklearn| = {p_max_diff:.3g} (largest p_ij {p_df3d.max():.3g}; sklearn's "
          "perplexity search runs in float32)")


if __name__ == "__main__":
    main()
