"""The controller alone in wind: steady hover error and path APE against the mean wind, both controller kinds.

    python scripts/controller_wind.py                                   # docs/figures/controller_wind.png + table
    python scripts/controller_wind.py --episodes 100 --json wind.json   # more episodes per point

Two measurements per controller kind (`quadjax.sim.controller.CONTROLLERS`: the thesis's, eq 3.2-3.22, and the
disturbance-observer kind "dob"):

* **Hover**: the quadcopter holds a point (speed scale 0) for ``--hover-s`` seconds in a steady horizontal wind of
  0-38 m/s (no gusts); the steady error is the mean distance to the point over the last quarter.
* **Path**: episodes of the obstacle-free beginner world (thesis Table 4.1, zero action) under the robustness
  suite's wind (`quadjax.evaluation.robustness.perturbation`: mean W in a random horizontal direction, gusts
  sigma = W / 2 per axis, tau 2 s), W = 0-8 m/s: success and the average path error (eq 3.37).

Beside them, the physical limit: the wind whose drag the vehicle balances at the "dob" kind's maximum tilt,
D w = m g tan(tilt_max) (Table 3.1 drag, mass; ``DobGains.tilt_max_deg``). Prints a Markdown table (the one in
RESULTS.md and docs/concepts/controller.md) and writes the figure.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import quadjax.env as qenv
from quadjax.evaluation import robustness
from quadjax.evaluation.episodes import make_episode_runner, summarize, zero_policy
from quadjax.sim import controller as qc
from quadjax.sim import dynamics
from quadjax.sim.params import ControllerGains, DobGains, QuadParams

KINDS = qc.CONTROLLERS
LABELS = {"thesis": "thesis controller (eq 3.2-3.22)", "dob": "disturbance observer (\"dob\")"}


def physical_limit_mps(quad: QuadParams, dob: DobGains) -> float:
    """The wind whose drag balances the horizontal thrust at the maximum tilt: D w = m g tan(tilt_max)."""
    return quad.mass_kg * quad.gravity_mps2 * math.tan(math.radians(dob.tilt_max_deg)) / quad.linear_drag[0]


def required_tilt_deg(wind: float, quad: QuadParams) -> float:
    """The tilt at which the thrust's horizontal part balances the drag of a steady wind (hover)."""
    return math.degrees(math.atan(quad.linear_drag[0] * wind / (quad.mass_kg * quad.gravity_mps2)))


