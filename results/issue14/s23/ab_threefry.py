"""Issue 14, session 23: the default config's training update with JAX's CPU lowering of the Threefry hash
(a rolled `fori_loop` of 5 x 4 rounds: a while loop of several thunks per random draw) against the unrolled
lowering JAX uses on every other platform (the same integer arithmetic: bitwise the same bits). Both programs
compiled in one process and called alternately, each on its own runner.

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s23/ab_threefry.py taught|untaught [CALLS]
"""
import statistics
import sys
import time

import jax
from jax._src.interpreters import mlir
from jax._src.random import threefry2x32 as tf

from quadjax import ppo, scaling
from quadjax.config import default_config_path, load_yaml

config = load_yaml(default_config_path())
teach = (sys.argv[1] if len(sys.argv) > 1 else "taught") == "taught"
calls = int(sys.argv[2]) if len(sys.argv) > 2 else 8
trainer = ppo.make_trainer(config)
scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
update = trainer.update if teach else trainer.update_untaught


def build():
    runner = jax.block_until_ready(scaled.init())
    t0 = time.perf_counter()
    f = jax.jit(lambda r, p: update(r, p)).lower(runner, scaled.env_params).compile()
    print("compile s", round(time.perf_counter() - t0, 1), "whiles", f.as_text().count(" while("))
    return f, runner


progs = {"rolled": build()}
mlir.register_lowering(tf.threefry2x32_p, tf._threefry2x32_lowering_rule, platform="cpu", inline=False)
progs["unrolled"] = build()
state = {}
for k, (f, r) in progs.items():
    state[k] = jax.block_until_ready(f(r, scaled.env_params)[0])
times = {k: [] for k in progs}
for _ in range(calls):
    for k, (f, _r) in progs.items():
        t0 = time.perf_counter()
        state[k] = jax.block_until_ready(f(state[k], scaled.env_params)[0])
        times[k].append(time.perf_counter() - t0)
a, b = (jax.tree.leaves(state[k]) for k in progs)
print("bitwise equal after", calls + 1, "updates:", all(bool((x == y).all()) for x, y in zip(a, b, strict=True)))
for k, v in times.items():
    med = statistics.median(v)
    print(k, "median s", round(med, 4), "min", round(min(v), 4), "agent steps/s", round(config.batch_size / med))
