#!/bin/bash
# Which target-domain factor costs real-image accuracy? From P, I2V --no-video, 100 steps, on 8
# videos (seeds 700-707, labelled every 6th frame) of each variant; then SCARED/cones/teddy/KITTI.
T=/work/exp/factor/tistsl; P=/work/main/data/weights/source_pretrained_int8.safetensors
M=/work/shared/data/middlebury_2003; K=/work/shared/data/kitti2015_000046; S=/work/shared/data/scared_d1_k2_590x512
RV=/work/exp/realval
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
  line="$job"
  for sc in scared cones teddy kitti; do
    case $sc in kitti) L=$K/image_2/000046_10.png; R=$K/image_3/000046_10.png; G=$RV/gt_kitti;;
      scared) L=$S/left.png; R=$S/right.png; G=/work/exp/scared/gt;;
      *) L=$M/$sc/im2.png; R=$M/$sc/im6.png; G=$RV/gt_$sc;; esac
    o=pred/${job}_$sc; mkdir -p $o
    [ -f $o.json ] || { $T predict --weights $r/student.safetensors --left $L --right $R --out $o/000000.pfm --threads 2 >/dev/null 2>&1 && $T eval --pred $o --gt $G --json $o.json >/dev/null 2>&1; }
    line="$line $sc $(/usr/bin/python3 -c "import json;print('%.3f'%json.load(open('$o.json'))['summary']['EPE_px'])")"
  done; echo $line | tee -a results.txt
done
