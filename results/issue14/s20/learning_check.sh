#!/bin/bash
# Issue 14, session 20: the default config retrained with seeds 1-3 on this session's code (one vmapped program)
# and evaluated like sessions 15 and 19 (11 rows x 100 episodes x evaluation seeds 12345 and 31337).
#   bash results/issue14/s20/learning_check.sh   (from the repository root, virtual environment active)
set -euo pipefail
out=results/issue14/s20
python train.py --seed 1 --num-seeds 3 --out runs/s20_s123 > $out/train_s123.log 2>&1
for s in 1 2 3; do
  mkdir -p $out/s20_s${s}_run
  cp runs/s20_s123/seed_$s/metrics.jsonl runs/s20_s123/config.yaml $out/s20_s${s}_run/ 2>/dev/null \
    || cp runs/s20_s123/seed_$s/metrics.jsonl $out/s20_s${s}_run/
done
rows="--only beginner --only intermediate --only proficient --only expert --only helix --only dead_end"
rows="$rows --only vertical --only horizontal --only wall_gap --only forest --only slalom"
for s in 1 2 3; do
  for e in 12345 31337; do
    python evaluate.py --policy runs/s20_s123/seed_$s --suite full --episodes 100 --seed $e $rows \
      --json $out/s20_s${s}_all_s$e.json > $out/s20_s${s}_all_s$e.txt 2>&1
  done
done
echo done
