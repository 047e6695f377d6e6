"""Does the student average the teacher's choices? The planner's labels along a student's own flights (issue 11).

    python scripts/label_consistency.py --family wall_gap --episodes 32 [--policy RUN_DIR] [--json F]

Flies ``--episodes`` episodes of the deterministic student (default: the shipped policy) in worlds of a
generalisation family (`quadjax.novel`; ``--seed`` picks them as evaluate.py's seed does) or a named scenario
(``--scenario``), and at every agent step asks the evaluation planner (`quadjax.planner.TEACHERS["full"]`, the
shipped recipe's teacher) for its label in the student's state. Over the steps where the label is large
(|a_teacher| >= 0.3: the teacher wants a detour), separately for episodes the student passes and those it
collides in, it prints:

* the mean |a_teacher| and |a_student|, and the mean cosine between them (also over each episode's first
  FIRST large-label steps: the onset of the detour);
* the mean magnitude ratio |a_student| / |a_teacher|;
* how often the teacher's label direction turns by more than 90 degrees from one large-label step to the next
  (a teacher that flips between two detours gives the student contradictory targets for near-identical
  observations: a mean-squared loss then teaches their mean).
"""

from __future__ import annotations

import argparse
import json

import jax
import jax.numpy as jnp
import numpy as np

import quadjax.env as qenv
from quadjax import novel
from quadjax.planner import TEACHERS, planner_action
from quadjax.policy import load_policy_fn

LARGE = 0.3  # |a_teacher| at and above which the teacher asks for a detour
FIRST = 20  # the first large-label steps of an episode: the onset of the detour


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--family", default="wall_gap", help="a quadjax.novel family (ignored with --scenario)")
    p.add_argument("--scenario", default=None, help="a named scenario instead of a family")
    p.add_argument("--policy", default=None, help="run directory (default: the shipped policy)")
    p.add_argument("--episodes", type=int, default=32)
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--steps", type=int, default=1600, help="agent steps flown per episode at most")
    p.add_argument("--json", default=None)
    args = p.parse_args()
    if not 1 <= args.episodes <= 1024:
        p.error(f"--episodes {args.episodes}: allowed 1..1024")
    _, policy = load_policy_fn(args.policy)
    options = getattr(policy, "env_options", {})
    if args.scenario is None:
        env = qenv.make(novel.family_specs(args.family, args.seed, args.episodes), **options)
    else:
        env = qenv.make(args.scenario, **options)
    params = env.default_params
    teacher = TEACHERS["full"].validate()

    @jax.jit
    def step(keys, states, obs):
        action = jnp.clip(policy(obs, keys[0]), -1.0, 1.0)
        label = jax.vmap(lambda s: planner_action(s, params, teacher))(states)
        out = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))(keys, states, action, params)
        return out, action, label

    keys = jax.random.split(jax.random.PRNGKey(args.seed), args.episodes)
    obs, states = jax.vmap(env.reset_env, in_axes=(0, None))(keys, params)
    alive = np.ones(args.episodes, bool)
    collided = np.zeros(args.episodes, bool)
    records = []  # (episode, student action, teacher label) at every step the episode was alive
    for t in range(args.steps):
        (obs, states, _, terminated, truncated, info), action, label = step(
            jax.random.split(jax.random.fold_in(keys[0], t), args.episodes), states, obs
        )
        a, lab = np.asarray(action), np.asarray(label)
        for i in np.flatnonzero(alive):
            records.append((i, a[i], lab[i]))
        done = np.asarray(terminated | truncated)
        collided |= alive & np.asarray(info["collision"])
        alive &= ~done
        if not alive.any():
            break

    summary = {"policy": args.policy or "shipped", "world": args.scenario or args.family, "seed": args.seed,
               "episodes": args.episodes, "collisions": int(collided.sum())}
    for group, members in (("passed", ~collided), ("collided", collided)):
        rows = [(i, a, lab) for i, a, lab in records if members[i] and np.linalg.norm(lab) >= LARGE]
        if not rows:
            summary[group] = None
            continue
        ta = np.array([np.linalg.norm(lab) for _, _, lab in rows])
        sa = np.array([np.linalg.norm(a) for _, a, _ in rows])
        cos = np.array([a @ lab / max(np.linalg.norm(a) * np.linalg.norm(lab), 1e-9) for _, a, lab in rows])
        flips, pairs, first = 0, 0, []
        for i in np.flatnonzero(members):
            labs = [lab for j, _, lab in rows if j == i]
            first += [c for (j, _, _), c in zip(rows, cos, strict=True) if j == i][:FIRST]
            for u, v in zip(labs[:-1], labs[1:], strict=True):
                pairs += 1
                flips += int(u @ v < 0.0)
        summary[group] = {
            "large_label_steps": len(rows),
            "mean_teacher_norm": float(ta.mean()),
            "mean_student_norm": float(sa.mean()),
            "mean_norm_ratio": float(np.mean(sa / ta)),
            "mean_cosine": float(cos.mean()),
            "mean_cosine_first_steps": float(np.mean(first)),
            "label_flip_rate": flips / max(pairs, 1),
        }
    print(json.dumps(summary, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=2)


if __name__ == "__main__":
    main()
