"""Compile time of the smoke config's training update under the XLA_FLAGS of the environment (issue 14, session
22): trace + lower, XLA compile, and two runs.

    QUADJAX_PROGRAM_CACHE=0 XLA_FLAGS="--xla_backend_optimization_level=0" python results/issue14/s22/compile_probe.py
"""

import os
import pathlib
import time

import jax

from quadjax import ppo, scaling
from quadjax.config import load_yaml

config = load_yaml(pathlib.Path(__file__).resolve().parents[3] / "configs" / "smoke.yaml")
trainer = ppo.make_trainer(config)
scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
runner = scaled.init()


def run(r, p):
    return jax.lax.scan(lambda c, _: trainer.update(c, p), r, None, length=1)


t0 = time.perf_counter()
lowered = jax.jit(run).lower(runner, scaled.env_params)
t1 = time.perf_counter()
compiled = lowered.compile()
t2 = time.perf_counter()
out = jax.block_until_ready(compiled(runner, scaled.env_params))
t3 = time.perf_counter()
out = jax.block_until_ready(compiled(out[0], scaled.env_params))
t4 = time.perf_counter()
print(f"{os.environ.get('XLA_FLAGS', '')!r}: trace+lower {t1 - t0:.1f} s, compile {t2 - t1:.1f} s, "
      f"run {t3 - t2:.2f} s, again {t4 - t3:.2f} s", flush=True)
