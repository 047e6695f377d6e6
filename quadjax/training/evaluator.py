"""The evaluation a training run performs every ``eval_every`` updates: complete episodes of the deterministic
policy in the training worlds (`quadjax.evaluation.episodes`), summarised as the thesis's metrics."""

from __future__ import annotations

import jax

from quadjax.evaluation.episodes import make_episode_runner, summarize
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
