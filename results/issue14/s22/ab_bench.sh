#!/usr/bin/env bash
# usage: ab_bench.sh BASE_TREE HEAD_TREE ROUNDS OUTFILE  -- python -m quadjax.bench train --json, alternately
. "$(cd "$(dirname "$0")/../../.." && pwd)/.venv/bin/activate"
for r in $(seq 1 $3); do
  for side in base head; do
    tree=$1; [ $side = head ] && tree=$2
    line=$(cd $tree && PYTHONPATH=$tree python -m quadjax.bench train --json 2>/dev/null | tail -1)
    echo "$side round $r $(echo "$line" | python -c 'import json,sys; d=json.loads(sys.stdin.read()); print(round(d["agent_steps_per_s"]), round(d.get("taught_agent_steps_per_s",0)), round(d.get("untaught_agent_steps_per_s",0)))')" | tee -a $4
  done
done
