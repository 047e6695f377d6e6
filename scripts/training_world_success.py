"""Success of policies on named worlds, training world kinds included (`evaluate.py` covers only the test suites).

    python scripts/training_world_success.py --scenarios train_deep_cups train_cups --policies shipped planner

50 episodes per (world, policy) by default, key ``--seed``; prints the success and collision rates.
"""

from __future__ import annotations

import argparse

import jax

import quadjax.env as qenv
from quadjax.evaluation import make_episode_runner
from quadjax.policy import load_policy_fn


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--scenarios", nargs="+", default=["train_deep_cups", "train_cups", "dead_end"])
    p.add_argument("--policies", nargs="+", default=["shipped", "planner"],
                   help="'shipped', a named policy (planner, reactive, ...) or a run directory")
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--seed", type=int, default=777)
    args = p.parse_args()
    for scenario in args.scenarios:
        env = qenv.make(scenario)
        for spec in args.policies:
            _, policy = load_policy_fn(None if spec == "shipped" else spec)
            out = jax.device_get(make_episode_runner(env, policy, args.episodes)(jax.random.PRNGKey(args.seed),
                                                                                env.default_params))
            print(f"{scenario} {spec}: success {float(out['success'].mean()):.2f}, "
                  f"collision {float(out['collision'].mean()):.2f}", flush=True)


if __name__ == "__main__":
    main()
