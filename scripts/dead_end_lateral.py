"""Distance from the path axis along the dead-end (thesis Table 4.3's half-shell) for up to three policies.

    python scripts/dead_end_lateral.py shipped runs/cups_bias planner --out docs/figures/dead_end_lateral.png

Prints each episode's largest |action| and lateral distance; the figure shows the shell (+ safety radius) and
the corner of the action square (14.1 m), the only way round it.
"""

from __future__ import annotations

import argparse

import jax
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import quadjax.env as qenv  # noqa: E402
from quadjax.policy import load_policy_fn  # noqa: E402
from quadjax.rollout import rollout  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("policies", nargs="+", help="'shipped', 'planner', 'reactive' or a run directory")
    p.add_argument("--episodes", type=int, default=6)
    p.add_argument("--out", default="docs/figures/dead_end_lateral.png")
    args = p.parse_args()
    fig, axes = plt.subplots(1, len(args.policies), figsize=(6 * len(args.policies), 4.5), squeeze=False)
    for ax, spec in zip(axes[0], args.policies, strict=True):
        _, policy = load_policy_fn(None if spec == "shipped" else spec)
        env = qenv.make("dead_end", **getattr(policy, "env_options", {}))  # e.g. a spherical policy's action
        traj = rollout(env, policy, jax.random.PRNGKey(5), args.episodes, 1000)
        quad, valid, act = np.asarray(traj.quad), np.asarray(traj.valid), np.asarray(traj.actions)
        for i in range(args.episodes):
            x, lat = quad[i, valid[i], 0], np.hypot(quad[i, valid[i], 1], quad[i, valid[i], 2])
            end = "success" if traj.success[i] else "collision" if traj.collision[i] else "running"
            ax.plot(x, lat, lw=1, label=f"episode {i}: {end}")
            print(f"{spec} episode {i}: max |a| {np.abs(act[i, valid[i]]).max(0).round(2)}, "
                  f"max lateral {lat.max():.1f} m, {end}")
        th = np.linspace(0, np.pi / 2, 60)
        for radius, label in ((12.745, "shell (outer, inner) + safety radius"), (7.255, None)):
            ax.plot(45 + radius * np.cos(th), radius * np.sin(th), "k--", label=label)
        ax.axhline(np.sqrt(2) * 10, color="gray", ls=":", label="action corner (14.1 m)")
        top = max(16.0, float(np.hypot(quad[..., 1], quad[..., 2])[valid].max()) + 1.0)
        ax.set(title=spec, xlabel="x [m]", ylabel="distance from the path axis [m]", xlim=(0, 80), ylim=(0, top))
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
