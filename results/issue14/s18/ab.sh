#!/bin/bash
# A/B of one benchmark between a base tree and this checkout, alternately, one process per run (issue 14, s18).
#   bash results/issue14/s18/ab.sh BASE_TREE ROUNDS quadjax.bench-args...   e.g. /tmp/base 3 sim --num-envs 512
# Prints each run's JSON line prefixed with base/head; both use this checkout's virtual environment.
base=$1; rounds=$2; shift 2
here=$(cd "$(dirname "$0")/../../.." && pwd)
py=$here/.venv/bin/python
for r in $(seq "$rounds"); do
  for side in base head; do
    tree=$here; [ $side = base ] && tree=$base
    echo "$side $(cd "$tree" && PYTHONPATH=$tree $py -m quadjax.bench "$@" --json 2>/dev/null | tail -1)"
  done
done
