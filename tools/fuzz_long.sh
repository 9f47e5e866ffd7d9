#!/usr/bin/env bash
# Long fuzzing runs (issue 18): the three libFuzzer targets of tests/fuzz_readers.sh side by side,
# each for SECONDS (or until RUNS executions), with seeds from real files: the repository's CMU
# BVH heads, an ASF skeleton followed by AMC motion (the target reads its first half as ASF), and
# tests/fuzz_readers.sh's seeds for the index reader and the requests. Findings land in OUT.
# usage: tools/fuzz_long.sh FUZZ_BUILD OUT [SECONDS] [RUNS]   (FUZZ_BUILD: after fuzz/readers ran)
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
build=$1
out=$2
seconds=${3:-3600}
runs=${4:-10000000}
mkdir -p "$out/motion" "$out/index" "$out/requests"
cp "$src/tests/fixtures/mixamo_tiny.bvh" "$out/motion/"
for f in "$src"/data/cmu/bvh-daz/*.bvh; do head -c 30000 "$f" > "$out/motion/$(basename "$f").head"; done
# The skeleton then its motion, in equal halves (comment lines pad the shorter one).
python3 - "$src/data/cmu/asf-amc/01" "$out/motion" <<'PY'
import glob, os, sys
asf = open(os.path.join(sys.argv[1], "01.asf"), "rb").read()
for amc in sorted(glob.glob(os.path.join(sys.argv[1], "*.amc")))[:4]:
    motion = open(amc, "rb").read()[:12000]
    n = max(len(asf), len(motion))
    pad = lambda b: b + b"\n" + b"#" * (n - len(b) - 1) if len(b) < n else b
    open(os.path.join(sys.argv[2], os.path.basename(amc) + ".pair"), "wb").write(pad(asf) + pad(motion))
PY
printf '\x00' > "$out/index/valid"
printf '\x02\x00\x50\x01' > "$out/index/edit"
printf '\x03\x00\x50\x01' > "$out/index/edit_resealed"
for t in 0 1 2 3 4 5 6 7 8 9; do
  printf "\\x00\\x0$t" > "$out/requests/type$t"
  printf "\\x00\\x0$t\\x01" > "$out/requests/bodiless$t"
done
pids=()
for target in fuzz_motion_readers:motion fuzz_index_reader:index fuzz_daemon_requests:requests; do
  exe=${target%%:*}
  dir=${target##*:}
  nice -n 15 "$build/tests/$exe" -max_total_time="$seconds" -runs="$runs" -max_len=65536 \
    -rss_limit_mb=2048 -artifact_prefix="$out/$exe-" -print_final_stats=1 "$out/$dir" \
    > "$out/$exe.log" 2>&1 &
  pids+=($!)
done
status=0
for pid in "${pids[@]}"; do wait "$pid" || status=1; done
for exe in fuzz_motion_readers fuzz_index_reader fuzz_daemon_requests; do
  echo "$exe: $(grep -E 'stat::number_of_executed_units' "$out/$exe.log" || tail -3 "$out/$exe.log")"
done
exit $status
