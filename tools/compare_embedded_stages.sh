#!/usr/bin/env bash
# Evaluates each stage of the embedded-checkpoint training (tools/train_embedded_checkpoint.sh)
# and SGBM on the held-out synthetic video (seed 900, never trained on): EPE and the CODD
# temporal metrics per method, and paired tests of V2V against I2V and I2V against IP.
#
# usage: tools/compare_embedded_stages.sh [WORK_DIR]   (default: out/embedded_training)
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$root/out/embedded_training}"
threads="${THREADS:-2}"
bin="$work/tistsl"
held="$work/heldout/s900"
out="$work/eval"
mkdir -p "$out"

predict() {  # predict NAME infer-args...
  local name="$1"; shift
  rm -rf "$out/$name"
  "$bin" infer "$held" --out "$out/$name" --no-vis --no-video --threads "$threads" "$@"
  "$bin" eval --pred "$out/$name/disparity" --gt "$held/disparity" --flow "$held/flow" \
    --json "$out/$name.json" --name "$name"
}

predict sgbm --matcher sgbm
predict ip --weights "$work/pretrain/weights.safetensors" --mode ip
predict ip_fvp --weights "$work/pretrain/weights.safetensors" --mode fvp  # fusion at identity
predict i2v_fvp --weights "$work/i2v/weights.safetensors" --mode fvp
predict i2v_student_fvp --weights "$work/i2v/student.safetensors" --mode fvp
predict v2v_fvp --weights "$work/v2v/weights.safetensors" --mode fvp
predict v2v_student_fvp --weights "$work/v2v/student.safetensors" --mode fvp
predict v2v_ip --weights "$work/v2v/weights.safetensors" --mode ip
predict v2v_bidirectional --weights "$work/v2v/weights.safetensors" --mode bidirectional
[ -f "$work/embedded.safetensors" ] &&
  predict v2v_int8_fvp --weights "$work/embedded.safetensors" --mode fvp

compare() {  # compare A B: paired tests of A against B over frames
  "$bin" eval --pred "$out/$1/disparity" --compare "$out/$2/disparity" --gt "$held/disparity" \
    --flow "$held/flow" --name "$1" --compare-name "$2"
}
compare v2v_fvp i2v_fvp
compare i2v_fvp ip
compare v2v_fvp ip
