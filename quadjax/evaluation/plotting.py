"""Figures in the style of thesis Figures 4.1-4.4 and an animated flight with its LiDAR image.

- `plot_world_3d` / `plot_world_top`: path, spheres drawn as spheres, trajectories coloured by outcome,
  start and goal marked, equal axis scaling.
- `scenario_figures`: roll out a few episodes of a policy and save ``<name>_3d.png`` and ``<name>_top.png``.
- `flight_animation`: an animated GIF of one flight (top-down view and the 15 x 15 LiDAR image).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from quadjax.env.core import QuadEnv  # noqa: E402
from quadjax.evaluation.episodes import PolicyFn, episode_step_limit  # noqa: E402
from quadjax.evaluation.rollout import Trajectory, rollout  # noqa: E402
from quadjax.sim import lidar as qlidar  # noqa: E402
from quadjax.sim import path as qpath  # noqa: E402

OUTCOME_COLORS = {"success": "tab:green", "collision": "tab:red", "timeout": "tab:orange"}


def _episode(traj: Trajectory, i: int):
    valid = np.asarray(traj.valid[i])
    pos = np.concatenate([np.asarray(traj.start[i, None, 0:3]), np.asarray(traj.quad[i, valid, 0:3])])
    if bool(traj.success[i]):
        outcome = "success"
    elif bool(traj.collision[i]):
        outcome = "collision"
    else:
        outcome = "timeout"
    return pos, outcome


def _world(traj: Trajectory, i: int):
    w = jax.tree.map(lambda x: jnp.asarray(x[i]), traj.world)
    us = np.linspace(0.0, float(w.path.length), 600)
    pts = np.asarray(jax.vmap(lambda s: qpath.evaluate(w.path, s)[0])(jnp.asarray(us)))
    mask = np.asarray(w.mask)
    centers, radii = np.asarray(w.centers)[mask], np.asarray(w.radii)[mask]
    n = int(w.path.num_waypoints)
    return pts, np.asarray(w.path.waypoints[:n]), centers, radii


def _set_equal_3d(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(0), pts.max(0)
    mid, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1.0)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))


def plot_world_3d(traj: Trajectory, episodes: list[int], title: str, ax=None):
    """3-D view of the world of ``episodes[0]`` with the given episodes' trajectories."""
    fig = None
    if ax is None:
        fig = plt.figure(figsize=(8, 7))
        ax = fig.add_subplot(projection="3d")
    pts, wps, centers, radii = _world(traj, episodes[0])
    ax.plot(*pts.T, color="k", lw=1.2, ls="--", label="path")
    ax.scatter(*wps.T, color="k", s=8)
    uu, vv = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
    for c, r in zip(centers, radii, strict=True):
        ax.plot_surface(
            c[0] + r * np.cos(uu) * np.sin(vv), c[1] + r * np.sin(uu) * np.sin(vv), c[2] + r * np.cos(vv),
            color="tab:gray", alpha=0.35, linewidth=0,
        )
    extent = [pts, centers + radii[:, None], centers - radii[:, None]] if len(radii) else [pts]
    seen = set()
    for i in episodes:
        pos, outcome = _episode(traj, i)
        ax.plot(*pos.T, color=OUTCOME_COLORS[outcome], lw=1.5, label=None if outcome in seen else outcome)
        seen.add(outcome)
        ax.scatter(*pos[0], color="tab:blue", marker="o", s=25)
        extent.append(pos)
    ax.scatter(*wps[0], color="tab:blue", marker="o", s=40, label="start")
    ax.scatter(*wps[-1], color="gold", edgecolor="k", marker="*", s=200, label="goal")
    _set_equal_3d(ax, np.concatenate(extent))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    return fig


