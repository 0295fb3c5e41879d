#!/bin/bash
# Chain stage B with the 16 target training videos rendered without instruments (seeds 100-115,
# --instruments 0, keyframe labels only), the same source videos, steps, seed and momentum.
T=/work/exp/chain/tistsl; P=/work/main/data/weights/source_pretrained_int8.safetensors
here="$(cd "$(dirname "$0")" && pwd)"
for s in $(seq 100 115); do [ -d train_noinst/v$s ] || $T synth --domain target --instruments 0 --out train_noinst/v$s --frames 24 --seed $s --label-first >/dev/null; done
data="$(ls -d train_noinst/v* source/s* | paste -sd,)"
n=Bnoinst
[ -f runs/$n/weights.safetensors ] || $T train --stage i2v --init $P --data $data --out runs/$n --crop 128x160 --iters 8 --clip 4 --batch 1 --steps 150 --threads 2 --seed 1 --momentum 0.9 --checkpoint-every 1000 --log-every 50 --no-video > runs/$n.log 2>&1
for f in weights student; do T=$T "$here/real_epe.sh" ${n}_$f runs/$n/$f.safetensors scared; done | tee -a results.txt
T=$T "$here/real_epe.sh" B_student runs/B/student.safetensors scared | tee -a results.txt
cd /work/exp/wise
for m in B Bnoinst; do
  bash "$here/target_eval.sh" chain$m /work/exp/chain/runs/$m/weights.safetensors ip "960 961 962 963"
done
