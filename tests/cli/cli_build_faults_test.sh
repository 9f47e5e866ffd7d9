#!/usr/bin/env bash
# posetree-build index under faults (issue 18): SIGKILL at the start of every stage leaves the old
# index byte-identical and nothing but hidden temporaries (which the next run removes); the next
# run reuses the stage cache; a full disk (the writer's ENOSPC hook) fails by name and keeps the old
# file; a cache entry changed behind the builder's back (still a valid tree) fails its checksum
# and is rebuilt.
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# The daemon tests' library (1,205 frames): every stage takes long enough to be killed inside it.
clips=("$src/data/cmu/bvh-daz/07_01.bvh" "$src/data/cmu/bvh-daz/09_01.bvh" "$src/data/cmu/asf-amc/01/01_02.amc")
index() { "$build" index "${clips[@]}" --out "$tmp/lib.ptree" --preset quick --epochs 3 "$@"; }

index --json > "$tmp/first.json" 2> "$tmp/first.err" || { cat "$tmp/first.err"; fail "index failed"; }
cp "$tmp/lib.ptree" "$tmp/old.ptree"
visible() { (cd "$tmp" && ls | grep -v -e '^old.ptree$' -e '\.err$' -e '\.json$' -e '^progress$' | sort | tr '\n' ' '); }
before=$(visible)

# Every stage of a build with new tree parameters (so that tree, codes and write run again).
# The progress lines come through a FIFO, so the kill follows a stage's first line at once.
mkfifo "$tmp/progress"
for stage in import abstraction tree encoder codes knn-lists knn-quantized write; do
  # exec: $! is then the builder itself, not a subshell that the kill would leave it behind.
  (exec "$build" index "${clips[@]}" --out "$tmp/lib.ptree" --preset quick --epochs 3 --ratio 1.7 \
    --knn-lists-min-frames 1 2> "$tmp/progress" > /dev/null) &
  pid=$!
  while IFS= read -r -t 300 line; do
    case "$line" in "[$stage] ..."*) kill -9 $pid; break ;; esac
  done < "$tmp/progress"
  status=0
  wait $pid 2> /dev/null || status=$?
  if [ $status -eq 0 ]; then
    # On a loaded machine a stage of milliseconds can end, and the build with it, before the
    # kill lands: the new index must then be whole; the old one is put back for the next stage.
    "$build" verify "$tmp/lib.ptree" > /dev/null || fail "a build past [$stage] left a broken index"
    echo "note: the build ended before the kill at [$stage] landed"
    cp "$tmp/old.ptree" "$tmp/lib.ptree"
    continue
  fi
  [ $status -eq 137 ] || fail "the build was not killed at [$stage] (exit $status)"
  if [ "$stage" = write ] && ! cmp -s "$tmp/lib.ptree" "$tmp/old.ptree"; then
    # The write takes milliseconds: the kill may land after the rename, and then the new index
    # must be whole.
    "$build" verify "$tmp/lib.ptree" > /dev/null || fail "SIGKILL at [write] left a broken index"
  else
    cmp -s "$tmp/lib.ptree" "$tmp/old.ptree" || fail "SIGKILL at [$stage] changed the index"
  fi
  [ "$(visible)" = "$before" ] || fail "SIGKILL at [$stage] left a visible file: $(visible)"
done

# The next run finishes, from the cache where it can, and leaves no temporary anywhere.
index --ratio 1.7 --knn-lists-min-frames 1 --json > "$tmp/after.json" 2> /dev/null || fail "the run after the kills failed"
grep -q '"abstraction": "cached"' "$tmp/after.json" || fail "AP recomputed after the kills: $(cat "$tmp/after.json")"
grep -q '"encoder": "cached"' "$tmp/after.json" || fail "encoder retrained after the kills"
"$build" verify "$tmp/lib.ptree" > /dev/null || fail "the index after the kills does not verify"
if find "$tmp" -name '.*.tmp.*' -o -name '.*.old.*' | grep -q .; then
  fail "temporaries left: $(find "$tmp" -name '.*.tmp.*' -o -name '.*.old.*')"
fi
cp "$tmp/lib.ptree" "$tmp/old.ptree"

# A full disk while writing the index: a clear message, the old file kept, no temporary.
if POSETREE_FAULT_ENOSPC_AFTER=4096 index --ratio 1.9 2> "$tmp/full.err" > /dev/null; then
  fail "a full disk went unnoticed"
fi
grep -q "No space left on device (the previous file is unchanged)" "$tmp/full.err" || fail "no ENOSPC message: $(cat "$tmp/full.err")"
cmp -s "$tmp/lib.ptree" "$tmp/old.ptree" || fail "a full disk changed the index"
if find "$tmp" -name '.*.tmp.*' | grep -q .; then fail "a full disk left a temporary"; fi
# What the failed run cached is whole or absent: the next run's index verifies.
index --ratio 1.9 --json > "$tmp/room.json" 2> /dev/null || fail "the run after the full disk failed"
"$build" verify "$tmp/lib.ptree" > /dev/null || fail "the index after the full disk does not verify"

# A cached tree with two edges swapped is still a whole tree; its checksum tells it changed.
python3 - "$tmp/lib.ptree.cache" <<'PY'
import glob, os, struct, sys
path = max(glob.glob(sys.argv[1] + "/tree-*.npy"), key=os.path.getmtime)
data = bytearray(open(path, "rb").read())
start = 10 + struct.unpack("<H", data[8:10])[0]
row = 16  # an edge: two int64
a, b = data[start:start + row], data[start + row:start + 2 * row]
data[start:start + row], data[start + row:start + 2 * row] = b, a
open(path, "wb").write(data)
PY
index --ratio 1.9 --json > "$tmp/corrupt.json" 2> /dev/null || fail "the run over a changed cache failed"
grep -q '"tree": "computed"' "$tmp/corrupt.json" || fail "a changed cache entry was trusted: $(cat "$tmp/corrupt.json")"
echo "ok"
