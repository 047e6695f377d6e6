"""One configuration of results/issue14/s17/micro/flagsweep.sh: bench env (64 envs, training mixture) and bench
sim (512 envs) under this process's XLA_FLAGS; prints one JSON line."""

from __future__ import annotations

import json
import sys

from quadjax import benchmark
from quadjax.config import default_config_path, load_yaml

MIXTURE = dict(load_yaml(default_config_path()).scenario)  # the default config's training mixture
r64 = benchmark.bench_env(64, scenario=MIXTURE, agent_steps=256, repeats=3)
r512 = benchmark.bench_sim(512, repeats=3)
print(json.dumps({"flags": sys.argv[1], "env64": int(r64["agent_steps_per_s"]), "sim512": int(r512["sim_steps_per_s"]),
                  "compile": round(r64["compile_s"] + r512["compile_s"], 1)}), flush=True)
