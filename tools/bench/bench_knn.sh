#!/usr/bin/env bash
# bench-knn's libraries and runs: the distinct shared CMU takes imported, a quick-preset encoder
# trained on them, libraries of 10^5 and 10^6 frames of transformed copies (make_knn_library.py),
# their codes and indexes (bench-knn-index, with KNN's lists), then bench-knn on each.
#   tools/bench/bench_knn.sh BUILD_DIR WORK_DIR [SHARED_DATA] [SIZES...]
# Reuses what WORK_DIR already holds; SIZES default to "100000 1000000".
set -euo pipefail
build=$(cd "$1" && pwd) work=$2 shared=$(cd "${3:-$(dirname "$0")/../../../shared/data}" && pwd)
shift $(($# < 3 ? $# : 3))
sizes=${*:-100000 1000000}
tools=$build/tools
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work"
cd "$work"
"$here"/import_distinct_takes.sh "$tools" "$shared"
[[ -f model.bin ]] || "$tools"/posetree-build train --poses base_poses.npy --clips base_clips.csv \
  --model model.bin --preset quick --threads 2
for n in $sizes; do
  mkdir -p "lib$n"
  if [[ ! -f lib$n/library_poses.npy ]]; then
    /usr/bin/python3 "$here"/make_knn_library.py --poses base_poses.npy --clips base_clips.csv \
      --frames "$n" --out "lib$n"
  fi
  for part in library queries; do
    [[ -f lib$n/${part}_codes.npy ]] || "$tools"/posetree-build encode --model model.bin \
      --poses "lib$n/${part}_poses.npy" --clips "lib$n/${part}_clips.csv" \
      --out "lib$n/${part}_codes.npy" --threads 2
  done
  if [[ ! -f lib$n/lib.ptree ]]; then
    "$tools"/bench-knn-index --poses "lib$n/library_poses.npy" --clips "lib$n/library_clips.csv" \
      --codes "lib$n/library_codes.npy" --model model.bin --out "lib$n/lib.ptree" |
      tee "lib$n/index.log"
  fi
  lists_s=$(sed -n 's/.* in \([0-9.]*\) s$/\1/p' "lib$n/index.log")
  "$tools"/bench-knn "lib$n/lib.ptree" --queries "lib$n/queries_codes.npy" \
    --lists-build-s "${lists_s:-0}" --json "lib$n/bench.json" ${BENCH_KNN_ARGS:-} |
    tee "lib$n/bench.txt"
done
