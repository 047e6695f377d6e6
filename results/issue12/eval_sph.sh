#!/bin/bash
# usage: results/issue12/eval_sph.sh RUN_DIR NAME SEED [SEED ...]: the eight rows of the spherical students plus
# the unseen suite (helix, vertical, horizontal), 100 episodes each, one evaluation seed per argument.
set -e
run=$1; name=$2; shift 2; out=results/issue12
for S in "$@"; do
  python evaluate.py --policy "$run" --suite full --episodes 100 --seed $S --only beginner --only intermediate \
    --only proficient --only expert --only dead_end --only wall_gap --only forest --only slalom --only helix \
    --only vertical --only horizontal --json $out/${name}_all_s$S.json > $out/${name}_all_s$S.txt 2>&1
done
