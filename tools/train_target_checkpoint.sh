#!/usr/bin/env bash
# The second target-domain pilot (data/weights/README.md, "Keyframe clips"): the candidates for an
# embedded checkpoint trained on target-domain video from sparse labels, and the no-video
# baselines with the same labels and steps:
#
#   P    the source-domain model, data/weights/source_pretrained_int8.safetensors (the same bytes
#        as the embedded checkpoint; tools/train_embedded_checkpoint.sh trains it on clean
#        synthetic video: pretrain, I2V, V2V);
#   B    I2V --no-video from P, 150 steps: the image model fine-tuned on the labelled frames
#        (the paper's "teacher trained solely on labeled image data"), the teacher of K;
#   K    I2V from B with --keyframe-clips, 150 steps: the paper's I2V (student FVP on teacher IP
#        pseudo labels plus student IP on the labels) and the student's FVP on clips that end at
#        a labelled frame, against its ground truth;
#   V    V2V from K with --keyframe-clips, 80 steps at lr 5e-5 (ST-CFM eps 10, tau 1);
#   BL1  I2V --no-video from B, 150 steps, and BL2 from BL1, 80 steps at lr 5e-5: the baseline,
#        the same labelled data and the same number of steps at the same learning rates as
#        B -> K -> V, without video;
#   S    a supervised cool-down of K: --stage pretrain --keyframe-clips, 60 steps at lr 2e-5, on
#        the target keyframes and 2 fully labelled source videos (seeds 510, 511); BL3 the same
#        cool-down of BL2 without keyframe clips.
#
# Data (320x256, 24 frames): 16 target-domain training videos (seeds 100-115) labelled on frame 0
# only, and 4 source-domain videos (seeds 500-503) labelled every 6th frame, so that the labelled
# frames are half target, half source (the source half keeps the model good on the clean sample).
# Every stage: batch 1, clips of 4, crop 128x160, 8 GRU iterations, EMA momentum 0.9, fusion at
# 30 x lr, one photometric draw per student frame.
#
# The fifth pilot (data/weights/README.md, "Fifth pilot") compares, from the cooled-down baseline
# BL3 and with one training seed per pair (SEEDS, default "21 22"):
#   N<s>   I2V --no-video, 60 steps at lr 2e-5: the baseline (Table III row 1);
#   T<s>   I2V with video and keyframe clips, the same steps and lr, with the FVP/BVP temporal
#          filter (FILTER weight, FILTER_PX sigma; not in the paper) trained in;
#   TV<s>  V2V from T<s> with keyframe clips, 40 steps at lr 1e-5 (ST-CFM eps 10, tau 1).
#
# The sixth pilot ("Sixth pilot") repeats T<s> and TV<s> with --full-frame-teacher (the teacher
# predicts whole frames; its pseudo labels are cut to the student's crop):
#   F<s>   T<s> with the full-frame teacher;   FV<s>  TV<s> from F<s>, with it.
#
# The seventh pilot ("Seventh pilot"): since then I2V and V2V hold BatchNorm3d's running
# statistics at their start's (train --update-bn-statistics restores the earlier behaviour, which
# every stage above was trained with), and the video stages run with a slow teacher:
#   M<s>   T<s> with EMA momentum 0.999, so that the teacher stays near BL3;
#   MV<s>  V2V from M<s>'s student, momentum 0.999, 40 steps at lr 1e-5;
#   Q<s>   M<s> with --no-fvp (Table III row 3: the student learns from video in IP mode);
#   MN<s>  MV<s> with --no-stcfm (Table III row 4: V2V without the confidence weight).
# With momentum 0.999 the teacher (weights.safetensors) hardly moves in 60 steps, so the models
# of this pilot are the students (student.safetensors), N<s>'s too.
#
# usage: [APPEARANCE=preset|varied] tools/train_target_checkpoint.sh [WORK_DIR]   (default: out/target_training); about
# 80 minutes on an idle 2-core machine for the second pilot, 60 for the fifth. Stages whose
# weights exist are skipped, interrupted ones resume; P=FILE starts from other weights;
# STAGES="B BL1 ..." runs only the named ones (default: all; "fifth" = B BL1 BL2 BL3 and the
# fifth pilot's N, T, TV for each seed; "sixth" = B BL1 BL2 BL3 and F, FV for each seed;
# "seventh" = B BL1 BL2 BL3 and N, M, MV, Q, MN for each seed).
set -euo pipefail

root="${TISTSL_ROOT:-$(cd "$(dirname "$0")/.." && pwd)}"  # set when running a copy of this script
work="${1:-$root/out/target_training}"
threads="${THREADS:-2}"
mkdir -p "$work"
bin="$work/tistsl"
cp "$root/build/tistsl" "$bin"  # rebuilding the project while this runs cannot change it

p="${P:-$root/data/weights/source_pretrained_int8.safetensors}"

