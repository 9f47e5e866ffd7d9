#!/usr/bin/env bash
# bench-scale's runs: the whole `posetree-build index` (quick preset, encoder trained within its
# budget) over libraries of 10^5 and 10^6 frames tiled from the shared takes (make_knn_library.py:
# the distinct takes, their mirrors, and mirrored or not, time-warped and noised copies), timed
# with its peak memory; posetreed started on each index and timed until it serves; bench-scale
# against it (handlers on every level, KNN over loopback at 1 and 8 clients).
#   tools/bench/bench_scale.sh BUILD_DIR WORK_DIR [SHARED_DATA] [SIZES...]
# Reuses what WORK_DIR already holds (the libraries, and each build's stage cache).
set -euo pipefail
build=$(cd "$1" && pwd) work=$2 shared=$(cd "${3:-$(dirname "$0")/../../../shared/data}" && pwd)
shift $(($# < 3 ? $# : 3))
sizes=${*:-100000 1000000}
tools=$build/tools
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work"
cd "$work"
"$here"/import_distinct_takes.sh "$tools" "$shared"
for n in $sizes; do
  mkdir -p "lib$n"
  if [[ ! -f lib$n/library_poses.npy ]]; then
    /usr/bin/python3 "$here"/make_knn_library.py --poses base_poses.npy --clips base_clips.csv \
      --frames "$n" --out "lib$n"
  fi
  if [[ ! -f lib$n/scale.ptree ]]; then
    /usr/bin/time -v "$tools"/posetree-build index --poses "lib$n/library_poses.npy" \
      --clips "lib$n/library_clips.csv" --preset quick --out "lib$n/scale.ptree" --json \
      >"lib$n/build.json" 2>"lib$n/build.log"
  fi
  grep -E "Elapsed|Maximum resident" "lib$n/build.log" || true
  port=$((5800 + RANDOM % 100))
  rm -f "lib$n/ready"
  start=$(date +%s.%N)
  "$build"/daemon/posetreed --index "lib$n/scale.ptree" --bind "tcp://127.0.0.1:$port" \
    --ready-file "lib$n/ready" >"lib$n/daemon.log" 2>&1 &
  daemon=$!
  while [[ ! -s lib$n/ready ]]; do
    kill -0 "$daemon" 2>/dev/null || { cat "lib$n/daemon.log"; exit 1; }
    sleep 0.01
  done
  echo "posetreed serving lib$n/scale.ptree after $(awk "BEGIN{print $(date +%s.%N) - $start}") s"
  "$tools"/bench-scale "lib$n/scale.ptree" --connect "tcp://127.0.0.1:$port" | tee "lib$n/scale.txt"
  kill "$daemon"
  wait "$daemon" || true
done
