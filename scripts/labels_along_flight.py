"""The teacher's DAgger labels along a policy's own flight: what distillation asks for in the states the student
actually reaches (issue 11).

    python scripts/labels_along_flight.py --scenario dead_end --teachers full escape --every 10

One episode (``--seed``) of ``--policy`` (default: the shipped student); every ``--every`` agent steps prints
the position, the distance from the x axis, the policy's action and each teacher preset's label in that state;
``--corners [PRESET]`` adds a quadrant teacher's set of acceptable plans (`quadjax.planner.planner_corner_actions`, the
candidate labels of ``bc_candidates``).
"""

from __future__ import annotations

import argparse

import jax
import numpy as np

import quadjax.env as qenv
from quadjax.planner import TEACHERS, planner_action, planner_corner_actions
from quadjax.policy import load_policy_fn


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--scenario", default="dead_end")
    p.add_argument("--policy", default=None, help="run directory (default: the shipped policy)")
    p.add_argument("--teachers", nargs="+", default=["full", "escape"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--every", type=int, default=10)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--corners", nargs="?", const="quadrant", default=None, metavar="PRESET",
                   help="also a quadrant teacher's corner set (default preset: quadrant)")
    args = p.parse_args()
    _, policy = load_policy_fn(args.policy)
    env = qenv.make(args.scenario, **getattr(policy, "env_options", {}))  # e.g. the spherical action
    params = env.default_params
    step, reset = jax.jit(env.step_env), jax.jit(env.reset_env)
    def teacher(preset):
        return jax.jit(lambda s: planner_action(s, params, preset))

    labels = {name: teacher(TEACHERS[name].validate()) for name in args.teachers}
    if args.corners:
        quadrant = TEACHERS[args.corners].validate()
        labels[f"corners({args.corners})"] = jax.jit(lambda s: planner_corner_actions(s, params, quadrant))
    act = jax.jit(lambda o, k: policy(jax.tree.map(lambda x: x[None], o), k)[0])
    key = jax.random.PRNGKey(args.seed)
    obs, state = reset(key, params)
    for t in range(args.steps):
        key, k_act, k_env = jax.random.split(key, 3)
        a = act(obs, k_act)
        if t % args.every == 0:
            q = np.asarray(state.quad)
            taught = "  ".join(f"{n} {np.asarray(f(state)).round(2).tolist()}" for n, f in labels.items())
            print(f"t {t:4d}  x {q[0]:6.1f}  off-axis {np.hypot(q[1], q[2]):4.1f} m  policy {np.asarray(a).round(2)}"
                  f"  {taught}")
        obs, state, _, term, trunc, info = step(k_env, state, a, params)
        if bool(term | trunc):
            end = [k for k in ("success", "collision", "timeout") if bool(info[k])]
            print(f"episode ended at step {t}: {', '.join(end) or 'diverged'}")
            break


if __name__ == "__main__":
    main()
