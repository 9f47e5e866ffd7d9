#!/usr/bin/env bash
# Live streams against posetreed: S replays of TAKE at RATE fps at once (posetree stream
# --streams), each asking every EVERY frames; prints the summary (per-frame latency from the frame's
# push to its answer, p50/p99, frames dropped, how often the best match is the take) and the load.
#   tools/bench/bench_stream.sh BUILD_DIR INDEX TAKE [STREAMS 8] [RATE 120] [EVERY 1] [THREADS 2]
#     [IN_FLIGHT: asks outstanding per stream, posetree stream's default if not given]
set -euo pipefail
build=$(cd "$1" && pwd) index=$2 take=$3 streams=${4:-8} rate=${5:-120} every=${6:-1}
threads=${7:-2} in_flight=${8:+--in-flight $8}
work=$(mktemp -d)
daemon=
trap '[ -n "$daemon" ] && kill "$daemon" 2>/dev/null; rm -rf "$work"' EXIT
"$build/daemon/posetreed" --index "$index" --bind 'tcp://127.0.0.1:*' --threads "$threads" \
  --ready-file "$work/endpoint" > "$work/daemon.log" 2>&1 &
daemon=$!
for _ in $(seq 300); do [ -s "$work/endpoint" ] && break; sleep 0.1; done
[ -s "$work/endpoint" ] || { cat "$work/daemon.log"; exit 1; }
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
"$build/tools/posetree" --connect "$(cat "$work/endpoint")" --json stream --file "$take" \
  --rate "$rate" --every "$every" --streams "$streams" $in_flight --quiet
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
