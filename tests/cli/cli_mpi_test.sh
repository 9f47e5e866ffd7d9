#!/usr/bin/env bash
# posetree-build over MPI ranks on localhost (the bundled sample): sparse AP's labels at 1, 2 and
# 3 ranks, a run whose rank was killed resumed from its checkpoint, and an index built by 2 ranks,
# each equal byte for byte to one process's output.
set -euo pipefail
build=$1
src=$2
mpirun=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# Containers run us as root, which OpenMPI refuses unless told; more ranks than cores is fine.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1
ranks() { local np=$1; shift; "$mpirun" -np "$np" "$build" "$@"; }
# json FILE EXPR: evaluates EXPR over the parsed summary j; fails the test when false.
json() { python3 -c "import json,sys; j=json.load(open('$1')); sys.exit(0 if ($2) else 1)" ||
  fail "$1: not ($2): $(cat "$1")"; }

"$build" import "$src/data" --out "$tmp/poses.npy" --clips "$tmp/clips.csv" > /dev/null
abstract=(abstract --poses "$tmp/poses.npy" --sparse 16 --json)
"$build" "${abstract[@]}" --labels "$tmp/plain.npy" --exemplars "$tmp/plain-ex.npy" \
  > "$tmp/plain.json" 2> /dev/null
json "$tmp/plain.json" "j['ranks'] == 1 and j['edge_share'] == [1.0] and j['k'] > 100"

for np in 1 2 3; do
  ranks "$np" "${abstract[@]}" --labels "$tmp/l$np.npy" --exemplars "$tmp/e$np.npy" \
    > "$tmp/s$np.json" 2> "$tmp/s$np.err" || fail "np $np: $(cat "$tmp/s$np.err")"
  cmp -s "$tmp/l$np.npy" "$tmp/plain.npy" || fail "np $np: labels differ from one process's"
  cmp -s "$tmp/e$np.npy" "$tmp/plain-ex.npy" || fail "np $np: exemplars differ"
  # Every rank held a part of the edges, not all of them; the parts add up to the whole graph.
  json "$tmp/s$np.json" "j['ranks'] == $np and len(j['edge_share']) == $np and \
    abs(sum(j['edge_share']) - 1) < 1e-9 and ($np == 1 or max(j['edge_share']) < 0.7) and \
    sum(j['edges']) == sum(json.load(open('$tmp/plain.json'))['edges']) and \
    j['iterations'] == json.load(open('$tmp/plain.json'))['iterations']"
done
json "$tmp/s3.json" "j['traffic_bytes_per_iteration'] > 0 and j['graph_bytes_sent'] > 0"

# Rank 1 of 2 dies (SIGKILL) after iteration 12; checkpoints every 5 iterations: 10 is the last.
ckpt=(--checkpoint "$tmp/ckpt" --checkpoint-every 5)
if POSETREE_TEST_KILL_RANK_AT=1:12 ranks 2 "${abstract[@]}" "${ckpt[@]}" \
  --labels "$tmp/killed.npy" > /dev/null 2>&1; then
  fail "the job with a killed rank succeeded"
fi
[ ! -e "$tmp/killed.npy" ] || fail "the killed job wrote labels"
grep -q "^10 2$" "$tmp/ckpt/ap-latest" || fail "manifest: $(cat "$tmp/ckpt/ap-latest")"
# rerun NAME MESSAGE RESUMED_FROM: 2 ranks again over the checkpoint folder; stderr says MESSAGE,
# --json the iteration it resumed from, and the labels are one process's.
rerun() {
  ranks 2 "${abstract[@]}" "${ckpt[@]}" --labels "$tmp/$1.npy" > "$tmp/$1.json" \
    2> "$tmp/$1.err" || fail "$1: $(cat "$tmp/$1.err")"
  grep -q "$2" "$tmp/$1.err" || fail "$1: $(cat "$tmp/$1.err")"
  json "$tmp/$1.json" "j['resumed_from_iteration'] == $3"
  cmp -s "$tmp/$1.npy" "$tmp/plain.npy" || fail "$1: labels differ from one process's"
}
rerun resumed "resumed from the checkpoint after iteration 10" 10
# A checkpoint with a flipped byte is refused by its CRC, and the run starts over, same labels.
file=$(ls "$tmp"/ckpt/ap-*-rank0of2.ckpt)
printf '\x55' | dd of="$file" bs=1 seek=100 conv=notrunc status=none
rerun fresh "no checkpoint to resume (.*CRC-32 does not match)" 0
# Dense AP does not shard: said so, not run on every rank.
if ranks 2 abstract --poses "$tmp/poses.npy" --dense --labels "$tmp/d.npy" 2> "$tmp/dense.err" \
  > /dev/null; then fail "--dense over 2 ranks was accepted"; fi
grep -q "dense runs on one process" "$tmp/dense.err" || fail "dense: $(cat "$tmp/dense.err")"
if ranks 2 abstract --poses "$tmp/poses.npy" --labels "$tmp/d.npy" 2> "$tmp/auto.err" \
  > /dev/null; then fail "abstract over 2 ranks without --sparse was accepted"; fi
grep -q "give --sparse K" "$tmp/auto.err" || fail "no --sparse: $(cat "$tmp/auto.err")"

# The index: three clips, a one-epoch encoder given to both (so this compares the sharded stages:
# AP, the codes coded by clip over the ranks, the file from rank 0); 2 ranks against one process.
clips=("$src/data/cmu/bvh-daz/07_01.bvh" "$src/data/cmu/bvh-daz/08_01.bvh"
  "$src/data/cmu/bvh-daz/09_01.bvh")
"$build" import "${clips[@]}" --out "$tmp/p3.npy" --clips "$tmp/c3.csv" > /dev/null
"$build" train --poses "$tmp/p3.npy" --clips "$tmp/c3.csv" --model "$tmp/model.bin" --preset quick \
  --epochs 1 --hidden 8 > /dev/null 2>&1 || fail "train"
index=(index "${clips[@]}" --model "$tmp/model.bin" --sparse 16)
"$build" "${index[@]}" --out "$tmp/one.ptree" --cache "$tmp/one.cache" > /dev/null 2>&1 ||
  fail "one-process index"
for np in 2; do
  ranks "$np" "${index[@]}" --out "$tmp/n$np.ptree" --cache "$tmp/n$np.cache" --json \
    > "$tmp/n$np.json" 2> "$tmp/n$np.err" || fail "$np-rank index: $(cat "$tmp/n$np.err")"
  cmp -s "$tmp/one.ptree" "$tmp/n$np.ptree" || fail "the $np-rank index differs from one process's"
  json "$tmp/n$np.json" "j['ranks'] == $np and len(j['edge_share']) == $np"
done
if ranks 2 index "${clips[@]}" --out "$tmp/x.ptree" 2> "$tmp/x.err" > /dev/null; then
  fail "index over 2 ranks without --sparse was accepted"
fi
grep -q "give --sparse K" "$tmp/x.err" || fail "index without --sparse: $(cat "$tmp/x.err")"
echo "ok"
