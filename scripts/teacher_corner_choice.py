"""Which way round does a teacher take a concave obstacle? The spread of its choice over worlds (issue 11).

    python scripts/teacher_corner_choice.py --scenario train_shells --teachers full consistent --episodes 64

Each teacher preset (`quadjax.planner.TEACHERS`) flies ``--episodes`` worlds of ``--scenario`` itself. For every
episode the quadcopter's largest displacement from the path is taken in the path's world-anchored lateral frame
(h = left, v = up, `quadjax.path.lateral_frame`) and binned by quadrant (left/right x up/down). A teacher
whose quadrant is spread evenly over worlds that look alike to the LiDAR gives a student regressing on its
labels four contradictory targets, whose mean is the path itself: the student commands a fraction of the
detour. Prints the success rate, the quadrant counts and their entropy (bits; 2 = uniform over the four).
"""

from __future__ import annotations

import argparse
import json

import jax
import jax.numpy as jnp
import numpy as np

import quadjax.env as qenv
from quadjax import path as qpath
from quadjax.evaluation import freeze_finished
from quadjax.path import lateral_frame
from quadjax.planner import TEACHERS, plan_actions


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default="train_shells")
    p.add_argument("--teachers", nargs="+", default=["full", "consistent"])
    p.add_argument("--episodes", type=int, default=64)
    p.add_argument("--steps", type=int, default=2600, help="agent steps flown per episode at most")
    p.add_argument("--seed", type=int, default=777)
    p.add_argument("--json", default=None)
    args = p.parse_args()
    if not 1 <= args.episodes <= 4096:
        p.error(f"--episodes {args.episodes}: allowed 1..4096")
    for name in args.teachers:
        if name not in TEACHERS:
            p.error(f"--teachers {name!r}: allowed {', '.join(TEACHERS)}")
    env = qenv.make(args.scenario)
    params = env.default_params
    keys = jax.random.split(jax.random.PRNGKey(args.seed), args.episodes)

    def lateral(state):
        p0, tan, _, _ = qpath.frame(state.world.path, state.u_path)
        h, v = lateral_frame(tan)
        d = state.quad[0:3] - p0
        return jnp.stack([d @ h, d @ v])

    def fly(teacher):
        def run(keys):
            _, states = jax.vmap(env.reset_env, in_axes=(0, None))(keys, params)

            def body(carry, key):
                states, done, best, success = carry
                actions = plan_actions(states, params, teacher)
                step_keys = jax.random.split(key, args.episodes)
                _, nxt, _, term, trunc, info = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))(
                    step_keys, states, actions, params)
                lat = jax.vmap(lateral)(nxt)
                larger = (jnp.linalg.norm(lat, axis=-1) > jnp.linalg.norm(best, axis=-1)) & ~done
                best = jnp.where(larger[:, None], lat, best)
                success = success | (~done & info["success"])
                done = done | term | trunc
                states = freeze_finished(done, states, nxt)
                return (states, done, best, success), None

            n = args.episodes
            init = (states, jnp.zeros(n, bool), jnp.zeros((n, 2)), jnp.zeros(n, bool))
            (_, done, best, success), _ = jax.lax.scan(body, init, jax.random.split(keys[0], args.steps))
            return done, best, success

        return jax.jit(run)

    out = {}
    for name in args.teachers:
        done, best, success = jax.device_get(fly(TEACHERS[name].validate())(keys))
        far = np.linalg.norm(best, axis=-1) > 2.0  # episodes with a detour
        left, up = best[:, 0] > 0, best[:, 1] > 0
        quad = {f"{'left' if h else 'right'}/{'up' if v else 'down'}": int(np.sum(far & (left == h) & (up == v)))
                for h in (True, False) for v in (True, False)}
        counts = np.array(list(quad.values()), float)
        prob = counts / max(counts.sum(), 1.0)
        entropy = float(-(prob[prob > 0] * np.log2(prob[prob > 0])).sum())
        out[name] = {"success": float(success.mean()), "finished": float(done.mean()),
                     "detours": int(far.sum()), "quadrants": quad, "entropy_bits": entropy,
                     "mean_max_displacement_m": float(np.linalg.norm(best, axis=-1)[far].mean()) if far.any() else 0.0}
        print(f"{args.scenario} {name}: finished {out[name]['finished']:.2f}, success {out[name]['success']:.2f}, "
              f"detours {int(far.sum())}/{args.episodes}, "
              f"quadrants {quad}, entropy {entropy:.2f} bits", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"scenario": args.scenario, "episodes": args.episodes, "seed": args.seed, "teachers": out},
                      f, indent=2)


if __name__ == "__main__":
    main()
