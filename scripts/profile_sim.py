"""Where one simulator step's time goes (docs/performance.md).

    python scripts/profile_sim.py --json profile_sim.json [--num-envs 512] [--scenario expert]

Decomposition by ablation: `quadjax.bench.measure.bench_sim` (zero action, no reset, 100 agent steps of 10
sub-steps) is timed as it is, and again with one part replaced by a trivial stand-in of the same shapes
(patched into the module the step calls it from, before tracing): the followed path's closest-point search,
the original path's closest-point search, the controller, the RK4 step, the LiDAR scan. Full minus ablated
is what that part costs. Each variant is its own compiled program timed after a warm-up (median of
``--repeats``); the variants run alternately ``--rounds`` times, so machine noise spreads over all of them.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics

import jax.numpy as jnp

from quadjax import env as qenv
from quadjax.bench import measure as benchmark
from quadjax.sim import path as qpath


@contextlib.contextmanager
def _patched(module, name: str, value):
    old = getattr(module, name)
    setattr(module, name, value)
    try:
        yield
    finally:
        setattr(module, name, old)


def _variants():
    def no_search(eval_fn, position, u_prev, lo, hi, **kwargs):
        del eval_fn, position, lo, hi, kwargs
        return u_prev

    def no_projection(path, position, u_prev, **kwargs):
        del path, position, kwargs
        return u_prev

    def no_control(quad, pa, da1, ff, memory, *args, **kwargs):
        return jnp.full(4, 1.0) + 0.0 * (pa[0] + da1[0] + ff[0] + quad[0]), memory

    def no_rk4(quad, thrust, true_quad, dt, wind=None):
        return quad + 1e-3 * jnp.sum(thrust), jnp.zeros((), bool)

    def no_lidar(self, quad, world, params, perturbed=None, key=None):
        return jnp.zeros((15, 15), jnp.float32) + 0.0 * quad[0]

    return {
        "full": [],
        "no_path_searches": [(qpath, "closest_u_local", no_search)],
        "no_original_path_search": [(qpath, "closest_u", no_projection)],
        "no_controller": [(qenv, "control", no_control)],
        "no_rk4": [(qenv, "safe_step", no_rk4)],
        "no_lidar": [(qenv.QuadEnv, "_scan", no_lidar)],
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--num-envs", type=int, default=512)
    p.add_argument("--scenario", default="expert")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--only", action="append", default=None, help="variants to run (default: all)")
    p.add_argument("--json", default=None)
    a = p.parse_args()
    variants = _variants()
    names = a.only or list(variants)
    seconds: dict[str, list[float]] = {n: [] for n in names}
    for _ in range(a.rounds):
        for name in names:
            with contextlib.ExitStack() as stack:
                for module, attr, value in variants[name]:
                    stack.enter_context(_patched(module, attr, value))
                r = benchmark.bench_sim(a.num_envs, a.scenario, repeats=a.repeats)
            seconds[name].append(a.num_envs * 100 / r["agent_steps_per_s"])
            print(f"{name:26s} {seconds[name][-1]:.3f} s per 100 agent steps", flush=True)
    median = {n: statistics.median(v) for n, v in seconds.items()}
    out = {
        "num_envs": a.num_envs, "scenario": a.scenario, "device": benchmark._device(),
        "timing": f"median over {a.rounds} rounds of the median of {a.repeats} calls (100 agent steps each)",
        "seconds_per_100_agent_steps": median, "all": seconds,
    }
    if "full" in median:
        out["cost_s"] = {n: median["full"] - v for n, v in median.items() if n != "full"}
        out["share"] = {n: c / median["full"] for n, c in out["cost_s"].items()}
    print(json.dumps(out, indent=1))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
