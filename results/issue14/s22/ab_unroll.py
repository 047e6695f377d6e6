"""Record of a session-22 A/B (issue 14); it needs the temporary change it measured, not in the committed code:
an env.py module constant SUBSTEP_UNROLL passed as the sub-step scan's unroll=. 64 envs x 64 batch_steps per
unroll value, compiled in one process and called alternately.

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s22/ab_unroll.py ...
"""
import statistics
import sys
import time

import jax
import jax.numpy as jnp

import quadjax.env as qenv
from quadjax import ppo
from quadjax.config import default_config_path, load_yaml

config = load_yaml(default_config_path())
env = ppo.make_env(config)
params = env.default_params
N, T = 64, 64
obs, state0 = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(0), N), params)
def build(u):
    qenv.SUBSTEP_UNROLL = u
    def run(state, key):
        def body(st, k):
            k1, k2 = jax.random.split(k)
            a = jax.random.uniform(k1, (N, env.action_space.shape[0]), minval=-1, maxval=1)
            o, st, r, te, tr, info = env.batch_step(jax.random.split(k2, N), st, a, params)
            return st, r
        return jax.lax.scan(body, state, jax.random.split(key, T))
    t0 = time.perf_counter()
    f = jax.jit(run).lower(state0, jax.random.PRNGKey(1)).compile()
    print("unroll", u, "compile s", round(time.perf_counter() - t0, 1), flush=True)
    return f
us = [int(a) for a in sys.argv[1:]] or [1, 2]
progs = {u: build(u) for u in us}
st = {u: jax.block_until_ready(progs[u](state0, jax.random.PRNGKey(1))[0]) for u in us}
ref = {u: progs[u](state0, jax.random.PRNGKey(1))[1] for u in us}
print("rewards equal", {u: bool(jnp.array_equal(ref[us[0]], ref[u])) for u in us})
times = {u: [] for u in us}
for rep in range(10):
    for u in us:
        t0 = time.perf_counter()
        st[u] = jax.block_until_ready(progs[u](st[u], jax.random.PRNGKey(rep))[0])
        times[u].append(time.perf_counter() - t0)
for u, v in times.items():
    print(u, "median", round(N * T / statistics.median(v)), "best", round(N * T / min(v)), "agent steps/s")
