#!/usr/bin/env bash
# posetree-build index --clip-tags --mirror, then posetree's filters and a live stream against it:
# tags and mirrors in inspect and Info, KNN kept to a tag, to mirrored or unmirrored clips and
# out of excluded frames, a bad tags file refused naming its line, and a take replayed as a stream
# (imported, and as its skeleton's raw joints).
# usage: cli_filters_test.sh POSETREE_BUILD POSETREED POSETREE SOURCE_DIR
set -euo pipefail
build=$1 posetreed=$2 posetree=$3 src=$4
work=$(mktemp -d)
daemon=
trap '[ -n "$daemon" ] && kill "$daemon" 2>/dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
takes=("$src/data/cmu/bvh-daz/07_01.bvh" "$src/data/cmu/bvh-daz/09_01.bvh")

printf 'clip,tags\n09_01,run,take:good\n' > "$work/bad.csv"
printf '07_01,walk\n' >> "$work/bad.csv"
printf '99_99,walk\n' >> "$work/bad.csv"
if "$build" index "${takes[@]}" --out "$work/bad.ptree" --preset quick --epochs 1 --hidden 4 \
  --clip-tags "$work/bad.csv" > "$work/bad.log" 2>&1; then fail "a tags file naming no clip was accepted"; fi
grep -q "bad.csv:4: clip '99_99' is not in the index (2 clips)" "$work/bad.log" ||
  fail "the error does not name the file and line: $(cat "$work/bad.log")"
[ ! -e "$work/bad.ptree" ] || fail "an index was written anyway"

printf 'clip,tags\n07_01,walk,actor:a\n09_01,run,actor:a,NG\n' > "$work/tags.csv"
"$build" index "${takes[@]}" --out "$work/lib.ptree" --preset quick --epochs 2 --hidden 8 \
  --clip-tags "$work/tags.csv" --mirror > "$work/build.log" 2>&1 || fail "index: $(cat "$work/build.log")"
"$build" verify "$work/lib.ptree" > /dev/null || fail "verify refused the index"
"$build" inspect "$work/lib.ptree" --json > "$work/inspect.json"
grep -q '"name": "clip_tags"' "$work/inspect.json" || fail "no clip_tags section"
grep -q '"name": "clip_mirrors"' "$work/inspect.json" || fail "no clip_mirrors section"
grep -q '"frames": 236' "$work/inspect.json" || fail "the mirrors did not double the 118 frames"

source "$(dirname "$0")/serve_index.sh"
serve_index "$posetreed" "$work/lib.ptree" "$work"
q() { "$posetree" --connect "$ep" --json "$@"; }

python3 - "$(q info)" <<'PY' || fail "info"
import json, sys
info = json.loads(sys.argv[1])
assert info["tags"] == ["NG", "actor:a", "run", "walk"], info["tags"]
clips = {c["name"]: c for c in info["clips"]}
assert set(clips) == {"07_01", "09_01", "07_01~mirror", "09_01~mirror"}, clips
assert clips["07_01"]["tags"] == ["actor:a", "walk"] and clips["07_01~mirror"]["tags"] == ["actor:a", "walk"]
assert not clips["07_01"]["mirrored"] and clips["07_01~mirror"]["mirrored"]
names = [c["name"] for c in info["clips"]]
assert names[clips["07_01"]["mirror"]] == "07_01~mirror" and names[clips["09_01~mirror"]["mirror"]] == "09_01"
PY
check_knn() {  # check_knn PYTHON-CONDITION-ON-m ARGS...
  local condition=$1; shift
  python3 - "$(q knn --clip 07_01 --frame 20 -k 6 --min-gap 0 "$@")" "$condition" <<'PY' || fail "knn $*"
import json, sys
knn = json.loads(sys.argv[1])
assert knn["matches"], knn
for m in knn["matches"]:
    assert eval(sys.argv[2]), (sys.argv[2], m)
PY
}
check_knn 'm["clip"].startswith("07_01")' --tag walk
check_knn 'm["clip"] == "07_01~mirror" and m["mirrored"]' --tag walk --mirroring mirrored
check_knn 'not m["mirrored"]' --mirroring unmirrored --not-tag NG
check_knn 'not (m["clip"] == "07_01" and m["frame"] < 40)' --exclude 07_01:0-40
check_knn 'm["clip"].startswith("09_01")' --tag NG
if q knn --clip 07_01 --frame 20 --tag sprint > "$work/out" 2>&1; then fail "an unknown tag was accepted"; fi
grep -q "filter.include_tags\[0\] = 'sprint' is not a tag of this index (4 tags)" "$work/out" ||
  fail "unknown tag: $(cat "$work/out")"
