#!/usr/bin/env bash
# Issue 14, session 24: the tests whose time is mostly running (not compiling) programs, at the suite's LLVM -O0
# backend and at the production default, each on an empty compilation cache, alternately.
#   bash results/issue14/s24/opt_ab.sh OUT
set -uo pipefail
cd "$(dirname "$0")/../../.."
. .venv/bin/activate
out=$1
tests="tests/test_train.py::test_ppo_learns_to_avoid_an_obstacle_on_the_path
tests/test_train.py::test_sigterm_saves_every_seeds_checkpoint_and_the_run_resumes
tests/test_train.py::test_train_py_writes_a_run_and_resumes_bit_identically
tests/test_regression.py
tests/test_evaluation.py::test_zero_action_beginner_episodes
tests/test_perturb.py::test_example_sweep_vmaps_over_levels"
for t in $tests; do
  for opt in O0 default; do
    cache=$(mktemp -d)
    start=$(date +%s.%N)
    if [ $opt = default ]; then
      QUADJAX_TEST_BACKEND_OPT=default QUADJAX_JAX_CACHE=$cache python -m pytest -q -p no:cacheprovider "$t" > /tmp/opt_ab_last.txt 2>&1
    else
      QUADJAX_JAX_CACHE=$cache python -m pytest -q -p no:cacheprovider "$t" > /tmp/opt_ab_last.txt 2>&1
    fi
    rc=$?
    end=$(date +%s.%N)
    printf "%-8s %7.1f s rc %d  %s\n" $opt "$(echo "$end - $start" | bc)" $rc "$t" | tee -a "$out"
    rm -rf "$cache"
  done
done
