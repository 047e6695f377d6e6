"""Teacher labels alone (issue 14, session 21): `ppo.planner_teacher` of the default config on 2 states per call,
256 calls in one compiled scan (one update's labels), on states of 64 envs of the training mixture after 10-40
random steps. Imported by teacher_ab.py:

    PYTHONPATH=<checkout> python results/issue14/s21/teacher_ab.py TAG
"""

from __future__ import annotations

import statistics
import time

import jax
import jax.numpy as jnp

from quadjax import ppo
from quadjax.config import default_config_path, load_yaml

config = load_yaml(default_config_path())
env = ppo.make_env(config)
params = env.default_params
NUM_ENVS = 64
_, _state = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(0), NUM_ENVS), params)
_step = jax.jit(jax.vmap(env.step_env, in_axes=(0, 0, 0, None)))
_key = jax.random.PRNGKey(1)
_kept = []
for t in range(40):
    _key, k1, k2 = jax.random.split(_key, 3)
    a = jax.random.uniform(k1, (NUM_ENVS, env.action_space.shape[0]), minval=-0.3, maxval=0.3)
    _, _state, *_ = _step(jax.random.split(k2, NUM_ENVS), _state, a, params)
    if t % 10 == 9:
        _kept.append(_state)
STATES = jax.tree.map(lambda *x: jnp.concatenate(x), *_kept)  # 256 states
teacher = ppo.planner_teacher(config.bc_teacher)


def make_run():
    """A compiled scan of 256 teacher calls on 2 of `STATES` each: (sum of labels, labels (256, 2, 3))."""

    @jax.jit
    def run(st):
        def body(c, i):
            pick = jnp.stack([2 * i, 2 * i + 1]) % 256
            lab = teacher(jax.tree.map(lambda x: x[pick], st), params)
            return c + lab.sum(), lab

        return jax.lax.scan(body, 0.0, jnp.arange(256))

    return run


def timeit(run, reps: int = 5):
    """(median s, min s, output) of ``reps`` calls after a warm-up call."""
    out = jax.block_until_ready(run(STATES))
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        jax.block_until_ready(run(STATES))
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), out
