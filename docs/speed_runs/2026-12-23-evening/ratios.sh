#!/usr/bin/env bash
# The official code and tistsl (after) alternated, two rounds, for the ratios against it.
R=/work/ref/IGEV-Stereo; A=/work/exp/bench/after2_tistsl; O=/work/exp/bench/evening
for round in 1 2; do
  for q in fp32 bf16; do
    f=""; [ $q = bf16 ] && f=--bf16
    /usr/bin/python3 /work/shared/tools/ref_igev_bench.py $R --reps 5 $f 2>/dev/null | sed "s/^{/{\"round\":$round,\"who\":\"official code\",/"
    for p in official small; do
      $A bench model --preset $p --precision $q --mode ip --reps 5 --json | sed "s/^{/{\"round\":$round,\"who\":\"after\",/"
    done
  done
done > $O/ratios.jsonl
