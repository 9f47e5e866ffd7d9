#!/usr/bin/env bash
# The README's first command, last step: serve the sample index with posetreed and ask it a few
# questions with the posetree CLI, printing the answers; the daemon is stopped afterwards.
set -euo pipefail
posetreed=$1
posetree=$2
index=$3
data=$4
work=$(mktemp -d)
"$posetreed" --index "$index" --bind 'tcp://127.0.0.1:*' --ready-file "$work/endpoint" \
  > "$work/posetreed.log" 2>&1 &
daemon=$!
trap 'kill $daemon 2>/dev/null || true; wait $daemon 2>/dev/null || true; rm -rf "$work"' EXIT
for _ in $(seq 100); do [ -s "$work/endpoint" ] && break; sleep 0.1; done
[ -s "$work/endpoint" ] || { cat "$work/posetreed.log"; exit 1; }
endpoint=$(cat "$work/endpoint")
ask() {
  echo
  echo "\$ posetree $*"
  "$posetree" --connect "$endpoint" "$@"
}
echo "posetreed serves $index on $endpoint"
ask info
exemplars=$("$posetree" --connect "$endpoint" --json info | sed -n 's/^  "exemplars": \([0-9]*\),$/\1/p')
ask tree
ask center 0
ask region 0
ask region "$((exemplars + 3))" --min-length 5 --limit 8
ask knn --clip 01_01 --frame 100 -k 5
ask knn --file "$data/cmu/bvh-daz/07_01.bvh" --frame 40 -k 5
ask recluster --motions 01_01:100 01_01:400 01_02:300 01_03:700 01_04:500 01_05:900 \
  05_01:70 06_01:60 07_01:40 08_01:35 09_01:19
ask stats
