"""Sub-step scan unrolling, tried in session 17 (issue 14). Needs a temporary ``unroll=SUBSTEP_UNROLL``
argument in `quadjax.env.QuadEnv.step_env`'s sub-step scan and ``SUBSTEP_UNROLL = 1`` in the module (not kept).

    python unroll.py N   # prints bench env (64 envs, training mixture) and bench sim (512 envs)
"""

from __future__ import annotations

import sys

import quadjax.env as qenv
from quadjax import benchmark
from quadjax.config import default_config_path, load_yaml

MIXTURE = dict(load_yaml(default_config_path()).scenario)  # the default config's training mixture
qenv.SUBSTEP_UNROLL = int(sys.argv[1])
r64 = benchmark.bench_env(64, scenario=MIXTURE, agent_steps=256, repeats=5)
r512 = benchmark.bench_sim(512, repeats=3)
print("unroll", sys.argv[1], "env64", int(r64["agent_steps_per_s"]), "compile", round(r64["compile_s"], 1),
      "sim512", int(r512["sim_steps_per_s"]), flush=True)
