"""Issue 14, session 24: compile one representative test program (the env's jitted step, default
training env, 8 envs) at the suite's -O0, without any cache, for a native profiler (perf) to sample.

    XLA_FLAGS=--xla_backend_optimization_level=0 QUADJAX_PROGRAM_CACHE=0 \
        python results/issue14/s24/compile_one.py
"""
import time

import jax

from quadjax import ppo
from quadjax.config import default_config_path, load_yaml

jax.config.update("jax_enable_compilation_cache", False)
config = load_yaml(default_config_path())
env = ppo.make_env(config)
env_params = env.default_params
key = jax.random.PRNGKey(0)
obs, state = jax.jit(jax.vmap(env.reset, in_axes=(0, None)))(jax.random.split(key, 8), env_params)
act = jax.numpy.zeros((8, env.action_size(env_params) if hasattr(env, "action_size") else 3))
f = jax.jit(jax.vmap(env.step, in_axes=(0, 0, 0, None)))
t0 = time.perf_counter()
low = f.lower(jax.random.split(key, 8), state, act, env_params)
t1 = time.perf_counter()
comp = low.compile()
t2 = time.perf_counter()
print(f"lower {t1 - t0:.2f} s  compile {t2 - t1:.2f} s")
txt = comp.as_text()
print("fusions", txt.count("fusion("), "whiles", txt.count(" while("), "hlo chars", len(txt))
