#!/usr/bin/env bash
# Codes across rigs on the six takes both the ASF/AMC and the Daz BVH folders have (README,
# "Codes across rigs"), over several seeds: one seed's 74 windows are too few to judge rig noise.
# Usage (from the repository root, so ../shared/data resolves):
#   tools/eval/rig_noise_seeds.sh POSETREE_EVAL WORKDIR REST_DEGREES LENGTH_SD SEED...
# Prints per seed and training rig Spearman(ELS, DTW) held out in the same rig and in the other,
# then the mean and spread of cross - same and how many seeds keep it within 0.05.
# BUDGET_SEGMENTS (default 1024) sets each model's training budget.
set -euo pipefail
eval_tool=$1
work=$2
rest=$3
length=$4
shift 4
mkdir -p "$work"
common=(--normalize retarget --preset quick --budget-segments "${BUDGET_SEGMENTS:-1024}" --windows 200
  --augment-rest "$rest" --augment-length "$length" --json)
spearman() {
  python3 -c 'import json,sys; print("%.3f" % json.load(open(sys.argv[1]))["spearman"]["els_dtw"])' "$1"
}
echo "rest $rest degrees, length SD $length"
echo "seed trained_as same cross cross-same"
for seed in "$@"; do
  for trained in asf+daz daz+asf; do
    other=daz+asf
    [ "$trained" = daz+asf ] && other=asf+daz
    run="$work/r${rest}_l${length}_b${BUDGET_SEGMENTS:-1024}_s${seed}_${trained}"
    "$eval_tool" encoder "${common[@]}" --seed "$seed" --train-as "$trained" --eval-as "$trained" \
      --save-model "$run.bin" --save-model-beta0 "$run.beta0.bin" > "$run.same.json" 2> "$run.log"
    "$eval_tool" encoder "${common[@]}" --seed "$seed" --train-as "$trained" --eval-as "$other" \
      --model "$run.bin" --model-beta0 "$run.beta0.bin" > "$run.cross.json" 2>> "$run.log"
    same=$(spearman "$run.same.json")
    cross=$(spearman "$run.cross.json")
    echo "$seed $trained $same $cross $(python3 -c "print(f'{$cross - $same:+.3f}')")"
  done
done | tee "$work/r${rest}_l${length}_b${BUDGET_SEGMENTS:-1024}.txt"
python3 - "$work/r${rest}_l${length}_b${BUDGET_SEGMENTS:-1024}.txt" << 'EOF'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1]) if l[0].isdigit()]
for trained in ("asf+daz", "daz+asf"):
    r = [(float(s), float(c)) for _, t, s, c, _ in rows if t == trained]
    d = [c - s for s, c in r]
    print(f"trained as {trained}: same {statistics.mean(s for s, _ in r):.3f}, "
          f"cross {statistics.mean(c for _, c in r):.3f}, cross - same {statistics.mean(d):+.3f} "
          f"(SD {statistics.pstdev(d):.3f}, {min(d):+.3f} to {max(d):+.3f}), "
          f"within 0.05 at {sum(abs(x) <= 0.05 for x in d)} of {len(d)} seeds")
EOF
