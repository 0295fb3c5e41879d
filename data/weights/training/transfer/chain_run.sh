#!/bin/bash
# The embedded chain's no-video stages again (tools/train_target_checkpoint.sh: B, BL1, BL2, BL3,
# N22), BL1/BL2 with --update-bn-statistics as they were trained then, SCARED after each stage.
T=/work/exp/chain/tistsl; P=/work/main/data/weights/source_pretrained_int8.safetensors
here="$(cd "$(dirname "$0")" && pwd)"
for s in 510 511; do [ -d source_full/s$s ] || $T synth --domain source --out source_full/s$s --frames 24 --seed $s >/dev/null; done
data="$(ls -d train/v* source/s* | paste -sd,)"; labels="$(ls -d train/v* source_full/s* | paste -sd,)"
st() { n=$1; kind=$2; init=$3; seed=$4; steps=$5; d=$6; shift 6
  [ -f runs/$n/weights.safetensors ] || $T train --stage $kind --init $init --data $d --out runs/$n --crop 128x160 --iters 8 --clip 4 --batch 1 --steps $steps --threads 2 --seed $seed --momentum 0.9 --checkpoint-every 1000 --log-every 50 "$@" > runs/$n.log 2>&1
  T=$T "$here/real_epe.sh" $n runs/$n/weights.safetensors scared | tee -a results.txt; }
mkdir -p runs pred
st B i2v $P 1 150 "$data" --no-video
st BL1 i2v runs/B/weights.safetensors 2 150 "$data" --no-video --update-bn-statistics
st BL2 i2v runs/BL1/weights.safetensors 3 80 "$data" --no-video --lr 5e-5 --update-bn-statistics
st BL3 pretrain runs/BL2/weights.safetensors 4 60 "$labels" --lr 2e-5
st N22 i2v runs/BL3/weights.safetensors 22 60 "$data" --no-video --lr 2e-5