def plot_world_top(traj: Trajectory, episodes: list[int], title: str, ax=None):
    """Top-down (x-y) view; spheres drawn as their horizontal great circles."""
    fig = None
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 7))
    pts, wps, centers, radii = _world(traj, episodes[0])
    ax.plot(pts[:, 0], pts[:, 1], "k--", lw=1.2, label="path")
    for c, r in zip(centers, radii, strict=True):
        ax.add_patch(plt.Circle((c[0], c[1]), r, color="tab:gray", alpha=0.35))
    seen = set()
    for i in episodes:
        pos, outcome = _episode(traj, i)
        ax.plot(pos[:, 0], pos[:, 1], color=OUTCOME_COLORS[outcome], lw=1.5, label=None if outcome in seen else outcome)
        seen.add(outcome)
    ax.plot(*wps[0, :2], "o", color="tab:blue", label="start")
    ax.plot(*wps[-1, :2], "*", color="gold", mec="k", ms=16, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def _max_steps(env: QuadEnv) -> int:
    return int(episode_step_limit(env.default_params))


def scenario_figures(
    env: QuadEnv, policy: PolicyFn, out_dir: Path, name: str, seed: int = 0, episodes: int = 5
) -> list[Path]:
    """Save ``<name>_3d.png`` and ``<name>_top.png`` for a few episodes of ``policy``.

    Fixed worlds (helix, dead_end, vertical, horizontal, custom) show all episodes in the one world; random
    worlds show the first episode's world and trajectory.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    traj = jax.device_get(rollout(env, policy, jax.random.PRNGKey(seed), episodes, _max_steps(env)))
    random_world = bool(np.asarray(env.default_params.scenarios.random_path).any())
    shown = [0] if random_world else list(range(episodes))
    outcomes = ", ".join(_episode(traj, i)[1] for i in shown)
    files = []
    for kind, fn in (("3d", plot_world_3d), ("top", plot_world_top)):
        fig = fn(traj, shown, f"{name} ({outcomes})")
        f = out_dir / f"{name}_{kind}.png"
        fig.savefig(f, dpi=110, bbox_inches="tight")
        plt.close(fig)
        files.append(f)
    return files


def flight_animation(
    env: QuadEnv, policy: PolicyFn, out_dir: Path, seed: int = 0, frames: int = 60, name: str | None = None,
    episodes: int = 5,
) -> Path:
    """Animated GIF of one flight: top-down view (left) and the LiDAR closeness image (right).

    The flight is episode 0 of a batch of ``episodes`` (the same episode for any batch size: keys are split
    prefix-stably), so with the default 5 it is the rollout program `scenario_figures` compiles, not another.
    """
    from PIL import Image

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    name = name or (env.scenario_names[0] if env.scenario_names else "flight")
    traj = jax.device_get(rollout(env, policy, jax.random.PRNGKey(seed), episodes, _max_steps(env)))
    pos, outcome = _episode(traj, 0)
    steps = len(pos) - 1
    idx = np.unique(np.linspace(0, max(steps - 1, 0), frames).astype(int))
    pts, wps, centers, radii = _world(traj, 0)
    el, az = qlidar.ray_angles_deg()

    fig, (ax, axl) = plt.subplots(1, 2, figsize=(11, 5), gridspec_kw={"width_ratios": [1.2, 1]})
    ax.plot(pts[:, 0], pts[:, 1], "k--", lw=1)
    for c, r in zip(centers, radii, strict=True):
        ax.add_patch(plt.Circle((c[0], c[1]), r, color="tab:gray", alpha=0.35))
    ax.plot(*wps[-1, :2], "*", color="gold", mec="k", ms=14)
    (line,) = ax.plot([], [], color=OUTCOME_COLORS[outcome], lw=1.5)
    (dot,) = ax.plot([], [], "o", color="tab:blue")
    extent = [pts[:, :2], pos[:, :2], (centers + radii[:, None])[:, :2], (centers - radii[:, None])[:, :2]]
    allp = np.concatenate(extent)
    lo, hi = allp.min(0) - 5, allp.max(0) + 5
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    img = axl.imshow(
        np.zeros((qlidar.NUM_ELEVATION, qlidar.NUM_AZIMUTH)), vmin=0, vmax=1, cmap="inferno", origin="lower",
        aspect="auto",
        extent=(az[0] - 12, az[-1] + 12, el[0] - 6.4, el[-1] + 6.4),
    )
    axl.set_xlabel("azimuth [deg] (0 = heading)")
    axl.set_ylabel("elevation [deg]")
    fig.colorbar(img, ax=axl, label="closeness")
    title = fig.suptitle("")

    def update(k):
        i = idx[k]
        line.set_data(pos[: i + 2, 0], pos[: i + 2, 1])
        dot.set_data([pos[i + 1, 0]], [pos[i + 1, 1]])
        img.set_data(np.asarray(traj.lidar[0, i]))
        title.set_text(f"{name}: t = {0.1 * (i + 1):.1f} s, outcome: {outcome}")

    # The static parts (axes, path, spheres, colour bar) are drawn once; each frame restores them and draws only
    # the four moving artists over them (matplotlib's animation writers redraw the whole figure every frame,
    # ~0.25 s a frame here).
    moving = (line, dot, img, title)
    for artist in moving:
        artist.set_animated(True)
    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)
    frames = []
    for k in range(len(idx)):
        update(k)
        fig.canvas.restore_region(background)
        for artist in moving:
            fig.draw_artist(artist)
        rgba = np.asarray(fig.canvas.buffer_rgba())
        frames.append(Image.fromarray(rgba[..., :3].copy()))
    plt.close(fig)
    f = out_dir / f"{name}_flight.gif"
    frames[0].save(f, save_all=True, append_images=frames[1:], duration=100, loop=0)
    return f


# ---------------------------------------------------------------------------------------------------------
# Learning curves of a training run (metrics.jsonl rows)
# ---------------------------------------------------------------------------------------------------------
def _rolling(xs, ws, window: int):
    """Episode-count-weighted rolling mean of per-update values (None where nothing finished)."""
    out, num, den = [], [], []
    for x, w in zip(xs, ws, strict=True):
        ok = x is not None and w
        num.append(x * w if ok else 0.0)
        den.append(w if ok else 0.0)
        n, d = sum(num[-window:]), sum(den[-window:])
        out.append(n / d if d > 0 else float("nan"))
    return out


def _steps_axes(axes, last_step: float) -> None:
    """Every panel on the same agent-step range, ticks as 200k / 1.5M (plain integers overlap)."""
    from matplotlib.ticker import EngFormatter, MaxNLocator

    for ax in axes.flat:
        ax.set_xlim(0, max(last_step, 1))
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))


def plot_learning_curve(rows: list[dict], path: Path, title: str = "") -> None:
    """The six panels of a training run from its metrics rows (`quadjax.training.run.read_metrics`)."""
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5), constrained_layout=True)
    if not rows:
        fig.savefig(path)
        plt.close(fig)
        return
    steps = [r["agent_steps"] for r in rows]
    eps = [r.get("episodes") or 0 for r in rows]
    window = max(1, len(rows) // 25)

    def series(key):
        return [r.get(key) for r in rows]

    def nanlist(xs):
        return [float("nan") if x is None else x for x in xs]

    ax = axes[0, 0]
    ax.scatter(steps, nanlist(series("episode_return")), s=6, alpha=0.35, label="per update")
    ax.plot(steps, _rolling(series("episode_return"), eps, window), lw=2, label=f"rolling ({window} updates)")
    ax.set(title="episode return", xlabel="agent steps")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    for key, colour in (("success_rate", "tab:green"), ("collision_rate", "tab:red"), ("timeout_rate", "tab:gray")):
        ax.plot(steps, _rolling(series(key), eps, window), color=colour, lw=2, label=key.replace("_rate", ""))
    evals = [r for r in rows if r.get("eval_success_rate") is not None]
    if evals:
        for key, colour in (("eval_success_rate", "tab:green"), ("eval_collision_rate", "tab:red")):
            ax.plot([r["agent_steps"] for r in evals], [r[key] for r in evals], "o--", color=colour, ms=4,
                    label=key.replace("_rate", "").replace("_", " ") + " (deterministic)")
    ax.set(title="episode outcomes (training rollouts; o: evaluation)", xlabel="agent steps", ylim=(-0.02, 1.02))
    ax.legend(fontsize=8)
    ax = axes[0, 2]
    ax.plot(steps, nanlist(series("reward_mean")), lw=1)
    ax.set(title="mean reward per agent step (rollouts)", xlabel="agent steps")
    ax = axes[1, 0]
    ax.plot(steps, _rolling(series("ape_m"), eps, window), lw=2, label="APE [m]")
    ax.plot(steps, [10 * p for p in _rolling(series("progression"), eps, window)], lw=2, label="10 x progression")
    ax.set(title="path error and progression", xlabel="agent steps")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    ax.semilogy(steps, nanlist(series("loss_value")), lw=1, label="value loss")
    ax.set(title="value loss", xlabel="agent steps")
    ax = axes[1, 2]
    ax.plot(steps, nanlist(series("loss_entropy")), lw=1, label="entropy")
    ax.plot(steps, nanlist(series("action_std")), lw=1, label="action std")
    ax.plot(steps, [100 * (x or 0) for x in series("loss_approx_kl")], lw=1, label="100 x approx KL")
    ax.set(title="policy", xlabel="agent steps")
    ax.legend(fontsize=8)
    _steps_axes(axes, steps[-1])
    fig.suptitle(f"PPO training {title}")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_seed_curves(runs: list[list[dict]], path: Path, seeds: list[int], title: str = "") -> None:
    """Learning curves of a multi-seed run: mean +- standard deviation over seeds (rolling means per seed)."""
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5), constrained_layout=True)
    length = min((len(r) for r in runs), default=0)
    if length:
        steps = np.asarray([r["agent_steps"] for r in runs[0][:length]])
        window = max(1, length // 25)
        panels = (("episode_return", "episode return", True), ("success_rate", "success rate (rollouts)", True),
                  ("collision_rate", "collision rate (rollouts)", True), ("reward_mean", "mean reward per step", False),
                  ("loss_value", "value loss", False), ("action_std", "action std", False))
        for ax, (key, name, per_episode) in zip(axes.flat, panels, strict=True):
            curves = []
            for rows in runs:
                xs = [r.get(key) for r in rows[:length]]
                if per_episode:
                    curves.append(_rolling(xs, [r.get("episodes") or 0 for r in rows[:length]], window))
                else:
                    curves.append([float("nan") if x is None else x for x in xs])
            curves = np.asarray(curves, dtype=float)
            with np.errstate(all="ignore"):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    mean, std = np.nanmean(curves, axis=0), np.nanstd(curves, axis=0)
            ax.plot(steps, mean, lw=2, label=f"mean of {len(runs)} seeds")
            ax.fill_between(steps, mean - std, mean + std, alpha=0.3, label="+- std")
            ax.set(title=name, xlabel="agent steps")
            ax.legend(fontsize=8)
        _steps_axes(axes, steps[-1])
    fig.suptitle(f"PPO training {title} (seeds {seeds[0]}..{seeds[-1]})")
    fig.savefig(path, dpi=110)
    plt.close(fig)
