"""Gymnasium wrappers (optional extra ``quadjax[gym]``): API conformance (gymnasium's `check_env`), episode ends,
and the vector env's same-step auto-reset. Skipped when gymnasium is not installed."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from quadjax import env as qenv  # noqa: E402
from quadjax.env import gym as qgym  # noqa: E402

NUM_ENVS = 4
SCENARIO = "beginner"


@pytest.fixture(scope="module")
def single_env():
    env = qgym.QuadjaxEnv(SCENARIO)
    yield env
    env.close()


@pytest.fixture(scope="module")
def vector_env():
    env = qgym.QuadjaxVectorEnv(NUM_ENVS, SCENARIO)
    yield env
    env.close()


def test_check_env_passes(single_env):
    with warnings.catch_warnings():
        warnings.filterwarnings("error")  # any other checker warning fails the test
        # The navigation vector (p_Delta - p in the body frame) is unbounded by design.
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum) value is")
        check_env(single_env, skip_render_check=True)


def test_spaces_and_one_step(single_env):
    obs, info = single_env.reset(seed=3)
    assert obs in single_env.observation_space and info == {}
    assert obs["lidar"].dtype == np.float32 and obs["lidar"].shape == (15, 15)
    assert obs["nav"].dtype == np.float32 and obs["nav"].shape == (12,)
    assert single_env.action_space.shape == (2,) and single_env.action_space.dtype == np.float32
    obs, reward, terminated, truncated, info = single_env.step(np.array([0.2, -0.4]))
    assert obs in single_env.observation_space
    assert isinstance(reward, float) and np.isfinite(reward)
    assert terminated is False and truncated is False
    assert set(qgym.INFO_KEYS) <= set(info) and isinstance(info["progression"], float)
    obs2, _ = single_env.reset(seed=3)
    obs3, _ = single_env.reset(seed=3)
    np.testing.assert_array_equal(obs2["nav"], obs3["nav"])


def test_time_limit_is_truncation_and_reset_starts_over():
    env = qgym.QuadjaxEnv(env=qenv.make(SCENARIO), params=qenv.make_params(SCENARIO, max_sim_steps=20))
    env.reset(seed=0)
    _, _, terminated, truncated, _ = env.step(np.zeros(2))
    assert not (terminated or truncated)
    _, _, terminated, truncated, info = env.step(np.zeros(2))
    assert truncated and not terminated and info["timeout"] and info["sim_steps"] == 20
    env.reset()
    assert int(env.state.sim_step) == 0


def test_wrapping_an_existing_env_and_bad_arguments():
    quad_env = qenv.make(SCENARIO)
    env = qgym.QuadjaxEnv(env=quad_env, params=qenv.make_params(SCENARIO, max_sim_steps=30))
    assert env.params.max_sim_steps == 30
    with pytest.raises(ValueError, match="either env= or environment overrides"):
        qgym.QuadjaxEnv(env=quad_env, lookahead_m=3.0)
    with pytest.raises(ValueError, match="lookahead_m"):
        qgym.QuadjaxEnv(SCENARIO, lookahead_m=-1.0)
    with pytest.raises(RuntimeError, match="before reset"):
        qgym.QuadjaxEnv(SCENARIO).step(np.zeros(2))
    with pytest.raises(ValueError, match="num_envs"):
        qgym.QuadjaxVectorEnv(0, SCENARIO)


def test_registered_with_gymnasium():
    env = gymnasium.make(qgym.ENV_ID, scenario=SCENARIO)
    obs, _ = env.reset(seed=1)
    assert obs in env.observation_space
    env.close()
    vec = gymnasium.make_vec(qgym.ENV_ID, num_envs=NUM_ENVS, vectorization_mode="vector_entry_point",
                             scenario=SCENARIO)
    assert isinstance(vec.unwrapped, qgym.QuadjaxVectorEnv) and vec.num_envs == NUM_ENVS
    vec.close()


def test_vector_env_reset_step_spaces_and_determinism(vector_env):
    assert vector_env.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.SAME_STEP
    obs, info = vector_env.reset(seed=5)
    assert obs in vector_env.observation_space and info == {}
    again, _ = vector_env.reset(seed=5)
    np.testing.assert_array_equal(obs["nav"], again["nav"])
    # Every env gets its own world.
    wp = np.asarray(vector_env.states.world.path.waypoints)
    assert np.all(np.abs(wp[0] - wp[1:]).reshape(NUM_ENVS - 1, -1).max(-1) > 1e-3)
    vector_env.action_space.seed(0)
    obs, reward, terminated, truncated, info = vector_env.step(vector_env.action_space.sample())
    assert obs in vector_env.observation_space
    assert reward.shape == (NUM_ENVS,) and reward.dtype == np.float32 and np.all(np.isfinite(reward))
    assert terminated.dtype == bool and truncated.dtype == bool and not np.any(terminated | truncated)
    for k in qgym.INFO_KEYS:
        assert info[k].shape == (NUM_ENVS,) and info[f"_{k}"].all()
    assert "final_obs" not in info
    per_env, _ = vector_env.reset(seed=list(range(NUM_ENVS)))
    assert per_env in vector_env.observation_space
    with pytest.raises(ValueError, match="seeds for"):
        vector_env.reset(seed=[1, 2])


def test_vector_env_same_step_autoreset(vector_env):
    vec = vector_env
    default = vec.params
    vec.params = qenv.make_params(SCENARIO, max_sim_steps=20)  # params are data: no recompilation
    try:
        obs0, _ = vec.reset(seed=7)
        zeros = np.zeros((NUM_ENVS, 2), np.float32)
        obs1, _, terminated, truncated, info = vec.step(zeros)
        assert not np.any(terminated | truncated)
        obs2, reward, terminated, truncated, info = vec.step(zeros)
    finally:
        vec.params = default
    assert np.all(truncated) and not np.any(terminated) and np.all(np.isfinite(reward))
    assert info["_final_obs"].all() and info["final_obs"].dtype == object
    for i in range(NUM_ENVS):
        final = info["final_obs"][i]
        assert final in vec.single_observation_space
        assert np.abs(final["nav"] - obs2["nav"][i]).max() > 1e-3  # obs2 is the next episode's first
    assert np.all(info["final_info"]["timeout"]) and np.all(info["final_info"]["sim_steps"] == 20)
    assert np.all(np.asarray(vec.states.sim_step) == 0)
    assert obs2 in vec.observation_space
