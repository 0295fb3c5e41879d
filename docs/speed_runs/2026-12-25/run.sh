#!/usr/bin/env bash
# One run, after ratios.sh: 1024x1280 for both presets in fp32, IP and FVP (before: IP only),
# tistsl infer on the sample and
# the real video with the defaults, the SCARED keyframe through predict, one fresh video.
set -u
cd /work/main
A=/work/exp/bench/s9_final2; B=/work/exp/bench/r8_after
O=/work/exp/bench/round9; mkdir -p $O
lscpu | grep -E "Model name" > $O/cpu.txt
for pq in "official fp32" "small fp32"; do
  set -- $pq
  for m in ip fvp; do
    $A bench model --preset $1 --precision $2 --mode $m --height 1024 --width 1280 --reps 2 --json | sed "s/^{/{\"who\":\"after\",/"
  done
  $B bench model --preset $1 --precision $2 --mode ip --height 1024 --width 1280 --reps 2 --json | sed "s/^{/{\"who\":\"before\",/"
done > $O/model_1024x1280.jsonl
for who in after before; do
  BIN=$A; [ $who = before ] && BIN=$B
  rm -rf /tmp/inf_$who; $BIN infer --out /tmp/inf_$who/sample > $O/infer_sample_$who.log 2>&1
  $BIN infer /work/shared/data/real_video_1280x720 --out /tmp/inf_$who/real > $O/infer_real_$who.log 2>&1
done
S=/work/shared/data/scared_d1_k2_590x512
for who in after before; do
  BIN=$A; [ $who = before ] && BIN=$B
  rm -rf /tmp/sc_$who; mkdir -p /tmp/sc_$who/pred /tmp/sc_$who/gt; ln -sf $S/disparity.tiff /tmp/sc_$who/gt/000000.tiff
  $BIN predict --left $S/left.png --right $S/right.png --out /tmp/sc_$who/pred/000000.pfm > $O/scared_$who.log 2>&1
  $BIN eval --pred /tmp/sc_$who/pred --gt /tmp/sc_$who/gt --json $O/scared_$who.json >> $O/scared_$who.log 2>&1
done
for s in 7071; do
  V=/tmp/fresh_v$s; [ -d $V ] || $A synth --domain target --out $V --frames 24 --seed $s > /dev/null
  for who in after before; do
    BIN=$A; [ $who = before ] && BIN=$B
    for m in ip fvp bidirectional; do
      rm -rf /tmp/rc_$m; $BIN infer $V --out /tmp/rc_$m --mode $m > /dev/null 2>&1
      C=""; [ $m = bidirectional ] && C="--confidence /tmp/rc_$m/confidence"
      $BIN eval --pred /tmp/rc_$m/disparity --gt $V/disparity --flow $V/flow $C --json $O/fresh${s}_${m}_$who.json > /dev/null
    done
  done
done
echo finished
