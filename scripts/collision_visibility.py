"""When did the LiDAR first see the sphere a policy collided with? (novel world families, issue 11.)

    python scripts/collision_visibility.py --family forest --episodes 40 [--policy RUN_DIR]

For every collided episode: the sphere hit (the one nearest the last state), in how many of the last
``--window`` agent steps at least one LiDAR ray hit it (`quadjax.lidar.visible_spheres`), and its surface
distance when it was first seen inside the window. A sphere seen for the whole window was a decision error;
one first seen a few metres before the collision a perception limit (the scan's 24-degree azimuth spacing
hits a sphere of radius r reliably only within about r / sin(12 deg)).
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import numpy as np

import quadjax.env as qenv
from quadjax import lidar as qlidar
from quadjax import novel
from quadjax.policy import load_policy_fn
from quadjax.rollout import rollout


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--family", default="forest", choices=sorted(novel.GENERATORS))
    p.add_argument("--policy", default=None, help="run directory (default: the shipped policy)")
    p.add_argument("--episodes", type=int, default=40)
    p.add_argument("--window", type=int, default=60)
    p.add_argument("--seed", type=int, default=12345)
    args = p.parse_args()
    params = novel.family_params(args.family, args.seed, count=args.episodes)
    env = qenv.QuadEnv(params)
    _, policy = load_policy_fn(args.policy)
    traj = rollout(env, policy, jax.random.PRNGKey(args.seed), args.episodes, 3000, params)
    quad, valid = np.asarray(traj.quad), np.asarray(traj.valid)
    c, r, m = (np.asarray(x) for x in (traj.world.centers, traj.world.radii, traj.world.mask))
    visible = jax.jit(jax.vmap(
        lambda pos, att, cc, rr, mm: qlidar.visible_spheres(pos, att, cc, rr, mm, float(params.lidar_range_m)),
        in_axes=(0, 0, None, None, None)))
    print(f"success {float(np.mean(traj.success)):.2f}, collision {float(np.mean(traj.collision)):.2f}")
    whole = 0
    for i in np.flatnonzero(np.asarray(traj.collision)):
        end = int(valid[i].sum())
        d = np.where(m[i], np.linalg.norm(c[i] - quad[i, end - 1, :3], axis=1) - r[i], np.inf)
        k = int(np.argmin(d))
        lo = max(0, end - args.window)
        seen = np.asarray(visible(jnp.asarray(quad[i, lo:end, :3]), jnp.asarray(quad[i, lo:end, 3:6]),
                                  c[i], r[i], m[i]))[:, k]
        dist = np.linalg.norm(quad[i, lo:end, :3] - c[i, k], axis=1) - r[i, k]
        first = int(np.argmax(seen)) if seen.any() else None
        whole += int(seen.all())
        when = "never" if first is None else f"{end - lo - first} steps before, at {dist[first]:.1f} m"
        print(f"episode {i}: sphere r = {r[i, k]:.2f} m, seen in {int(seen.sum())}/{end - lo} of the last steps, "
              f"first {when}: {''.join('x' if s else '.' for s in seen)}")
    print(f"{whole} of {int(np.sum(traj.collision))} collisions with a sphere seen over the whole window")


if __name__ == "__main__":
    main()
