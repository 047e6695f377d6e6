#!/bin/bash
# usage: [OUT=DIR] results/issue11/s10/eval.sh RUN_DIR NAME SEED [SEED ...]   (OUT: where the files go; default results/issue11/s10)
# The seven rows that differ between students, 100 episodes each, one evaluation seed per argument
# (session 10: 12345 and 31337 report; 27182 is the validation seed the shipped policy is chosen on).
set -e
run=$1; name=$2; shift 2; out=${OUT:-results/issue11/s10}
for S in "$@"; do
  python evaluate.py --policy "$run" --suite full --episodes 100 --seed $S --only intermediate --only proficient \
    --only expert --only dead_end --only wall_gap --only forest --only slalom --json $out/${name}_sub_s$S.json \
    > $out/${name}_sub_s$S.txt 2>&1
done
