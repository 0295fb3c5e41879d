#!/bin/bash
# The embedded checkpoint's FVP (and bidirectional) with its temporal filter's weight overridden
# at inference (`tistsl infer --temporal-filter F`; trained at 0.6, it stored 0.6 when this ran):
# the sample and target videos. One JSON line per run in /work/exp/wise/results.jsonl (model embF).
# usage: filter_sweep.sh "WEIGHTS..." "MODES" "SEEDS"
E=/work/main/data/weights/tistsl_small_synthetic_int8.safetensors
here="$(cd "$(dirname "$0")" && pwd)"
cd /work/exp/wise; mkdir -p out
for f in $1; do
  (cd out && "$here/sample_epe.sh" embF$f $E --temporal-filter $f)
  INFER_FLAGS="--temporal-filter $f" bash "$here/target_eval.sh" embF$f $E "$2" "$3"
done
