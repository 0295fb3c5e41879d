#!/bin/bash
# Which target-domain factor costs real-image accuracy? From P, I2V --no-video, 100 steps, on 8
# videos (seeds 700-707, labelled every 6th frame) of each variant; then SCARED/cones/teddy/KITTI.
T=/work/exp/factor/tistsl; P=/work/main/data/weights/source_pretrained_int8.safetensors
here="$(cd "$(dirname "$0")" && pwd)"
variant() { case $1 in
  T) echo "--domain target";;  S) echo "--domain source";;
  Tnoise) echo "--domain target --noise 0 --shot-noise 0";;
  Tsmoke) echo "--domain target --smoke 0";;
  Tinstr) echo "--domain target --instruments 0";;
  Tcolour) echo "--domain target --palette pink --lighting white";;
  Tphoto) echo "--domain target --vignetting 0 --exposure-flicker 0 --white-balance-flicker 0";;
  Tlight) echo "--domain target --highlights 1 --light-motion 0";;
esac; }
for job in "$@"; do
  v=${job%_*}; seed=${job##*_}
  for s in $(seq 700 707); do [ -d data/$v/v$s ] || $T synth $(variant $v) --out data/$v/v$s --frames 24 --seed $s --label-every 6 >/dev/null; done
  r=runs/$job
  [ -f $r/weights.safetensors ] || $T train --stage i2v --no-video --init $P --data "$(ls -d data/$v/v* | paste -sd,)" --out $r \
     --crop 128x160 --iters 8 --clip 4 --batch 1 --steps 100 --threads 2 --seed $seed --checkpoint-every 1000 --log-every 50 > $r.log 2>&1
  T=$T "$here/real_epe.sh" "$job" $r/student.safetensors scared cones teddy kitti | tee -a results.txt
done
