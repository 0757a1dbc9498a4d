#!/bin/bash
# the changing GRNN's search chosen on its own objective: 4 candidates x tuning seeds 100-102
cd /work/runs/fair
EB=/work/main/.venv/bin/evobrains
CFG=/work/runs/fair/grnn-sparse-long.toml
job() {  # name seed overrides...
  name=$1; seed=$2; shift 2
  sets=(); for o in "$@"; do sets+=(--set "$o"); done
  NUMBA_NUM_THREADS=1 $EB run $CFG --seed $seed --out /work/runs/fair/$name-seed$seed --quiet --no-report "${sets[@]}" > /work/runs/fair/$name-seed$seed.log 2>&1
  echo "$name $seed rc=$?" >> /work/runs/fair/done.log
}
export -f job; export EB CFG
{
for s in 100 101 102; do
  echo "base $s"
  echo "inorder $s 'behaviour.descriptors=[\"in_order_visits\",\"nest_alternation\"]'"
  echo "genes15 $s map_elites.gene_rate=0.15"
  echo "both $s 'behaviour.descriptors=[\"in_order_visits\",\"nest_alternation\"]' map_elites.gene_rate=0.15"
done
} | xargs -P 2 -L 1 bash -c 'job "$@"' _
echo all >> /work/runs/fair/done.log
