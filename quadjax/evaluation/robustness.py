"""The robustness suite (``evaluate.py --suite robustness``): success against the level of each perturbation.

Each perturbation of `quadjax.worlds.perturb` gets levels from off to severe; every (kind, level) is evaluated
on the intermediate and the expert worlds, and the wind also on the obstacle-free beginner world (the controller's
own test, thesis Table 4.1). Levels are fixed values (low = high), except model mismatch, whose scales are drawn
per episode within +-x of nominal. "off" is one row per world, shared by all kinds. All rows use one compiled
program per obstacle capacity: the perturbations are values of the env params. Rows are named
``<world>/<kind>=<level>`` (``expert/wind=4``) and ``<world>/off``.

| kind | what varies | levels (intermediate, expert) | beginner |
|---|---|---|---|
| ``lidar_noise`` | Gaussian range noise sigma [m] | 0, 0.25, 0.5, 1.0 | |
| ``lidar_dropout`` | probability a ray returns nothing | 0, 0.1, 0.25, 0.5 | |
| ``wind`` | mean wind [m/s], random direction (gusts sigma = half of it, tau 2 s) | 0, 1-4, 6, 8 | 0, 2, 4, 6, 8 |
| ``mismatch`` | mass, inertia, drag, thrust limits, each within +-x of nominal | 0, 0.1, 0.2, 0.3 | |
| ``moving`` | sphere speed [m/s], random direction per sphere | 0, 0.5, 1, 2 | |
| ``crossing`` | speed [m/s] of spheres crossing the path, timed to meet the quadcopter | 0, 0.5, 1, 2 | |

A row's episodes draw from the evaluation seed plus the row's index in the suite (``evaluate.py``), so rows added
later (`ADDED`: the beginner world, wind 4-8 m/s) come after the first version's rows (`WORLDS` x `LEVELS`),
which keep their indices and their numbers.

``moving`` mostly carries the spheres off the path (an easier world); ``crossing`` is the moving-obstacle family
proper: each sphere comes from the side and is where the world put it when the quadcopter, progressing at
``Perturbations.sphere_cross_eta_mps``, gets there (`quadjax.worlds.perturb.crossing`).
"""

from __future__ import annotations

from quadjax.worlds.perturb import Perturbations

WORLDS = ("intermediate", "expert")
LEVELS: dict[str, tuple[float, ...]] = {
    "lidar_noise": (0.0, 0.25, 0.5, 1.0),
    "lidar_dropout": (0.0, 0.1, 0.25, 0.5),
    "wind": (0.0, 1.0, 2.0, 3.0),
    "mismatch": (0.0, 0.1, 0.2, 0.3),
    "moving": (0.0, 0.5, 1.0, 2.0),
    "crossing": (0.0, 0.5, 1.0, 2.0),
}
UNITS = {"lidar_noise": "sigma [m]", "lidar_dropout": "dropout probability", "wind": "mean wind [m/s]",
         "mismatch": "model error +-", "moving": "sphere speed [m/s]",
         "crossing": "crossing speed [m/s]"}


def perturbation(kind: str, level: float) -> Perturbations:
    """The `Perturbations` of one (kind, level) of the suite."""
    x = float(level)
    if kind == "lidar_noise":
        return Perturbations.create(lidar_noise_m=x)
    if kind == "lidar_dropout":
        return Perturbations.create(lidar_dropout=x)
    if kind == "wind":
        return Perturbations.create(wind_mps=x, gust_mps=x / 2)
    if kind == "mismatch":
        r = (1.0 - x, 1.0 + x)
        return Perturbations.create(mass_scale=r, inertia_scale=r, drag_scale=r, thrust_scale=r)
    if kind == "moving":
        return Perturbations.create(sphere_speed_mps=x)
    if kind == "crossing":
        return Perturbations.create(sphere_cross_mps=x)
    raise ValueError(f"unknown robustness kind {kind!r}; known: {', '.join(LEVELS)}")


#: Rows added after the suite's first version, appended after its rows: world -> kind -> levels (without 0).
ADDED: dict[str, dict[str, tuple[float, ...]]] = {
    "beginner": {"wind": (2.0, 4.0, 6.0, 8.0)},  # the controller alone, on the obstacle-free path
    "intermediate": {"wind": (4.0, 6.0, 8.0)},
    "expert": {"wind": (4.0, 6.0, 8.0)},
}
#: Every world of the suite, in the order of the figure's rows.
SUITE_WORLDS = (*WORLDS, *(w for w in ADDED if w not in WORLDS))


