#!/bin/bash
# A chain's candidate (MV22's student, int8) and its no-video baseline (N22's student, int8)
# against the committed embedded checkpoint and baseline: the sample, SCARED/Middlebury/KITTI,
# held-out 960-963 and the fresh videos 1357, 2468, 3690. Eighth pilot: TAG 8, RUN_DIR the
# APPEARANCE=varied chain; ninth: TAG 9, the video stages from BL3 blended 0.3 toward P.
# Ninth: TAG 9b, CAND=MBV, the video stages from that start with --update-bn-statistics.
# usage: [CAND=MV] [BTAG=TAG] [FRESH="..."] chain_eval.sh RUN_DIR TAG [SEED] (RUN_DIR: the chain's work dir;
# results go to RUN_DIR/eval; SEED: the chain's training seed, CAND<SEED> and N<SEED>, default 22)
T=/work/main/build/tistsl; W=/work/main/data/weights; R=$1; tag=${2:-8}; seed=${3:-22}
cand=${CAND:-MV}; btag=${BTAG:-$tag}; fresh=${FRESH:-1357 2468 3690}
sfx=""; [ "$seed" = 22 ] || sfx="_s$seed"  # the names of seed 22's results stay as first written
here="$(cd "$(dirname "$0")" && pwd)"
E=$W/tistsl_small_synthetic_int8.safetensors; B=$W/baseline_no_video_int8.safetensors
pre=candidate; [ $cand = MV ] || pre=$cand  # MV's files keep their first names
C=$R/eval/${pre}${seed}_int8.safetensors; CB=$R/eval/baseline${seed}_int8.safetensors
mkdir -p $R/eval && cd $R/eval
[ -f $C ] || $T convert --in $R/runs/$cand$seed/student.safetensors --out $C --storage int8 >/dev/null
[ -f $CB ] || $T convert --in $R/runs/N$seed/student.safetensors --out $CB --storage int8 >/dev/null
for m in $pre$sfx:$C embedded:$E; do n=${m%%:*}; w=${m#*:}
  for p in auto fp32; do "$here/sample_epe.sh" ${n}_$p $w --precision $p | tee -a summary.txt; done
done
"$here/real_epe.sh" cand$tag$sfx $C scared cones teddy kitti | tee -a summary.txt
"$here/real_epe.sh" base$btag$sfx $CB scared cones teddy kitti | tee -a summary.txt
"$here/real_epe.sh" emb $E scared cones teddy kitti | tee -a summary.txt
cd /work/exp/wise
bash "$here/target_eval.sh" cand$tag$sfx $C "ip fvp bidirectional" "960 961 962 963 $fresh"
bash "$here/target_eval.sh" base$btag$sfx $CB "ip fvp" "960 961 962 963 $fresh"
bash "$here/target_eval.sh" emb $E "bidirectional" "960 961 962 963"
bash "$here/target_eval.sh" base $B "ip fvp" "960 961 962 963"
