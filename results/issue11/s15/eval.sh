#!/bin/bash
# usage: results/issue11/s15/eval.sh RUN_DIR NAME SEED [SEED ...]: the goal's rows (beginner, intermediate,
# proficient, expert, the unseen suite and the novel families), 100 episodes each, one evaluation seed per
# argument; writes results/issue11/s15/NAME_all_sSEED.{json,txt}.
set -e
run=$1; name=$2; shift 2; out=results/issue11/s15
for S in "$@"; do
  python evaluate.py --policy "$run" --suite full --episodes 100 --seed $S --only beginner --only intermediate \
    --only proficient --only expert --only dead_end --only wall_gap --only forest --only slalom --only helix \
    --only vertical --only horizontal --json $out/${name}_all_s$S.json > $out/${name}_all_s$S.txt 2>&1
done
