#!/usr/bin/env bash
# Sparse AP over 1, 2, 4 MPI ranks on one machine: each run's time and peak memory per rank, the
# ranks' edges, the bytes exchanged an iteration and to build the graph; checks that every run's
# labels equal the first's. Ranks share this machine's cores: read it as work and traffic, not
# speed-up.
# usage: bench_mpi_builder.sh POSETREE_BUILD POSES.npy [CLIPS.csv] [K=64] [RANKS="1 2 4"]
set -euo pipefail
build=$1
poses=$2
clips=${3:-}
k=${4:-64}
counts=${5:-1 2 4}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1
extra=()
[ -n "$clips" ] && extra=(--clips "$clips")
echo "# $(basename "$poses"), sparse K=$k; $(nproc) cores; load $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%5s %8s %10s %22s %26s %14s %12s %s\n' ranks seconds iterations "seconds per rank" \
  "peak MiB per rank" "MiB/iteration" "graph MiB" "edge share"
for np in $counts; do
  /usr/bin/env time -f "%e" -o "$tmp/wall" mpirun -np "$np" "$build" abstract --poses "$poses" \
    "${extra[@]}" --sparse "$k" --labels "$tmp/l$np.npy" --json > "$tmp/s$np.json" 2> "$tmp/e$np"
  [ -f "$tmp/l${counts%% *}.npy" ] && { cmp -s "$tmp/l$np.npy" "$tmp/l${counts%% *}.npy" ||
    echo "LABELS DIFFER at $np ranks"; }
  python3 - "$tmp/s$np.json" "$(cat "$tmp/wall")" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
f = lambda v: "/".join("%.0f" % x for x in v)
print("%5d %8s %10d %22s %26s %14.2f %12.2f %s" % (
    j["ranks"], sys.argv[2], j["iterations"], f(j["seconds_per_rank"]),
    f(j["peak_rss_mib_per_rank"]), j["traffic_bytes_per_iteration"] / 2**20,
    j["graph_bytes_sent"] / 2**20, "/".join("%.3f" % s for s in j["edge_share"])))
PY
done
