"""Micro-benchmark (issue 14, session 18): the closest-point search's Newton steps with forward-mode autodiff
(jvp of jvp, as `quadjax.path._newton` does) against the blended curve's derivatives written out (one evaluation
per step, `evaluate_blended` below), fewer samples, and `quadjax.path.closest_u` as it is.

    python results/issue14/s18/micro/newton.py

512 random 7-waypoint paths, 1,000 chained warm-started projections; each variant compiled and warmed up, then
all timed in turn 7 times (min and median); prints each variant's time and its largest difference in u from
the autodiff one.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from quadjax import path as qpath

N, STEPS = 512, 1000
paths = jax.jit(jax.vmap(lambda k: qpath.make_path(*qpath.pad_waypoints(qpath.random_waypoints(k, 7), 32))))(
    jax.random.split(jax.random.PRNGKey(0), N))
u0 = jnp.full((N,), 10.0)
pos0 = jax.vmap(lambda p, u: qpath.evaluate(p, u)[0])(paths, u0) + 0.5


jvp_newton = qpath._newton  # the reference: quadjax's own Newton steps (jvp of jvp)


def search(newton, p, x, u, samples=5, iterations=2, back_m=1.0, ahead_m=3.0):
    lo, hi = 0.0, p.length
    offsets = jnp.linspace(-back_m, ahead_m, samples)
    us = jnp.clip(u + offsets, lo, hi)
    pts = jax.vmap(lambda s: qpath.evaluate(p, s)[0])(us)
    d2 = jnp.sum((pts - x) ** 2, axis=-1)
    u_0 = us[jnp.argmin(d2)]
    wlo = jnp.maximum(lo, u - back_m)
    whi = jnp.minimum(hi, u + ahead_m)
    return newton(p, x, u_0, wlo, whi, iterations)


def compiled(fn):
    @jax.jit
    def run(u, pos):
        def body(c, _):
            u, pos = c
            un = jax.vmap(fn)(paths, pos, u)
            return (un, pos + jax.vmap(lambda p, v: qpath.evaluate(p, v)[1])(paths, un) * 0.1), None

        return jax.lax.scan(body, (u, pos), None, length=STEPS)[0]

    return run


def timed(run):
    t0 = time.perf_counter()
    r = jax.block_until_ready(run(u0, pos0))
    return time.perf_counter() - t0, r


def alternate(variants: dict, rounds: int = 7):
    """Compile every variant, then time them in turn ``rounds`` times; the minimum per variant (the run least
    disturbed by the machine's other tenants) and each result of the last round."""
    runs = {name: compiled(fn) for name, fn in variants.items()}
    for run in runs.values():
        timed(run)
    times = {name: [] for name in runs}
    results = {}
    for _ in range(rounds):
        for name, run in runs.items():
            t, results[name] = timed(run)
            times[name].append(t)
    return {name: (min(ts), float(np.median(ts))) for name, ts in times.items()}, results


def evaluate_blended(path, u):
    """P(u) of eq 2.25 and its exact derivatives, membership functions included (mu_r' = 1 / span inside a
    segment, 1 / (2 span) on its ends, as forward-mode autodiff of `quadjax.path.evaluate` gives, 0 outside)."""
    u = jnp.asarray(u, jnp.float32)
    n = path.num_waypoints
    k = jnp.clip(jnp.sum(path.u_waypoints <= u) - 1, 0, n - 2)
    left, right = jnp.clip(k, 1, n - 2), jnp.clip(k + 1, 1, n - 2)
    span = path.u_waypoints[k + 1] - path.u_waypoints[k]
    safe = jnp.where(span > 0, span, 1.0)
    raw = (u - path.u_waypoints[k]) / safe
    mu_r = jnp.clip(raw, 0.0, 1.0)
    dmu = jnp.where((raw > 0.0) & (raw < 1.0), 1.0, jnp.where((raw == 0.0) | (raw == 1.0), 0.5, 0.0)) / safe
    pl, dl, ddl = qpath._quadratic(path, left, u)
    pr, dr, ddr = qpath._quadratic(path, right, u)
    mu_f = 1.0 - mu_r
    return (mu_f * pl + mu_r * pr, mu_f * dl + mu_r * dr + dmu * (pr - pl),
            mu_f * ddl + mu_r * ddr + 2.0 * dmu * (dr - dl))


def exact_newton(eval_fn, position, u, lo, hi, iterations):
    def body(_, u):
        pos, d1, d2 = eval_fn(u)
        r = pos - position
        g = jnp.dot(r, d1)
        h = jnp.dot(d1, d1) + jnp.dot(r, d2)
        h = jnp.where(h > 1e-6, h, jnp.maximum(jnp.dot(d1, d1), 1e-6))
        step = jnp.clip(g / h, -2.0, 2.0)
        return jnp.clip(u - step, lo, hi)

    return jax.lax.fori_loop(0, iterations, body, u, unroll=True)


VARIANTS = {
    "jvp newton (reference)": lambda p, x, u: search(
        lambda p, x, u0, lo, hi, it: jvp_newton(lambda s: qpath.evaluate(p, s), x, u0, lo, hi, it), p, x, u),
    "exact derivatives": lambda p, x, u: search(
        lambda p, x, u0, lo, hi, it: exact_newton(lambda s: evaluate_blended(p, s), x, u0, lo, hi, it), p, x, u),
    "quadjax.path.closest_u": lambda p, x, u: qpath.closest_u(p, x, u),
    "3 samples, exact": lambda p, x, u: search(
        lambda p, x, u0, lo, hi, it: exact_newton(lambda s: evaluate_blended(p, s), x, u0, lo, hi, it), p, x, u,
        samples=3),
    "no samples (from u_prev), exact": lambda p, x, u: exact_newton(
        lambda s: evaluate_blended(p, s), x, u, jnp.maximum(0.0, u - 1.0), jnp.minimum(p.length, u + 3.0), 2),
}
if __name__ == "__main__":
    times, results = alternate(VARIANTS)
    ref = results["jvp newton (reference)"]
    for name, (best, med) in times.items():
        r = results[name]
        print(f"{name:32s} min {best:.3f} s  median {med:.3f} s  max |du| {float(jnp.max(jnp.abs(r[0] - ref[0]))):.2e}"
              f"  bitwise {bool(jnp.all(r[0] == ref[0]))}", flush=True)