# APPEARANCE=varied (the eighth pilot, data/weights/README.md): each training video gets its own
# camera exposure and instrument reflectance, so that brightness stops telling the instruments
# (near) from the tissue (far), which in the preset alone is always so and which real images
# (SCARED: bright tissue) punish. Drawn once, log-uniform, exposure in [1, 2.2] and reflectance in
# [0.25, 1] (Python's random.Random(seed)); written out so that no other tool is needed.
varied_appearance="
100 1.122 0.470
101 1.581 0.327
102 1.124 0.587
103 2.164 0.471
104 2.132 0.837
105 1.998 0.406
106 1.751 0.872
107 1.215 0.560
108 1.108 0.774
109 1.247 0.473
110 2.089 0.428
111 1.920 0.336
112 1.461 0.629
113 1.024 0.832
114 1.209 0.286
115 2.027 0.328"
for s in $(seq 100 115); do
  [ -d "$work/train/v$s" ] && continue
  appearance=()
  if [ "${APPEARANCE:-preset}" = varied ]; then
    read -r _ exposure reflectance < <(grep "^$s " <<< "$varied_appearance")
    appearance=(--exposure "$exposure" --instrument-reflectance "$reflectance")
  fi
  "$bin" synth --domain target "${appearance[@]}" --out "$work/train/v$s" --frames 24 --seed "$s" \
    --label-first
done
for s in 500 501 502 503; do
  [ -d "$work/source/s$s" ] ||
    "$bin" synth --domain source --out "$work/source/s$s" --frames 24 --seed "$s" --label-every 6
done
for s in 510 511; do
  [ -d "$work/source_full/s$s" ] ||
    "$bin" synth --domain source --out "$work/source_full/s$s" --frames 24 --seed "$s"
done
data="$(ls -d "$work"/train/v* "$work"/source/s* | paste -sd,)"
labels="$(ls -d "$work"/train/v* "$work"/source_full/s* | paste -sd,)"

seeds="${SEEDS:-21 22}"
selected="${STAGES:-all}"
if [ "$selected" = fifth ]; then
  selected="B BL1 BL2 BL3"
  for s in $seeds; do selected+=" N$s T$s TV$s"; done
elif [ "$selected" = sixth ]; then
  selected="B BL1 BL2 BL3"
  for s in $seeds; do selected+=" F$s FV$s"; done
elif [ "$selected" = seventh ]; then
  selected="B BL1 BL2 BL3"
  for s in $seeds; do selected+=" N$s M$s MV$s Q$s MN$s"; done
fi

stage() {  # stage NAME STAGE INIT SEED STEPS extra-args...   (MOMENTUM=m: the teacher's EMA)
  local name="$1" kind="$2" init="$3" seed="$4" steps="$5"
  shift 5
  [ "$selected" = all ] || [[ " $selected " == *" $name "* ]] || return 0
  [ -f "$work/runs/$name/weights.safetensors" ] && return 0
  local resume=()
  [ -f "$work/runs/$name/checkpoint.safetensors" ] && resume=(--resume)
  "$bin" train --stage "$kind" --init "$init" --data "${DATA:-$data}" --out "$work/runs/$name" \
    --crop 128x160 --iters 8 --clip 4 --batch 1 --steps "$steps" --threads "$threads" \
    --seed "$seed" --momentum "${MOMENTUM:-0.9}" --checkpoint-every 25 --log-every 10 "$@" "${resume[@]}"
}

video=(--keyframe-clips --fusion-lr-scale 30 --frame-augment)
stage B i2v "$p" 1 150 --no-video
stage K i2v "$work/runs/B/weights.safetensors" 2 150 "${video[@]}"
stage V v2v "$work/runs/K/weights.safetensors" 3 80 "${video[@]}" --lr 5e-5
stage BL1 i2v "$work/runs/B/weights.safetensors" 2 150 --no-video
stage BL2 i2v "$work/runs/BL1/weights.safetensors" 3 80 --no-video --lr 5e-5
DATA="$labels" stage S pretrain "$work/runs/K/weights.safetensors" 4 60 "${video[@]}" --lr 2e-5
DATA="$labels" stage BL3 pretrain "$work/runs/BL2/weights.safetensors" 4 60 --lr 2e-5
filter=(--temporal-filter "${FILTER:-0.5}" --temporal-filter-px "${FILTER_PX:-1}")
bl3="$work/runs/BL3/weights.safetensors"
for s in $seeds; do
  stage "N$s" i2v "$bl3" "$s" 60 --no-video --lr 2e-5
  stage "T$s" i2v "$bl3" "$s" 60 "${video[@]}" "${filter[@]}" --lr 2e-5
  stage "TV$s" v2v "$work/runs/T$s/weights.safetensors" "$s" 40 "${video[@]}" --lr 1e-5
  stage "F$s" i2v "$bl3" "$s" 60 "${video[@]}" "${filter[@]}" --lr 2e-5 --full-frame-teacher
  stage "FV$s" v2v "$work/runs/F$s/weights.safetensors" "$s" 40 "${video[@]}" --lr 1e-5 \
    --full-frame-teacher
  MOMENTUM=0.999 stage "M$s" i2v "$bl3" "$s" 60 "${video[@]}" "${filter[@]}" --lr 2e-5
  MOMENTUM=0.999 stage "MV$s" v2v "$work/runs/M$s/student.safetensors" "$s" 40 "${video[@]}" \
    --lr 1e-5
  MOMENTUM=0.999 stage "Q$s" i2v "$bl3" "$s" 60 "${video[@]}" "${filter[@]}" --lr 2e-5 --no-fvp
  MOMENTUM=0.999 stage "MN$s" v2v "$work/runs/M$s/student.safetensors" "$s" 40 "${video[@]}" \
    --lr 1e-5 --no-stcfm
done
echo "weights: $work/runs/*/weights.safetensors"
