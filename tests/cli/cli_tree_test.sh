#!/usr/bin/env bash
# import -> abstract -> tree -> render-tree on one bundled clip, as a user chains them.
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$build" import "$src/data/cmu/bvh-daz/07_01.bvh" --out "$tmp/poses.npy" --clips "$tmp/clips.csv" > /dev/null
"$build" abstract --poses "$tmp/poses.npy" --labels "$tmp/labels.npy" --exemplars "$tmp/ex.npy" > /dev/null 2>&1
for method in wqmc qmc nj kmeans; do
  "$build" tree --poses "$tmp/poses.npy" --exemplars "$tmp/ex.npy" --method $method \
    --newick "$tmp/$method.nwk" --json > "$tmp/$method.json"
  grep -q '"n": ' "$tmp/$method.json" || fail "$method: no summary"
  tail -c 2 "$tmp/$method.nwk" | grep -q ';' || fail "$method: Newick does not end in ';'"
done
grep -q '"satisfied_weight_share"' "$tmp/wqmc.json" || fail "wqmc summary lacks the satisfied share"
"$build" tree --poses "$tmp/poses.npy" --exemplars "$tmp/ex.npy" --quartets "$tmp/q.txt" > /dev/null
grep -Eq '^[0-9]+,[0-9]+\|[0-9]+,[0-9]+:[0-9.e-]+$' "$tmp/q.txt" || fail "quartet file format: $(head -2 "$tmp/q.txt")"
n=$(tr -cd ',' < "$tmp/wqmc.nwk" | wc -c)
"$build" render-tree --poses "$tmp/poses.npy" --newick "$tmp/wqmc.nwk" --out "$tmp/tree.svg" > /dev/null
[ "$(grep -o '<title>' "$tmp/tree.svg" | wc -l)" -eq $((n + 1)) ] || fail "SVG should hold one figure per leaf ($((n + 1)))"

# Bad input: a malformed tree and out-of-range exemplars get clear errors.
echo "((1,2),(3;" > "$tmp/bad.nwk"
if "$build" render-tree --poses "$tmp/poses.npy" --newick "$tmp/bad.nwk" --out "$tmp/x.svg" 2> "$tmp/err"; then fail "bad Newick accepted"; fi
grep -q "bad.nwk: Newick" "$tmp/err" || fail "message: $(cat "$tmp/err")"
if "$build" tree --poses "$tmp/poses.npy" --exemplars "$tmp/labels.npy" 2> "$tmp/err"; then fail "unsorted exemplars accepted"; fi
grep -q "labels.npy: exemplars must be sorted and distinct" "$tmp/err" || fail "message: $(cat "$tmp/err")"
if "$build" tree --poses "$tmp/poses.npy" --exemplars "$tmp/ex.npy" --ratio 0.5 2> /dev/null; then fail "--ratio 0.5 accepted"; fi
echo "cli tree: all checks passed"
