#!/bin/bash
# The blended checkpoint (w = 0.2 toward P, chosen by the sample rule) against the committed
# embedded checkpoint and baseline: sample, SCARED/Middlebury/KITTI, validation 960-963, fresh videos.
T=/work/main/build/tistsl; W=/work/main/data/weights; N=/work/exp/adopt/emb0.2_int8.safetensors
E=$W/tistsl_small_synthetic_int8.safetensors; B=$W/baseline_no_video_int8.safetensors
here="$(cd "$(dirname "$0")" && pwd)"
for p in auto fp32; do "$here/sample_epe.sh" 20_$p $N --precision $p | tee -a summary.txt; done
"$here/real_epe.sh" emb20 $N cones teddy kitti scared | tee -a summary.txt
cd /work/exp/wise
bash "$here/target_eval.sh" n20 $N "ip fvp bidirectional" "960 961 962 963"
for s in 1357 2468 3690; do [ -d t$s ] || $T synth --domain target --out t$s --frames 24 --seed $s >/dev/null; done
bash "$here/target_eval.sh" n20 $N "ip fvp bidirectional" "1357 2468 3690"
bash "$here/target_eval.sh" base $B "ip fvp" "1357 2468 3690"
bash "$here/target_eval.sh" emb $E "ip fvp bidirectional" "1357 2468 3690"
