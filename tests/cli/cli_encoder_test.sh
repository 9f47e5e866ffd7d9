#!/usr/bin/env bash
# posetree-build train and encode as a user runs them: outputs, resume, and clear refusals.
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$build" import "$src/data/cmu/bvh-daz/09_01.bvh" "$src/data/cmu/bvh-daz/07_01.bvh" \
  --out "$tmp/poses.npy" --clips "$tmp/clips.csv" > /dev/null
small=(--hidden 8 --decoder-width 16 --epochs 2 --batch 2 --seed 5)
"$build" train --poses "$tmp/poses.npy" --clips "$tmp/clips.csv" --model "$tmp/m.bin" "${small[@]}" \
  2> "$tmp/progress.txt" > /dev/null || fail "train failed: $(cat "$tmp/progress.txt")"
grep -q "^epoch 2/2: loss [0-9.]* (reconstruction" "$tmp/progress.txt" || fail "progress: $(cat "$tmp/progress.txt")"
head -c 8 "$tmp/m.bin" | grep -q PTENCODR || fail "model lacks its magic"
[ -f "$tmp/m.bin.ckpt" ] || fail "no checkpoint written"

"$build" encode --model "$tmp/m.bin" --poses "$tmp/poses.npy" --clips "$tmp/clips.csv" \
  --out "$tmp/codes.npy" > "$tmp/encode.txt" || fail "encode failed"
grep -q "(118 x 128 float32)" "$tmp/encode.txt" || fail "encode summary: $(cat "$tmp/encode.txt")"
head -c 128 "$tmp/codes.npy" | grep -aq "'shape': (118, 128)" || fail "codes.npy header"

# The same seed gives the same model; a finished checkpoint resumes to the same model.
"$build" train --poses "$tmp/poses.npy" --clips "$tmp/clips.csv" --model "$tmp/m2.bin" "${small[@]}" \
  --checkpoint "$tmp/m.bin.ckpt" --resume 2> /dev/null > /dev/null || fail "resume failed"
cmp -s "$tmp/m.bin" "$tmp/m2.bin" || fail "resumed model differs"

# Refusals name what is wrong and exit 1.
if "$build" train --poses "$tmp/poses.npy" --clips "$tmp/clips.csv" --model "$tmp/x.bin" --preset huge 2> "$tmp/e1"; then fail "bad preset accepted"; fi
grep -qi "preset" "$tmp/e1" || fail "bad preset message: $(cat "$tmp/e1")"
if "$build" train --poses "$tmp/poses.npy" --clips "$tmp/clips.csv" --model "$tmp/x.bin" --beta -1 2> "$tmp/e2"; then fail "negative beta accepted"; fi
grep -qi "beta" "$tmp/e2" || fail "bad beta message: $(cat "$tmp/e2")"
head -c 100 "$tmp/m.bin" > "$tmp/cut.bin"
if "$build" encode --model "$tmp/cut.bin" --poses "$tmp/poses.npy" --clips "$tmp/clips.csv" --out "$tmp/c2.npy" 2> "$tmp/e3"; then fail "cut model accepted"; fi
grep -q "cut.bin: encoder model: .*(truncated)" "$tmp/e3" || fail "cut model message: $(cat "$tmp/e3")"
[ -f "$tmp/c2.npy" ] && fail "a failed encode wrote codes"
if "$build" encode --model "$tmp/poses.npy" --poses "$tmp/poses.npy" --clips "$tmp/clips.csv" --out "$tmp/c2.npy" 2> "$tmp/e4"; then fail "npy as model accepted"; fi
grep -q "poses.npy: encoder model: not a posetree encoder model" "$tmp/e4" || fail "foreign model message: $(cat "$tmp/e4")"
echo "cli encoder: all checks passed"
