"""Gymnasium wrappers (optional extra ``pip install quadjax[gym]``) around the jitted functional environment.

`QuadjaxEnv` is a `gymnasium.Env` (one environment, NumPy in and out), so Stable-Baselines3 and other
Gymnasium libraries can train on quadjax directly::

    from quadjax.env.gym import QuadjaxEnv
    env = QuadjaxEnv("train")                        # any scenario name, mixture or ScenarioSpec; env overrides
    obs, info = env.reset(seed=0)                    # obs = {"lidar": (15, 15) float32, "nav": (12,) float32}
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

With SB3: ``PPO("MultiInputPolicy", make_vec_env(lambda: QuadjaxEnv("train"), n_envs=8))``.

`QuadjaxVectorEnv` is a `gymnasium.vector.VectorEnv` that steps N environments in one compiled call
(`QuadEnv.batch_step`) and auto-resets finished ones in the same step (``metadata["autoreset_mode"]`` is
``SAME_STEP``: the finished episode's last observation is in ``info["final_obs"]``, as in Gymnasium's
`SyncVectorEnv` in that mode). Both are registered: ``gymnasium.make("quadjax/Quadcopter-v0",
scenario="expert")`` and ``gymnasium.make_vec("quadjax/Quadcopter-v0", num_envs=64,
vectorization_mode="vector_entry_point")``.

Time-limit cut-off (``max_sim_steps``) is ``truncated``; collisions, success, divergence and the minimum
return are ``terminated`` (thesis 3.4, ERRATA "Termination").
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.vector import VectorEnv
    from gymnasium.vector.utils import batch_space
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("quadjax.env.gym needs gymnasium>=1.0: pip install 'quadjax[gym]'") from exc
try:
    from gymnasium.vector import AutoresetMode

    SAME_STEP: Any = AutoresetMode.SAME_STEP
except ImportError:  # pragma: no cover - gymnasium 1.0 has no AutoresetMode enum yet
    SAME_STEP = "same-step"

from quadjax import env as qenv
from quadjax.env import spaces as qspaces

ENV_ID = "quadjax/Quadcopter-v0"

# Scalar per-episode quantities copied from the functional env's `StepInfo` into Gymnasium's info dicts.
INFO_KEYS = tuple(k for k in qenv.INFO_KEYS if k != "done")


def _box(box: qspaces.Box) -> spaces.Box:
    return spaces.Box(box.low, box.high, box.shape, np.dtype(box.dtype))


def observation_space(env: qenv.QuadEnv | None = None) -> spaces.Dict:
    """The env's declared observation space (`quadjax.env.spaces`; default: the thesis's): LiDAR closeness in
    [0, 1] (eq 3.30), the navigation values (eq 3.28-3.29, unbounded) and, with a LiDAR history, the earlier
    scans."""
    space = qspaces.OBSERVATION_SPACE if env is None else env.observation_space
    return spaces.Dict({k: _box(b) for k, b in space.items()})


def action_space(env: qenv.QuadEnv | None = None) -> spaces.Box:
    """The env's declared action space (default: the thesis's, (c_n, c_b) / 10 m in [-1, 1]^2, eq 3.26-3.27,
    ERRATA; with ``action: spherical`` the 3-D waypoint of `quadjax.env.actions.spherical`)."""
    return _box(qspaces.ACTION_SPACE if env is None else env.action_space)


def _build(scenario: qenv.ScenarioArg, env: qenv.QuadEnv | None, params: qenv.EnvParams | None, overrides):
    if env is None:
        env = qenv.make(scenario, **overrides)
    elif overrides:
        raise ValueError(f"pass either env= or environment overrides, not both (got {sorted(overrides)})")
    return env, (env.default_params if params is None else params)


def _numpy_obs(obs: dict[str, Any]) -> dict[str, np.ndarray]:
    return {k: np.array(v, np.float32) for k, v in obs.items()}  # writable copies, never shared


def _seed_key(rng: np.random.Generator) -> jax.Array:
    return jax.random.key(int(rng.integers(0, 2**31 - 1)))


class QuadjaxEnv(gymnasium.Env):
    """One quadjax environment behind the Gymnasium API (no auto-reset: call `reset` after an episode ends).

    Args:
        scenario: a scenario name, list/mixture of names or a `ScenarioSpec` (see `quadjax.env.make`).
        env, params: an existing `QuadEnv` and/or `EnvParams` instead of ``scenario`` / overrides.
        **overrides: environment options of `quadjax.env.make` (validated, ``ValueError`` naming the field).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: qenv.ScenarioArg = "train",
        *,
        env: qenv.QuadEnv | None = None,
        params: qenv.EnvParams | None = None,
        **overrides: Any,
    ):
        self.quad_env, self.params = _build(scenario, env, params, overrides)
        self.observation_space = observation_space(self.quad_env)
        self.action_space = action_space(self.quad_env)
        self._reset_fn = jax.jit(self.quad_env.reset_env)
        self._step_fn = jax.jit(self.quad_env.step_env)
        self._step_key = jax.random.key(0)  # the dynamics are deterministic; step_env ignores its key
        self.state: qenv.EnvState | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        obs, self.state = self._reset_fn(_seed_key(self.np_random), self.params)
        return _numpy_obs(obs), {}

    def step(self, action):
        if self.state is None:
            raise RuntimeError("QuadjaxEnv.step called before reset()")
        action = jnp.asarray(np.asarray(action, np.float32).reshape(2))
        obs, self.state, reward, terminated, truncated, info = self._step_fn(
            self._step_key, self.state, action, self.params
        )
        obs, reward, terminated, truncated, info = jax.device_get(
            (obs, reward, terminated, truncated, {k: info[k] for k in INFO_KEYS})
        )
        info = {k: v.item() for k, v in info.items()}
        return _numpy_obs(obs), float(reward), bool(terminated), bool(truncated), info


