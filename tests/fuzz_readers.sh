#!/usr/bin/env bash
# Builds the libFuzzer targets (motion readers, index reader, daemon requests) with clang (ASan +
# UBSan) and runs each briefly from seed inputs.
set -euo pipefail
src=$1
build=$2
clang=$3
seconds=${POSETREE_FUZZ_SECONDS:-20}
cmake -S "$src" -B "$build" -DCMAKE_CXX_COMPILER="$clang" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DPOSETREE_FUZZ=ON -DPOSETREE_BUILD_TESTS=ON > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j2 --target fuzz_motion_readers fuzz_index_reader fuzz_daemon_requests > "$build.build.log" 2>&1 || { tail -50 "$build.build.log"; exit 1; }
corpus=$(mktemp -d)
trap 'rm -rf "$corpus"' EXIT
mkdir -p "$corpus/motion" "$corpus/index" "$corpus/requests"
cp "$src/tests/fixtures/mixamo_tiny.bvh" "$corpus/motion/"
head -c 20000 "$src/data/cmu/bvh-daz/09_01.bvh" > "$corpus/motion/daz_head.bvh"
printf '\x00' > "$corpus/index/valid"
printf '\x02\x00\x50\x01' > "$corpus/index/edit"
# Seeds: each request type, whole and bodiless (flags 1), and KNN queries without query (2) or
# without fields (4) for each query kind (the byte after the flags).
for t in 0 1 2 3 4 5 6 7 8 9; do
  printf "\\x00\\x0$t" > "$corpus/requests/type$t"
  [ -n "${POSETREE_FUZZ_NO_BODILESS_SEEDS:-}" ] || printf "\\x00\\x0$t\\x01" > "$corpus/requests/bodiless$t"
done
if [ -z "${POSETREE_FUZZ_NO_BODILESS_SEEDS:-}" ]; then
  for q in 1 2 3; do
    printf "\\x00\\x05\\x02\\x0$q" > "$corpus/requests/no_query$q"
    printf "\\x00\\x05\\x04\\x0$q" > "$corpus/requests/empty_query$q"
  done
fi
# Each finding of the long runs, fixed, runs first as it was found (tests/fixtures/fuzz-findings).
for findings in "$src"/tests/fixtures/fuzz-findings/*/; do
  exe=$(basename "$findings")
  echo "replaying $exe's findings: $(ls "$findings" | tr '\n' ' ')"
  "$build/tests/$exe" "$findings"* > "$corpus/$exe.findings.log" 2>&1 || { tail -40 "$corpus/$exe.findings.log"; exit 1; }
done
for target in fuzz_motion_readers:motion fuzz_index_reader:index fuzz_daemon_requests:requests; do
  exe=${target%%:*}
  dir=${target##*:}
  echo "fuzzing $exe for $seconds s"
  set +e
  "$build/tests/$exe" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
    -artifact_prefix="$corpus/" -print_final_stats=1 "$corpus/$dir" > "$corpus/$exe.log" 2>&1
  rc=$?
  set -e
  grep -E 'stat::number_of_executed_units' "$corpus/$exe.log" || true
  # libFuzzer exits non-zero on a crash, leak or timeout and saves the input beside the corpus.
  if [ $rc -ne 0 ]; then tail -40 "$corpus/$exe.log"; ls "$corpus"; exit 1; fi
done
echo "fuzz/readers: no crash"
