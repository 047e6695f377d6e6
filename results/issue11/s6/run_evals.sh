#!/usr/bin/env bash
# Issue 11, session 6: evaluations of a run directory on the full suite (standard + unseen + novel), two seeds
# in parallel (about 12 minutes on the 2-core development machine).
#   bash results/issue11/s6/run_evals.sh runs/dagger dagger
set -euo pipefail
run=$1; name=$2; out=results/issue11/s6
for s in 12345 31337; do
  nice python evaluate.py --policy "$run" --suite full --episodes 100 --seed $s --json $out/${name}_full_s$s.json \
    > $out/${name}_full_s$s.txt 2>&1 &
done
wait
