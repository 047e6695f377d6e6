"""Shared, compiled-once environment functions for the environment tests (test_env, test_reward, ...).

Every scenario is built with the same obstacle capacity (128, what dead_end needs), so all of them have the
same array shapes and one compiled `step` / `rollout` serves every scenario: scenarios are data, passed as the
``params`` argument. Keeping these jitted functions at module scope (imported by several test modules) means
each is traced and compiled once per test session.
"""

from __future__ import annotations

import chex
import jax
import jax.numpy as jnp

from quadjax import env as qenv
from quadjax.worlds import scenarios as qscen

CAPACITY = qscen.LARGE_OBSTACLE_CAPACITY
NUM_ENVS = 8
ROLLOUT_STEPS = 120

ENV = qenv.make("train", max_obstacles=CAPACITY)
PARAMS = {name: qenv.make_params(name, max_obstacles=CAPACITY) for name in qscen.SCENARIOS}


def params_for(scenario, **overrides) -> qenv.EnvParams:
    """Params at the shared capacity; ``scenario`` is a name or a `ScenarioSpec` of capacity 128."""
    return qenv.make_params(scenario, max_obstacles=CAPACITY, **overrides)


def custom_params(waypoints, centers=(), radii=(), start_noise_m: float = 0.0, **overrides) -> qenv.EnvParams:
    """Params of a custom fixed world at the shared capacity."""
    spec = qscen.fixed_spec(waypoints, centers, radii, start_noise_m, obstacle_capacity=CAPACITY)
    return params_for(spec, **overrides)


# Single environment. `step` must be traced exactly once for every scenario and custom world in the session.
reset = jax.jit(ENV.reset)
step = jax.jit(chex.assert_max_traces(ENV.step, n=1))


def rollout_keys(key: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(reset keys (NUM_ENVS,), per-step keys (ROLLOUT_STEPS,)) that `rollout` uses."""
    k_reset, k_loop = jax.random.split(key)
    return jax.random.split(k_reset, NUM_ENVS), jax.random.split(k_loop, ROLLOUT_STEPS)


UNIFORM, BANG_BANG, ZERO_ACTION = 0, 1, 2  # action modes of `rollout`


def rollout_actions(step_key: jax.Array, mode) -> tuple[jax.Array, jax.Array]:
    """(actions (NUM_ENVS, 2), env keys (NUM_ENVS,)) of one rollout step."""
    k_act, k_step = jax.random.split(step_key)
    u = jax.random.uniform(k_act, (NUM_ENVS, 2), minval=-1.0, maxval=1.0)
    action = jnp.where(mode == BANG_BANG, jnp.where(u >= 0.0, 1.0, -1.0), u)
    action = jnp.where(mode == ZERO_ACTION, 0.0, action)
    return action, jax.random.split(k_step, NUM_ENVS)


def _rollout(key: jax.Array, params: qenv.EnvParams, mode: jax.Array, start_sim_step: jax.Array):
    """NUM_ENVS envs x ROLLOUT_STEPS agent steps of `batch_step` (auto-reset) with uniform random, +-1
    bang-bang or zero actions (``mode``). ``start_sim_step`` (NUM_ENVS,) sets the first episodes' elapsed
    simulation steps."""
    reset_keys, step_keys = rollout_keys(key)
    obs0, states = ENV.batch_reset(reset_keys, params)
    states = states.replace(sim_step=start_sim_step.astype(jnp.int32))

    def body(carry, k):
        obs, states = carry
        action, env_keys = rollout_actions(k, mode)
        obs, states, reward, terminated, truncated, info = ENV.batch_step(env_keys, states, action, params)
        out = {
            "obs": obs,
            "final_obs": info["final_obs"],
            "reward": reward,
            "terminated": terminated,
            "truncated": truncated,
            "collision": info["collision"],
            "success": info["success"],
            "diverged": info["diverged"],
            "position": states.quad[:, 0:3],
            "waypoints": states.world.path.waypoints,
            "start_position": states.world.start_position,
            "sim_step": states.sim_step,
            "agent_step": states.agent_step,
            "episode_return": states.episode_return,
        }
        return (obs, states), out

    _, traj = jax.lax.scan(body, (obs0, states), step_keys)
    return obs0, traj


_rollout_jit = jax.jit(_rollout)


def rollout(key: jax.Array, params: qenv.EnvParams, mode: int = UNIFORM, start_sim_step=None):
    """Compiled once for every scenario (params, the mode and the start steps are traced arguments)."""
    if start_sim_step is None:
        start_sim_step = jnp.zeros(NUM_ENVS, jnp.int32)
    return _rollout_jit(key, params, jnp.asarray(mode, jnp.int32), jnp.asarray(start_sim_step, jnp.int32))


def key(seed: int) -> jax.Array:
    return jax.random.key(seed)