def hover_errors(kind: str, winds: np.ndarray, seconds: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(steady error [m], max error [m], diverged) of holding the origin in each steady wind (along x), vmapped;
    a hover that left the simulator's valid range (`quadjax.sim.dynamics.safe_step`) is ``diverged``."""
    quad, gains, dob = QuadParams(), ControllerGains(), DobGains()
    steps = int(round(seconds / quad.dt_s))
    target, tangent = jnp.zeros(3), jnp.array([1.0, 0.0, 0.0])

    def one(speed):
        wind = jnp.stack([speed, 0.0 * speed, 0.0 * speed])

        def step(carry, _):
            state, memory = carry
            thrust, memory = qc.command(kind, state, target, tangent, jnp.zeros(3), memory, gains, dob, quad,
                                        jnp.float32(0.0), jnp.float32(0.0))
            state, diverged = dynamics.safe_step(state, thrust, quad, quad.dt_s, wind)
            return (state, memory), (jnp.linalg.norm(state[0:3] - target), diverged)

        carry = (jnp.zeros(12, jnp.float32), qc.init_memory(kind, jnp.zeros(3)))
        error, diverged = jax.lax.scan(step, carry, None, length=steps)[1]
        return jnp.mean(error[-steps // 4:]), jnp.max(error), jnp.any(diverged)

    steady, worst, diverged = jax.jit(jax.vmap(one))(jnp.asarray(winds, jnp.float32))
    return np.asarray(steady), np.asarray(worst), np.asarray(diverged)


def path_rows(kind: str, winds: np.ndarray, episodes: int, seed: int) -> list[dict]:
    """`summarize` rows of the beginner world at each mean wind (one compiled program for all levels)."""
    env = qenv.make("beginner", perturb=robustness.perturbation("wind", 0.0), controller=kind)
    run = make_episode_runner(env, zero_policy, episodes)
    out = []
    for i, w in enumerate(winds):
        params = env.default_params.replace(perturb=robustness.perturbation("wind", float(w)))
        t0 = time.time()
        row = summarize(jax.device_get(run(jax.random.PRNGKey(seed + i), params)), f"beginner/wind={w:g}")
        row["wind_mps"] = float(w)
        out.append(row)
        print(f"  {kind:6s} wind {w:4.1f} m/s: success {row['success_rate']:.0%}  APE {row['ape_m']:.3f} m  "
              f"timeout {row['timeout_rate']:.0%}  ({time.time() - t0:.1f} s)", file=sys.stderr, flush=True)
    return out


def _hover_cell(hover: dict, i: int) -> str:
    if hover["diverged"][i]:
        return "diverged"
    e = hover["steady_m"][i]
    return "< 0.1 mm" if e < 1e-4 else f"{e:.3g} m"


def markdown(result: dict) -> str:
    """The table: every path wind, and the hover's winds every 4 m/s and the two around the physical limit."""
    lines = ["| mean wind [m/s] | tilt needed | hover error, thesis | hover error, dob | beginner path, thesis "
             "(success, APE) | beginner path, dob (success, APE) |", "|---|---|---|---|---|---|"]
    path_winds = result["path_winds_mps"]
    limit = result["physical_limit_mps"]
    hover_winds = result["hover_winds_mps"]
    near = sorted(hover_winds, key=lambda w: abs(w - limit))[:2]
    for i, w in enumerate(hover_winds):
        if not (w in path_winds or w % 4 == 0 or w in near):
            continue
        cells = [f"{w:g}", f"{required_tilt_deg(w, QuadParams()):.0f}°"]
        cells += [_hover_cell(result["hover"][k], i) for k in KINDS]
        if w in path_winds:
            j = path_winds.index(w)
            for k in KINDS:
                r = result["path"][k][j]
                cells.append(f"{100 * r['success_rate']:.0f} %, {r['ape_m']:.3g} m")
        else:
            cells += ["", ""]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    limit = result["physical_limit_mps"]
    floor, top = 1e-4, 3e2
    fig, (ax_h, ax_p, ax_s) = plt.subplots(1, 3, figsize=(15, 4.6), gridspec_kw={"width_ratios": [1.6, 1, 1]})
    for n, kind in enumerate(KINDS):
        hover = result["hover"][kind]
        winds = np.asarray(result["hover_winds_mps"])
        steady = np.clip(hover["steady_m"], floor, top)
        bad = np.asarray(hover["diverged"])
        ax_h.semilogy(winds[~bad], steady[~bad], "o-", color=f"C{n}", label=LABELS[kind])
        if bad.any():
            ax_h.semilogy(winds[bad], np.full(bad.sum(), top), "x", color=f"C{n}", ms=8,
                          label=f"{kind}: diverged (the simulator's limits)")
        rows = result["path"][kind]
        ax_p.semilogy(result["path_winds_mps"], [r["ape_m"] for r in rows], "o-", color=f"C{n}", label=LABELS[kind])
        ax_s.plot(result["path_winds_mps"], [100 * r["success_rate"] for r in rows], "o-", color=f"C{n}",
                  label=LABELS[kind])
    for ax in (ax_h, ax_p, ax_s):
        ax.set_xlabel("mean wind [m/s]")
        ax.grid(alpha=0.3, which="both")
    ax_h.set_xlim(-0.5, max(result["hover_winds_mps"]) + 1.0)
    for ax in (ax_p, ax_s):
        ax.set_xlim(-0.3, max(result["path_winds_mps"]) + 0.3)
    ax_h.axvline(limit, color="k", ls="--", lw=1)
    ax_h.set_ylim(floor / 2, top * 3)
    ax_h.text(limit - 0.5, floor * 3, f"physical limit:\nD w = m g tan {result['tilt_max_deg']:g}°\n"
              f"w = {limit:.1f} m/s", fontsize=8, va="bottom", ha="right")
    ax_h.axhline(0.1, color="grey", ls=":", lw=1)
    ax_h.text(0.5, 0.12, "0.1 m", fontsize=7, color="grey")
    ax_h.set_ylabel("steady hover error [m] (floored at 0.1 mm)")
    ax_h.set_title(f"hover, steady wind, no gusts ({result['hover_s']:g} s, mean of the last quarter)", fontsize=9)
    ax_p.set_ylabel("average path error, APE [m]")
    ax_p.set_title(f"beginner path, gusts sigma = wind / 2 ({result['episodes']} episodes)", fontsize=9)
    ax_s.set_ylabel("success [%]")
    ax_s.set_ylim(-3, 103)
    ax_s.set_title("beginner path: success", fontsize=9)
    ax_h.legend(fontsize=8, loc="center left")
    fig.suptitle("The controller alone in wind")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--episodes", type=int, default=32, help="beginner episodes per wind level and controller")
    p.add_argument("--seed", type=int, default=4242)
    p.add_argument("--hover-s", type=float, default=40.0, help="seconds of each hover")
    p.add_argument("--hover-winds", default="0:40:2", help="START:STOP:STEP of the hover's winds [m/s]")
    p.add_argument("--path-winds", default="0,1,2,3,4,5,6,7,8", help="the path's mean winds [m/s]")
    p.add_argument("--out", default="docs/figures/controller_wind.png")
    p.add_argument("--json", dest="json_file", default=None)
    p.add_argument("--replot", default=None, metavar="JSON", help="only redraw the figure and table from --json output")
    args = p.parse_args(argv)
    if args.replot:
        result = json.loads(Path(args.replot).read_text())
        print(markdown(result))
        plot(result, Path(args.out))
        return 0
    start, stop, step = (float(x) for x in args.hover_winds.split(":"))
    hover_winds = np.arange(start, stop, step)
    path_winds = np.array([float(x) for x in args.path_winds.split(",")])
    quad, dob = QuadParams(), DobGains()
    result: dict = {"hover_winds_mps": hover_winds.tolist(), "path_winds_mps": path_winds.tolist(),
                    "hover_s": args.hover_s, "episodes": args.episodes, "seed": args.seed,
                    "tilt_max_deg": dob.tilt_max_deg, "physical_limit_mps": physical_limit_mps(quad, dob),
                    "hover": {}, "path": {}}
    t0 = time.time()
    for kind in KINDS:
        steady, worst, diverged = hover_errors(kind, hover_winds, args.hover_s)
        result["hover"][kind] = {"steady_m": steady.tolist(), "max_m": worst.tolist(), "diverged": diverged.tolist()}
        result["path"][kind] = path_rows(kind, path_winds, args.episodes, args.seed)
    result["wall_s"] = round(time.time() - t0, 1)
    print(markdown(result))
    print(f"\nphysical limit (tilt {dob.tilt_max_deg:g}°): {result['physical_limit_mps']:.1f} m/s; "
          f"wall time {result['wall_s']} s")
    plot(result, Path(args.out))
    print(f"figure: {args.out}")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
