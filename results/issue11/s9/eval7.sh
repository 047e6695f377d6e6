#!/bin/bash
# usage: results/issue11/s9/eval7.sh RUN_DIR NAME  -- the seven rows that differ between students, two evaluation seeds
set -e
run=$1; name=$2; out=results/issue11/s9
for S in 12345 31337; do
  python evaluate.py --policy "$run" --suite full --episodes 100 --seed $S --only intermediate --only proficient \
    --only expert --only dead_end --only wall_gap --only forest --only slalom --json $out/${name}_sub_s$S.json \
    > $out/${name}_sub_s$S.txt 2>&1
done
