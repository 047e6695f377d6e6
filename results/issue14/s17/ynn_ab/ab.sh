#!/bin/bash
# A/B of XLA:CPU's YNNPACK fusion types on the three benchmarks
cd /work/main; . .venv/bin/activate
for what in sim env; do
for v in default none individual_dot; do
  case $v in default) fl="";; none) fl="--xla_cpu_experimental_ynn_fusion_type=";; *) fl="--xla_cpu_experimental_ynn_fusion_type=$v";; esac
  XLA_FLAGS="$fl" python -m quadjax.bench $what --json --num-envs 512 > runs/ynn/${what}_$v.json 2>runs/ynn/${what}_$v.err
  echo "$what $v $(python -c "import json;d=json.load(open('runs/ynn/${what}_$v.json'));print(int(d.get('sim_steps_per_s',0)), int(d['agent_steps_per_s']))")"
done; done
