"""The wiring of a config to the quadcopter task (`quadjax.training.task`): the env from the scenario or a world
file, the planner teacher only when the config distils, and the trainer that carries the config as its cache key.
Nothing here compiles a training program."""

from __future__ import annotations

import json

import jax
import pytest
import yaml

from quadjax.agents.planner import TEACHERS, plan_actions, plan_corner_actions
from quadjax.training import ppo, task
from quadjax.training.config import ConfigError, TrainConfig, to_dict

SMALL = dict(num_envs=4, num_steps=8, num_minibatches=2, total_steps=4 * 8 * 2, checkpoint_every=0)


def test_the_teacher_is_the_planner_preset_only_when_the_config_distils():
    assert task.make_teacher(TrainConfig(**SMALL)) is None
    for kw, fn in ((dict(bc_coef=1.0), plan_actions),
                   (dict(bc_coef_final=0.5, bc_candidates=True), plan_corner_actions)):
        teacher = task.make_teacher(TrainConfig(**SMALL, bc_teacher="full", **kw))
        assert teacher.func is fn and teacher.keywords == {"planner": TEACHERS["full"]}


def test_a_world_file_scenario_is_loaded_and_the_overrides_reach_the_env(tmp_path):
    world = tmp_path / "dodge.YAML"
    world.write_text(yaml.safe_dump({"waypoints": [[0, 0, 0], [15, 0.5, 0], [30, 0, 0]],
                                     "obstacles": [{"center": [12, 0, 0], "radius": 3}]}))
    env = task.make_env(TrainConfig(**SMALL, scenario=str(world), env_overrides={"lidar_history": 2}))
    assert env.observation_space["lidar_past"].shape == (1, 15, 15)
    assert str(world).lower().endswith(task.WORLD_FILE_SUFFIXES)
    with pytest.raises(ValueError):
        task.make_env(TrainConfig(**SMALL, scenario=str(tmp_path / "missing.json")))


def test_the_task_trainer_is_make_trainer_on_the_config_env_and_teacher():
    config = TrainConfig(**SMALL, bc_coef=1.0, bc_labels=8)
    trainer = task.make_task_trainer(config)
    assert trainer.cache_key == json.dumps(to_dict(config), sort_keys=True, default=str)
    assert trainer.network == ppo.make_network(config)
    env = task.make_env(config)
    by_hand = ppo.make_trainer(config, env, teacher=task.make_teacher(config))
    assert by_hand.cache_key is None  # the caller's own env and teacher: nothing names the program
    a, b = ([(x.shape, x.dtype) for x in jax.tree.leaves(jax.eval_shape(t.init, ppo.seed_key(0)))]
            for t in (trainer, by_hand))
    assert a == b
    with pytest.raises(ConfigError, match="num_minibatches"):  # the config is checked before the env is built
        task.make_task_trainer(config.replace(num_minibatches=3, scenario="no-such-scenario"))
