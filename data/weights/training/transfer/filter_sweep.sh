#!/bin/bash
# The embedded checkpoint's FVP (and bidirectional) with its temporal filter's weight overridden
# at inference (`tistsl infer --temporal-filter F`; its own is 0.6): the sample, held-out 960-963
# and fresh 1357, 2468, 3690. One JSON line per run in /work/exp/wise/results.jsonl (model embF).
# usage: filter_sweep.sh "WEIGHTS..." "MODES" "SEEDS"
T=/work/main/build/tistsl; E=/work/main/data/weights/tistsl_small_synthetic_int8.safetensors
SV=/work/main/data/sample_video
cd /work/exp/wise; mkdir -p out
for f in $1; do
  o=out/sample_embF${f}; [ -f $o.json ] || { $T infer $SV --out $o --weights $E --temporal-filter $f --threads 2 --no-vis --no-video >/dev/null 2>&1; $T eval --pred $o/disparity --gt $SV/disparity --json $o.json >/dev/null 2>&1; }
  echo "sample filter $f EPE $(/usr/bin/python3 -c "import json;print('%.4f'%json.load(open('$o.json'))['summary']['EPE_px'])")"
  for s in $3; do for m in $2; do
    o=out/embF${f}_${s}_$m; [ -f $o.json ] && continue
    $T infer t$s --out $o --mode $m --weights $E --temporal-filter $f --threads 2 --no-vis --no-video >/dev/null 2>$o.err || { echo "fail $o"; continue; }
    c=""; [ $m = bidirectional ] && c="--confidence $o/confidence"
    $T eval --pred $o/disparity --gt t$s/disparity --flow t$s/flow $c --json $o.json >/dev/null 2>>$o.err
    python3 -c "import json;d=json.load(open('$o.json'))['summary'];print(json.dumps({'model':'embF$f','seed':$s,'mode':'$m',**{k:v for k,v in d.items() if v is not None}}))" >> results.jsonl
  done; done
done
