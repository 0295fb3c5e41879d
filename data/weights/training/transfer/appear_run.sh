#!/bin/bash
# Chain stage B with the 16 target training videos (seeds 100-115, keyframe labels only) rendered
# with a per-video camera exposure and instrument reflectance, so that brightness no longer tells
# the instruments (near) from the tissue (far): exposure log-uniform in [1, 2.2] (tissue mean grey
# 77-150; SCARED's keyframe 101), reflectance log-uniform in [0.25, 1] (instruments from as dark
# as the tissue to the preset's). The same source videos, steps, seed and momentum as stage B.
# usage: appear_run.sh SEED  (run in /work/exp/appear)
T=/work/exp/appear/tistsl; P=/work/main/data/weights/source_pretrained_int8.safetensors
here="$(cd "$(dirname "$0")" && pwd)"; seed=${1:-1}
for s in $(seq 100 115); do
  [ -d train/v$s ] && continue
  read -r e r < <(/usr/bin/python3 -c "import random,math;g=random.Random($s);print('%.3f %.3f'%(math.exp(g.uniform(0,math.log(2.2))),math.exp(g.uniform(math.log(0.25),0))))")
  $T synth --domain target --exposure $e --instrument-reflectance $r --out train/v$s --frames 24 --seed $s --label-first >/dev/null
  echo "v$s exposure $e reflectance $r" >> draws.txt
done
data="$(ls -d train/v* /work/exp/chain/source/s* | paste -sd,)"
n=A$seed; mkdir -p runs pred
[ -f runs/$n/weights.safetensors ] || $T train --stage i2v --init $P --data $data --out runs/$n --crop 128x160 --iters 8 --clip 4 --batch 1 --steps 150 --threads 2 --seed $seed --momentum 0.9 --checkpoint-every 1000 --log-every 50 --no-video > runs/$n.log 2>&1
for f in weights student; do
  T=$T "$here/real_epe.sh" ${n}_$f runs/$n/$f.safetensors scared cones kitti | tee -a results.txt
done
cd /work/exp/wise
bash "$here/target_eval.sh" appear$n /work/exp/appear/runs/$n/weights.safetensors ip "960 961 962 963"
bash "$here/target_eval.sh" appear${n}s /work/exp/appear/runs/$n/student.safetensors ip "960 961 962 963"
