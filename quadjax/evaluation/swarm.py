"""The swarm suite (``evaluate.py --suite swarm``): per-agent outcomes of a policy flown by every agent of a swarm.

Rows (`ROWS`): ``swap-8``, ``swap-16``, ``swap-32`` (`quadjax.swarm.scenarios.swap` with 8, 16, 32 agents),
``swap-8-spheres`` and ``crossing-8``, each at the scenario's default geometry (radius 20 m; lanes 4 m apart).
Every agent flies the same policy on its own observation (decentralised, parameter sharing); a row's episodes run
batched (`vmap` over worlds) in one compiled `lax.while_loop` until every agent of every world has ended.

Per row, over all agents of all episodes: ``success_rate`` (goal reached without a collision, eq 3.40),
``agent_collision_rate`` (ended by another agent, `quadjax.swarm.core`), ``sphere_collision_rate`` (by a static
sphere), ``deadlock_rate`` (no collision, goal not reached: cut off at the time limit, or below r_min),
``diverged_rate``, ``progression`` and ``ape_m`` (eq 3.37-3.39, per agent); per episode the smallest centre
distance between two flying agents, its mean (``min_distance_mean_m``) and 5th percentile
(``min_distance_p5_m``) over episodes.

Figures: `plot_traces` (top-down traces of every agent, one panel per policy) and `animate_traces` (a GIF of one
policy's episode), both of `swarm_rollout` episodes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from quadjax.agents.policy import PolicyFn
from quadjax.swarm import make as make_swarm
from quadjax.swarm.core import SwarmEnv, SwarmParams

#: Row name -> (scenario, number of agents).
ROWS: dict[str, tuple[str, int]] = {
    "swap-8": ("swap", 8),
    "swap-16": ("swap", 16),
    "swap-32": ("swap", 32),
    "swap-8-spheres": ("swap-spheres", 8),
    "crossing-8": ("crossing", 8),
}
OUTCOME_KEYS = ("success", "agent_collision", "sphere_collision", "diverged", "timeout", "progression", "ape_m")


def row_env(row: str, **options: Any) -> SwarmEnv:
    """The env of a suite row (`ROWS`), with each agent's env ``options`` (e.g. the policy's action kind)."""
    scenario, n = ROWS[row]
    return make_swarm(scenario, n, **options)


def _act(policy: PolicyFn, obs: dict[str, jax.Array], key: jax.Array) -> jax.Array:
    """The policy on every agent of every world: observations (E, N, ...) flattened to one batch."""
    lead = obs["nav"].shape[:2]
    flat = jax.tree.map(lambda x: x.reshape(-1, *x.shape[2:]), obs)
    actions = policy(flat, key)
    return actions.reshape(*lead, *actions.shape[1:])


def step_limit(params: SwarmParams) -> jax.Array:
    """Agent steps after which every agent has ended (the time limit in agent steps, plus one)."""
    return jnp.asarray(params.env.max_sim_steps, jnp.int32) // params.env.sim_substeps + 1


def make_swarm_runner(env: SwarmEnv, policy: PolicyFn, num_episodes: int, max_agent_steps: int | None = None):
    """Compiled ``run(key, params) -> outcomes``: ``num_episodes`` worlds, every agent flying ``policy``.

    ``outcomes``: each of `OUTCOME_KEYS` as (num_episodes, N) and ``min_distance_m`` (num_episodes,)."""
    if getattr(policy, "privileged", False):
        raise ValueError("policy: a privileged policy (it reads the world) cannot fly the swarm")
    step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
    reset = jax.vmap(env.reset_env, in_axes=(0, None))

    @jax.jit
    def run(key: jax.Array, params: SwarmParams) -> dict[str, jax.Array]:
        limit = step_limit(params) if max_agent_steps is None else max_agent_steps
        k_reset, k_loop = jax.random.split(key)
        obs, state = reset(jax.random.split(k_reset, num_episodes), params)

        def cond(carry):
            _, state, i, _ = carry
            return jnp.any(state.active) & (i < limit)

        def body(carry):
            obs, state, i, key = carry
            key, k_pol, k_env = jax.random.split(key, 3)
            actions = _act(policy, obs, k_pol)
            obs, state, *_ = step(jax.random.split(k_env, num_episodes), state, actions, params)
            return obs, state, i + 1, key

        _, state, _, _ = jax.lax.while_loop(cond, body, (obs, state, 0, k_loop))
        agents = state.agents
        return {
            "success": state.success,
            "agent_collision": state.agent_collision,
            "sphere_collision": state.sphere_collision,
            "diverged": state.diverged,
            "timeout": state.truncated | state.active,  # still flying at the loop's limit: cut off too
            "progression": agents.u_path / agents.world.path.length,
            "ape_m": agents.path_error_sum / jnp.maximum(agents.sim_step, 1).astype(jnp.float32),
            "min_distance_m": state.min_distance_m,
        }

    return run


def summarize(outcomes: dict[str, Any], row: str) -> dict[str, Any]:
    """A row of the suite from per-agent outcomes (module docstring)."""
    o = {k: np.asarray(v) for k, v in outcomes.items()}
    episodes, agents = o["success"].shape
    collided = o["agent_collision"] | o["sphere_collision"]
    deadlock = ~o["success"] & ~collided & ~o["diverged"]
    dmin = o["min_distance_m"].astype(np.float64)
    finite = dmin[np.isfinite(dmin)]
    return {
        "scenario": row,
        "episodes": int(episodes),
        "agents": int(agents),
        "success_rate": float(np.mean(o["success"])),
        "agent_collision_rate": float(np.mean(o["agent_collision"])),
        "sphere_collision_rate": float(np.mean(o["sphere_collision"])),
        "deadlock_rate": float(np.mean(deadlock)),
        "diverged_rate": float(np.mean(o["diverged"])),
        "progression": float(np.mean(np.clip(o["progression"], 0.0, 1.0))),
        "ape_m": float(np.mean(o["ape_m"])),
        "min_distance_mean_m": float(np.mean(finite)) if finite.size else None,
        "min_distance_p5_m": float(np.percentile(finite, 5)) if finite.size else None,
    }


def evaluate_row(row: str, policy: PolicyFn, episodes: int, seed: int, env_options: dict[str, Any] | None = None,
                 runners: dict | None = None) -> dict[str, Any]:
    """One row of the suite: ``episodes`` episodes of ``policy`` from ``seed``. ``runners`` caches the compiled
    programs by (row, episodes) across calls."""
    env = row_env(row, **(env_options or {}))
    cache = {} if runners is None else runners
    key = (row, episodes, id(policy), tuple(sorted((env_options or {}).items())))
    if key not in cache:
        cache[key] = make_swarm_runner(env, policy, episodes)
    outcomes = jax.device_get(cache[key](jax.random.PRNGKey(seed), env.default_params))
    return summarize(outcomes, row)


# ------------------------------------------------------------------------------------------------------------
# Traces
# ------------------------------------------------------------------------------------------------------------
def swarm_rollout(env: SwarmEnv, policy: PolicyFn, key: jax.Array, params: SwarmParams | None = None,
                  num_steps: int | None = None) -> dict[str, np.ndarray]:
    """One episode of ``policy`` flown by every agent: ``positions`` (T + 1, N, 3) (the start first), ``flying``
    (T + 1, N) (whether each agent was still flying), the final outcomes (N,) of `OUTCOME_KEYS`, the static spheres
    (``centers``, ``radii``, masked) and the goals (N, 3)."""
    params = env.default_params if params is None else params
    steps = int(step_limit(params)) if num_steps is None else num_steps

    @jax.jit
    def run(key):
        k_reset, k_loop = jax.random.split(key)
        obs, state = env.reset_env(k_reset, params)

        def body(carry, _):
            obs, state, key = carry
            key, k_pol, k_env = jax.random.split(key, 3)
            actions = _act(policy, jax.tree.map(lambda x: x[None], obs), k_pol)[0]
            obs, state, *_ = env.step_env(k_env, state, actions, params)
            return (obs, state, key), (state.agents.quad[:, 0:3], state.active)

        (_, last, _), (pos, flying) = jax.lax.scan(body, (obs, state, k_loop), None, length=steps)
        pos = jnp.concatenate([state.agents.quad[None, :, 0:3], pos])
        flying = jnp.concatenate([state.active[None], flying])
        path = state.agents.world.path
        goals = jax.vmap(lambda w, n: w[n - 1])(path.waypoints, path.num_waypoints)
        return pos, flying, last, goals

    pos, flying, last, goals = jax.device_get(run(key))
    mask = np.asarray(params.mask)
    return {
        "positions": np.asarray(pos), "flying": np.asarray(flying), "goals": np.asarray(goals),
        "success": np.asarray(last.success), "agent_collision": np.asarray(last.agent_collision),
        "sphere_collision": np.asarray(last.sphere_collision), "min_distance_m": float(last.min_distance_m),
        "centers": np.asarray(params.centers)[mask], "radii": np.asarray(params.radii)[mask],
    }


def _end_steps(flying: np.ndarray) -> np.ndarray:
    """(N,) the step after each agent's last step in flight, from ``flying`` (T + 1, N): the step on which it ended
    (0 for an agent that never flew)."""
    return np.array([int(np.max(np.nonzero(fly)[0])) + 1 if fly.any() else 0 for fly in flying.T])


def _agent_colors(n: int) -> np.ndarray:
    """One colour per agent (matplotlib's tab10, or tab20 beyond ten agents), (n, 4) RGBA."""
    import matplotlib

    cycle = 20 if n > 10 else 10
    return matplotlib.colormaps[f"tab{cycle}"](np.arange(n) % cycle)


def plot_traces(traces: dict[str, dict[str, np.ndarray]], path: Path, title: str = "") -> Path:
    """Top-down traces (x, y) of every agent, one panel per entry of ``traces`` (name -> `swarm_rollout`): a
    line per agent from its start (dot) toward its goal (ring), ending in a green dot at a goal reached, a red
    cross at a collision (agent-agent or sphere) and an orange square where it was still flying at the time limit;
    static spheres grey."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(traces), figsize=(5.2 * len(traces), 5.8), squeeze=False)
    for ax, (name, tr) in zip(axes[0], traces.items(), strict=True):
        n = tr["positions"].shape[1]
        colors = _agent_colors(n)
        ends = _end_steps(tr["flying"])
        for c, r in zip(tr["centers"], tr["radii"], strict=True):
            ax.add_patch(plt.Circle((c[0], c[1]), r, color="0.6", alpha=0.5, lw=0))
        for i in range(n):
            xy = tr["positions"][: ends[i] + 1, i, :2]
            ax.plot(xy[:, 0], xy[:, 1], color=colors[i], lw=1.2)
            ax.plot(*xy[0], "o", color=colors[i], ms=4)
            ax.plot(*tr["goals"][i, :2], "o", mfc="none", mec=colors[i], ms=7)
            if tr["success"][i]:
                ax.plot(*xy[-1], "o", color="tab:green", ms=5)
            elif tr["agent_collision"][i] or tr["sphere_collision"][i]:
                ax.plot(*xy[-1], "x", color="tab:red", ms=8, mew=2)
            else:
                ax.plot(*xy[-1], "s", color="tab:orange", ms=5)
        ok = int(np.sum(tr["success"]))
        hit = int(np.sum(tr["agent_collision"])), int(np.sum(tr["sphere_collision"]))
        ax.set_title(f"{name}\nsuccess {ok}/{n}, agent collisions {hit[0]}, sphere {hit[1]}, "
                     f"min dist {tr['min_distance_m']:.2f} m", fontsize=9)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.94 if title else 1))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def animate_traces(trace: dict[str, np.ndarray], path: Path, title: str = "", every: int = 2,
                   fps: int = 20) -> Path:
    """An animated top-down view (GIF, matplotlib's Pillow writer) of one `swarm_rollout`: every agent a dot with
    a fading tail of its last 3 s, its goal a ring, the static spheres grey; an agent that has ended turns green
    (goal), red (collision) or stays orange (still flying at the end). One frame every ``every`` agent steps
    (0.1 s each) at ``fps`` frames per second, i.e. real time at the defaults."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    pos, flying = trace["positions"], trace["flying"]
    steps, n = flying.shape
    ended_at = _end_steps(flying)
    end_color = np.where(trace["success"], "tab:green",
                         np.where(trace["agent_collision"] | trace["sphere_collision"], "tab:red", "tab:orange"))
    colors = _agent_colors(n)
    last_step = int(min(steps - 1, ended_at.max() + 5))
    frames = list(range(0, last_step + 1, every))
    xy_all = np.concatenate([pos[:, :, :2].reshape(-1, 2), trace["goals"][:, :2]])
    lo, hi = xy_all.min(axis=0) - 3.0, xy_all.max(axis=0) + 3.0

    fig, ax = plt.subplots(figsize=(5.0, 5.0))
    for c, r in zip(trace["centers"], trace["radii"], strict=True):
        ax.add_patch(plt.Circle((c[0], c[1]), r, color="0.6", alpha=0.5, lw=0))
    ax.scatter(trace["goals"][:, 0], trace["goals"][:, 1], s=40, facecolors="none", edgecolors=colors, lw=1.2)
    tails = [ax.plot([], [], color=colors[i], lw=1.0, alpha=0.6)[0] for i in range(n)]
    dots = ax.scatter(pos[0, :, 0], pos[0, :, 1], s=22, c=colors, zorder=3)
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=8)
    ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), aspect="equal", xlabel="x [m]", ylabel="y [m]")
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()

    def draw(t):
        shown = np.minimum(t, ended_at)  # an ended agent stays where it ended
        for i in range(n):
            tail = pos[max(0, shown[i] - 30): shown[i] + 1, i]
            tails[i].set_data(tail[:, 0], tail[:, 1])
        dots.set_offsets(pos[shown, np.arange(n), :2])
        done = t >= ended_at
        dots.set_facecolors([end_color[i] if done[i] else colors[i] for i in range(n)])
        label.set_text(f"t = {0.1 * t:4.1f} s   arrived {int(np.sum(done & trace['success']))}/{n}")
        return [*tails, dots, label]

    animation = FuncAnimation(fig, draw, frames=frames, blit=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    animation.save(path, writer=PillowWriter(fps=fps), dpi=80)
    plt.close(fig)
    return path


# ------------------------------------------------------------------------------------------------------------
# The suite
# ------------------------------------------------------------------------------------------------------------
def run_suite(policies: list[tuple[str, PolicyFn, dict[str, Any]]], rows: list[str], episodes: int, seed: int,
              progress=None) -> list[dict[str, Any]]:
    """Every row of ``rows`` (in `ROWS`) for every ``(name, policy, env options)``; row i of `ROWS` draws from
    ``seed + i`` for every policy. Each result carries ``policy``, ``controller`` and ``wall_s``."""
    import time

    out = []
    order = list(ROWS)
    for name, policy, options in policies:
        for row in rows:
            t0 = time.time()
            if progress:
                progress(f"{name}: {row}: {episodes} episodes ...")
            result = evaluate_row(row, policy, episodes, seed + order.index(row), options)
            result.update(policy=name, controller=options.get("controller", "dob"),
                          wall_s=round(time.time() - t0, 2))
            out.append(result)
            if progress:
                progress(f"    success {result['success_rate']:.1%}  agent collisions "
                         f"{result['agent_collision_rate']:.1%}  sphere {result['sphere_collision_rate']:.1%}  "
                         f"deadlock {result['deadlock_rate']:.1%}  ({result['wall_s']} s)")
    return out


def markdown_table(results: list[dict[str, Any]]) -> str:
    """The suite's results as one table, a line per (row, policy)."""

    def pct(x):
        return f"{100 * x:.1f} %"

    def m(x):
        return "–" if x is None else f"{x:.2f} m"

    lines = ["| row | policy | agents x episodes | success | agent collision | sphere collision | deadlock "
             "| min distance (mean) | min distance (5 %) | APE |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(results, key=lambda r: (list(ROWS).index(r["scenario"]), r["policy"])):
        lines.append(f"| {r['scenario']} | {r['policy']} | {r['agents']} x {r['episodes']} | {pct(r['success_rate'])} "
                     f"| {pct(r['agent_collision_rate'])} | {pct(r['sphere_collision_rate'])} "
                     f"| {pct(r['deadlock_rate'])} | {m(r['min_distance_mean_m'])} | {m(r['min_distance_p5_m'])} "
                     f"| {m(r['ape_m'])} |")
    return "\n".join(lines)


def row_traces(policies: list[tuple[str, PolicyFn, dict[str, Any]]], row: str, seed: int
               ) -> dict[str, dict[str, np.ndarray]]:
    """One `swarm_rollout` of ``row`` per ``(name, policy, env options)``, the same world for each (from ``seed``)."""
    traces = {}
    for name, policy, options in policies:
        env = row_env(row, **options)
        traces[name] = swarm_rollout(env, policy, jax.random.PRNGKey(seed))
    return traces
