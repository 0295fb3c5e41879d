#!/bin/bash
# real_epe.sh NAME WEIGHTS SCENE...: EPE px on real images with ground truth (scenes: scared,
# cones, teddy, kitti), `tistsl predict` (fp32, IP, 12 iterations) then `tistsl eval`; prints
# "NAME scene EPE ...". Predictions go to pred/NAME_scene/ and are reused when present.
# $T: the tistsl binary; $GT: folder of one-frame ground-truth folders gt_<scene> (disparity as
# `tistsl eval --gt` reads it, converted from ../shared/data).
T="${T:-/work/main/build/tistsl}"; GT="${GT:-/work/exp/realval}"; D=/work/shared/data
name=$1; weights=$2; shift 2
line="$name"
for scene in "$@"; do
  case $scene in
    scared) L=$D/scared_d1_k2_590x512/left.png; R=$D/scared_d1_k2_590x512/right.png ;;
    kitti) L=$D/kitti2015_000046/image_2/000046_10.png; R=$D/kitti2015_000046/image_3/000046_10.png ;;
    *) L=$D/middlebury_2003/$scene/im2.png; R=$D/middlebury_2003/$scene/im6.png ;;
  esac
  o=pred/${name}_$scene; mkdir -p "$o"
  [ -f "$o.json" ] || { "$T" predict --weights "$weights" --left "$L" --right "$R" \
      --out "$o/000000.pfm" --threads 2 >/dev/null 2>&1 &&
    "$T" eval --pred "$o" --gt "$GT/gt_$scene" --json "$o.json" >/dev/null 2>&1; }
  line="$line $scene $(/usr/bin/python3 -c \
    "import json;print('%.3f'%json.load(open('$o.json'))['summary']['EPE_px'])")"
done
echo "$line"
