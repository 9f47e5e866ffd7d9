#!/usr/bin/env bash
# What the broker's hop costs and what replicas add: posetree-bench against one posetreed
# straight, then through posetree-broker with 1, 2 and 3 replicas of the same index, from 1 and 8
# clients (SECONDS each); one line per run (--json lines with BENCH_JSON set).
# usage: tools/bench/bench_replicas.sh BUILD_DIR INDEX [SECONDS]
# env: REPLICA_THREADS (workers per daemon, default 2), REPLICAS (default "1 2 3"),
#      BENCH_CLIENTS (default "1 8"), BENCH_REQUEST (default knn), BENCH_JSON (set: JSON lines)
set -euo pipefail
build=$1
index=$2
seconds=${3:-5}
threads=${REPLICA_THREADS:-2}
work=$(mktemp -d)
pids=()
stop_all() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  pids=()
}
trap 'stop_all; rm -rf "$work"' EXIT
wait_file() {  # FILE LOG: until FILE is written (a daemon's or the broker's ready file)
  for _ in $(seq 600); do [ -s "$1" ] && return 0; sleep 0.1; done
  echo "bench_replicas: $1 never appeared" >&2
  cat "$2" >&2
  exit 1
}
cpu_s() {  # PID...: user + system CPU seconds of these processes so far
  local ticks=0
  for p in "$@"; do ticks=$((ticks + $(awk '{print $14 + $15}' "/proc/$p/stat"))); done
  awk -v t="$ticks" -v hz="$(getconf CLK_TCK)" 'BEGIN { printf "%.3f", t / hz }'
}
bench() {  # LABEL ENDPOINT: the runs (CPU counted from here, after the daemons' loads)
  : > "$work/runs"
  for p in "${pids[@]}"; do echo "$p $(cpu_s "$p")"; done > "$work/cpu"
  for clients in ${BENCH_CLIENTS:-1 8}; do
    [ -n "${BENCH_JSON:-}" ] || printf '%-12s ' "$1"
    "$build/tools/posetree-bench" --connect "$2" --request "${BENCH_REQUEST:-knn}" \
      --clients "$clients" --seconds "$seconds" --attempts 3 ${BENCH_JSON:+--json} |
      tee -a "$work/runs" || true
  done
}
per_request() {  # LABEL PID...: CPU microseconds per benchmarked request, since bench began
  local requests before
  requests=$(grep -oE '[0-9]+ requests|"requests": [0-9]+' "$work/runs" | grep -oE '[0-9]+' |
    awk '{ n += $1 } END { print n }')
  before=$(for p in "${@:2}"; do awk -v p="$p" '$1 == p {print $2}' "$work/cpu"; done |
    awk '{ s += $1 } END { print s }')
  awk -v label="$1" -v now="$(cpu_s "${@:2}")" -v before="$before" -v n="$requests" \
    'BEGIN { printf "  %s CPU: %.1f us per request\n", label, (now - before) * 1e6 / n }'
}

"$build/daemon/posetreed" --index "$index" --bind 'tcp://127.0.0.1:*' --threads "$threads" \
  --ready-file "$work/direct" > "$work/direct.log" 2>&1 &
pids+=($!)
wait_file "$work/direct" "$work/direct.log"
"$build/tools/posetree" --connect "$(cat "$work/direct")" info | sed -n 1p
bench direct "$(cat "$work/direct")"
per_request daemon "${pids[0]}"
stop_all

for n in ${REPLICAS:-1 2 3}; do
  rm -f "$work"/ready.*
  "$build/daemon/posetree-broker" --bind 'tcp://127.0.0.1:*' --backend 'tcp://127.0.0.1:*' \
    --ready-file "$work/ready.broker" > "$work/broker.log" 2>&1 &
  pids+=($!)
  wait_file "$work/ready.broker" "$work/broker.log"
  frontend=$(sed -n 1p "$work/ready.broker")
  backend=$(sed -n 2p "$work/ready.broker")
  for r in $(seq "$n"); do
    "$build/daemon/posetreed" --index "$index" --replica-of "$backend" --threads "$threads" \
      --ready-file "$work/ready.$r" > "$work/replica$r.log" 2>&1 &
    pids+=($!)
  done
  for r in $(seq "$n"); do wait_file "$work/ready.$r" "$work/replica$r.log"; done
  bench "broker+$n" "$frontend"
  per_request broker "${pids[0]}"
  per_request replicas "${pids[@]:1}"
  stop_all
  grep -h 'stopping' "$work/broker.log" | sed 's/^.*stopping; /  broker: /' || true
done
