#!/usr/bin/env bash
# After ratios.sh: tistsl infer with the defaults (small preset, FVP, bf16 here) on the sample and
# the real video, and one fresh target video in IP, FVP and bidirectional mode, before and after.
# Writes into $O; outputs.jsonl is collected from there.
set -u
cd /work/main
A=/work/exp/bench/s10_final; B=/work/exp/bench/s9_final2
O=/work/exp/bench/round10; mkdir -p $O
for who in after before; do
  BIN=$A; [ $who = before ] && BIN=$B
  rm -rf /tmp/inf_$who; $BIN infer --out /tmp/inf_$who/sample > $O/infer_sample_$who.log 2>&1
  $BIN infer /work/shared/data/real_video_1280x720 --out /tmp/inf_$who/real > $O/infer_real_$who.log 2>&1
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
