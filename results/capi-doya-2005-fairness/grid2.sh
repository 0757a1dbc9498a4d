#!/bin/bash
# session 27: after the fixed LRNN's arm, (a) the GRNN's member as it is on tuning layouts 103-109,
# (b) the changing FFNN's search chosen on its own objective: 3 settings x tuning layouts 100-102
cd /work/runs/fair
until grep -q "^rc=" /work/runs/strong-all3.log 2>/dev/null; do sleep 20; done
EB=/work/main/.venv/bin/evobrains
job() {  # cfg name seed overrides...
  cfg=$1; name=$2; seed=$3; shift 3
  sets=(); for o in "$@"; do sets+=(--set "$o"); done
  NUMBA_NUM_THREADS=1 $EB run /work/runs/fair/$cfg --seed $seed --out /work/runs/fair/$name-seed$seed --quiet --no-report "${sets[@]}" > /work/runs/fair/$name-seed$seed.log 2>&1
  echo "$name $seed rc=$?" >> /work/runs/fair/done2.log
}
export -f job; export EB
{
for s in 103 104 105 106 107 108 109; do echo "grnn-sparse-long.toml base $s"; done
for s in 100 101 102; do
  echo "ffnn-sparse-long.toml ffbase $s"
  echo "ffnn-sparse-long.toml ffmem $s 'behaviour.descriptors=[\"memory_information\",\"nest_alternation\"]'"
  echo "ffnn-sparse-long.toml ffgenes15 $s map_elites.gene_rate=0.15"
done
} | xargs -P 2 -L 1 bash -c 'job "$@"' _
echo all >> /work/runs/fair/done2.log
