#!/usr/bin/env bash
# The one-seed target-domain pilot recorded in data/weights/README.md ("Target-domain pilot"):
# does I2V on target video with one keyframe label per video make FVP differ from IP, and what
# does the fusion's learning rate change? Starts from the embedded checkpoint (the source-domain
# model P), trains on 6 target videos (24 frames, frame 0 labelled), tests on 2 held-out target
# videos (16 frames, every frame labelled) in IP, FVP and bidirectional mode.
#
# usage: tools/pilot_target_domain.sh [WORK_DIR]   (default: out/pilot_target); about 2 h on an
# idle 2-core machine. Runs whose weights exist are reused.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$root/out/pilot_target}"
bin="$root/build/tistsl"
init="$root/data/weights/source_pretrained_int8.safetensors"
mkdir -p "$work"

for s in 100 101 102 103 104 105; do
  [ -d "$work/train/v$s" ] || "$bin" synth --domain target --out "$work/train/v$s" --frames 24 \
    --seed "$s" --label-first
done
for s in 900 901; do
  [ -d "$work/test/t$s" ] || "$bin" synth --domain target --out "$work/test/t$s" --frames 16 --seed "$s"
done
data=$(ls -d "$work"/train/v* | paste -sd,)

evaluate() {  # evaluate NAME WEIGHTS
  for t in 900 901; do
    for mode in ip fvp bidirectional; do
      local out="$work/out/$1/t$t/$mode" confidence=()
      [ -f "$out/m.json" ] && continue
      "$bin" infer "$work/test/t$t" --out "$out" --weights "$2" --mode "$mode" --threads 2 --no-vis --no-video
      [ "$mode" = bidirectional ] && confidence=(--confidence "$out/confidence")
      "$bin" eval --pred "$out/disparity" --gt "$work/test/t$t/disparity" --flow "$work/test/t$t/flow" \
        "${confidence[@]}" --json "$out/m.json"
    done
  done
}

train() {  # [STEPS=N] train NAME STAGE INIT SEED extra-args...   (40 steps unless STEPS)
  local name="$1" stage="$2" from="$3" seed="$4"; shift 4
  [ -f "$work/runs/$name/weights.safetensors" ] || "$bin" train --stage "$stage" --init "$from" \
    --data "$data" --out "$work/runs/$name" --crop 128x160 --iters 8 --clip 4 --batch 1 \
    --steps "${STEPS:-40}" --threads 2 --seed "$seed" "$@"
  evaluate "$name" "$work/runs/$name/weights.safetensors"
}

evaluate P "$init"
train R1 i2v "$init" 1 --no-video --momentum 0.99                  # lr 2e-4 (paper)
train R1s i2v "$init" 1 --no-video --momentum 0.99 --lr 2e-5
train R1h i2v "$init" 1 --no-video --momentum 0.9
train R2 i2v "$init" 1 --momentum 0.99                             # the paper's settings
train R2F i2v "$init" 1 --momentum 0.99 --lr 2e-5 --fusion-lr-scale 20 --frame-augment
train R2G i2v "$init" 1 --momentum 0.9 --lr 2e-5 --fusion-lr-scale 300 --frame-augment
train R2H i2v "$init" 1 --momentum 0.9 --fusion-lr-scale 30 --frame-augment  # as the protocol
train R2Hs2 i2v "$init" 2 --momentum 0.9 --fusion-lr-scale 30 --frame-augment
STEPS=100 train R2H100 i2v "$init" 1 --momentum 0.9 --fusion-lr-scale 30 --frame-augment
train R5G v2v "$work/runs/R2G/weights.safetensors" 1 --momentum 0.9 --lr 2e-5 \
  --fusion-lr-scale 300 --frame-augment
for t in 900 901; do
  "$bin" infer "$work/test/t$t" --out "$work/out/SGBM/t$t/ip" --matcher sgbm --no-vis --no-video
  "$bin" eval --pred "$work/out/SGBM/t$t/ip/disparity" --gt "$work/test/t$t/disparity" \
    --flow "$work/test/t$t/flow" --json "$work/out/SGBM/t$t/ip/m.json"
done
