#!/bin/bash
# usage: results/issue13/s14/eval_lidar_rows.sh RUN_DIR NAME [SEED]: session 13's eight LiDAR rows, files here.
OUT=results/issue13/s14 exec "$(dirname "$0")/../s13/eval_lidar_rows.sh" "$@"
