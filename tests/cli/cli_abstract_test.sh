#!/usr/bin/env bash
# posetree-build abstract as a user runs it: outputs, --json, bad parameters and bad poses files.
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
poses=$src/tests/fixtures/ap_poses.npy

# The fixture's 346 poses: scikit-learn found 216 exemplars in 130 iterations (ap_cases.txt).
"$build" abstract --poses "$poses" --labels "$tmp/labels.npy" --exemplars "$tmp/exemplars.npy" \
  --json > "$tmp/summary.json" 2> "$tmp/progress.txt"
for want in '"n": 346' '"k": 216' '"iterations": 130' '"converged": true' '"messages": "double"'; do
  grep -q "$want" "$tmp/summary.json" || fail "summary lacks $want: $(cat "$tmp/summary.json")"
done
grep -q "iteration 130: 216 exemplars, 0 changes" "$tmp/progress.txt" ||
  fail "progress: $(cat "$tmp/progress.txt")"
head -c 6 "$tmp/labels.npy" | grep -q NUMPY || fail "labels.npy is not .npy"
grep -aq "'descr': '<i8', 'fortran_order': False, 'shape': (346,)" "$tmp/labels.npy" ||
  fail "labels.npy header"
grep -aq "'shape': (216,)" "$tmp/exemplars.npy" || fail "exemplars.npy header"
[ "$(stat -c %s "$tmp/labels.npy")" = $((128 + 346 * 8)) ] || fail "labels.npy size"
"$build" abstract --poses "$poses" --preference -0.6153824329376221 > "$tmp/text.txt" 2> /dev/null
grep -q "abstracted 346 poses into 34 exemplars: 23 iterations (converged)" "$tmp/text.txt" ||
  fail "text summary: $(cat "$tmp/text.txt")"

# Sparse AP says what each stage before the iterations took.
"$build" abstract --poses "$poses" --sparse 16 --labels "$tmp/sparse.npy" > /dev/null \
  2> "$tmp/stages.txt"
grep -q "median similarity -0.*(exact, all 59685 pairs)" "$tmp/stages.txt" ||
  fail "stages: $(cat "$tmp/stages.txt")"
grep -q "neighbour graph: [0-9]* edges" "$tmp/stages.txt" || fail "stages: $(cat "$tmp/stages.txt")"

# Bad parameters and bad files fail with a message naming the field or file; outputs stay whole.
cp "$tmp/labels.npy" "$tmp/before.npy"
expect_error() {  # expect_error PATTERN ARGS...: the command fails and stderr matches PATTERN
  local pattern=$1
  shift
  if "$build" abstract "$@" --labels "$tmp/labels.npy" > /dev/null 2> "$tmp/err.txt"; then
    fail "accepted: $*"
  fi
  grep -q -- "$pattern" "$tmp/err.txt" || fail "message for $*: $(cat "$tmp/err.txt")"
  cmp -s "$tmp/labels.npy" "$tmp/before.npy" || fail "a failed run changed labels.npy: $*"
}
expect_error "damping must be in \[0.5, 1), got 1" --poses "$poses" --damping 1
expect_error "damping must be in \[0.5, 1), got 0.4" --poses "$poses" --damping 0.4
expect_error "max_iter must be at least 1" --poses "$poses" --max-iter 0
expect_error "convergence_iter must be at least 1" --poses "$poses" --convergence-iter 0
expect_error "delta must be finite and > 0" --poses "$poses" --delta -0.2
expect_error "excludes" --poses "$poses" --delta 0.2 --preference -1
expect_error "ap_similarity.npy: shape is (346 x 346), expected N x 16 x 3" \
  --poses "$src/tests/fixtures/ap_similarity.npy"
expect_error "nothing.npy" --poses "$tmp/nothing.npy"
expect_error "dtype" --poses "$src/tests/fixtures/ap_labels.npy"

# A NaN in frame 5, joint 2 (neck), y: the float at index 5*48 + 2*3 + 1 after the header.
header=$(( $(od -An -tu2 -j8 -N2 "$poses" | tr -d ' ') + 10 ))
cp "$poses" "$tmp/nan.npy"
printf '\x00\x00\xc0\x7f' | dd of="$tmp/nan.npy" bs=1 seek=$((header + 4 * (5 * 48 + 7))) \
  conv=notrunc status=none
expect_error "nan.npy: frame 5, joint neck is not finite" --poses "$tmp/nan.npy"

# Labels and exemplars are one pair: when the exemplars cannot be put in place (their path is a
# folder, or in a missing folder), the labels written by the earlier run stay as they were, a
# labels file that did not exist is not created, and no temporary or backup file is left behind.
"$build" abstract --poses "$poses" --labels "$tmp/labels.npy" --exemplars "$tmp/exemplars.npy" \
  2> /dev/null > /dev/null
cp "$tmp/labels.npy" "$tmp/pair_labels.npy"
cp "$tmp/exemplars.npy" "$tmp/pair_exemplars.npy"
mkdir "$tmp/folder.npy"
expect_pair_kept() {  # expect_pair_kept PATTERN EXEMPLARS_PATH
  if "$build" abstract --poses "$poses" --preference -0.6153824329376221 \
    --labels "$tmp/labels.npy" --exemplars "$2" > /dev/null 2> "$tmp/err.txt"; then
    fail "accepted exemplars at $2"
  fi
  grep -q -- "$1" "$tmp/err.txt" || fail "message for exemplars at $2: $(cat "$tmp/err.txt")"
  cmp -s "$tmp/labels.npy" "$tmp/pair_labels.npy" || fail "labels.npy replaced without $2"
  cmp -s "$tmp/exemplars.npy" "$tmp/pair_exemplars.npy" || fail "exemplars.npy changed"
  if ls "$tmp" | grep -q '\.\(tmp\|old\)\.'; then fail "left behind: $(ls "$tmp")"; fi
}
expect_pair_kept "folder.npy: .* (the files already replaced were put back)" \
  "$tmp/folder.npy"
expect_pair_kept "missing/exemplars.npy: cannot create temporary file" "$tmp/missing/exemplars.npy"
if "$build" abstract --poses "$poses" --labels "$tmp/fresh.npy" --exemplars "$tmp/folder.npy" \
  > /dev/null 2>&1; then
  fail "accepted exemplars at a folder"
fi
[ ! -e "$tmp/fresh.npy" ] || fail "a failed run created fresh.npy"
if "$build" abstract --poses "$poses" --labels "$tmp/same.npy" --exemplars "$tmp/same.npy" \
  > /dev/null 2> "$tmp/err.txt"; then
  fail "accepted the same file for both outputs"
fi
grep -q "name the same file" "$tmp/err.txt" || fail "same-file message: $(cat "$tmp/err.txt")"
# A run that succeeds replaces both: 34 exemplars now.
"$build" abstract --poses "$poses" --preference -0.6153824329376221 --labels "$tmp/labels.npy" \
  --exemplars "$tmp/exemplars.npy" > /dev/null 2>&1
grep -aq "'shape': (34,)" "$tmp/exemplars.npy" || fail "exemplars.npy not replaced"
cmp -s "$tmp/labels.npy" "$tmp/pair_labels.npy" && fail "labels.npy not replaced"
echo "cli abstract: all checks passed"
