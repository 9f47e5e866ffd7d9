#!/usr/bin/env python3
"""Which takes of the library match a motion file? Slides the encoder's window along the file,
asks posetreed for the nearest frames of each window, and ranks takes by the share of windows
whose nearest frame lies in them.

    find_takes.py take.bvh [--connect tcp://127.0.0.1:5730] [--stride 15] [-k 5] [--json]

The file is read by `posetree-build import` (BVH or AMC, normalized to the 16-joint model at
30 fps), so that it is read exactly as the index's own takes were.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
from collections import defaultdict

import numpy as np

import posetree


def import_poses(posetree_build, path):
    """The file's frames as an n x 16 x 3 float32 array, through `posetree-build import`."""
    with tempfile.TemporaryDirectory() as work:
        out = os.path.join(work, "poses.npy")
        run = subprocess.run([posetree_build, "import", path, "--out", out],
                             capture_output=True, text=True)
        if run.returncode != 0:
            raise SystemExit("posetree-build import: " + run.stderr.strip())
        return np.load(out).reshape(-1, 16, 3).astype(np.float32)


def window_at(poses, centre, frames):
    """`frames` frames centred on `centre`, the ends padded by repetition (as `posetree knn
    --file` does)."""
    at = np.clip(np.arange(centre - frames // 2, centre + frames // 2 + 1), 0, len(poses) - 1)
    return poses[at]


def rank_takes(client, poses, stride, k):
    """Per take: the windows whose nearest frame is in it, and their distances."""
    window_frames = client.info()["window_frames"]
    centres = range(0, len(poses), stride)
    hits = defaultdict(list)
    for centre in centres:
        knn = client.knn(window=window_at(poses, centre, window_frames), k=k, min_gap=-1)
        if len(knn.frames):
            hits[int(knn.clips[0])].append((centre, int(knn.frames[0]), float(knn.distances[0])))
    takes = []
    for clip, found in hits.items():
        takes.append({"clip": client.clip_name(clip), "share": len(found) / len(centres),
                      "windows": len(found),
                      "median_distance": float(np.median([d for _, _, d in found])),
                      "frames": [min(f for _, f, _ in found), max(f for _, f, _ in found)]})
    takes.sort(key=lambda t: (-t["share"], t["median_distance"]))
    return takes, len(centres)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("file", help="a BVH or AMC file")
    parser.add_argument("--connect", default="tcp://127.0.0.1:5730")
    parser.add_argument("--timeout-ms", type=int, default=10000)
    parser.add_argument("--posetree-build", default="posetree-build")
    parser.add_argument("--stride", type=int, default=15, help="frames between query windows")
    parser.add_argument("-k", type=int, default=5)
    parser.add_argument("--top", type=int, default=10)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    poses = import_poses(args.posetree_build, args.file)
    try:
        with posetree.Client(args.connect, timeout_ms=args.timeout_ms) as client:
            takes, windows = rank_takes(client, poses, args.stride, args.k)
    except posetree.PosetreeError as e:
        raise SystemExit("find_takes: %s" % e)
    takes = takes[:args.top]
    if args.json:
        print(json.dumps({"file": args.file, "frames": len(poses), "windows": windows,
                          "takes": takes}, indent=2))
        return
    print("%s: %d frames, %d windows" % (args.file, len(poses), windows))
    for t in takes:
        print("  %-12s %5.1f%% of windows  median distance %.4f  frames %d..%d" %
              (t["clip"], 100 * t["share"], t["median_distance"], *t["frames"]))


if __name__ == "__main__":
    sys.exit(main())
