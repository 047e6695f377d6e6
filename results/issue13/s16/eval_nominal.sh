#!/bin/bash
# usage: results/issue13/s16/eval_nominal.sh RUN_DIR NAME SEED [SEED ...]: the nominal rows that show what a
# randomised training costs beyond the robustness suite's own intermediate/off and expert/off (beginner,
# proficient, dead-end, wall with one opening, forest; the rows where the nominal students differ), 100 episodes
# each, one evaluation seed per argument; writes results/issue13/s16/NAME_nominal_sSEED.{json,txt}.
set -e
run=$1; name=$2; shift 2; out=results/issue13/s16
for S in "$@"; do
  python evaluate.py --policy "$run" --suite full --episodes 100 --seed $S --only beginner --only proficient \
    --only dead_end --only wall_gap --only forest \
    --json $out/${name}_nominal_s$S.json > $out/${name}_nominal_s$S.txt 2>&1
done
