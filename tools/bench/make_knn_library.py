#!/usr/bin/env python3
"""A large pose library for bench-knn from a small one: transformed copies of its takes.

Reads the poses.npy / clips.csv of `posetree-build import` (normalized 16-joint poses), holds out
every HOLDOUT-th take (and all of its copies) as queries, and tiles the library with copies of
the other takes until it has FRAMES frames: copy 0 is the take itself, copy 1 its mirror (left and
right joints swapped, x negated, so the hip line stays along +x), and every further copy is
mirrored or not at random, time-warped (resampled at a speed drawn from 0.8-1.25x, linear
interpolation) and noised (Gaussian, 1 cm on every coordinate), seeded. Writes library_poses.npy,
library_clips.csv, queries_poses.npy and queries_clips.csv into OUT.
"""
import argparse
import csv
import os

import numpy as np

# Joint order of index/core/include/posetree/core/skeleton16.h.
MIRROR = [0, 1, 2, 3, 7, 8, 9, 4, 5, 6, 13, 14, 15, 10, 11, 12]


def read_clips(path):
    with open(path, newline="") as f:
        return [dict(r) for r in csv.DictReader(f)]


def write_clips(path, clips):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["name", "source", "first_frame", "frame_count", "fps"])
        for c in clips:
            w.writerow([c["name"], c["source"], c["first_frame"], c["frame_count"], c["fps"]])


def mirrored(poses):
    out = poses[:, MIRROR, :].copy()
    out[:, :, 0] *= -1.0
    return out


def time_warped(poses, speed):
    n = poses.shape[0]
    m = max(2, int(round((n - 1) / speed)) + 1)
    t = np.linspace(0.0, n - 1.0, m)
    i = np.minimum(np.floor(t).astype(np.int64), n - 2)
    w = (t - i)[:, None, None]
    return (1.0 - w) * poses[i] + w * poses[i + 1]


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--poses", required=True)
    p.add_argument("--clips", required=True)
    p.add_argument("--frames", type=int, required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--holdout", type=int, default=20, help="every HOLDOUT-th take is held out")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    rng = np.random.default_rng(a.seed)
    poses = np.load(a.poses).reshape(-1, 16, 3).astype(np.float32)
    clips = read_clips(a.clips)
    takes = []
    for c in clips:
        first, count = int(c["first_frame"]), int(c["frame_count"])
        takes.append((c, poses[first:first + count]))
    held = [t for i, t in enumerate(takes) if i % a.holdout == a.holdout // 2]
    kept = [t for i, t in enumerate(takes) if i % a.holdout != a.holdout // 2]

    out_clips, out_poses, total, copy = [], [], 0, 0
    while total < a.frames:
        for c, x in kept:
            if total >= a.frames:
                break
            if copy == 0:
                y, tag = x, "orig"
            elif copy == 1:
                y, tag = mirrored(x), "mirror"
            else:
                mirror = rng.random() < 0.5
                speed = float(rng.uniform(0.8, 1.25))
                y = time_warped(mirrored(x) if mirror else x, speed)
                y = y + rng.normal(0.0, 0.01, y.shape)
                tag = "%swarp%.2f+noise" % ("mirror+" if mirror else "", speed)
            y = y[: max(61, a.frames - total)].astype(np.float32)  # a clip holds a window
            out_clips.append({"name": "%s~%d" % (c["name"], copy), "source": tag + ":" + c["source"],
                              "first_frame": total, "frame_count": y.shape[0], "fps": c["fps"]})
            out_poses.append(y)
            total += y.shape[0]
        copy += 1
    os.makedirs(a.out, exist_ok=True)
    lib = np.concatenate(out_poses).reshape(-1, 48)
    np.save(os.path.join(a.out, "library_poses.npy"), lib.reshape(-1, 16, 3))
    write_clips(os.path.join(a.out, "library_clips.csv"), out_clips)
    q_clips, q_poses, total = [], [], 0
    for c, x in held:
        q_clips.append({"name": c["name"], "source": c["source"], "first_frame": total,
                        "frame_count": x.shape[0], "fps": c["fps"]})
        q_poses.append(x)
        total += x.shape[0]
    np.save(os.path.join(a.out, "queries_poses.npy"), np.concatenate(q_poses).reshape(-1, 16, 3))
    write_clips(os.path.join(a.out, "queries_clips.csv"), q_clips)
    print("library: %d frames in %d clips (%d copies of %d takes); queries: %d frames of %d "
          "held-out takes" % (lib.shape[0], len(out_clips), copy, len(kept), total, len(held)))


if __name__ == "__main__":
    main()
