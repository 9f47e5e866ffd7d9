#!/usr/bin/env bash
# posetree-build import as a user runs it: exit codes, --json, and that failures keep old outputs.
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$build" import "$src/data/cmu/bvh-daz/09_01.bvh" "$src/data/cmu/bvh-daz/07_01.bvh" \
  --out "$tmp/poses.npy" --clips "$tmp/clips.csv" --json > "$tmp/summary.json"
grep -q '"clips": 2' "$tmp/summary.json" || fail "summary lacks clip count: $(cat "$tmp/summary.json")"
grep -q '"frames": 118' "$tmp/summary.json" || fail "expected 38 + 80 frames: $(cat "$tmp/summary.json")"
head -c 6 "$tmp/poses.npy" | grep -q NUMPY || fail "poses.npy is not .npy"
[ "$(sed -n 2p "$tmp/clips.csv" | cut -d, -f1,3,4,5)" = "09_01,0,38,30" ] || fail "clips.csv row: $(sed -n 2p "$tmp/clips.csv")"

# A bad input fails with a message naming the file and line, and leaves earlier outputs whole.
cp "$tmp/poses.npy" "$tmp/before.npy"
head -c 3000 "$src/data/cmu/bvh-daz/09_01.bvh" > "$tmp/cut.bvh"
if "$build" import "$tmp/cut.bvh" --out "$tmp/poses.npy" 2> "$tmp/err.txt"; then fail "cut file accepted"; fi
grep -q "cut.bvh:[0-9]*: file ends inside the hierarchy" "$tmp/err.txt" || fail "message: $(cat "$tmp/err.txt")"
cmp -s "$tmp/poses.npy" "$tmp/before.npy" || fail "a failed import changed poses.npy"
ls -A "$tmp" | grep -q '\.tmp\.' && fail "temporary file left behind"

# --skip-bad imports the rest and says what it skipped.
"$build" import "$tmp/cut.bvh" "$src/data/cmu/bvh-daz/09_01.bvh" --skip-bad --out "$tmp/some.npy" \
  2> "$tmp/skipped.txt" > /dev/null || fail "--skip-bad failed"
grep -q "skipped .*cut.bvh" "$tmp/skipped.txt" || fail "skip not reported: $(cat "$tmp/skipped.txt")"
if "$build" import "$tmp/nothing-here" 2> /dev/null; then fail "missing input accepted"; fi
if "$build" import "$src/data" --up sideways 2> /dev/null; then fail "bad --up accepted"; fi
echo "cli import: all checks passed"
