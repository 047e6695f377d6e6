"""What the evaluation flies: a policy function and what it needs from the env.

A policy maps a batch of observations and a key to actions, ``act(obs, key) -> (N, action_dim)``. A privileged
one (the planner, `quadjax.agents.planner.make_planner_policy`) also reads the world: ``act(obs, key, states,
params)``. A trained policy carries the env options it was trained with (its action kind, its LiDAR history:
`quadjax.env.construct.observation_options`), which every evaluation env must be built with.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

import jax

#: ``act(obs, key)`` or, privileged, ``act(obs, key, states, params)`` -> actions.
PolicyFn = Callable[..., jax.Array]


@dataclasses.dataclass(frozen=True, eq=False)
class Policy:
    """A `PolicyFn` with what the evaluation needs to know about it; callable like the function it wraps."""

    act: PolicyFn
    privileged: bool = False  # act(obs, key, states, params): it reads the world
    env_options: Mapping[str, Any] = dataclasses.field(default_factory=dict)  # for every evaluation env

    def __call__(self, obs: dict[str, jax.Array], key: jax.Array, states: Any = None, params: Any = None) -> jax.Array:
        return self.act(obs, key, states, params) if self.privileged else self.act(obs, key)


def call_policy(policy: PolicyFn, obs: dict[str, jax.Array], key: jax.Array, states: Any, params: Any) -> jax.Array:
    """``policy(obs, key)``, or ``policy(obs, key, states, params)`` for a privileged `Policy`."""
    if isinstance(policy, Policy):
        return policy(obs, key, states, params)
    return policy(obs, key)
