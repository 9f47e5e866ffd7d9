#!/usr/bin/python3
"""scikit-learn's side of bench-ap: AffinityPropagation(affinity="precomputed") on a poses .npy.

Usage: bench_ap_sklearn.py POSES.npy LABELS_OUT.npy [--delta 0.2] [--damping 0.5]
                           [--max-iter 200] [--convergence-iter 15]
bench-ap runs it on the same .npy it clusters and compares the labels. It builds
S(i,j) = -max_v |x_iv - x_jv| in float32 with pose_similarity.cpp's operation order (row blocks,
so the n x n x 16 differences never exist at once), preference = delta * the median of the
off-diagonal similarities (as posetree: scikit-learn's default would include the zero diagonal),
fits with random_state=0 and writes, per frame, the frame index of its exemplar (int64). Prints
one JSON line: n, k, iterations, converged, similarity_s, median_s, fit_s, seconds, peak_rss_mib.
"""
import argparse
import json
import resource
import time
import warnings

import numpy as np
from sklearn.cluster import AffinityPropagation
from sklearn.exceptions import ConvergenceWarning

ROWS = 256  # rows of S per block: ROWS x n x 16 x 3 float32 differences at a time


def similarity(poses):
    n = len(poses)
    s = np.empty((n, n), dtype=np.float32)
    for b in range(0, n, ROWS):
        d = poses[b:b + ROWS, None, :, :] - poses[None, :, :, :]
        sq = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]
        s[b:b + ROWS] = -np.sqrt(sq.max(axis=2))
    np.fill_diagonal(s, 0)
    return s


def main():
    p = argparse.ArgumentParser()
    p.add_argument("poses")
    p.add_argument("labels")
    p.add_argument("--delta", type=float, default=0.2)
    p.add_argument("--damping", type=float, default=0.5)
    p.add_argument("--max-iter", type=int, default=200)
    p.add_argument("--convergence-iter", type=int, default=15)
    a = p.parse_args()
    poses = np.load(a.poses).astype(np.float32).reshape(-1, 16, 3)
    start = time.perf_counter()
    s = similarity(poses)
    t_sim = time.perf_counter()
    n = len(s)
    median = float(np.median(s[np.triu_indices(n, 1)].astype(np.float64))) if n > 1 else 0.0
    t_median = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ap = AffinityPropagation(affinity="precomputed", preference=median * a.delta,
                                 damping=a.damping, max_iter=a.max_iter,
                                 convergence_iter=a.convergence_iter, random_state=0,
                                 copy=False).fit(s)
    t_fit = time.perf_counter()
    converged = not any(issubclass(w.category, ConvergenceWarning) for w in caught)
    if len(ap.cluster_centers_indices_):
        labels = ap.cluster_centers_indices_[ap.labels_].astype(np.int64)
    else:
        labels = np.full(n, -1, dtype=np.int64)
    np.save(a.labels, labels)
    print(json.dumps({
        "n": n, "k": int(len(ap.cluster_centers_indices_)), "iterations": int(ap.n_iter_),
        "converged": converged, "preference": median * a.delta,
        "similarity_s": t_sim - start, "median_s": t_median - t_sim, "fit_s": t_fit - t_median,
        "seconds": t_fit - start,
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))


if __name__ == "__main__":
    main()
