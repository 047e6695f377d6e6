"""Record of a session-22 A/B (issue 14); it needs the temporary change it measured, not in the committed code:
quadjax.networks.single_channel_conv (a custom-VJP conv, docs/performance.md "Session 22"). Whole training updates
of the default config with and without it, compiled in one process and called alternately.

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s22/ab_update.py ...
"""
import statistics
import sys
import time

import jax

from quadjax import networks, ppo, scaling
from quadjax.config import default_config_path, load_yaml

config = load_yaml(default_config_path())
teach = (sys.argv[1] if len(sys.argv) > 1 else "taught") == "taught"
new_fn = networks.single_channel_conv
def build(use_new):
    networks.single_channel_conv = new_fn if use_new else networks._tap_sum
    trainer = ppo.make_trainer(config)
    scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
    runner = jax.block_until_ready(scaled.init())
    update = trainer.update if teach else trainer.update_untaught
    f = jax.jit(lambda r, p: update(r, p)).lower(runner, scaled.env_params).compile()
    networks.single_channel_conv = new_fn
    return f, runner, scaled.env_params
progs = {"old": build(False), "new": build(True)}
state = {k: v[1] for k, v in progs.items()}
for k, (f, r, p) in progs.items():
    state[k] = jax.block_until_ready(f(r, p)[0])
times = {k: [] for k in progs}
for _ in range(int(sys.argv[2]) if len(sys.argv) > 2 else 6):
    for k, (f, _r, p) in progs.items():
        t0 = time.perf_counter()
        state[k] = jax.block_until_ready(f(state[k], p)[0])
        times[k].append(time.perf_counter() - t0)
for k, v in times.items():
    med = statistics.median(v)
    print(k, "median s", round(med, 4), "min", round(min(v), 4), "agent steps/s", round(16384 / med))
