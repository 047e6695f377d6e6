"""The evaluation a training run performs every ``eval_every`` updates: complete episodes of the deterministic
policy in the training worlds (`quadjax.evaluation.episodes`), summarised as the thesis's metrics; for a swarm,
complete episodes of every training scenario flown by every agent (`quadjax.evaluation.swarm`), per agent."""

from __future__ import annotations

import jax
import numpy as np

from quadjax.evaluation import swarm as swarm_eval
from quadjax.evaluation.episodes import make_episode_runner, summarize
from quadjax.swarm.batched import BatchedSwarm
from quadjax.training import ppo


def make_policy_evaluator(trainer, num_episodes: int | None = None, seed: int | None = None):
    """For a `quadjax.training.ppo.Trainer`: compiled ``evaluate(params, obs_norm[, env_params]) ->
    {"eval_success_rate",
    ...}``, complete episodes of the deterministic policy (the Gaussian's mean) in the training scenario(s).
    The worlds are the same at every evaluation of a run (a fixed key), so the curve compares policies."""
    config = trainer.config
    episodes = config.eval_episodes if num_episodes is None else num_episodes
    policy_apply = ppo.make_policy_apply(config)
    key = jax.random.fold_in(ppo.seed_key(config.seed if seed is None else seed), 10_000)
    if isinstance(trainer.env, BatchedSwarm):
        return _swarm_evaluator(trainer.env, policy_apply, episodes, key)

    @jax.jit
    def outcomes(params, obs_norm, env_params):
        def policy(obs, k):
            return policy_apply(params, obs_norm, obs, deterministic=True)

        return make_episode_runner(trainer.env, policy, episodes)(key, env_params)

    def evaluate(params, obs_norm, env_params=None) -> dict:
        env_params = trainer.env_params if env_params is None else env_params
        row = summarize(jax.device_get(outcomes(params, obs_norm, env_params)), "train")
        keys = ("success_rate", "collision_rate", "timeout_rate", "progression", "ape_m", "mean_return")
        return {f"eval_{k}": float(row[k]) for k in keys}

    return evaluate


def _swarm_evaluator(env: BatchedSwarm, policy_apply, episodes: int, key: jax.Array):
    """``evaluate(params, obs_norm, env_params=None)`` for a swarm: ``episodes`` episodes of each training scenario
    (`BatchedSwarm.scenario_params`; ``env_params`` is not used), per-agent rates averaged over the scenarios:
    ``eval_success_rate``, ``eval_collision_rate`` (an agent or a sphere), ``eval_agent_collision_rate``,
    ``eval_timeout_rate`` (deadlock), ``eval_progression``, ``eval_ape_m``."""

    @jax.jit
    def outcomes(params, obs_norm, swarm_params):
        def policy(obs, k):
            return policy_apply(params, obs_norm, obs, deterministic=True)

        return swarm_eval.make_swarm_runner(env.swarm, policy, episodes)(key, swarm_params)

    def evaluate(params, obs_norm, env_params=None) -> dict:
        rows = [swarm_eval.summarize(jax.device_get(outcomes(params, obs_norm, p)), name)
                for name, p in env.scenario_params.items()]
        keys = {"success_rate": "success_rate", "agent_collision_rate": "agent_collision_rate",
                "timeout_rate": "deadlock_rate", "progression": "progression", "ape_m": "ape_m"}
        out = {f"eval_{k}": float(np.mean([r[v] for r in rows])) for k, v in keys.items()}
        out["eval_collision_rate"] = float(np.mean([r["agent_collision_rate"] + r["sphere_collision_rate"]
                                                    for r in rows]))
        return out

    return evaluate
