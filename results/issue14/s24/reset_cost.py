"""Issue 14, session 24: what the auto-reset costs in a rollout of the default config's env.

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s24/reset_cost.py [CALLS=30]

(1) `batch_reset` jitted for 64, 8, 2 and 1 keys (medians / minima of alternating calls); (2) over 256 steps of
64 envs with random actions and with zero actions, how many agent steps had some env finish (the steps at which
`batch_step` generates 64 new worlds).
"""
import statistics
import sys
import time

import jax
import jax.numpy as jnp

from quadjax import ppo
from quadjax.config import default_config_path, load_yaml

calls = int(sys.argv[1]) if len(sys.argv) > 1 else 30
config = load_yaml(default_config_path())
env = ppo.make_env(config)
params = env.default_params
key = jax.random.PRNGKey(0)
fns = {n: jax.jit(env.batch_reset) for n in (64, 8, 2, 1)}
keys = {n: jax.random.split(key, n) for n in fns}
for n, f in fns.items():
    jax.block_until_ready(f(keys[n], params))
times = {n: [] for n in fns}
for _ in range(calls):
    for n, f in fns.items():
        t0 = time.perf_counter()
        jax.block_until_ready(f(keys[n], params))
        times[n].append(time.perf_counter() - t0)
for n, v in times.items():
    print(f"batch_reset {n:3d} keys: median {1e3 * statistics.median(v):7.3f} ms  min {1e3 * min(v):7.3f} ms")

obs, state = fns[64](keys[64], params)
adim = env.action_space.shape[-1]


def rollout(state, key, zero):
    def body(carry, k):
        s = carry
        ka, ks = jax.random.split(k)
        a = jnp.zeros((64, adim)) if zero else jax.random.uniform(ka, (64, adim), minval=-1, maxval=1)
        _, s, _, term, trunc, _ = env.batch_step(jax.random.split(ks, 64), s, a, params)
        d = term | trunc
        return s, (jnp.any(d), jnp.sum(d), jnp.any(trunc))
    return jax.lax.scan(body, state, jax.random.split(key, 256))


for zero in (False, True):
    _, (anyd, nd, anyt) = jax.jit(rollout, static_argnums=2)(state, jax.random.PRNGKey(1), zero)
    _, (anyd2, nd2, anyt2) = jax.jit(rollout, static_argnums=2)(_, jax.random.PRNGKey(2), zero)
    print(("zero" if zero else "random") + " actions, 2 x 256 steps of 64 envs: steps with a done",
          int(anyd.sum()), int(anyd2.sum()), " episodes ended", int(nd.sum()), int(nd2.sum()),
          " steps with a truncation", int(anyt.sum()), int(anyt2.sum()))
