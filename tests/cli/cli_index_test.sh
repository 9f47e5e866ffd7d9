#!/usr/bin/env bash
# posetree-build index -> inspect -> verify, the stage cache, and corrupt or truncated files.
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
clips=("$src/data/cmu/bvh-daz/07_01.bvh" "$src/data/cmu/bvh-daz/09_01.bvh")

"$build" index "${clips[@]}" --out "$tmp/lib.ptree" --preset quick --epochs 2 --hidden 8 --json \
  > "$tmp/first.json" 2> "$tmp/first.err" || { cat "$tmp/first.err"; fail "index failed"; }
grep -q '"encoder": "trained"' "$tmp/first.json" || fail "first run did not train: $(cat "$tmp/first.json")"
grep -q '\[tree\]' "$tmp/first.err" || fail "no per-stage progress"
"$build" verify "$tmp/lib.ptree" > "$tmp/verify.txt" || fail "verify refused a fresh index: $(cat "$tmp/verify.txt")"
"$build" inspect "$tmp/lib.ptree" --json > "$tmp/inspect.json"
for name in metadata clips poses frame_cluster exemplars tree codes encoder; do
  grep -q "\"name\": \"$name\"" "$tmp/inspect.json" || fail "inspect lacks section $name"
done
grep -q '"format_version": 2' "$tmp/inspect.json" || fail "not format version 2"
if grep -q '"name": "tree_distances"' "$tmp/inspect.json"; then fail "version 2 has no K x K section"; fi
# The version-1 golden file is still read and verified.
"$build" verify "$src/tests/fixtures/golden-v1.ptree" > /dev/null || fail "verify refused the v1 golden file"
"$build" inspect "$src/tests/fixtures/golden-v1.ptree" | grep -q "tree_distances" || fail "inspect v1: no tree_distances"
grep -q '"frames": 118' "$tmp/inspect.json" || fail "inspect frame count: $(grep frames "$tmp/inspect.json")"

# Only the tree parameters change: AP and the encoder come from the cache.
"$build" index "${clips[@]}" --out "$tmp/lib.ptree" --preset quick --epochs 2 --hidden 8 --ratio 1.5 --json \
  > "$tmp/second.json" 2> /dev/null
grep -q '"encoder": "cached"' "$tmp/second.json" || fail "encoder retrained: $(cat "$tmp/second.json")"
grep -q '"abstraction": "cached"' "$tmp/second.json" || fail "AP recomputed"
grep -q '"ap": "dense"' "$tmp/second.json" || fail "118 poses should take dense AP: $(cat "$tmp/second.json")"
grep -q '"tree": "computed"' "$tmp/second.json" || fail "a new ratio kept the cached tree"
# Only the encoder's parameters change: the tree comes from the cache, and the file is the one a
# full run makes.
"$build" index "${clips[@]}" --out "$tmp/third.ptree" --preset quick --epochs 3 --hidden 8 --ratio 1.5 \
  --cache "$tmp/lib.ptree.cache" --json > "$tmp/third.json" 2> /dev/null
grep -q '"tree": "cached"' "$tmp/third.json" || fail "tree recomputed: $(cat "$tmp/third.json")"
"$build" index "${clips[@]}" --out "$tmp/fresh.ptree" --preset quick --epochs 3 --hidden 8 --ratio 1.5 \
  --cache "$tmp/fresh.cache" > /dev/null 2>&1
cmp -s "$tmp/third.ptree" "$tmp/fresh.ptree" || fail "a cached tree made another file than a computed one"

# A damaged cache entry (a labelling whose exemplars do not label themselves) is recomputed.
python3 - "$tmp/lib.ptree.cache" <<'PY'
import glob, struct, sys
path = glob.glob(sys.argv[1] + "/ap-*.npy")[0]
data = bytearray(open(path, "rb").read())
start = 10 + struct.unpack("<H", data[8:10])[0]
n = (len(data) - start) // 8
for i in range(n):
    data[start + 8 * i:start + 8 * i + 8] = struct.pack("<q", (i + 1) % n)
open(path, "wb").write(data)
PY
"$build" index "${clips[@]}" --out "$tmp/lib.ptree" --preset quick --epochs 2 --hidden 8 --json \
  > "$tmp/third.json" 2> /dev/null
grep -q '"abstraction": "computed"' "$tmp/third.json" || fail "a damaged AP cache was used"
"$build" verify "$tmp/lib.ptree" > /dev/null || fail "index built over a damaged cache is invalid"

# The AP method is part of AP's cache key, not the encoder's; --dense and --sparse exclude each other.
"$build" index "${clips[@]}" --out "$tmp/sparse.ptree" --cache "$tmp/lib.ptree.cache" --preset quick \
  --epochs 2 --hidden 8 --sparse 8 --json > "$tmp/sparse.json" 2> /dev/null || fail "--sparse 8 failed"
grep -q '"ap": "sparse K=8"' "$tmp/sparse.json" || fail "--sparse ignored: $(cat "$tmp/sparse.json")"
grep -q '"abstraction": "computed"' "$tmp/sparse.json" || fail "sparse AP reused dense labels"
grep -q '"encoder": "cached"' "$tmp/sparse.json" || fail "the AP method retrained the encoder"
"$build" verify "$tmp/sparse.ptree" > /dev/null || fail "the sparse-AP index is invalid"
"$build" index "${clips[@]}" --out "$tmp/sparse.ptree" --cache "$tmp/lib.ptree.cache" --preset quick \
  --epochs 2 --hidden 8 --sparse 8 --json > "$tmp/sparse2.json" 2> /dev/null
grep -q '"abstraction": "cached"' "$tmp/sparse2.json" || fail "sparse AP labels not cached"
if "$build" index "${clips[@]}" --out "$tmp/x.ptree" --dense --sparse 4 2> /dev/null; then
  fail "--dense with --sparse accepted"
fi

# A failed build leaves the previous index whole.
cp "$tmp/lib.ptree" "$tmp/before.ptree"
echo "not motion" > "$tmp/bad.bvh"
if "$build" index "$tmp/bad.bvh" --out "$tmp/lib.ptree" --preset quick 2> /dev/null; then fail "bad input indexed"; fi
cmp -s "$tmp/lib.ptree" "$tmp/before.ptree" || fail "a failed build changed the index"

# A flipped byte in the poses and a truncated file are named.
offset=$(python3 -c "import json; s=[x for x in json.load(open('$tmp/inspect.json'))['sections'] if x['name']=='poses'][0]; print(s['offset'] + 100)")
cp "$tmp/lib.ptree" "$tmp/flipped.ptree"
printf '\xff' | dd of="$tmp/flipped.ptree" bs=1 seek="$offset" conv=notrunc status=none
if "$build" verify "$tmp/flipped.ptree" > "$tmp/v2.txt"; then fail "flipped byte passed verify"; fi
grep -q "corrupt section poses" "$tmp/v2.txt" || fail "message: $(cat "$tmp/v2.txt")"
head -c 5000 "$tmp/lib.ptree" > "$tmp/short.ptree"
if "$build" verify "$tmp/short.ptree" > "$tmp/v3.txt"; then fail "truncated file passed verify"; fi
grep -q "truncated" "$tmp/v3.txt" || fail "message: $(cat "$tmp/v3.txt")"
echo "cli index: all checks passed"