if q knn --clip 07_01 --frame 20 --exclude 07_01:40 > "$work/out" 2>&1; then fail "a bad range was accepted"; fi
grep -q "is not CLIP:START-END" "$work/out" || fail "bad range: $(cat "$work/out")"

# The take replayed at 120 fps, every 8th frame: each ask answered (or replaced while one waited).
q stream --file "${takes[0]}" --rate 120 --every 8 --quiet --answers-csv "$work/answers.csv" \
  > "$work/stream.json" 2> "$work/stream.err" || fail "stream: $(cat "$work/stream.err")"
python3 - "$work/stream.json" "$work/answers.csv" <<'PY' || fail "stream summary: $(cat "$work/stream.json")"
import csv, json, math, statistics, sys
s = json.load(open(sys.argv[1]))
assert s["frames"] > 300 and s["failed"] == 0, s
assert s["warming"] == 120, s  # half the encoder's window: 1 s at 120 fps
assert s["asked"] + s["dropped"] == math.ceil((s["frames"] - s["warming"]) / 8), s
assert s["answered"] == s["asked"] and s["p50_ms"] > 0, s
# --answers-csv: a row per answer, in arrival order (answers may overtake each other, so the
# frames are checked as a set), asks 8 frames apart from frame 120 on, and the same latencies
# the summary's p50 comes from.
rows = list(csv.DictReader(open(sys.argv[2])))
assert len(rows) == s["answered"], (len(rows), s)
frames = sorted(int(r["frame"]) for r in rows)
arrived = [float(r["arrived_s"]) for r in rows]
assert frames[0] >= 120 and all(b > a and (b - a) % 8 == 0 for a, b in zip(frames, frames[1:])), frames[:5]
assert all(b >= a for a, b in zip(arrived, arrived[1:])), "arrivals out of order"
assert arrived[-1] - arrived[0] > 0.5 * (frames[-1] - frames[0]) / 120, (arrived[0], arrived[-1])
lat = sorted(float(r["latency_ms"]) for r in rows)
assert abs(lat[len(lat) // 2] - s["p50_ms"]) < 1e-3, (lat[len(lat) // 2], s["p50_ms"])
assert {r["stream"] for r in rows} == {"0"}
PY
if q stream --file "${takes[0]}" --every 8 --quiet --answers-csv "$work/no/such/dir/a.csv" > "$work/out" 2>&1; then
  fail "an unwritable --answers-csv was accepted"
fi
grep -q -- "--answers-csv $work/no/such/dir/a.csv: cannot be written" "$work/out" ||
  fail "answers-csv message: $(cat "$work/out")"
# The same take as its skeleton's own joints (the Daz BVH's, at the file's 120 fps), mapped to
# the 16 by the daemon: the same frames, every ask answered, and the take found as often as the
# imported frames find it.
q stream --file "${takes[0]}" --raw-joints --every 8 --quiet > "$work/raw.json" 2> "$work/raw.err" ||
  fail "raw stream: $(cat "$work/raw.err")"
python3 - "$work/stream.json" "$work/raw.json" <<'PY' || fail "raw stream summary: $(cat "$work/raw.json")"
import json, sys
s, r = (json.load(open(p)) for p in sys.argv[1:3])
assert r["rate"] == 120 and r["frames"] == s["frames"] and r["failed"] == 0, r
assert r["answered"] == r["asked"] > 0, r
assert r["best_is_the_take"] >= s["best_is_the_take"] - 0.1, (r, s)
PY
if q stream --file "${takes[0]}" --raw-joints --rate 60 > "$work/out" 2>&1; then
  fail "--raw-joints at another rate than the file's was accepted"
fi
grep -q "leave out --rate or give --rate 120" "$work/out" || fail "raw rate: $(cat "$work/out")"
lines=$(q stream --file "${takes[0]}" --rate 120 --every 60 2>/dev/null | grep -c '^frame ' || true)
[ "$lines" -ge 4 ] || fail "posetree stream printed $lines match lines"
echo "ok"
