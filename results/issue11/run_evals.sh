#!/usr/bin/env bash
# Issue 11 evaluations (the commands behind RESULTS.md's distillation section), run after
# `python train.py --config configs/distill.yaml --out runs/distill`.
set -u
cd "$(dirname "$0")/../.."
. .venv/bin/activate
P=${1:-runs/distill}
while [ ! -f "$P/policy.msgpack" ]; do sleep 10; done
R=results/issue11
for S in 12345 31337; do
  python evaluate.py --policy "$P" --suite full --episodes 100 --seed $S --json $R/distill_full_s$S.json > $R/distill_full_s$S.txt 2>&1
done
python evaluate.py --policy reactive --suite full --episodes 100 --seed 12345 --json $R/reactive_full_s12345.json > $R/reactive_full_s12345.txt 2>&1
python evaluate.py --policy ${OLD:-/work/ppo_shipped_policy} --suite novel --episodes 100 --seed 12345 --json $R/ppo_shipped_novel_s12345.json > $R/ppo_shipped_novel_s12345.txt 2>&1
