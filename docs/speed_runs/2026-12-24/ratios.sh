#!/usr/bin/env bash
# The official code, tistsl before (7c8e722, the IP state fp32 under bf16) and after (the IP state
# in the autocast type, as the official code keeps it), alternated, two rounds.
R=/work/ref/IGEV-Stereo; B=/work/exp/bench/head3_tistsl; A=/work/exp/bench/bf16state_tistsl
for round in 1 2; do
  for q in fp32 bf16; do
    f=""; [ $q = bf16 ] && f=--bf16
    /usr/bin/python3 /work/shared/tools/ref_igev_bench.py $R --reps 5 $f 2>/dev/null | sed "s/^{/{\"round\":$round,\"who\":\"official code\",/"
    for p in official small; do
      for w in before after; do
        X=$A; [ $w = before ] && X=$B
        [ $q = fp32 ] && [ $w = before ] && continue  # fp32 runs the same code before and after
        $X bench model --preset $p --precision $q --mode ip --reps 5 --json | sed "s/^{/{\"round\":$round,\"who\":\"$w\",/"
      done
    done
  done
done
