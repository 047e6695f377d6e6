"""The agents of many swarms as one batch of single-agent environments, for training one shared policy.

`BatchedSwarm` presents W worlds of N agents each as ``num_envs = W * N`` environments with the single-agent
contract that `quadjax.training.ppo.make_trainer` reads (``default_params``, ``reset``, ``step``, the spaces):
observations (W N, ...), actions (W N, A), rewards, ``terminated`` and ``truncated`` of each agent, agent
``w * N + i`` being agent i of world w. Every agent's experience goes into the same PPO batch and one network acts
for all of them (parameter sharing); each acts on its own observation only (decentralised).

A world runs until every one of its agents has ended, and only then resets (`quadjax.swarm.core.SwarmEnv.step`).
So an agent that ended while others still fly sits out the rest of its world's episode. Its flags are set once,
in the step it ended (``terminated`` or ``truncated`` of that step only, not the swarm's sticky flags), and its
further steps until the reset are not transitions at all: `sample_mask` marks the agents whose next step is one
(the agents still flying), and a trainer leaves the others out of its loss and its statistics. Because an
agent's episode ends with its flag, its advantage estimates never reach into those steps (GAE stops at the flag).

Worlds of several scenarios can train together: ``scenario = {"swap": 2, "crossing": 1}`` gives each scenario
whole worlds in proportion to its weight (at least one each), every world keeping its scenario; their static
sphere slots are padded to the same count, so all worlds run in one vmapped program.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from quadjax.env import spaces as qspaces
from quadjax.swarm.construct import make_params
from quadjax.swarm.core import AGENT_INFO_KEYS, SwarmEnv, SwarmParams, SwarmState

Obs = dict[str, jax.Array]


def world_counts(weights: Mapping[str, float], num_worlds: int) -> dict[str, int]:
    """Worlds per scenario: ``num_worlds`` split in proportion to ``weights``, at least one each (largest
    remainders); `ValueError` when there are fewer worlds than scenarios."""
    names = list(weights)
    if num_worlds < len(names):
        raise ValueError(f"num_worlds = {num_worlds}: allowed >= {len(names)} (one world per scenario of "
                         f"{', '.join(names)})")
    w = np.asarray([float(weights[n]) for n in names])
    share = 1.0 + (num_worlds - len(names)) * w / w.sum()  # one each, the rest by weight
    counts = np.floor(share).astype(int)
    for i in np.argsort(-(share - counts), kind="stable")[: num_worlds - counts.sum()]:
        counts[i] += 1
    return dict(zip(names, counts.tolist(), strict=True))


def _pad_spheres(params: SwarmParams, slots: int) -> SwarmParams:
    """``params`` with its static sphere slots padded (masked) to ``slots``."""
    extra = slots - params.centers.shape[0]
    if extra == 0:
        return params
    return params.replace(
        centers=jnp.concatenate([params.centers, jnp.zeros((extra, 3), params.centers.dtype)]),
        radii=jnp.concatenate([params.radii, jnp.ones((extra,), params.radii.dtype)]),
        mask=jnp.concatenate([params.mask, jnp.zeros((extra,), bool)]),
    )


class BatchedSwarm:
    """W worlds x N agents as W N single-agent environments (module docstring).

    ``scenario_params`` maps each scenario to its `SwarmParams` (all of the same shapes), ``counts`` to its number
    of worlds. `default_params` stacks one `SwarmParams` per world (leaves (W, ...)); the state is the worlds'
    `SwarmState` (leaves (W, ...)).
    """

    def __init__(self, scenario_params: Mapping[str, SwarmParams], counts: Mapping[str, int]):
        first = next(iter(scenario_params.values()))
        self.swarm = SwarmEnv(first, next(iter(scenario_params)))  # one world's env: its functions serve every world
        self.scenario_params = dict(scenario_params)
        self.counts = dict(counts)
        self.num_agents = first.num_agents
        self.num_worlds = sum(self.counts.values())
        self.num_envs = self.num_worlds * self.num_agents
        self.num_sim_substeps = first.env.sim_substeps
        per_world = [self.scenario_params[name] for name, c in self.counts.items() for _ in range(c)]
        self._default_params = jax.tree.map(lambda *xs: jnp.stack([jnp.asarray(x) for x in xs]), *per_world)
        self._step = jax.vmap(self.swarm.step, in_axes=(0, 0, 0, 0))
        self._reset = jax.vmap(self.swarm.reset_env, in_axes=(0, 0))

    @property
    def default_params(self) -> SwarmParams:
        return self._default_params

    @property
    def observation_space(self) -> dict[str, qspaces.Box]:
        """One agent's observation space (the single-agent env's)."""
        return self.swarm.observation_space

    @property
    def action_space(self) -> qspaces.Box:
        return self.swarm.action_space

    # ----------------------------------------------------------------------------------------------------
    def _flat(self, x: jax.Array) -> jax.Array:
        """(W, N, ...) -> (W N, ...)."""
        return x.reshape((self.num_envs, *x.shape[2:]))

    def _world_keys(self, keys: jax.Array) -> jax.Array:
        """One key per world from one per agent (the world's first agent's)."""
        return keys.reshape((self.num_worlds, self.num_agents, *keys.shape[1:]))[:, 0]

    def sample_mask(self, state: SwarmState) -> jax.Array:
        """(W N,) bool: the agents whose next step is a transition (still flying; after a reset, all)."""
        return self._flat(state.active)

    def batch_reset(self, keys: jax.Array, params: SwarmParams) -> tuple[Obs, SwarmState]:
        """New episodes in every world; ``keys`` (W N, 2), one per agent (a world uses its first agent's)."""
        obs, state = self._reset(self._world_keys(keys), params)
        return jax.tree.map(self._flat, obs), state

    def batch_step(self, keys: jax.Array, state: SwarmState, actions: jax.Array, params: SwarmParams
                   ) -> tuple[Obs, SwarmState, jax.Array, jax.Array, jax.Array, dict[str, jax.Array]]:
        """One agent step of every world (a world resets once all its agents have ended). ``actions`` (W N, A).

        ``terminated`` / ``truncated``: the agent ended in this step (set once, not sticky); ``info`` holds the
        swarm's per-agent info flattened to (W N,) (its outcomes as of this step: sticky), ``collision`` (an
        agent or a sphere), ``final_obs`` (before a reset) and the per-world values repeated for each agent."""
        n = self.num_agents
        acting = state.active
        obs, state, rewards, terminated, truncated, info = self._step(
            self._world_keys(keys), state, actions.reshape((self.num_worlds, n, *actions.shape[1:])), params)
        out = {k: self._flat(info[k]) for k in AGENT_INFO_KEYS}
        out["collision"] = out["sphere_collision"] | out["agent_collision"]
        for k in ("min_distance_m", "all_done"):
            out[k] = self._flat(jnp.broadcast_to(info[k][:, None], (self.num_worlds, n)))
        out["final_obs"] = jax.tree.map(self._flat, info["final_obs"])
        return (jax.tree.map(self._flat, obs), state, self._flat(rewards), self._flat(terminated & acting),
                self._flat(truncated & acting), out)

    def reset(self, key: jax.Array, params: SwarmParams | None = None) -> tuple[Obs, SwarmState]:
        """`batch_reset` of every agent from one key."""
        params = self._default_params if params is None else params
        return self.batch_reset(jax.random.split(key, self.num_envs), params)

    def step(self, key: jax.Array, state: SwarmState, actions: jax.Array, params: SwarmParams | None = None):
        """`batch_step` of every agent from one key."""
        params = self._default_params if params is None else params
        return self.batch_step(jax.random.split(key, self.num_envs), state, actions, params)


def make_batched(scenario: str | Mapping[str, float], num_agents: int, num_worlds: int,
                 **options: Any) -> BatchedSwarm:
    """`BatchedSwarm` of ``num_worlds`` worlds of ``num_agents`` agents: one swarm scenario, or a ``{name: weight}``
    mixture (`world_counts`); ``options`` are `quadjax.swarm.make`'s (the swarm's and each agent's env options)."""
    weights = {scenario: 1.0} if isinstance(scenario, str) else dict(scenario)
    counts = world_counts(weights, num_worlds)
    built = {name: make_params(name, num_agents, **options) for name in weights}
    slots = max(p.centers.shape[0] for p in built.values())
    return BatchedSwarm({name: _pad_spheres(p, slots) for name, p in built.items()}, counts)
