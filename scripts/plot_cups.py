"""The cup training worlds seen along the path (its n/b plane at the midpoint), with the action's reach.

    python scripts/plot_cups.py --out docs/figures/cups_along_path.png

Each sphere is drawn with its radius (dark) and its radius + the 1 m safety radius (light: where the
quadcopter's centre collides); the dashed square is the action's reach (+-10 m in n and b), its corners
(14.1 m) the only way past a `train_deep_cups` cup. Spheres are projected along the tangent, so the view shows
what blocks a straight flight at a fixed lateral offset (behind one another, spheres overlap).
"""

from __future__ import annotations

import argparse

import jax
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from quadjax.sim import path as qpath  # noqa: E402
from quadjax.worlds import scenarios as qscen  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--kinds", nargs="+", default=["train_cups", "train_deep_cups"])
    p.add_argument("--worlds", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="docs/figures/cups_along_path.png")
    args = p.parse_args()
    fig, axes = plt.subplots(len(args.kinds), args.worlds, figsize=(3.6 * args.worlds, 3.8 * len(args.kinds)),
                             squeeze=False)
    for row, kind in zip(axes, args.kinds, strict=True):
        spec = qscen.named_spec(kind)
        keys = jax.random.split(jax.random.key(args.seed), args.worlds)
        worlds = jax.vmap(qscen.generate_world, in_axes=(0, None))(keys, spec)
        for k, ax in enumerate(row):
            w = jax.tree.map(lambda x: x[k], worlds)  # noqa: B023
            mid, tan, n, b = (np.asarray(v, np.float64) for v in qpath.frame(w.path, 0.5 * w.path.length))
            mask = np.asarray(w.mask)
            rel = np.asarray(w.centers, np.float64)[mask] - mid
            radii = np.asarray(w.radii, np.float64)[mask]
            depth = rel @ tan
            for (x, y), r, d in sorted(zip(rel @ np.stack([n, b], 1), radii, depth, strict=True), key=lambda t: -t[2]):
                if abs(d) > 30.0:  # spheres far along the path (the random ones) are left out
                    continue
                ax.add_patch(plt.Circle((x, y), r + 1.0, color="tab:red", alpha=0.18, lw=0))
                ax.add_patch(plt.Circle((x, y), r, color="tab:red", alpha=0.55, lw=0.5, ec="k"))
            ax.add_patch(plt.Rectangle((-10, -10), 20, 20, fill=False, ls="--", ec="k", lw=1))
            ax.plot([-10, 10, 10, -10], [-10, -10, 10, 10], "o", color="tab:green", ms=5)
            ax.plot(0, 0, "+", color="k", ms=10)
            ax.set_xlim(-16, 16)
            ax.set_ylim(-16, 16)
            ax.set_aspect("equal")
            ax.set_title(f"{kind} world {k}", fontsize=9)
            ax.set_xlabel("n [m]")
            ax.set_ylabel("b [m]")
    fig.suptitle("Training worlds seen along the path (dark: sphere, light: + 1 m safety; dashed: action reach, "
                 "green: its corners)", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(args.out)


if __name__ == "__main__":
    main()
