#!/bin/bash
# usage: results/issue11/s10/eval.sh RUN_DIR NAME SEED [SEED ...]
# The seven rows that differ between students, 100 episodes each, one evaluation seed per argument
# (12345 and 31337 report; 27182 validation, session 10).
set -e
run=$1; name=$2; shift 2; out=results/issue11/s11
for S in "$@"; do
  python evaluate.py --policy "$run" --suite full --episodes 100 --seed $S --only intermediate --only proficient \
    --only expert --only dead_end --only wall_gap --only forest --only slalom --json $out/${name}_sub_s$S.json \
    > $out/${name}_sub_s$S.txt 2>&1
done
