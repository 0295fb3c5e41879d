#!/usr/bin/env bash
# Trains the source-domain model P (data/weights/source_pretrained_int8.safetensors, the embedded
# checkpoint until the fifth pilot; tools/train_target_checkpoint.sh trains today's from it) with
# the project's own commands: clean synthetic training video, then pretrain -> I2V -> V2V on the
# small preset, sized to about an hour on a 2-core CPU. The paper's settings are kept where the CPU allows (AdamW, one-cycle lr 2e-4,
# clips of 4, ST-CFM eps 10 / tau 1); what is cut for time is said where it is cut.
#
# usage: tools/train_embedded_checkpoint.sh [WORK_DIR]   (default: out/embedded_training)
# Needs a built binary (tools/setup.sh); the binary is copied first so that rebuilding the
# project while this runs cannot change it under the run.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$root/out/embedded_training}"
threads="${THREADS:-2}"
mkdir -p "$work"
bin="$work/tistsl"
cp "$root/build/tistsl" "$bin"

# Six training videos (48 frames each) and one held-out video with seeds no run trains on.
for seed in 101 102 103 104 105 106; do
  [ -d "$work/train/s$seed" ] || "$bin" synth --out "$work/train/s$seed" --frames 48 --seed "$seed"
done
[ -d "$work/heldout/s900" ] || "$bin" synth --out "$work/heldout/s900" --frames 24 --seed 900
data="$(printf "$work/train/s%s," 101 102 103 104 105 106)"
data="${data%,}"

# Cut for CPU time: 8 GRU iterations in training (paper 22), crop 128x160 (paper 320x736-ish
# crops of SCARED), a few hundred steps per stage instead of tens of thousands.
common=(--data "$data" --crop 128x160 --iters 8 --threads "$threads" --log-every 25
        --checkpoint-every 50)

stage() {  # stage NAME extra-args...: runs one stage, resuming when a checkpoint is already there
  local name="$1"; shift
  local resume=()
  [ -f "$work/$name/checkpoint.safetensors" ] && resume=(--resume)
  [ -f "$work/$name/weights.safetensors" ] && return 0
  "$bin" train --stage "$name" --out "$work/$name" "${common[@]}" "$@" "${resume[@]}"
}

stage pretrain --preset small --steps 1000 --batch 2 --seed 1
# EMA momentum 0.99 instead of the paper's 0.999: over 100 steps a 0.999 teacher keeps 90% of its
# initial weights (0.999^100) and would export almost the pretrained model; 0.99 keeps 37%.
stage i2v --init "$work/pretrain/weights.safetensors" --steps 100 --batch 1 --clip 4 --seed 2 \
  --momentum 0.99
stage v2v --init "$work/i2v/weights.safetensors" --steps 100 --batch 1 --clip 4 --seed 3 \
  --momentum 0.99
echo "weights: $work/pretrain, $work/i2v, $work/v2v (weights.safetensors each)"
