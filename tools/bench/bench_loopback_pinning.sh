#!/usr/bin/env bash
# One client's KNN over loopback (bench-scale), p50/p99 per run, alternating three set-ups: the
# daemon as is, with --front-end-cpu 0, and pinned with the client on CPU 1 (taskset); RUNS
# rounds per index, the daemon restarted for every run.
#   tools/bench/bench_loopback_pinning.sh BUILD_DIR RUNS INDEX...
set -euo pipefail
build=$(cd "$1" && pwd)
runs=$2
shift 2
work=$(mktemp -d)
daemon=
trap '[ -n "$daemon" ] && kill "$daemon" 2>/dev/null; rm -rf "$work"' EXIT
for index in "$@"; do
  for r in $(seq "$runs"); do
    for setup in "as is" pinned "pinned, client on CPU 1"; do
      extra=() client=()
      [ "$setup" != "as is" ] && extra=(--front-end-cpu 0)
      [ "$setup" = "pinned, client on CPU 1" ] && client=(taskset -c 1)
      rm -f "$work/endpoint"
      "$build/daemon/posetreed" --index "$index" --bind 'tcp://127.0.0.1:*' "${extra[@]}" \
        --ready-file "$work/endpoint" > "$work/daemon.log" 2>&1 &
      daemon=$!
      for _ in $(seq 300); do [ -s "$work/endpoint" ] && break; sleep 0.1; done
      line=$("${client[@]}" "$build/tools/bench-scale" "$index" --connect "$(cat "$work/endpoint")" \
        --knn-requests 5000 --requests 1 --seconds 0.2 2>&1 | grep "1 client" | sed 's/.*requests: //')
      kill "$daemon"
      wait "$daemon" 2>/dev/null || true
      daemon=
      echo "$(basename "$index") run $r, $setup: $line (load $(cut -d' ' -f1 /proc/loadavg))"
    done
  done
done
