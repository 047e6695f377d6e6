"""Issue 14, session 23: can XLA:CPU run two halves of the environment batch at once? The default config's
training env, 64 envs, SCAN agent steps of `QuadEnv.batch_step` with random actions, as one batch of 64 against
G independent batches of 64 / G in the same program (the thunk executor may run independent thunks concurrently
on its thread pool). Compiled in one process, called alternately; prints medians, minima and whether the states
are bitwise equal.

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s23/split_env.py [G=2] [CALLS=10] [SCAN=64]
"""
import statistics
import sys
import time

import jax
import jax.numpy as jnp

from quadjax import ppo
from quadjax.config import default_config_path, load_yaml

groups = int(sys.argv[1]) if len(sys.argv) > 1 else 2
calls = int(sys.argv[2]) if len(sys.argv) > 2 else 10
scan = int(sys.argv[3]) if len(sys.argv) > 3 else 64
config = load_yaml(default_config_path())
env = ppo.make_env(config)
params = env.default_params
n = config.num_envs
_, state0 = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(0), n), params)
dim = env.action_space.shape[0]


def step_all(keys, state, actions):
    return env.batch_step(keys, state, actions, params)


def step_split(keys, state, actions):
    size = n // groups
    outs = []
    for g in range(groups):
        part = slice(g * size, (g + 1) * size)
        outs.append(env.batch_step(keys[part], jax.tree.map(lambda x, part=part: x[part], state), actions[part],
                                   params))
    return jax.tree.map(lambda *xs: jnp.concatenate(xs), *outs)


def rollout(step):
    def run(state, key):
        def body(s, k):
            k_a, k_e = jax.random.split(k)
            actions = jax.random.uniform(k_a, (n, dim), minval=-1.0, maxval=1.0)
            obs, s, reward, *_ = step(jax.random.split(k_e, n), s, actions)
            return s, (obs["lidar"].sum() + obs["nav"].sum(), reward)
        return jax.lax.scan(body, state, jax.random.split(key, scan))
    return jax.jit(run).lower(state0, jax.random.PRNGKey(1)).compile()


progs = {"one batch": rollout(step_all), f"{groups} groups": rollout(step_split)}
outs = {k: jax.block_until_ready(f(state0, jax.random.PRNGKey(1))) for k, f in progs.items()}
a, b = (jax.tree.leaves(o) for o in outs.values())
print("bitwise equal:", all(bool((x == y).all()) for x, y in zip(a, b, strict=True)))
times = {k: [] for k in progs}
for i in range(calls):
    for k, f in progs.items():
        t0 = time.perf_counter()
        jax.block_until_ready(f(state0, jax.random.PRNGKey(2 + i)))
        times[k].append(time.perf_counter() - t0)
for k, v in times.items():
    med = statistics.median(v)
    print(f"{k:10s} median {med:.4f} s  min {min(v):.4f} s  agent steps/s {n * scan / med:,.0f}")
