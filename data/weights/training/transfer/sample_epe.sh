#!/bin/bash
# sample_epe.sh NAME WEIGHTS [INFER_FLAGS...]: EPE px of `tistsl infer` (defaults plus the flags)
# on the committed sample, then `tistsl eval`; prints "sample NAME EPE". The run goes to
# sample_NAME/ (and sample_NAME.json) in the current folder and is reused when present.
T="${T:-/work/main/build/tistsl}"; SV=/work/main/data/sample_video
name=$1; weights=$2; shift 2
o=sample_$name
[ -f $o.json ] || { "$T" infer $SV --out $o --weights "$weights" "$@" --threads 2 --no-vis --no-video >/dev/null 2>&1 &&
  "$T" eval --pred $o/disparity --gt $SV/disparity --json $o.json >/dev/null 2>&1; }
echo "sample $name $(/usr/bin/python3 -c "import json;print('%.4f'%json.load(open('$o.json'))['summary']['EPE_px'])")"
