"""The controller kind as an env option (``EnvParams.controller``): default, validation, memory, closed loop."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import quadjax.env as qenv
from quadjax.env.construct import observation_options
from quadjax.env.options import EnvConfig


def test_the_thesis_controller_is_the_default_and_its_memory_is_unchanged():
    env = qenv.make("beginner")
    assert env.default_params.controller == "thesis"
    _, state = env.reset(jax.random.PRNGKey(0), env.default_params)
    assert state.memory.disturbance is None and state.memory.ready is None
    assert len(jax.tree.leaves(state.memory)) == 3


@pytest.mark.parametrize("options, message", [
    ({"controller": "pid"}, "EnvParams.controller = 'pid': allowed thesis, dob"),
    ({"controller": "dob", "dob": {"tilt_max_deg": 90.0}}, "DobGains.tilt_max_deg = 90.0 is out of range"),
    ({"dob": {"gain": 1.0}}, "gain"),
])
def test_bad_controller_options_are_one_line_errors(options, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")) as err:
        qenv.make_params("beginner", **options)
    assert "\n" not in str(err.value)


def test_controller_options_travel_with_a_training_config_and_a_policy():
    config = EnvConfig.from_mapping({"controller": "dob", "dob": {"tilt_max_deg": 40}, "safety_radius_m": 2})
    assert config.overrides()["controller"] == "dob"
    options = observation_options(config)
    assert options == {"controller": "dob", "dob": {"tilt_max_deg": 40.0}}
    params = qenv.make_params("beginner", **options)
    assert params.controller == "dob" and params.dob.tilt_max_deg == 40.0


def _fly(controller: str, agent_steps: int, wind: float):
    env = qenv.make("beginner", controller=controller, perturb={"wind_mps": wind, "gust_mps": wind / 2})
    params = env.default_params
    _, state = env.reset(jax.random.PRNGKey(3), params)

    @jax.jit
    def run(state):
        def body(s, key):
            _, s, _, _, _, info = env.step_env(key, s, jnp.zeros(env.action_shape), params)
            return s, info["path_error"]

        return jax.lax.scan(body, state, jax.random.split(jax.random.PRNGKey(4), agent_steps))

    return run(state)


def test_the_dob_kind_flies_the_beginner_path_in_six_metres_per_second_of_wind():
    """40 s of the obstacle-free path in 6 m/s of wind (gusts 3 m/s): the dob kind stays within 1 m of the path
    and its memory is carried in the env state; the thesis's controller is blown metres off."""
    state, error = _fly("dob", 400, 6.0)
    error = np.asarray(error)
    assert float(state.memory.ready) == 1.0 and np.all(np.isfinite(np.asarray(state.memory.disturbance)))
    assert error.max() < 1.0, error.max()
    assert float(np.linalg.norm(state.memory.disturbance)) > 1.0  # it sees the wind's drag
    _, thesis_error = _fly("thesis", 400, 6.0)
    assert np.asarray(thesis_error).max() > 5.0
