#!/usr/bin/env bash
# import -> abstract -> hierarchy on one bundled clip: the files of every level, --json, refusals.
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$build" import "$src/data/cmu/bvh-daz/07_01.bvh" --out "$tmp/poses.npy" --clips "$tmp/clips.csv" > /dev/null
"$build" abstract --poses "$tmp/poses.npy" --labels "$tmp/labels.npy" --exemplars "$tmp/ex.npy" > /dev/null 2>&1
"$build" hierarchy --poses "$tmp/poses.npy" --exemplars "$tmp/ex.npy" --max-leaves 20 \
  --out "$tmp/h" --json > "$tmp/h.json" 2> /dev/null
grep -q '"levels": ' "$tmp/h.json" || fail "no levels in the summary"
grep -q '"peak_rss_mib": ' "$tmp/h.json" || fail "no peak memory in the summary"
[ -f "$tmp/h/level-0-exemplars.npy" ] && [ -f "$tmp/h/level-0-parents.npy" ] || fail "level 0 files"
[ -f "$tmp/h/level-1-exemplars.npy" ] && [ -f "$tmp/h/level-1-groups.nwk" ] || fail "level 1 files"
cmp -s "$tmp/ex.npy" "$tmp/h/level-0-exemplars.npy" || fail "level 0 is not the given exemplars"
tail -c 2 "$tmp/h/top.nwk" | grep -q ';' || fail "top.nwk does not end in ';'"
top=$(ls "$tmp/h" | sed -n 's/^level-\([0-9]*\)-exemplars.npy$/\1/p' | sort -n | tail -1)
[ ! -f "$tmp/h/level-$top-parents.npy" ] || fail "the top level has parents"
# The top tree is the one `tree` makes over the top level's exemplars.
"$build" tree --poses "$tmp/poses.npy" --exemplars "$tmp/h/level-$top-exemplars.npy" \
  --newick "$tmp/top.nwk" > /dev/null 2>&1
cmp -s "$tmp/top.nwk" "$tmp/h/top.nwk" || fail "top.nwk differs from posetree-build tree's"
# Under the cap: one level, and the same tree as `tree` over the given exemplars.
"$build" hierarchy --poses "$tmp/poses.npy" --exemplars "$tmp/ex.npy" --out "$tmp/one" > /dev/null 2>&1
"$build" tree --poses "$tmp/poses.npy" --exemplars "$tmp/ex.npy" --newick "$tmp/today.nwk" > /dev/null 2>&1
[ ! -f "$tmp/one/level-1-exemplars.npy" ] || fail "a library under the cap got a second level"
cmp -s "$tmp/today.nwk" "$tmp/one/top.nwk" || fail "one level: top.nwk differs from today's tree"

# Refusals name the field or the file.
if "$build" hierarchy --poses "$tmp/poses.npy" --exemplars "$tmp/ex.npy" --out "$tmp/x" --max-leaves 1 2> "$tmp/err"; then fail "--max-leaves 1 accepted"; fi
grep -q -- "--max-leaves must be at least 2, got 1" "$tmp/err" || fail "message: $(cat "$tmp/err")"
if "$build" hierarchy --poses "$tmp/poses.npy" --exemplars "$tmp/labels.npy" --out "$tmp/x" 2> "$tmp/err"; then fail "unsorted exemplars accepted"; fi
grep -q "labels.npy: exemplars must be sorted and distinct" "$tmp/err" || fail "message: $(cat "$tmp/err")"
echo "cli hierarchy: all checks passed"
