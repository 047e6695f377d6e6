#!/bin/bash
# usage: results/issue13/s16/eval_robust.sh POLICY NAME SEED [ROWS...]: `evaluate.py --suite robustness` for a
# policy (a run directory, or a packaged name / baseline as evaluate.py's --policy takes), 100 episodes per row,
# one evaluation seed; ROWS (e.g. expert/wind=2) restrict the rows (default: all 38). Writes
# results/issue13/s16/NAME_robust_sSEED.{json,txt}.
set -e
policy=$1; name=$2; seed=$3; shift 3; out=results/issue13/s16
only=(); for r in "$@"; do only+=(--only "$r"); done
python evaluate.py --policy "$policy" --suite robustness --episodes 100 --seed $seed "${only[@]}" \
  --json $out/${name}_robust_s$seed.json > $out/${name}_robust_s$seed.txt 2>&1
