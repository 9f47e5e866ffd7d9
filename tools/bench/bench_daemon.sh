#!/usr/bin/env bash
# Starts posetreed on INDEX and runs posetree-bench for every request type with 1, 8 and 64
# clients, SECONDS each; prints one line per run (add --json to get JSON lines).
# usage: tools/bench/bench_daemon.sh BUILD_DIR INDEX [SECONDS] [TYPES...]
# env: POSETREED_THREADS (default 2), POSETREED (another daemon binary, e.g. an older build),
#      POSETREED_BIND (default tcp://127.0.0.1:*; e.g. ipc:///tmp/posetree.sock),
#      BENCH_CLIENTS (default "1 8 64"), BENCH_JSON (set: JSON lines)
set -euo pipefail
build=$1
index=$2
seconds=${3:-5}
shift $(( $# >= 3 ? 3 : $# ))
types=${*:-info tree center region knn knn-window recluster poses clip stats}
work=$(mktemp -d)
"${POSETREED:-$build/daemon/posetreed}" --index "$index" --bind "${POSETREED_BIND:-tcp://127.0.0.1:*}" --ready-file "$work/endpoint" \
  --threads "${POSETREED_THREADS:-2}" > "$work/posetreed.log" 2>&1 &
daemon=$!
trap 'kill $daemon 2>/dev/null || true; wait $daemon 2>/dev/null || true; rm -rf "$work"' EXIT
for _ in $(seq 300); do [ -s "$work/endpoint" ] && break; sleep 0.1; done
[ -s "$work/endpoint" ] || { cat "$work/posetreed.log"; exit 1; }
endpoint=$(cat "$work/endpoint")
"$build/tools/posetree" --connect "$endpoint" info | sed -n 1p
for type in $types; do
  for clients in ${BENCH_CLIENTS:-1 8 64}; do
    "$build/tools/posetree-bench" --connect "$endpoint" --request "$type" --clients "$clients" \
      --seconds "$seconds" ${BENCH_JSON:+--json} || true
  done
done
"$build/tools/posetree" --connect "$endpoint" stats
