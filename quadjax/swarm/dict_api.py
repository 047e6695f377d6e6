"""The swarm as a JaxMARL-style ``MultiAgentEnv``: observations, actions, rewards and dones as dicts keyed by agent
name (``"agent_0"``, ...), ``dones["__all__"]`` ending the episode.

    env = quadjax.swarm.multi_agent_env("swap", num_agents=4)
    obs, state = env.reset(key)                                  # obs["agent_0"]["lidar"], obs["agent_0"]["nav"]
    obs, state, rewards, dones, infos = env.step(key, state, actions)   # auto-reset when dones["__all__"]

A thin layer over the array API (`quadjax.swarm.core.SwarmEnv`): the dicts are the arrays' rows, so everything
stays jittable and vmappable. ``dones[a]`` is agent a's terminated or truncated (sticky: it stays set once the
agent has ended); ``infos`` holds the array API's info, one row per agent.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from quadjax.env import spaces as qspaces
from quadjax.swarm.construct import make
from quadjax.swarm.core import SwarmEnv, SwarmParams, SwarmState


class SwarmMultiAgentEnv:
    """Dicts keyed by agent name over a `SwarmEnv` (module docstring)."""

    def __init__(self, env: SwarmEnv, params: SwarmParams | None = None):
        self.env = env
        self.params = env.default_params if params is None else params
        self.num_agents = env.num_agents
        self.agents = list(env.agent_names)

    def observation_space(self, agent: str) -> dict[str, qspaces.Box]:
        del agent
        return self.env.observation_space

    def action_space(self, agent: str) -> qspaces.Box:
        del agent
        return self.env.action_space

    def _split(self, tree: Any) -> dict[str, Any]:
        return {a: jax.tree.map(lambda x, i=i: x[i], tree) for i, a in enumerate(self.agents)}

    def stack_actions(self, actions: dict[str, jax.Array]) -> jax.Array:
        """(N, A) rows in agent order from a dict keyed by agent name."""
        return jnp.stack([jnp.asarray(actions[a], jnp.float32) for a in self.agents])

    def reset(self, key: jax.Array) -> tuple[dict[str, Any], SwarmState]:
        obs, state = self.env.reset_env(key, self.params)
        return self._split(obs), state

    def step(self, key: jax.Array, state: SwarmState, actions: dict[str, jax.Array]
             ) -> tuple[dict[str, Any], SwarmState, dict[str, jax.Array], dict[str, jax.Array], dict[str, Any]]:
        obs, state, rewards, terminated, truncated, info = self.env.step(key, state, self.stack_actions(actions),
                                                                         self.params)
        dones = self._split(terminated | truncated)
        dones["__all__"] = info["all_done"]
        return self._split(obs), state, self._split(rewards), dones, info


def multi_agent_env(scenario: str = "swap", num_agents: int = 8, **options: Any) -> SwarmMultiAgentEnv:
    """A `SwarmMultiAgentEnv` of ``scenario`` (`quadjax.swarm.make` options)."""
    return SwarmMultiAgentEnv(make(scenario, num_agents, **options))
