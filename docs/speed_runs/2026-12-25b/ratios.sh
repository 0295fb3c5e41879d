#!/usr/bin/env bash
# The official code, tistsl before (d8dffa1's binary: the eighth round) and after (this round),
# alternated, five rounds (ROUNDS=n for n), 256x320, 12 iterations, median of 5 each: IP for
# both presets and precisions, and FVP for the FVP/IP ratios. Prints one JSON line per run
# (../2026-12-24d/summarize.py < ratios.jsonl prints the ratios).
R=/work/ref/IGEV-Stereo; B=/work/exp/bench/s9_final2; A=/work/exp/bench/s10_final
for round in $(seq ${ROUNDS:-5}); do
  for q in fp32 bf16; do
    f=""; [ $q = bf16 ] && f=--bf16
    /usr/bin/python3 /work/shared/tools/ref_igev_bench.py $R --reps 5 $f 2>/dev/null | sed "s/^{/{\"round\":$round,\"who\":\"official code\",/"
    for p in official small; do
      for m in ip fvp; do
        for w in before after; do
          X=$A; [ $w = before ] && X=$B
          $X bench model --preset $p --precision $q --mode $m --reps 5 --json | sed "s/^{/{\"round\":$round,\"who\":\"$w\",/"
        done
      done
    done
  done
done
