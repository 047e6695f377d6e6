"""How much imprecision a teacher's plans tolerate: each planner preset flown with its action scaled down (a
student that under-reacts) and/or Gaussian noise added (one that imitates it to a given error), on novel
world families.

    python scripts/teacher_margin.py --teachers full deficit --families forest wall_gap --noise 0 --scale 1 0.5

Prints, per (teacher, family, noise, scale): success rate and the mean over episodes of the smallest clearance
(distance to the nearest sphere surface minus the safety radius) the quadcopter kept. JSON with --json.
"""

from __future__ import annotations

import argparse
import itertools
import json

import jax
import jax.numpy as jnp
import numpy as np

import quadjax.env as qenv
from quadjax import novel
from quadjax.planner import TEACHERS, make_planner_policy
from quadjax.rollout import rollout


def noisy_planner(name: str, sigma: float, scale: float = 1.0):
    planner = make_planner_policy(TEACHERS[name])

    def policy(obs, key, states, params):
        a = scale * planner(obs, key, states, params)
        return jnp.clip(a + sigma * jax.random.normal(key, a.shape), -1.0, 1.0)

    policy.privileged = True  # type: ignore[attr-defined]
    return policy


def min_clearance(traj, safety_m: float) -> np.ndarray:
    quad, valid = np.asarray(traj.quad), np.asarray(traj.valid)
    c, r, m = (np.asarray(x) for x in (traj.world.centers, traj.world.radii, traj.world.mask))
    d = np.linalg.norm(quad[:, :, None, 0:3] - c[:, None], axis=-1) - r[:, None] - safety_m
    d = np.where(m[:, None], d, np.inf).min(-1)
    return np.where(valid, d, np.inf).min(-1)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--teachers", nargs="+", default=["full", "deficit"])
    p.add_argument("--families", nargs="+", default=["forest", "wall_gap"])
    p.add_argument("--noise", nargs="+", type=float, default=[0.0, 0.2])
    p.add_argument("--scale", nargs="+", type=float, default=[1.0],
                   help="the action multiplied by this (< 1: a student that under-reacts)")
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--json")
    args = p.parse_args()
    rows = []
    for fam in args.families:
        params = novel.family_params(fam, args.seed, count=args.episodes)
        env = qenv.QuadEnv(params)
        for name in args.teachers:
            for sigma, scale in itertools.product(args.noise, args.scale):
                traj = rollout(env, noisy_planner(name, sigma, scale), jax.random.PRNGKey(args.seed), args.episodes,
                               3000, params)
                clear = min_clearance(traj, float(params.safety_radius_m))
                row = dict(teacher=name, family=fam, noise=sigma, scale=scale, success=float(np.mean(traj.success)),
                           mean_min_clearance_m=float(np.mean(clear)))
                rows.append(row)
                print(json.dumps(row), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
