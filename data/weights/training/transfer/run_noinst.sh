#!/bin/bash
# Chain stage B with the 16 target training videos rendered without instruments (seeds 100-115,
# --instruments 0, keyframe labels only), the same source videos, steps, seed and momentum.
T=/work/exp/chain/tistsl; P=/work/main/data/weights/source_pretrained_int8.safetensors; S=/work/shared/data/scared_d1_k2_590x512
for s in $(seq 100 115); do [ -d train_noinst/v$s ] || $T synth --domain target --instruments 0 --out train_noinst/v$s --frames 24 --seed $s --label-first >/dev/null; done
data="$(ls -d train_noinst/v* source/s* | paste -sd,)"
n=Bnoinst
[ -f runs/$n/weights.safetensors ] || $T train --stage i2v --init $P --data $data --out runs/$n --crop 128x160 --iters 8 --clip 4 --batch 1 --steps 150 --threads 2 --seed 1 --momentum 0.9 --checkpoint-every 1000 --log-every 50 --no-video > runs/$n.log 2>&1
for f in weights student; do o=pred/${n}_$f; mkdir -p $o
  [ -f $o.json ] || { $T predict --weights runs/$n/$f.safetensors --left $S/left.png --right $S/right.png --out $o/000000.pfm --threads 2 >/dev/null 2>&1 && $T eval --pred $o --gt /work/exp/scared/gt --json $o.json >/dev/null 2>&1; }
  echo "${n}_$f scared $(/usr/bin/python3 -c "import json;print('%.3f'%json.load(open('$o.json'))['summary']['EPE_px'])")" | tee -a results.txt; done
o=pred/B_student; mkdir -p $o; [ -f $o.json ] || { $T predict --weights runs/B/student.safetensors --left $S/left.png --right $S/right.png --out $o/000000.pfm --threads 2 >/dev/null 2>&1 && $T eval --pred $o --gt /work/exp/scared/gt --json $o.json >/dev/null 2>&1; }
echo "B_student scared $(/usr/bin/python3 -c "import json;print('%.3f'%json.load(open('$o.json'))['summary']['EPE_px'])")" | tee -a results.txt
cd /work/exp/wise && bash run_target.sh chainB /work/exp/chain/runs/B/weights.safetensors ip "960 961 962 963" && bash run_target.sh chainBnoinst /work/exp/chain/runs/Bnoinst/weights.safetensors ip "960 961 962 963"
