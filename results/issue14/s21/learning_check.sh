#!/bin/bash
# Issue 14, session 21: one training seed of the default config, trained on the quadjax code of a given checkout
# and evaluated like sessions 15, 19 and 20 (11 rows x 100 episodes x evaluation seeds 12345 and 31337).
#   bash results/issue14/s21/learning_check.sh TREE TAG SEED
# TREE: a checkout (e.g. `git worktree add /tmp/wt_cb cb66280`); TAG names the run (runs/s21_TAG_sSEED).
# Run from the repository root with the virtual environment active; the checkout's own quadjax is imported.
set -euo pipefail
tree=$1 tag=$2 s=$3
root=$(pwd)
out=$root/results/issue14/s21
run=$root/runs/s21_${tag}_s$s
mkdir -p "$out"
( cd "$tree" && PYTHONPATH="$tree" python train.py --seed "$s" --out "$run" ) > "$out/train_${tag}_s$s.log" 2>&1
mkdir -p "$out/${tag}_s${s}_run"
cp "$run/metrics.jsonl" "$run/config.yaml" "$out/${tag}_s${s}_run/"
rows="--only beginner --only intermediate --only proficient --only expert --only helix --only dead_end"
rows="$rows --only vertical --only horizontal --only wall_gap --only forest --only slalom"
for e in 12345 31337; do
  # shellcheck disable=SC2086
  ( cd "$tree" && PYTHONPATH="$tree" python evaluate.py --policy "$run" --suite full --episodes 100 --seed "$e" \
    $rows --json "$out/${tag}_s${s}_all_s$e.json" ) > "$out/${tag}_s${s}_all_s$e.txt" 2>&1
done
echo "$tag seed $s done"
