#!/bin/bash
# M22/MV22 from the blended BL3 with --update-bn-statistics (BatchNorm3d's running statistics follow the batches)
T=/work/exp/t9/tistsl; W=/work/exp/t9
data="$(ls -d $W/train/v* $W/source/s* | paste -sd,)"
c=(--crop 128x160 --iters 8 --clip 4 --batch 1 --threads 2 --seed 22 --momentum 0.999 --checkpoint-every 25 --log-every 10 --keyframe-clips --fusion-lr-scale 30 --frame-augment --update-bn-statistics)
[ -f runs/MB22/weights.safetensors ] || $T train --stage i2v --init runs/BL3/weights.safetensors --data $data --out runs/MB22 --steps 60 --lr 2e-5 --temporal-filter 0.6 --temporal-filter-px 4 "${c[@]}"
[ -f runs/MBV22/weights.safetensors ] || $T train --stage v2v --init runs/MB22/student.safetensors --data $data --out runs/MBV22 --steps 40 --lr 1e-5 "${c[@]}"
cd /work/exp/wise && bash /work/main/data/weights/training/transfer/target_eval.sh bnblend /work/exp/t9/runs/MBV22/student.safetensors "ip fvp" "960 961 962 963"
