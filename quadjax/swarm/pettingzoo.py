"""The swarm as a PettingZoo ``ParallelEnv`` (``pip install "quadjax[pettingzoo]"``): NumPy in, NumPy out.

    env = quadjax.swarm.parallel_env("swap", num_agents=4)
    observations, infos = env.reset(seed=0)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

Every agent's observation is the single-agent env's (a ``Dict`` of ``"lidar"`` (15, 15) and ``"nav"`` (12,),
float32), its action the env's action kind's box. ``env.agents`` holds the agents still flying: an agent that
terminated or was truncated in a step is given that step's entries and then leaves (PettingZoo's convention;
`quadjax.swarm.core` for what ends an agent). The step and reset are the array API's
(`quadjax.swarm.core.SwarmEnv.step_env`, ``reset_env``), compiled once; a new episode needs ``reset``.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import jax
import numpy as np
from pettingzoo import ParallelEnv

from quadjax.swarm.core import SwarmEnv, SwarmParams


def _box(box) -> gymnasium.spaces.Box:
    return gymnasium.spaces.Box(low=np.float32(box.low), high=np.float32(box.high), shape=box.shape,
                                dtype=np.float32)


class SwarmParallelEnv(ParallelEnv):
    """A `SwarmEnv` behind PettingZoo's parallel API (module docstring)."""

    metadata = {"name": "quadjax_swarm_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, env: SwarmEnv, params: SwarmParams | None = None, seed: int = 0):
        self.swarm = env
        self.params = env.default_params if params is None else params
        self.possible_agents = list(env.agent_names)
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._observation_space = gymnasium.spaces.Dict({k: _box(b) for k, b in env.observation_space.items()})
        self._action_space = _box(env.action_space)
        self._key = jax.random.PRNGKey(seed)
        self._reset = jax.jit(env.reset_env)
        self._step = jax.jit(env.step_env)
        self._state = None

    def observation_space(self, agent: str) -> gymnasium.spaces.Dict:
        return self._observation_space

    def action_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._action_space

    def _rows(self, tree: Any, agents: list[str]) -> dict[str, Any]:
        host = jax.tree.map(np.asarray, jax.device_get(tree))
        return {a: jax.tree.map(lambda x, i=self._index[a]: x[i], host) for a in agents}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        del options
        if seed is not None:
            self._key = jax.random.PRNGKey(seed)
        self._key, key = jax.random.split(self._key)
        obs, self._state = self._reset(key, self.params)
        self.agents = list(self.possible_agents)
        return self._rows(obs, self.agents), {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if self._state is None:
            raise RuntimeError("step before reset: call reset() first")
        rows = np.zeros((len(self.possible_agents), *self._action_space.shape), np.float32)
        for agent, action in actions.items():
            if agent in self._index:
                rows[self._index[agent]] = np.clip(np.asarray(action, np.float32), -1.0, 1.0)
        self._key, key = jax.random.split(self._key)
        obs, self._state, rewards, terminated, truncated, info = self._step(key, self._state, rows, self.params)
        live = self.agents
        per_agent = {k: info[k] for k in ("success", "sphere_collision", "agent_collision", "diverged", "timeout",
                                          "progression", "ape_m", "episode_return")}
        out = (self._rows(obs, live), self._rows(rewards, live), self._rows(terminated, live),
               self._rows(truncated, live), self._rows(per_agent, live))
        obs_, rew, term, trunc, infos = out
        rew = {a: float(v) for a, v in rew.items()}
        term = {a: bool(v) for a, v in term.items()}
        trunc = {a: bool(v) for a, v in trunc.items()}
        infos = {a: {k: v.item() for k, v in d.items()} for a, d in infos.items()}
        self.agents = [a for a in live if not (term[a] or trunc[a])]
        return obs_, rew, term, trunc, infos

    def state(self) -> np.ndarray:
        """The global state: every agent's 12 quadcopter states, (N, 12) (for a centralised critic)."""
        if self._state is None:
            raise RuntimeError("state before reset: call reset() first")
        return np.asarray(self._state.agents.quad)

    def close(self) -> None:
        self._state = None
