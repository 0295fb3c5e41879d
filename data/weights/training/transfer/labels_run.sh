#!/bin/bash
# Is the real-image loss the few labels seen many times? From P, I2V --no-video, lr 2e-4, on the
# embedded chain's data (16 target videos labelled on frame 0, seeds 100-115; 4 source videos,
# 500-503, labelled every 6th = "e6", or fully = "full"); then SCARED/cones/teddy/KITTI.
T=/work/exp/labels/tistsl; P=/work/main/data/weights/source_pretrained_int8.safetensors
here="$(cd "$(dirname "$0")" && pwd)"
for s in $(seq 100 115); do [ -d data/train/v$s ] || $T synth --domain target --out data/train/v$s --frames 24 --seed $s --label-first >/dev/null; done
for s in 500 501 502 503; do [ -d data/e6/s$s ] || $T synth --domain source --out data/e6/s$s --frames 24 --seed $s --label-every 6 >/dev/null
  [ -d data/full/s$s ] || $T synth --domain source --out data/full/s$s --frames 24 --seed $s >/dev/null; done
for job in "$@"; do   # NAME:SOURCE:STEPS:SEED
  IFS=: read n src steps seed <<< "$job"; r=runs/$n
  [ -f $r/weights.safetensors ] || $T train --stage i2v --no-video $EXTRA --init $P --data "$(ls -d data/train/v* data/$src/s* | paste -sd,)" --out $r \
     --crop 128x160 --iters 8 --clip 4 --batch 1 --steps $steps --threads 2 --seed $seed --checkpoint-every 1000 --log-every 50 > $r.log 2>&1
  T=$T "$here/real_epe.sh" "$n" $r/student.safetensors scared cones teddy kitti | tee -a results.txt
  (cd /work/exp/wise && bash "$here/target_eval.sh" labstu_$n /work/exp/labels/$r/student.safetensors "ip" "960 961 962 963")
done
