#!/bin/bash
# Issue 14, session 21: the measurements run on the quiet machine after the learning check (from the repository
# root, virtual environment active). Base of the seed / teacher A/Bs: session 20's end (e2025c0, a worktree).
set -uo pipefail
out=results/issue14/s21
base=${BASE_TREE:-/tmp/wt_head}
python scripts/bench_compare.py --base 77eda32 --rounds 3 --startup-rounds 1 \
  --json $out/compare_77eda32_r3.json > $out/compare_77eda32_r3.txt 2>&1
for r in 1 2; do
  for t in "$base" "$PWD"; do
    (cd /tmp && PYTHONPATH=$t python "$OLDPWD/$out/seeds_env.py" 2>&1 | grep seed | sed "s#^#$t: #")
    (cd /tmp && PYTHONPATH=$t python "$OLDPWD/$out/teacher_ab.py" "r$r$(basename "$t")" 2>&1 | grep median)
  done
done > $out/ab_seeds_teacher.txt
for t in "$base" "$PWD"; do
  (cd /tmp && PYTHONPATH=$t python -m quadjax.bench train --num-seeds 3 --updates 1 --repeats 2 --json 2>/dev/null \
    | tail -1 | sed "s#^#$t: #")
done > $out/bench_train_3seeds.txt
echo done
