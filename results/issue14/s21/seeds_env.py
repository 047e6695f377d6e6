"""The environment's step with auto-reset (`QuadEnv.batch_step`, default config's env, 64 envs, 64 random-action
steps) for one seed and for 3 seeds vmapped (as `train.py --num-seeds 3` runs it): agent steps/s, median of 5
(issue 14, session 21):

    PYTHONPATH=<checkout> python results/issue14/s21/seeds_env.py
"""

import statistics
import time

import jax

from quadjax import ppo
from quadjax.config import default_config_path, load_yaml

config = load_yaml(default_config_path())
env = ppo.make_env(config)
params = env.default_params
n, S, T = 64, 3, 64
keys = jax.random.split(jax.random.PRNGKey(0), S * n).reshape(S, n, 2)
_, st = jax.jit(jax.vmap(env.batch_reset, in_axes=(0, None)))(keys, params)


def rollout(st, key):
    def body(s, k):
        a = jax.random.uniform(k, (n, env.action_space.shape[0]), minval=-1, maxval=1)
        o, s, r, te, tr, info = env.batch_step(jax.random.split(k, n), s, a, params)
        return s, r.sum()

    return jax.lax.scan(body, st, jax.random.split(key, T))


def tm(f, *a):
    jax.block_until_ready(f(*a))
    ts = []
    for _ in range(5):
        t0 = time.perf_counter()
        jax.block_until_ready(f(*a))
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


one = jax.jit(rollout)
many = jax.jit(jax.vmap(rollout))
t1 = tm(one, jax.tree.map(lambda x: x[0], st), jax.random.split(jax.random.PRNGKey(5), S)[0])
t3 = tm(many, st, jax.random.split(jax.random.PRNGKey(5), S))
print(f"one seed {n * T / t1:,.0f} agent steps/s; {S} seeds vmapped {S * n * T / t3:,.0f} agent steps/s in all "
      f"({t3 / t1:.2f}x the time of one)")
