"""Environment options (quadjax.env.options): one list of names (EnvParams's fields), coerced to the defaults'
types so that equal values share a compiled program, and typed inside a training config."""

from __future__ import annotations

import dataclasses

import pytest

import quadjax.env as qenv
from quadjax.env import options as env_options
from quadjax.training.config import ConfigError, TrainConfig, from_dict, to_dict


def test_the_names_are_the_env_params_fields():
    fields = {f.name for f in dataclasses.fields(qenv.EnvParams)} - {"scenarios", "scenario_weights"}
    assert set(env_options.NAMES) == fields | {"max_obstacles", "start_noise_m"}
    assert {f.name for f in dataclasses.fields(env_options.EnvConfig)} == set(env_options.NAMES)


def test_values_take_the_defaults_types():
    got = env_options.normalize({"lookahead_m": 3, "max_sim_steps": 3000.0, "reward": {"r_collision": -10000},
                                 "quad": {"mass_kg": 1}})
    assert type(got["lookahead_m"]) is float and type(got["max_sim_steps"]) is int
    assert type(got["reward"]["r_collision"]) is float and type(got["quad"]["mass_kg"]) is float
    # through make_params too: 3 and 3.0 give the same leaf type, so one compiled step serves both
    a = qenv.make_params("beginner", lookahead_m=3)
    b = qenv.make_params("beginner", lookahead_m=3.0)
    assert type(a.lookahead_m) is type(b.lookahead_m) is float


@pytest.mark.parametrize("options, message", [
    ({"lookahed_m": 3}, "unknown environment option(s) ['lookahed_m']; allowed: action"),
    ({"lookahead_m": "far"}, "lookahead_m = 'far': expected a number"),
    ({"lidar_history": 2.5}, "lidar_history = 2.5: expected an integer"),
    ({"heading_along_path": 1}, "heading_along_path = 1: expected true or false"),
    ({"action": 3}, "action = 3: expected a string"),
    ({"reward": {"r_colision": -1}}, "unknown reward option(s) ['r_colision']"),
    ({"reward": {"r_collision": "big"}}, "reward.r_collision = 'big': expected a number"),
    ({"gains": 3}, "gains = 3: expected a mapping of ControllerGains fields"),
])
def test_bad_options_name_the_field(options, message):
    with pytest.raises(ValueError) as exc:
        qenv.make_params("beginner", **options)
    assert message in str(exc.value)
    with pytest.raises(ConfigError) as exc:  # the same check, when the training config is read
        from_dict({"env_overrides": options})
    assert f"env_overrides: {message}" in str(exc.value)


def test_a_training_config_holds_them_typed_frozen_and_hashable():
    config = from_dict({"env_overrides": {"action": "spherical", "reward": {"progress_per_m": 50}}})
    env = config.env_overrides
    assert isinstance(env, env_options.EnvConfig)
    assert env.action == "spherical" and env.lookahead_m is None  # None: the env's default
    assert env.reward["progress_per_m"] == 50.0 and env.get("lidar_history", 1) == 1
    with pytest.raises(dataclasses.FrozenInstanceError):
        env.action = "offset"
    with pytest.raises(TypeError):
        env.reward["progress_per_m"] = 1.0
    assert hash(config) == hash(from_dict(to_dict(config)))  # the whole config is hashable now
    assert to_dict(config)["env_overrides"] == {"action": "spherical", "reward": {"progress_per_m": 50.0}}
    assert from_dict(to_dict(config)) == config  # YAML round trip
    assert TrainConfig(env_overrides={"critic_spheres": 4}).env_overrides.critic_spheres == 4  # a mapping converts
    assert config.replace(env_overrides={}).env_overrides == env_options.EnvConfig()
    params = qenv.make_params("beginner", **env.overrides())
    assert params.action == "spherical" and params.reward.progress_per_m == 50.0
    with pytest.raises(ValueError, match="'lookahed_m' is not an environment option"):
        env.get("lookahed_m")