class QuadjaxVectorEnv(VectorEnv):
    """``num_envs`` quadjax environments stepped in one compiled call, auto-reset in the same step.

    ``info`` holds every key of `INFO_KEYS` as an ``(num_envs,)`` array (with Gymnasium's ``_key`` masks); on
    a step where some environments finished, ``info["final_obs"]`` is an object array with the finished
    episodes' last observations (``None`` elsewhere) and ``info["final_info"]`` their infos, both masked by
    ``info["_final_obs"]``.
    """

    metadata = {"render_modes": [], "autoreset_mode": SAME_STEP}

    def __init__(
        self,
        num_envs: int = 8,
        scenario: qenv.ScenarioArg = "train",
        *,
        env: qenv.QuadEnv | None = None,
        params: qenv.EnvParams | None = None,
        **overrides: Any,
    ):
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r} must be an integer >= 1")
        self.quad_env, self.params = _build(scenario, env, params, overrides)
        self.num_envs = num_envs
        self.single_observation_space = observation_space(self.quad_env)
        self.single_action_space = action_space(self.quad_env)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        quad_env = self.quad_env

        def reset_fn(keys, params):
            return quad_env.batch_reset(keys, params)

        def step_fn(key, states, actions, params):
            key, k_step = jax.random.split(key)
            out = quad_env.batch_step(jax.random.split(k_step, num_envs), states, actions, params)
            return key, out

        self._reset_fn = jax.jit(reset_fn)
        self._step_fn = jax.jit(step_fn)
        self._key: jax.Array | None = None
        self.states: qenv.EnvState | None = None

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None):
        """Reset all environments. ``seed``: one int (keys for all envs derived from it) or one int per env."""
        if seed is not None and not isinstance(seed, (int, np.integer)):
            seeds = [int(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"got {len(seeds)} seeds for {self.num_envs} environments")
            super().reset(seed=seeds[0])
            keys = jnp.stack([jax.random.key(s) for s in seeds])
            self._key = jax.random.fold_in(jax.random.key(seeds[0]), len(seeds))
        else:
            super().reset(seed=None if seed is None else int(seed))
            k_reset, self._key = jax.random.split(_seed_key(self.np_random))
            keys = jax.random.split(k_reset, self.num_envs)
        obs, self.states = self._reset_fn(keys, self.params)
        return _numpy_obs(obs), {}

    def step(self, actions):
        if self.states is None:
            raise RuntimeError("QuadjaxVectorEnv.step called before reset()")
        actions = jnp.asarray(np.asarray(actions, np.float32).reshape(self.num_envs, *self.single_action_space.shape))
        self._key, (obs, self.states, reward, terminated, truncated, info) = self._step_fn(
            self._key, self.states, actions, self.params
        )
        obs, final_obs, reward, terminated, truncated, info = jax.device_get(
            (obs, info["final_obs"], reward, terminated, truncated, {k: info[k] for k in INFO_KEYS})
        )
        everyone = np.ones(self.num_envs, bool)
        infos: dict[str, Any] = {}
        for k, v in info.items():
            infos[k], infos[f"_{k}"] = np.array(v), everyone.copy()
        done = np.asarray(terminated | truncated)
        if done.any():
            finals = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):
                finals[i] = {k: np.array(v[i], np.float32) for k, v in final_obs.items()}
            final_info = {k: np.array(v) for k, v in info.items()}
            final_info.update({f"_{k}": done.copy() for k in info})
            infos["final_obs"], infos["_final_obs"] = finals, done.copy()
            infos["final_info"], infos["_final_info"] = final_info, done.copy()
        return (
            _numpy_obs(obs),
            np.array(reward, np.float32),
            np.array(terminated, bool),
            np.array(truncated, bool),
            infos,
        )


if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="quadjax.env.gym:QuadjaxEnv",
        vector_entry_point="quadjax.env.gym:QuadjaxVectorEnv",
        nondeterministic=False,
    )
