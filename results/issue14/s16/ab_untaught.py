"""Issue 14, session 16: the default config's taught and untaught update programs timed alternately in one process
(4 updates each after a warm-up): python results/issue14/s16/ab_untaught.py"""

import time
from pathlib import Path

import jax
import numpy as np

from quadjax import devices as qdev
from quadjax import ppo, scaling
from quadjax.config import load_yaml

qdev.enable_compilation_cache(Path(__file__).resolve().parents[3] / ".jax_cache")
config = load_yaml("configs/default.yaml")
trainer = ppo.make_trainer(config)
scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
runner = scaled.init()
fa, fb = scaled.compile_updates(runner, 1, True), scaled.compile_updates(runner, 1, False)
runner, _ = jax.block_until_ready(fa(runner))
runner, _ = jax.block_until_ready(fb(runner))
ta, tb = [], []
for _ in range(4):
    for f, t in ((fa, ta), (fb, tb)):
        t0 = time.perf_counter()
        runner, m = f(runner)
        jax.block_until_ready(m)
        t.append(time.perf_counter() - t0)
print("taught", np.round(ta, 2), "untaught", np.round(tb, 2), "ratio of medians", np.median(ta) / np.median(tb))
