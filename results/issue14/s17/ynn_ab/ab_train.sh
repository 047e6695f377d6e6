#!/bin/bash
cd /work/main; . .venv/bin/activate
for v in default none individual_dot default none individual_dot; do
  case $v in default) fl="";; none) fl="--xla_cpu_experimental_ynn_fusion_type=";; *) fl="--xla_cpu_experimental_ynn_fusion_type=$v";; esac
  XLA_FLAGS="$fl" python -m quadjax.bench train --json --num-envs 64 > runs/ynn/train_$v.json 2>runs/ynn/train_$v.err
  echo "train $v $(python -c "import json;d=json.load(open('runs/ynn/train_$v.json'));print(int(d['agent_steps_per_s']), int(d.get('taught_agent_steps_per_s',0)), int(d.get('untaught_agent_steps_per_s',0)), round(d['compile_s'],1))")"
done
