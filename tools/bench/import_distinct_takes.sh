#!/usr/bin/env bash
# The distinct shared CMU takes imported into base_poses.npy / base_clips.csv in the current
# folder, as bench-index takes them: AMC subjects 01-03 and the Daz BVH files that are not the
# same takes (02_01-02_04, 03_01-03_02). Used by bench_knn.sh and bench_scale.sh.
#   tools/bench/import_distinct_takes.sh TOOLS_DIR SHARED_DATA
set -euo pipefail
tools=$1 shared=$2
[[ -f base_poses.npy ]] && exit 0
inputs=("$shared"/cmu/asf-amc/0{1,2,3})
for f in "$shared"/cmu/bvh-daz/*/*.bvh; do
  case $(basename "$f" .bvh) in 02_0[1-4] | 03_0[12]) ;; *) inputs+=("$f") ;; esac
done
"$tools"/posetree-build import "${inputs[@]}" --out base_poses.npy --clips base_clips.csv
