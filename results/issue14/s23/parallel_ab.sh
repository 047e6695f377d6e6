#!/usr/bin/env bash
# Issue 14, session 23: two test files on empty compilation caches, one after the other and then as two pytest
# processes at once: does the 2-vCPU machine give a second process a second core's work?
#   bash results/issue14/s23/parallel_ab.sh OUTFILE FILE_A FILE_B
set -uo pipefail
out=$1 a=$2 b=$3
. "$(cd "$(dirname "$0")/../../.." && pwd)/.venv/bin/activate"
t0=$(date +%s)
QUADJAX_JAX_CACHE=$(mktemp -d) python -m pytest -p no:warnings "$a" 2>&1 | tail -1
QUADJAX_JAX_CACHE=$(mktemp -d) python -m pytest -p no:warnings "$b" 2>&1 | tail -1
t1=$(date +%s)
echo "sequential: $((t1 - t0)) s" | tee -a "$out"
QUADJAX_JAX_CACHE=$(mktemp -d) python -m pytest -p no:warnings "$a" > /tmp/par_a.txt 2>&1 &
QUADJAX_JAX_CACHE=$(mktemp -d) python -m pytest -p no:warnings "$b" > /tmp/par_b.txt 2>&1 &
wait
t2=$(date +%s)
tail -1 /tmp/par_a.txt; tail -1 /tmp/par_b.txt
echo "parallel: $((t2 - t1)) s" | tee -a "$out"
