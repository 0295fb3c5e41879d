#!/usr/bin/env bash
# Where the two open ratios of issue 14 come from: both presets in float32, IP and FVP, at 1 and
# 12 iterations, alternated, five rounds, 256x320, median of 5 each. The 12 - 1 difference over 11
# is the cost of one GRU iteration (FVP: with the temporal fusion), the rest the part before and
# after the iterations. Prints one JSON line per run. Usage: split.sh [tistsl binary]
T=${1:-build/tistsl}
for round in 1 2 3 4 5; do
  for p in official small; do
    for m in ip fvp; do
      for i in 1 12; do
        $T bench model --preset $p --precision fp32 --mode $m --iters $i --reps 5 --json |
          sed "s/^{/{\"round\":$round,/"
      done
    done
  done
done
