#!/usr/bin/env bash
# The official code, tistsl before (3ad289c, last round's final code) and after (the Winograd
# convolutions, 33182ae), alternated, two rounds, 256x320, 12 iterations, IP, median of 5 each.
R=/work/ref/IGEV-Stereo; B=/work/exp/bench/final_tistsl; A=/work/exp/bench/wino_tistsl
for round in 1 2; do
  for q in fp32 bf16; do
    f=""; [ $q = bf16 ] && f=--bf16
    /usr/bin/python3 /work/shared/tools/ref_igev_bench.py $R --reps 5 $f 2>/dev/null | sed "s/^{/{\"round\":$round,\"who\":\"official code\",/"
    for p in official small; do
      for w in before after; do
        X=$A; [ $w = before ] && X=$B
        $X bench model --preset $p --precision $q --mode ip --reps 5 --json | sed "s/^{/{\"round\":$round,\"who\":\"$w\",/"
      done
    done
  done
done
