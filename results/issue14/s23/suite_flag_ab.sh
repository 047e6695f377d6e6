#!/usr/bin/env bash
# Issue 14, session 23: test files on an empty compilation cache with the suite's compiler flags and with one
# more XLA flag, alternately; the wall time pytest reports.
#   bash results/issue14/s23/suite_flag_ab.sh "EXTRA_XLA_FLAG" OUTFILE test_file ...
set -uo pipefail
extra=$1; out=$2; shift 2
. "$(cd "$(dirname "$0")/../../.." && pwd)/.venv/bin/activate"
for side in plain flag; do
  cache=$(mktemp -d)
  flags="--xla_backend_optimization_level=0"; [ $side = flag ] && flags="$flags $extra"
  start=$(date +%s)
  line=$(XLA_FLAGS="$flags" QUADJAX_JAX_CACHE=$cache python -m pytest -p no:warnings "$@" 2>&1 | tail -1)
  echo "$side ($flags): $(( $(date +%s) - start )) s wall; $line" | tee -a "$out"
  rm -rf "$cache"
done
