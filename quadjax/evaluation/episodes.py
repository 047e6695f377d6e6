"""Batched evaluation of a policy in a scenario (thesis 3.5: success, collision, progression, APE).

All episodes of a row run together: `vmap` over episodes, stepped in a compiled `lax.while_loop` until every
episode has ended (finished episodes are frozen by masking, no Python loop over steps). Given a device mesh
(`quadjax.runtime.devices.make_mesh`), the episodes are split over its devices -- and over the processes of a
``jax.distributed`` run -- exactly as training splits its environments; every episode's outcome is the same
as on one device.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh

from quadjax.agents.policy import Policy, PolicyFn, call_policy  # noqa: F401  (re-exported)
from quadjax.env.core import EnvParams, QuadEnv
from quadjax.env.spaces import ACTION_SPACE
from quadjax.runtime import devices as qdev

OUTCOME_KEYS = (
    "success",
    "collision",
    "diverged",
    "below_min_reward",
    "timeout",
    "progression",
    "ape_m",
    "episode_return",
    "episode_length",
    "sim_steps",
)


def zero_policy(obs: dict[str, jax.Array], key: jax.Array) -> jax.Array:
    """The controller alone: the waypoint stays on the original path (a = 0)."""
    del key
    return ACTION_SPACE.zeros(obs["nav"].shape[:-1])


def episode_step_limit(params: EnvParams) -> jax.Array:
    """Agent steps after which every episode of ``params``'s worlds has ended: the longest time limit (the
    env's max_sim_steps times the largest scenario time_limit_scale) in agent steps, plus one."""
    longest = jnp.ceil(params.max_sim_steps * jnp.max(params.scenarios.time_limit_scale)).astype(jnp.int32)
    return longest // params.sim_substeps + 1


def freeze_finished(done: jax.Array, old, new):
    """``new`` where an episode still runs, ``old`` where it has ended (``done`` over the leading axes)."""

    def sel(o, n):
        return jnp.where(done.reshape(done.shape + (1,) * (n.ndim - done.ndim)), o, n)

    return jax.tree.map(sel, old, new)


def make_episode_runner(
    env: QuadEnv, policy: PolicyFn, num_episodes: int, max_agent_steps: int | None = None, mesh: Mesh | None = None
):
    """Compiled ``run(key, params) -> outcomes`` for ``num_episodes`` batched episodes.

    ``outcomes`` maps each of `OUTCOME_KEYS` to an ``(num_episodes,)`` array taken on each episode's last step.
    With a ``mesh`` the episode axis is sharded over its devices; the batch is padded to a multiple of the
    device count with extra episodes that are dropped from ``outcomes``. Episode ``i`` draws the same keys for
    any batch size (``jax.random.split`` is prefix-stable with partitionable threefry), so the outcomes equal
    the unsharded run's for the same key.
    """
    num_devices = 1 if mesh is None else mesh.devices.size
    batch = -(-num_episodes // num_devices) * num_devices
    step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
    reset = jax.vmap(env.reset_env, in_axes=(0, None))

    def shard(tree):
        if mesh is None:
            return tree
        return jax.lax.with_sharding_constraint(tree, qdev.batch_sharded(mesh))

    def run(key: jax.Array, params: EnvParams) -> dict[str, jax.Array]:
        limit = max_agent_steps
        if limit is None:
            limit = episode_step_limit(params)
        k_reset, k_loop = jax.random.split(key)
        obs, state = shard(reset(jax.random.split(k_reset, batch), params))
        outcomes = shard({k: jnp.zeros((batch,), jnp.float32) for k in OUTCOME_KEYS})
        done = shard(jnp.zeros((batch,), bool))

        def cond(carry):
            _, _, done, _, i, _ = carry
            return (~jnp.all(done)) & (i < limit)

        def body(carry):
            obs, state, done, outcomes, i, key = carry
            key, k_pol, k_env = jax.random.split(key, 3)
            action = call_policy(policy, obs, k_pol, state, params)
            env_keys = jax.random.split(k_env, batch)
            obs_new, state_new, _, term, trunc, info = shard(step(env_keys, state, action, params))
            ended = (term | trunc) & ~done
            outcomes = {k: jnp.where(ended, info[k].astype(jnp.float32), v) for k, v in outcomes.items()}
            state = freeze_finished(done, state, state_new)
            obs = freeze_finished(done, obs, obs_new)
            return obs, state, done | term | trunc, outcomes, i + 1, key

        _, state, done, outcomes, _, _ = jax.lax.while_loop(cond, body, (obs, state, done, outcomes, 0, k_loop))
        # Episodes still running when the step limit hit count as timeouts.
        unfinished = ~done
        outcomes["timeout"] = jnp.where(unfinished, 1.0, outcomes["timeout"])
        prog = state.u_path / state.world.path.length
        ape = state.path_error_sum / jnp.maximum(state.sim_step, 1)
        outcomes["progression"] = jnp.where(unfinished, prog, outcomes["progression"])
        outcomes["ape_m"] = jnp.where(unfinished, ape, outcomes["ape_m"])
        return {k: v[:num_episodes] for k, v in outcomes.items()}

    if mesh is None:
        return jax.jit(run)
    # Outcomes come back replicated (a few numbers per episode), so every process of a multi-host run has all.
    rep = qdev.replicated(mesh)
    compiled = jax.jit(run, in_shardings=(rep, rep), out_shardings=rep)

    def run_sharded(key: jax.Array, params: EnvParams) -> dict[str, jax.Array]:
        return compiled(qdev.put_replicated(key, mesh), qdev.put_replicated(params, mesh))

    return run_sharded


def summarize(outcomes: dict[str, Any], scenario: str) -> dict[str, Any]:
    """Row of the thesis's tables from per-episode outcomes (rates as fractions, eq 3.37-3.40)."""
    o = {k: np.asarray(v, np.float64) for k, v in outcomes.items()}
    n = int(o["success"].shape[0])
    return {
        "scenario": scenario,
        "episodes": n,
        "success_rate": float(np.mean(o["success"] > 0.5)),
        "collision_rate": float(np.mean(o["collision"] > 0.5)),
        "timeout_rate": float(np.mean(o["timeout"] > 0.5)),
        "diverged_rate": float(np.mean(o.get("diverged", np.zeros(n)) > 0.5)),
        "progression": float(np.mean(np.clip(o["progression"], 0.0, 1.0))),
        "ape_m": float(np.mean(o["ape_m"])),
        "mean_return": float(np.mean(o["episode_return"])),
        "mean_sim_steps": float(np.mean(o["sim_steps"])),
    }
