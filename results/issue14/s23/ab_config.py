"""Issue 14, session 23: the default config's training update against the same config with some fields
changed (a speed probe for changes of numerics that would need a learning check), compiled in one process and
called alternately, each on its own runner.

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s23/ab_config.py taught|untaught CALLS FIELD=VALUE ...

e.g. ``num_minibatches=4`` (minibatches of 4,096 instead of 2,048). VALUE is read as YAML.
"""
import statistics
import sys
import time

import jax
import yaml

from quadjax import ppo, scaling
from quadjax.config import default_config_path, load_yaml

teach = sys.argv[1] == "taught"
calls = int(sys.argv[2])
changes = {k: yaml.safe_load(v) for k, v in (a.split("=", 1) for a in sys.argv[3:])}
base = load_yaml(default_config_path())


def build(config):
    trainer = ppo.make_trainer(config)
    scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
    runner = jax.block_until_ready(scaled.init())
    update = trainer.update if teach else trainer.update_untaught
    f = jax.jit(lambda r, p: update(r, p)).lower(runner, scaled.env_params).compile()
    return f, jax.block_until_ready(f(runner, scaled.env_params)[0]), scaled.env_params


progs = {"default": build(base), str(changes): build(base.replace(**changes))}
state = {k: v[1] for k, v in progs.items()}
times = {k: [] for k in progs}
for _ in range(calls):
    for k, (f, _r, p) in progs.items():
        t0 = time.perf_counter()
        state[k] = jax.block_until_ready(f(state[k], p)[0])
        times[k].append(time.perf_counter() - t0)
for k, v in times.items():
    med = statistics.median(v)
    print(k, "median s", round(med, 4), "min", round(min(v), 4), "agent steps/s", round(base.batch_size / med))
