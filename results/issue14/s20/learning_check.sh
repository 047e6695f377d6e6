#!/bin/bash
# Issue 14, session 20: the default config retrained on this session's code, one training seed per call, and
# evaluated like sessions 15 and 19 (11 rows x 100 episodes x evaluation seeds 12345 and 31337).
#   bash results/issue14/s20/learning_check.sh SEED   (from the repository root, virtual environment active)
# (Seeds 1-3 vmapped in one program, `train.py --seed 1 --num-seeds 3`, read 6,600 agent steps/s in all on the
# loaded machine of session 20: ETA 1 h 37 min; stopped, one seed at a time instead.)
set -euo pipefail
s=$1
out=results/issue14/s20
python train.py --seed "$s" --out "runs/s20_s$s" > "$out/train_s$s.log" 2>&1
mkdir -p "$out/s20_s${s}_run"
cp "runs/s20_s$s/metrics.jsonl" "runs/s20_s$s/config.yaml" "$out/s20_s${s}_run/"
rows="--only beginner --only intermediate --only proficient --only expert --only helix --only dead_end"
rows="$rows --only vertical --only horizontal --only wall_gap --only forest --only slalom"
for e in 12345 31337; do
  # shellcheck disable=SC2086
  python evaluate.py --policy "runs/s20_s$s" --suite full --episodes 100 --seed "$e" $rows \
    --json "$out/s20_s${s}_all_s$e.json" > "$out/s20_s${s}_all_s$e.txt" 2>&1
done
echo "seed $s done"
