#!/bin/bash
# usage: [OUT=DIR] results/issue13/s13/eval_lidar_rows.sh RUN_DIR NAME [SEED]: the robustness suite's LiDAR rows that separate
# policies (off, noise sigma 1 m, dropout 0.25 and 0.5, on the intermediate and expert worlds), 100 episodes each.
set -e
run=$1; name=$2; S=${3:-12345}; out=${OUT:-results/issue13/s13}
only=""
for w in intermediate expert; do
  for r in off lidar_noise=1 lidar_dropout=0.25 lidar_dropout=0.5; do only="$only --only $w/$r"; done
done
python evaluate.py --policy "$run" --suite robustness --episodes 100 --seed $S $only \
  --json $out/${name}_lidar_s$S.json > $out/${name}_lidar_s$S.txt 2>&1
