"""Batched evaluation (thesis 3.5, eq 3.37-3.40): `summarize` on hand-built outcomes and
the compiled episode runner end to end (zero action on beginner: the controller alone follows the path)."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from quadjax import env as qenv
from quadjax.evaluation import episodes as qeval

BEGINNER = qenv.make("beginner")
NUM_EPISODES = 8  # the 100-episode figure is `test_zero_action_beginner_100_episodes` (slow)
# Flown 4 at a time: the controller-alone runner of 4 episodes at obstacle capacity 16 is also the program of
# test_regression and test_baselines (worlds are data), so it compiles once per session.
BATCH = 4
_run_batch = qeval.make_episode_runner(BEGINNER, qeval.zero_policy, BATCH)


def run_beginner(key, params) -> dict[str, np.ndarray]:
    """Outcomes of NUM_EPISODES episodes, NUM_EPISODES // BATCH calls of the 4-episode runner."""
    parts = [jax.device_get(_run_batch(k, params)) for k in jax.random.split(key, NUM_EPISODES // BATCH)]
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


# --------------------------------------------------------------------------------------------------------
# summarize
# --------------------------------------------------------------------------------------------------------
def _outcomes(**overrides) -> dict[str, np.ndarray]:
    base = {
        "success": [1, 0, 0, 1],
        "collision": [0, 1, 0, 0],
        "diverged": [0, 0, 0, 0],
        "below_min_reward": [0, 0, 0, 0],
        "timeout": [0, 0, 1, 0],
        "progression": [1.0, 0.5, 1.2, 0.3],
        "ape_m": [0.1, 0.2, 0.3, 0.4],
        "episode_return": [100.0, -900.0, 50.0, 10.0],
        "episode_length": [10, 20, 30, 40],
        "sim_steps": [100, 200, 300, 400],
    }
    base.update(overrides)
    return {k: np.asarray(v, np.float32) for k, v in base.items()}


def test_summarize_hand_built_outcomes():
    row = qeval.summarize(_outcomes(), "custom")
    assert row["scenario"] == "custom" and row["episodes"] == 4
    assert row["success_rate"] == pytest.approx(0.5)
    assert row["collision_rate"] == pytest.approx(0.25)
    assert row["timeout_rate"] == pytest.approx(0.25)
    assert row["diverged_rate"] == 0.0
    assert row["progression"] == pytest.approx((1.0 + 0.5 + 1.0 + 0.3) / 4)  # clipped to [0, 1]
    assert row["ape_m"] == pytest.approx(0.25)
    assert row["mean_return"] == pytest.approx(-185.0)
    assert row["mean_sim_steps"] == pytest.approx(250.0)
    assert all(isinstance(v, (str, int, float)) for v in row.values())


def test_summarize_without_diverged_key_and_with_jax_arrays():
    outcomes = _outcomes(diverged=[0, 1, 0, 0])
    row = qeval.summarize({k: jax.numpy.asarray(v) for k, v in outcomes.items()}, "x")
    assert row["diverged_rate"] == pytest.approx(0.25)
    del outcomes["diverged"]
    assert qeval.summarize(outcomes, "x")["diverged_rate"] == 0.0


def test_zero_policy_shape():
    obs = {"lidar": np.zeros((5, 15, 15), np.float32), "nav": np.zeros((5, 12), np.float32)}
    a = qeval.zero_policy(obs, jax.random.key(0))
    assert a.shape == (5, 2) and a.dtype == np.float32 and not np.any(np.asarray(a))


# --------------------------------------------------------------------------------------------------------
# The episode runner end to end
# --------------------------------------------------------------------------------------------------------
def _check_zero_action_beginner(outcomes, n: int) -> None:
    assert set(outcomes) == set(qeval.OUTCOME_KEYS)
    for v in outcomes.values():
        assert v.shape == (n,) and np.all(np.isfinite(np.asarray(v)))
    row = qeval.summarize(outcomes, "beginner")
    assert row["success_rate"] == 1.0, row
    assert row["collision_rate"] == 0.0 and row["timeout_rate"] == 0.0 and row["diverged_rate"] == 0.0
    assert row["ape_m"] <= 0.10, row  # thesis agent: 3.05 m; the controller alone: ~0.05 m
    assert row["progression"] > 0.99
    # A ~300 m path at ~1 m/s: ~28,000 simulation steps (ERRATA "Controller").
    steps = np.asarray(outcomes["sim_steps"])
    assert 20_000 < steps.min() and steps.max() < 40_000
    np.testing.assert_array_equal(np.asarray(outcomes["episode_length"]), np.ceil(steps / 10))


def test_zero_action_beginner_episodes():
    outcomes = run_beginner(jax.random.key(0), BEGINNER.default_params)
    _check_zero_action_beginner(outcomes, NUM_EPISODES)


def test_runner_reports_time_limit_as_timeout():
    params = qenv.make_params("beginner", max_sim_steps=50)  # same compiled runner: params are data
    outcomes = run_beginner(jax.random.key(1), params)
    row = qeval.summarize(outcomes, "beginner")
    assert row["timeout_rate"] == 1.0 and row["success_rate"] == 0.0 and row["collision_rate"] == 0.0
    np.testing.assert_array_equal(np.asarray(outcomes["sim_steps"]), 50)
    assert 0.0 <= row["progression"] < 0.05
    assert row["ape_m"] < 0.1


@pytest.mark.slow
def test_zero_action_beginner_100_episodes():
    """The controller alone on beginner over 100 episodes: success 100 %, APE <= 0.10 m (~20 s on 2 cores). Run
    with -m slow."""
    run = qeval.make_episode_runner(BEGINNER, qeval.zero_policy, 100)
    _check_zero_action_beginner(run(jax.random.key(100), BEGINNER.default_params), 100)
