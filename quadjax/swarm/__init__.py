"""Many quadcopters in one world, each seeing the others only through its own LiDAR (docs/swarm.md).

    import quadjax.swarm

    env = quadjax.swarm.make("swap", num_agents=8)          # the array API, agents on a leading axis
    obs, state = env.reset(key)
    obs, state, rewards, terminated, truncated, info = env.step(key, state, actions, env.default_params)

    marl = quadjax.swarm.multi_agent_env("crossing", num_agents=8)   # JaxMARL-style dicts keyed by agent name
    par = quadjax.swarm.parallel_env("swap", num_agents=4)           # a PettingZoo ParallelEnv (extra "pettingzoo")

`quadjax.swarm.core` holds the env (`SwarmEnv`, `SwarmParams`, `SwarmState`), `quadjax.swarm.scenarios` the
scenarios' geometry, `quadjax.swarm.construct` builds them from a name and options, `quadjax.swarm.dict_api` and
`quadjax.swarm.pettingzoo` are the two interfaces on top, and `quadjax.swarm.batched` presents many worlds' agents as
one batch of single-agent environments (for training one shared policy with `quadjax.training.ppo`).
"""

from __future__ import annotations

from typing import Any

from quadjax.swarm.batched import BatchedSwarm, make_batched
from quadjax.swarm.construct import SWARM_OPTIONS, make, make_params
from quadjax.swarm.core import AGENT_INFO_KEYS, SwarmEnv, SwarmParams, SwarmState
from quadjax.swarm.dict_api import SwarmMultiAgentEnv, multi_agent_env
from quadjax.swarm.scenarios import SCENARIOS


def parallel_env(scenario: str = "swap", num_agents: int = 8, **options: Any):
    """A PettingZoo ``ParallelEnv`` of ``scenario`` (`quadjax.swarm.pettingzoo.SwarmParallelEnv`; needs the
    ``pettingzoo`` extra: ``pip install "quadjax[pettingzoo]"``)."""
    from quadjax.swarm.pettingzoo import SwarmParallelEnv

    return SwarmParallelEnv(make(scenario, num_agents, **options))


__all__ = ["AGENT_INFO_KEYS", "SCENARIOS", "SWARM_OPTIONS", "BatchedSwarm", "SwarmEnv", "SwarmMultiAgentEnv",
           "SwarmParams", "SwarmState", "make", "make_batched", "make_params", "multi_agent_env", "parallel_env"]
