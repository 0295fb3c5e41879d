#!/bin/bash
# M/MV from the blended BL3 with --update-bn-statistics (BatchNorm3d's running statistics follow the batches).
# Usage: blended_bn_run.sh [SEED]   (default 22; writes runs/MB<SEED>, runs/MBV<SEED> under /work/exp/t9)
S=${1:-22}
T=/work/exp/t9/tistsl; W=/work/exp/t9
cd $W
data="$(ls -d $W/train/v* $W/source/s* | paste -sd,)"
c=(--crop 128x160 --iters 8 --clip 4 --batch 1 --threads 2 --seed $S --momentum 0.999 --checkpoint-every 25 --log-every 10 --keyframe-clips --fusion-lr-scale 30 --frame-augment --update-bn-statistics)
[ -f runs/MB$S/weights.safetensors ] || $T train --stage i2v --init runs/BL3/weights.safetensors --data $data --out runs/MB$S --steps 60 --lr 2e-5 --temporal-filter 0.6 --temporal-filter-px 4 "${c[@]}"
[ -f runs/MBV$S/weights.safetensors ] || $T train --stage v2v --init runs/MB$S/student.safetensors --data $data --out runs/MBV$S --steps 40 --lr 1e-5 "${c[@]}"
cd /work/exp/wise && bash /work/main/data/weights/training/transfer/target_eval.sh bnblend /work/exp/t9/runs/MBV$S/student.safetensors "ip fvp" "960 961 962 963"
