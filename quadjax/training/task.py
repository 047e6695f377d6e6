"""The wiring of a training config to the quadcopter task: the environment from ``config.scenario`` (a scenario
name, a ``{name: weight}`` mixture or a world file) and ``config.env_overrides`` -- or, with ``config.swarm``, the
agents of ``num_envs / swarm.num_agents`` swarm worlds as one batch (`quadjax.swarm.batched.BatchedSwarm`) --,
the distillation teacher from ``config.bc_teacher`` / ``config.bc_candidates`` (the privileged planner of
`quadjax.agents.planner`) and the starting weights from ``config.init_policy``.

`quadjax.training.ppo.make_trainer` receives the environment and the teacher as arguments (like Brax's
``train(environment, ...)``) and knows nothing of worlds or planners; the training run (`quadjax.training.run`),
the benchmarks and the exporter build the quadcopter's through this module::

    trainer = make_task_trainer(config)  # = ppo.make_trainer(config, make_env(config), teacher=make_teacher(config))
"""

from __future__ import annotations

import json
from collections.abc import Callable
from functools import partial
from typing import Any

import jax

import quadjax.env as qenv
from quadjax.swarm.batched import BatchedSwarm, make_batched
from quadjax.training import checkpoint, ppo
from quadjax.training.config import TrainConfig, to_dict
from quadjax.worlds import scenarios as qscen

#: A ``scenario`` string with one of these endings is the path of a world file, not a scenario name.
WORLD_FILE_SUFFIXES = (".json", ".yaml", ".yml")

Teacher = Callable[[Any, Any], jax.Array]


def make_env(config: TrainConfig) -> qenv.QuadEnv | BatchedSwarm:
    """``quadjax.env.make(config.scenario, **config.env_overrides.overrides())`` (validates the overrides).

    ``scenario`` is a scenario name, a ``{name: weight}`` mixture, or the path of a custom world file
    (JSON/YAML, `quadjax.worlds.scenarios.load_world_file`). With ``config.swarm`` it names swarm scenarios, and the
    env is `quadjax.swarm.batched.make_batched` of ``config.num_worlds`` worlds of ``swarm.num_agents`` agents, the
    swarm's other options and ``env_overrides`` given to every world (`quadjax.swarm.make`).
    """
    if config.swarm:
        options = {k: v for k, v in config.swarm.items() if k != "num_agents"}
        return make_batched(config.scenario, config.swarm["num_agents"], config.num_worlds,
                            **options, **config.env_overrides.overrides())
    scenario = config.scenario
    if isinstance(scenario, str) and scenario.lower().endswith(WORLD_FILE_SUFFIXES):
        scenario = qscen.load_world_file(scenario)
    return qenv.make(scenario, **config.env_overrides.overrides())


def planner_teacher(preset: str = "local", candidates: bool = False) -> Teacher:
    """`quadjax.agents.planner`'s privileged plan (preset ``preset`` of `quadjax.agents.planner.TEACHERS`) as a
    teacher ``teacher(env_states, env_params)`` for a batch of `quadjax.env.EnvState`: actions (batch,
    action_dim), or with ``candidates`` the quadrant teacher's acceptable plans (batch, 4, action_dim)
    (`quadjax.agents.planner.plan_corner_actions`)."""
    from quadjax.agents.planner import TEACHERS, plan_actions, plan_corner_actions  # loads only for distillation

    return partial(plan_corner_actions if candidates else plan_actions, planner=TEACHERS[preset])


def make_teacher(config: TrainConfig) -> Teacher | None:
    """The distillation teacher of ``config``: `planner_teacher` of ``bc_teacher`` / ``bc_candidates``, or None
    when the config does not distil (``bc_coef`` = ``bc_coef_final`` = 0, `quadjax.training.ppo.distils`)."""
    return planner_teacher(config.bc_teacher, config.bc_candidates) if ppo.distils(config) else None


def make_task_trainer(config: TrainConfig, env_params: Any = None) -> ppo.Trainer:
    """`quadjax.training.ppo.make_trainer` on the config's own task: ``make_trainer(config, make_env(config),
    env_params, teacher=make_teacher(config), init_policy=...)``, the last the weights of ``config.init_policy``
    (`quadjax.training.checkpoint.init_policy_of`, which checks that its network is this config's). The config is
    validated before the environment is built.

    Its env and teacher follow from the config, so the config names the compiled program: the trainer carries
    it as ``cache_key``, under which `quadjax.training.scaling.ScaledTrainer` keeps the traced update on disk.
    """
    config.validate()
    env = make_env(config)
    trainer = ppo.make_trainer(config, env, env_params, teacher=make_teacher(config),
                               init_policy=checkpoint.init_policy_of(config, env.observation_space))
    return trainer._replace(cache_key=json.dumps(to_dict(config), sort_keys=True, default=str))
