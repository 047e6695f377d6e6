"""Full trajectories of any policy in any scenario, as arrays (for analysis and plotting).

    traj = quadjax.evaluation.rollout.rollout(env, policy, key, num_episodes=8, num_steps=3000)
    traj.quad.shape == (8, 3000, 12); traj.valid marks the steps before each episode ended.

One episode per row; an environment that finished is frozen (no auto-reset), so row i is exactly one
episode in world ``traj.world`` (leaves with leading axis ``num_episodes``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from quadjax.env.core import EnvParams, QuadEnv
from quadjax.evaluation.episodes import PolicyFn, call_policy, freeze_finished
from quadjax.worlds.scenarios import World


@struct.dataclass
class Trajectory:
    world: World  # leaves (N, ...)
    quad: jax.Array  # (N, T, 12) state after each agent step
    actions: jax.Array  # (N, T, ACTION_DIM)
    lidar: jax.Array  # (N, T, NUM_ELEVATION, NUM_AZIMUTH) scan the action was taken on
    rewards: jax.Array  # (N, T)
    path_error: jax.Array  # (N, T) distance to the original path after the step [m]
    valid: jax.Array  # (N, T) bool, True while the episode was running
    success: jax.Array  # (N,) bool outcome
    collision: jax.Array  # (N,)
    timeout: jax.Array  # (N,) cut off at t_max or still running at num_steps
    start: jax.Array  # (N, 12) initial state


def rollout(
    env: QuadEnv,
    policy: PolicyFn,
    key: jax.Array,
    num_episodes: int,
    num_steps: int,
    params: EnvParams | None = None,
) -> Trajectory:
    """Roll out ``num_episodes`` episodes for at most ``num_steps`` agent steps (compiled ``lax.while_loop``
    that stops as soon as every episode has ended)."""
    params = env.default_params if params is None else params
    return _rollout_fn(env, policy, num_episodes, num_steps)(key, params)


def _rollout_fn(env: QuadEnv, policy: PolicyFn, n: int, num_steps: int):
    step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
    reset = jax.vmap(env.reset_env, in_axes=(0, None))

    @jax.jit
    def run(key: jax.Array, params: EnvParams) -> Trajectory:
        k_reset, k_loop = jax.random.split(key)
        obs, state = reset(jax.random.split(k_reset, n), params)
        start = state.quad

        zeros = jnp.zeros((n,))
        example = (state.quad, env.action_space.zeros((n,)), obs["lidar"], zeros, zeros, jnp.zeros((n,), bool))
        buffers = jax.tree.map(lambda x: jnp.zeros((num_steps,) + x.shape, x.dtype), example)

        def cond(carry):
            _, _, done, _, _, i, _ = carry
            return (i < num_steps) & ~jnp.all(done)

        def body(carry):
            obs, state, done, outcome, key, i, buffers = carry
            key, k_pol, k_env = jax.random.split(key, 3)
            action = call_policy(policy, obs, k_pol, state, params)
            obs_new, state_new, reward, term, trunc, info = step(jax.random.split(k_env, n), state, action, params)
            valid = ~done
            ended = (term | trunc) & valid
            outcome = {k: jnp.where(ended, info[k], v) for k, v in outcome.items()}
            rec = (state_new.quad, action, obs["lidar"], reward, info["path_error"], valid)
            buffers = jax.tree.map(lambda b, r: b.at[i].set(r.astype(b.dtype)), buffers, rec)
            state = freeze_finished(done, state, state_new)
            obs = freeze_finished(done, obs, obs_new)
            return obs, state, done | term | trunc, outcome, key, i + 1, buffers

        outcome0 = {k: jnp.zeros((n,), bool) for k in ("success", "collision", "timeout")}
        carry = (obs, state, jnp.zeros((n,), bool), outcome0, k_loop, 0, buffers)
        _, state, done, outcome, _, _, rec = jax.lax.while_loop(cond, body, carry)
        # Steps after the loop stopped stay zero with valid = False.
        quad, actions, lidar, rewards, err, valid = (jnp.swapaxes(x, 0, 1) for x in rec)
        return Trajectory(
            world=state.world,
            quad=quad,
            actions=actions,
            lidar=lidar,
            rewards=rewards,
            path_error=err,
            valid=valid,
            success=outcome["success"],
            collision=outcome["collision"],
            timeout=outcome["timeout"] | ~done,
            start=start,
        )

    return run
