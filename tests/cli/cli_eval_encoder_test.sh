#!/usr/bin/env bash
# posetree-eval encoder on the bundled sample (a CMU-like folder with two small label files):
# the report's fields, reuse of saved models, and refusals that name the file and line.
set -euo pipefail
eval_tool=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

mkdir -p "$tmp/cmu"
ln -s "$src/data/cmu/asf-amc" "$tmp/cmu/asf-amc"
ln -s "$src/data/cmu/bvh-daz" "$tmp/cmu/bvh-daz"
header='file,time, ,1 - check watch,2 - cross arms,3 - scratch head,4 - sit down,5 - get up,6 - turn,7 - walk,8 - wave,9 - punch,10 - kick,11 - point,12 - pick up,13 - throw oh,14 - throw b.,15 - run,'
cat > "$tmp/cmu/action-annotations-24fps.csv" <<CSV
$header
01_01,0:00:23,,,,,,,"208 - 248,384 - 428",,,,,,,,,,
05_01,0:00:05,,,,,,,,2 - 120,,,,,,,,,
06_01,0:00:04,,,,,,,,2 - 99,,,,,,,,,
07_01,0:00:03,,,,,,,,2 - 64,,,,,,,,,
08_01,0:00:02,,,,,,,,2 - 56,,,,,,,,,
CSV
cat > "$tmp/cmu/descriptions.csv" <<'CSV'
motion_id,short_label,long_label
01_01,climb,"playground - forward jumps, turn around"
01_02,climb,playground - climb
01_03,climb,"playground - climb, hang, swing"
01_04,climb,playground - climb
01_05,climb,"playground - climb, go under"
05_01,modern dance,walk
06_01,dribble,walk
07_01,walk,walk
08_01,walk,walk
09_01,run,run
CSV

tiny=(--cmu "$tmp/cmu" --hold-out-every 2 --windows 40 --preset quick --hidden 8 --epochs 1
      --timing-queries 2)
"$eval_tool" encoder "${tiny[@]}" --save-model "$tmp/m.bin" --save-model-beta0 "$tmp/m0.bin" \
  --json > "$tmp/out.json" 2> "$tmp/err.txt" || fail "eval failed: $(cat "$tmp/err.txt")"
python3 - "$tmp/out.json" <<'PY' || fail "report: $(cat "$tmp/out.json")"
import json, math, sys
j = json.load(open(sys.argv[1]))
s = j["split"]
assert s["held_out_takes"] == ["01_02", "01_04", "05_01", "07_01", "09_01"], s["held_out_takes"]
assert s["train_takes"] == ["01_01", "01_03", "01_05", "06_01", "08_01"], s["train_takes"]
assert j["windows"] == 40 and j["window_frames"] == 61
assert j["spearman"]["pairs"] == 40 * 39 // 2
assert -1 <= j["spearman"]["els_dtw"] <= 1 and -1 <= j["spearman"]["els_beta0_dtw"] <= 1
rp = j["recall_precision"]
assert len(rp["recall"]) == 20 and abs(rp["recall"][10] - 0.55) < 1e-9
for k in ("dtw", "els", "els_beta0"):
    p = rp[k]["precision"]
    assert all(0 <= x <= 1 for x in p) and all(a >= b - 1e-12 for a, b in zip(p, p[1:])), (k, p)
assert rp["queries"] > 0
assert set(j["labels"]) <= {"climb", "walk"}, j["labels"]
assert j["models"]["els"]["beta"] == 1 and j["models"]["els_beta0"]["beta"] == 0
r = j["ranking"]
assert r["others"] == 39 and r["queries"] == 2 and r["dtw_seconds"] > 0 and r["els_seconds"] > 0
PY
grep -q "beta 0 epoch 1/1" "$tmp/err.txt" || fail "no training progress: $(cat "$tmp/err.txt")"

# Saved models give the same figures without training.
"$eval_tool" encoder "${tiny[@]}" --model "$tmp/m.bin" --model-beta0 "$tmp/m0.bin" --json \
  > "$tmp/again.json" 2> "$tmp/err2.txt" || fail "eval with models failed: $(cat "$tmp/err2.txt")"
grep -q "epoch" "$tmp/err2.txt" && fail "trained although models were given"
python3 - "$tmp/out.json" "$tmp/again.json" <<'PY' || fail "saved models gave other figures"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
assert a["spearman"] == b["spearman"], (a["spearman"], b["spearman"])
assert a["recall_precision"] == b["recall_precision"]
PY

# --train-exclude leaves out training takes by name prefix (subject 1's here); held out unchanged.
"$eval_tool" encoder "${tiny[@]}" --train-exclude 01_ --json > "$tmp/no1.json" 2> "$tmp/err3.txt" \
  || fail "eval with --train-exclude failed: $(cat "$tmp/err3.txt")"
python3 - "$tmp/no1.json" <<'PY' || fail "--train-exclude: $(cat "$tmp/no1.json")"
import json, sys
s = json.load(open(sys.argv[1]))["split"]
assert s["train_takes"] == ["06_01", "08_01"], s["train_takes"]
assert s["held_out_takes"] == ["01_02", "01_04", "05_01", "07_01", "09_01"], s["held_out_takes"]
PY
if "$eval_tool" encoder "${tiny[@]}" --train-exclude 0 2> "$tmp/e5"; then fail "no training takes accepted"; fi
grep -q "no training takes" "$tmp/e5" || fail "empty training message: $(cat "$tmp/e5")"

# Refusals: exit 1 with the file and line, or the folder, named.
cp "$tmp/cmu/action-annotations-24fps.csv" "$tmp/good.csv"
sed -i 's/2 - 99/2 to 99/' "$tmp/cmu/action-annotations-24fps.csv"
if "$eval_tool" encoder "${tiny[@]}" 2> "$tmp/e1"; then fail "bad range accepted"; fi
grep -q "action-annotations-24fps.csv:4: range '2 to 99'" "$tmp/e1" || fail "bad range message: $(cat "$tmp/e1")"
cp "$tmp/good.csv" "$tmp/cmu/action-annotations-24fps.csv"
cp "$tmp/cmu/descriptions.csv" "$tmp/good_descriptions.csv"
printf '01_09,climb\n' >> "$tmp/cmu/descriptions.csv"
if "$eval_tool" encoder "${tiny[@]}" 2> "$tmp/e2"; then fail "short description row accepted"; fi
grep -q "descriptions.csv:12: 2 fields" "$tmp/e2" || fail "description message: $(cat "$tmp/e2")"
cp "$tmp/good_descriptions.csv" "$tmp/cmu/descriptions.csv"
if "$eval_tool" encoder --cmu "$tmp/nowhere" 2> "$tmp/e3"; then fail "missing folder accepted"; fi
grep -q "nowhere: no ASF/AMC trials" "$tmp/e3" || fail "missing folder message: $(cat "$tmp/e3")"
if "$eval_tool" encoder "${tiny[@]}" --model "$tmp/good.csv" 2> "$tmp/e4"; then fail "csv as model accepted"; fi
grep -q "good.csv: encoder model" "$tmp/e4" || fail "foreign model message: $(cat "$tmp/e4")"
echo "cli eval encoder: all checks passed"
