"""The RL environment (thesis 3.3-3.5) in gymnax's functional form, vmappable over environments and params::

    import quadjax.env

    env = quadjax.env.make("expert")
    params = env.default_params
    obs, state = env.reset(key, params)
    obs, state, reward, terminated, truncated, info = env.step(key, state, action, params)

`quadjax.env.core` holds the env (`QuadEnv`, `EnvParams`, `EnvState`, one agent step in `QuadEnv.step_env`),
`quadjax.env.construct` builds it from a scenario and named options (`make`, `make_params`), checked by
`quadjax.env.options`; the spaces, the reward and the action kinds have modules of their own.
"""

from quadjax.env.construct import ScenarioArg, make, make_params, observation_options
from quadjax.env.core import (
    ACTION_OPTIONS,
    CRITIC_CLIP,
    INFO_KEYS,
    MAX_CRITIC_SPHERES,
    MAX_LIDAR_HISTORY,
    MAX_LIDAR_MEMORY,
    MEMORY_RETURNS,
    OBSERVATION_OPTIONS,
    EnvParams,
    EnvState,
    Obs,
    QuadEnv,
    StepInfo,
    action_kind,
    critic_spheres,
)

__all__ = [
    "ACTION_OPTIONS", "CRITIC_CLIP", "INFO_KEYS", "MAX_CRITIC_SPHERES", "MAX_LIDAR_HISTORY", "MAX_LIDAR_MEMORY",
    "MEMORY_RETURNS", "OBSERVATION_OPTIONS", "EnvParams", "EnvState", "Obs", "QuadEnv", "ScenarioArg", "StepInfo",
    "action_kind", "critic_spheres", "make", "make_params", "observation_options",
]
