"""From how late can a teacher still save the shipped student on the dead end? (issue 11.)

    python scripts/dead_end_takeover.py --teachers full escape --switch 33 36 38 40

The shipped student flies the dead end until its closest path point passes ``switch`` metres, then the
teacher preset flies the rest. Prints the success rate of 4 episodes per (switch, teacher).
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp

import quadjax.env as qenv
from quadjax.evaluation import make_episode_runner
from quadjax.planner import TEACHERS, make_planner_policy
from quadjax.policy import load_policy_fn


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--teachers", nargs="+", default=["full", "escape"])
    p.add_argument("--switch", nargs="+", type=float, default=[33.0, 36.0, 38.0, 40.0])
    p.add_argument("--episodes", type=int, default=4)
    args = p.parse_args()
    env = qenv.make("dead_end")
    _, student = load_policy_fn(None)
    for switch in args.switch:
        for name in args.teachers:
            teacher = make_planner_policy(TEACHERS[name])

            def policy(obs, key, states, params, teacher=teacher, switch=switch):
                taught = teacher(obs, key, states, params)
                return jnp.where((states.u_path > switch)[:, None], taught, student(obs, key))

            policy.privileged = True  # type: ignore[attr-defined]
            out = jax.device_get(make_episode_runner(env, policy, args.episodes)(jax.random.PRNGKey(1),
                                                                                env.default_params))
            print(f"switch at {switch:.0f} m, teacher {name}: success {float(out['success'].mean()):.2f}", flush=True)


if __name__ == "__main__":
    main()
