#!/bin/bash
# Chain stage B on the preset-appearance training videos (/work/exp/chain/train) with training seed
# SEED, evaluated as appear_run.sh evaluates its runs.  usage: preset_b_seed.sh SEED (in /work/exp/appear)
T=/work/exp/appear/tistsl; P=/work/main/data/weights/source_pretrained_int8.safetensors
here=/work/main/data/weights/training/transfer; seed=$1; n=B$seed; mkdir -p runs pred
data="$(ls -d /work/exp/chain/train/v* /work/exp/chain/source/s* | paste -sd,)"
[ -f runs/$n/weights.safetensors ] || $T train --stage i2v --init $P --data $data --out runs/$n --crop 128x160 --iters 8 --clip 4 --batch 1 --steps 150 --threads 2 --seed $seed --momentum 0.9 --checkpoint-every 1000 --log-every 50 --no-video > runs/$n.log 2>&1
for f in weights student; do T=$T "$here/real_epe.sh" ${n}_$f runs/$n/$f.safetensors scared cones kitti | tee -a results.txt; done
cd /work/exp/wise
bash "$here/target_eval.sh" appear$n /work/exp/appear/runs/$n/weights.safetensors ip "960 961 962 963"
bash "$here/target_eval.sh" appear${n}s /work/exp/appear/runs/$n/student.safetensors ip "960 961 962 963"
