"""Swarm throughput behind ``python -m quadjax.bench swarm``: agent steps/s against the number of agents per world
at a fixed number of agents per batch, and the LiDAR's cost against the number of other vehicles it scans.

Agent steps: ``agents_per_batch`` agents in ``agents_per_batch / N`` worlds of ``swap`` with N agents (radius 20 m),
uniform random actions, `quadjax.swarm.core.SwarmEnv.step_env` vmapped over the worlds, ``agent_steps`` steps per
timed call (the agents that end stay in the batch, frozen: the step costs the same). Beside it, the single-agent
env (`quadjax.env.QuadEnv.step_env`, vmapped over ``agents_per_batch`` envs of the obstacle-free beginner world,
the same controller). LiDAR: one scan (eq 3.30) per agent of ``agents_per_batch`` agents, of one static slot and
M other vehicles (`quadjax.swarm.core.scan_with_agents`).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

import quadjax.env as qenv
import quadjax.swarm as qswarm
from quadjax.bench.measure import _device, _time_scan
from quadjax.swarm.core import scan_with_agents

AGENT_COUNTS = (1, 2, 4, 8, 16, 32)
OTHER_VEHICLES = (0, 1, 3, 7, 15, 31)


def _steps_per_s(step, state, params, worlds: int, shape: tuple[int, ...], agent_steps: int, repeats: int, seed: int):
    @jax.jit
    def run(carry):
        def body(c, _):
            s, key = c
            key, k_a, k_s = jax.random.split(key, 3)
            a = jax.random.uniform(k_a, (worlds, *shape), minval=-1.0, maxval=1.0)
            return (step(jax.random.split(k_s, worlds), s, a, params)[1], key), None

        return jax.lax.scan(body, carry, None, length=agent_steps)[0]

    return _time_scan(run, (state, jax.random.PRNGKey(seed)), repeats)[:2]


def bench_swarm(agents_per_batch: int = 256, agent_steps: int = 20, repeats: int = 3, seed: int = 0,
                controller: str = "dob", counts=AGENT_COUNTS, others=OTHER_VEHICLES) -> dict:
    """``{"agents": [...], "lidar": [...], "single_agent": {...}}``: per N the agent steps/s and compile seconds,
    per M the scans/s, and the single-agent env's agent steps/s at the same batch."""
    rows = []
    for n in counts:
        worlds = max(1, agents_per_batch // n)
        env = qswarm.make("swap", n, controller=controller)
        params = env.default_params
        _, state = jax.jit(jax.vmap(env.reset_env, in_axes=(0, None)))(
            jax.random.split(jax.random.PRNGKey(seed), worlds), params)
        step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
        compile_s, dt = _steps_per_s(step, state, params, worlds, (n, *env.action_space.shape), agent_steps,
                                     repeats, seed)
        rows.append({"num_agents": n, "worlds": worlds, "agents": worlds * n,
                     "agent_steps_per_s": worlds * n * agent_steps / dt, "compile_s": compile_s})
    single = qenv.make("beginner", controller=controller)
    sp = single.default_params
    _, s_state = jax.jit(single.batch_reset)(jax.random.split(jax.random.PRNGKey(seed), agents_per_batch), sp)
    compile_s, dt = _steps_per_s(jax.vmap(single.step_env, in_axes=(0, 0, 0, None)), s_state, sp, agents_per_batch,
                                 single.action_space.shape, agent_steps, repeats, seed)
    lidar = []
    for m in others:
        env = qswarm.make("swap", m + 1)
        params = env.default_params
        _, st = env.reset(jax.random.PRNGKey(seed), params)
        one = jax.tree.map(lambda x: x[0], st.agents)
        n = m + 1
        key = jax.random.PRNGKey(seed + 1)
        pos = jax.random.uniform(key, (agents_per_batch, n, 3), minval=-20.0, maxval=20.0)

        @jax.jit
        def scans(pos, one=one, params=params):
            def body(total, _):
                images = jax.vmap(lambda p: scan_with_agents(one.quad.at[0:3].set(p[0]), one.world, p,
                                                             jnp.ones((p.shape[0],), bool), 0, params))(pos + total)
                return total + 1e-3 * jnp.mean(images), None

            return jax.lax.scan(body, jnp.zeros(()), None, length=agent_steps)[0]

        compile_m, dt_m, _ = _time_scan(lambda _c, pos=pos, scans=scans: scans(pos), None, repeats)
        lidar.append({"other_vehicles": m, "sphere_slots": int(params.centers.shape[0]) + n,
                      "scans_per_s": agents_per_batch * agent_steps / dt_m, "compile_s": compile_m})
    return {
        "agents": rows,
        "single_agent": {"agent_steps_per_s": agents_per_batch * agent_steps / dt, "compile_s": compile_s,
                         "envs": agents_per_batch},
        "lidar": lidar,
        "agents_per_batch": agents_per_batch,
        "agent_steps": agent_steps,
        "controller": controller,
        "device": _device(),
    }