def world_levels(world: str) -> dict[str, tuple[float, ...]]:
    """Every kind's levels on ``world``, 0 (off) first, sorted (`LEVELS` and `ADDED`)."""
    base = LEVELS if world in WORLDS else {}
    kinds = {**{k: set(v) for k, v in base.items()}}
    for kind, levels in ADDED.get(world, {}).items():
        kinds.setdefault(kind, {0.0}).update(levels)
    return {k: tuple(sorted(v)) for k, v in kinds.items()}


def rows() -> list[tuple[str, str, float, str]]:
    """``(row name, kind, level, world)`` of the suite: for each of `WORLDS`, "off" then every other level of
    `LEVELS`; then the `ADDED` rows ("off" first for a world new to the suite)."""
    out = []
    for world in WORLDS:
        out.append((f"{world}/off", "off", 0.0, world))
        for kind, levels in LEVELS.items():
            out += [(f"{world}/{kind}={level:g}", kind, level, world) for level in levels[1:]]
    for world, kinds in ADDED.items():
        if world not in WORLDS:
            out.append((f"{world}/off", "off", 0.0, world))
        for kind, levels in kinds.items():
            out += [(f"{world}/{kind}={level:g}", kind, level, world) for level in levels]
    return out


def row_perturbation(kind: str, level: float) -> Perturbations:
    return Perturbations() if kind == "off" else perturbation(kind, level)


def success_by_row(policy_rows: list[dict]) -> dict[str, list[float]]:
    """Success [%] of every row name, one value per evaluation (several files of one policy: evaluation seeds,
    or training seeds of one recipe)."""
    out: dict[str, list[float]] = {}
    for r in policy_rows:
        out.setdefault(r["scenario"], []).append(100.0 * r["success_rate"])
    return out


def plot(results: dict[str, list[dict]], path, title: str = "robustness") -> None:
    """Success against level, one panel per kind and world, one line per policy. ``results``: policy name ->
    the ``rows`` of its ``evaluate.py --suite robustness --json`` file(s). Where a policy has several
    evaluations of a row (evaluation seeds, training seeds) the line is their mean and the bar their range. The
    beginner world gets a row of panels only where some result has one of its rows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = {r["scenario"] for policy_rows in results.values() for r in policy_rows}
    worlds = [w for w in SUITE_WORLDS if w in WORLDS or any(n.startswith(f"{w}/") for n in names)]
    kinds = list(LEVELS)
    fig, axes = plt.subplots(len(worlds), len(kinds), figsize=(3.2 * len(kinds), 3.0 * len(worlds)),
                             sharey=True, squeeze=False)
    for n, (policy, policy_rows) in enumerate(results.items()):
        by_name = success_by_row(policy_rows)
        shift = 0.012 * (n - (len(results) - 1) / 2)  # lines side by side where they overlap
        for i, world in enumerate(worlds):
            for j, kind in enumerate(kinds):
                levels = world_levels(world).get(kind)
                if levels is None:
                    continue
                xs, ys, lo, hi = [], [], [], []
                for level in levels:
                    name = f"{world}/off" if level == levels[0] else f"{world}/{kind}={level:g}"
                    if name in by_name:
                        v = np.asarray(by_name[name])
                        xs.append(level + shift * (levels[-1] - levels[0]))
                        ys.append(v.mean())
                        lo.append(v.mean() - v.min())
                        hi.append(v.max() - v.mean())
                label = policy if (i, j) == (0, 0) else None
                axes[i, j].errorbar(xs, ys, yerr=[lo, hi], marker="o", ms=4, capsize=2, label=label,
                                    color=f"C{n}")
    for i, world in enumerate(worlds):
        for j, kind in enumerate(kinds):
            ax = axes[i, j]
            levels = world_levels(world).get(kind)
            if levels is None:
                ax.set_axis_off()
                continue
            pad = 0.06 * (levels[-1] - levels[0])
            ax.set_xlim(levels[0] - pad, levels[-1] + pad)
            ax.set_xticks(levels)
            ax.set_title(f"{world}: {kind}", fontsize=9)
            ax.set_xlabel(UNITS[kind], fontsize=8)
            ax.set_ylim(-3, 103)
            ax.grid(alpha=0.3)
        axes[i, 0].set_ylabel("success [%]")
    fig.legend(loc="lower center", ncol=max(1, len(results)), fontsize=8, frameon=False)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
