#!/usr/bin/env bash
# The issue-16 figures in one run on one index: the C API in process beside the handler alone
# (bench-capi), posetreed end to end with one client per request type (bench_daemon.sh), and the
# bare ZeroMQ echo floor (bench-transport).
# usage: tools/bench/bench_capi.sh BUILD_DIR INDEX [SECONDS] [REQUESTS]
set -euo pipefail
build=$1 index=$2 seconds=${3:-5} requests=${4:-5000}
here=$(cd "$(dirname "$0")" && pwd)
types="tree center region knn knn-window poses clip recluster"
echo "== in process: libposetree.so and handle_request, k 30"
"$build/tools/bench-capi" "$index" --requests "$requests" -k 30 --types "$(echo $types | tr ' ' ,)"
echo "== posetreed end to end over loopback TCP, 1 client, k 30"
BENCH_CLIENTS=1 bash "$here/bench_daemon.sh" "$build" "$index" "$seconds" $types
echo "== bare ZeroMQ echo (ROUTER/DEALER, loopback TCP)"
"$build/tools/bench-transport" --sizes 64,1024,16384,262144 --requests 20000
