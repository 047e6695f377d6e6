#!/usr/bin/env bash
# Issue 11, session 5: evaluations of a run directory on the full suite (standard + unseen + novel), two seeds.
#   bash results/issue11/s5/run_evals.sh runs/deep deep
set -euo pipefail
run=$1; name=$2; out=results/issue11/s5
for s in 12345 31337; do
  python evaluate.py --policy "$run" --suite full --episodes 100 --seed $s --json $out/${name}_full_s$s.json \
    > $out/${name}_full_s$s.txt 2>&1
done
