#!/usr/bin/env bash
# Codes across rigs on the six takes both the ASF/AMC and the Daz BVH folders have (README,
# "Codes across rigs"), over several seeds: one seed's 74 windows are too few to judge rig noise.
# Usage (from the repository root, so ../shared/data resolves):
#   tools/eval/rig_noise_seeds.sh POSETREE_EVAL WORKDIR REST_DEGREES LENGTH_SD SEED...
# Prints per seed and training rig Spearman(ELS, DTW) held out in the same rig and in the other,
# then the mean and spread of cross - same and how many seeds keep it within 0.05, and beside it
# how far two seeds' same-rig figures lie apart (the retraining noise any gap is measured in).
# BUDGET_SEGMENTS (default 1024) sets each model's training budget; EXTRA adds options to both
# runs of a pair and TAG names the run's files apart (EXTRA="--hidden 96" TAG=h96).
set -euo pipefail
eval_tool=$1
work=$2
rest=$3
length=$4
shift 4
mkdir -p "$work"
common=(--normalize retarget --preset quick --budget-segments "${BUDGET_SEGMENTS:-1024}" --windows 200
  --augment-rest "$rest" --augment-length "$length" --json ${EXTRA:-})
name="r${rest}_l${length}_b${BUDGET_SEGMENTS:-1024}${TAG:+_$TAG}"
spearman() {
  python3 -c 'import json,sys; print("%.3f" % json.load(open(sys.argv[1]))["spearman"]["els_dtw"])' "$1"
}
echo "rest $rest degrees, length SD $length ${EXTRA:-}"
echo "seed trained_as same cross cross-same"
for seed in "$@"; do
  for trained in asf+daz daz+asf; do
    other=daz+asf
    [ "$trained" = daz+asf ] && other=asf+daz
    run="$work/${name}_s${seed}_${trained}"
    "$eval_tool" encoder "${common[@]}" --seed "$seed" --train-as "$trained" --eval-as "$trained" \
      --save-model "$run.bin" --save-model-beta0 "$run.beta0.bin" > "$run.same.json" 2> "$run.log"
    "$eval_tool" encoder "${common[@]}" --seed "$seed" --train-as "$trained" --eval-as "$other" \
      --model "$run.bin" --model-beta0 "$run.beta0.bin" > "$run.cross.json" 2>> "$run.log"
    same=$(spearman "$run.same.json")
    cross=$(spearman "$run.cross.json")
    echo "$seed $trained $same $cross $(python3 -c "print(f'{$cross - $same:+.3f}')")"
  done
done | tee "$work/$name.txt"
python3 - "$work/$name.txt" << 'EOF'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1]) if l[0].isdigit()]
for trained in ("asf+daz", "daz+asf"):
    r = [(float(s), float(c)) for _, t, s, c, _ in rows if t == trained]
    d = [c - s for s, c in r]
    print(f"trained as {trained}: same {statistics.mean(s for s, _ in r):.3f}, "
          f"cross {statistics.mean(c for _, c in r):.3f}, cross - same {statistics.mean(d):+.3f} "
          f"(SD {statistics.pstdev(d):.3f}, {min(d):+.3f} to {max(d):+.3f}), "
          f"within 0.05 at {sum(abs(x) <= 0.05 for x in d)} of {len(d)} seeds")
    # The retraining control: two models of the same rig and files, seeds apart.
    same = [s for s, _ in r]
    pairs = [abs(a - b) for i, a in enumerate(same) for b in same[i + 1:]]
    if pairs:
        print(f"  same rig, seed against seed: SD {statistics.pstdev(same):.3f}, "
              f"|difference| median {statistics.median(pairs):.3f}, "
              f"within 0.05 in {sum(x <= 0.05 for x in pairs)} of {len(pairs)} pairs")
EOF
