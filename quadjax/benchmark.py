"""Throughput measurements behind ``python -m quadjax.bench`` (simulator and environment).

Each measurement compiles once, warms up, then times a fixed number of compiled iterations; compilation
time is reported separately. Figures are steps per second of wall-clock time on the local device.
"""

from __future__ import annotations

import time
from typing import Any

import jax
import jax.numpy as jnp

import quadjax.env as qenv


def _device() -> str:
    d = jax.devices()[0]
    return f"{d.platform}:{getattr(d, 'device_kind', '')}".rstrip(":")


def _time_scan(fn, carry, repeats: int) -> tuple[float, float, Any]:
    t0 = time.perf_counter()
    carry = jax.block_until_ready(fn(carry))  # compile + first run
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(repeats):
        carry = jax.block_until_ready(fn(carry))
    return compile_s, (time.perf_counter() - t0) / repeats, carry


def bench_sim(num_envs: int, scenario: str = "expert", agent_steps: int = 100, repeats: int = 3, seed: int = 0):
    """Simulator alone: RK4 + controller + path projections + LiDAR at the agent rate, zero action, no reset."""
    env = qenv.make(scenario)
    params = env.default_params
    _, state = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(seed), num_envs), params)
    step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
    keys = jax.random.split(jax.random.PRNGKey(seed + 1), num_envs)
    actions = jnp.zeros((num_envs, 2), jnp.float32)

    @jax.jit
    def run(state):
        def body(s, _):
            return step(keys, s, actions, params)[1], None

        return jax.lax.scan(body, state, None, length=agent_steps)[0]

    compile_s, dt, _ = _time_scan(run, state, repeats)
    sim_steps = num_envs * agent_steps * env.num_sim_substeps
    return {
        "sim_steps_per_s": sim_steps / dt,
        "agent_steps_per_s": num_envs * agent_steps / dt,
        "num_envs": num_envs,
        "scenario": scenario,
        "compile_s": compile_s,
        "device": _device(),
    }


def bench_env(
    num_envs: int, scenario: str = "expert", agent_steps: int = 100, repeats: int = 3, seed: int = 0,
    batched_reset: bool = True,
):
    """Full environment: uniform random actions, auto-reset on (``batch_step``, or ``vmap(step)``)."""
    env = qenv.make(scenario)
    params = env.default_params
    _, state = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(seed), num_envs), params)
    step = env.batch_step if batched_reset else jax.vmap(env.step, in_axes=(0, 0, 0, None))

    @jax.jit
    def run(carry):
        def body(c, _):
            s, key = c
            key, k_a, k_s = jax.random.split(key, 3)
            a = jax.random.uniform(k_a, (num_envs, 2), minval=-1.0, maxval=1.0)
            return (step(jax.random.split(k_s, num_envs), s, a, params)[1], key), None

        return jax.lax.scan(body, carry, None, length=agent_steps)[0]

    compile_s, dt, _ = _time_scan(run, (state, jax.random.PRNGKey(seed + 1)), repeats)
    return {
        "sim_steps_per_s": num_envs * agent_steps * env.num_sim_substeps / dt,
        "agent_steps_per_s": num_envs * agent_steps / dt,
        "num_envs": num_envs,
        "scenario": scenario,
        "auto_reset": "batched" if batched_reset else "per-env",
        "compile_s": compile_s,
        "device": _device(),
    }
