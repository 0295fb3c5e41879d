#!/bin/bash
# target_eval.sh NAME WEIGHTS MODES SEEDS: `tistsl infer` (defaults) and `tistsl eval` of each target
# video tSEED (run in the folder that holds them); one JSON line per run appended to results.jsonl.
# $INFER_FLAGS: more `infer` flags for every run (e.g. --temporal-filter 0.4).
T=/work/main/build/tistsl
n=$1; w=$2
for s in $4; do for m in $3; do
  o=out/${n}_${s}_$m; [ -f $o.json ] && continue
  $T infer t$s --out $o --mode $m --weights $w $INFER_FLAGS --threads 2 --no-vis --no-video >/dev/null 2>$o.err || { echo "fail $o"; continue; }
  c=""; [ $m = bidirectional ] && c="--confidence $o/confidence"
  $T eval --pred $o/disparity --gt t$s/disparity --flow t$s/flow $c --json $o.json >/dev/null 2>>$o.err
  python3 -c "import json;d=json.load(open('$o.json'))['summary'];print(json.dumps({'model':'$n','seed':$s,'mode':'$m',**{k:v for k,v in d.items() if v is not None}}))" >> results.jsonl
done; done
