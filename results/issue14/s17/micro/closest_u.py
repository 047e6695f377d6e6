"""Micro-benchmark of the warm-started closest-point search (issue 14, session 17).

    XLA_FLAGS=--xla_cpu_experimental_ynn_fusion_type=VALUE QUADJAX_XLA_DEFAULTS=0 python closest_u.py [--variants]

512 random 7-waypoint paths, 1,000 chained projections (`quadjax.path.closest_u`), median of 3 timed calls
after a warm-up. ``--variants`` adds the evaluations tried as replacements (one-hot selection, the path's
data packed per waypoint and gathered as a 2-row window), each checked bitwise against `quadjax.path.evaluate`.
"""

from __future__ import annotations

import sys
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


def bench(evaluate, name: str, tables=None):
    def search(p, t, x, u):
        return qpath.closest_u_local(lambda s: evaluate(p, s, t), x, u, 0.0, p.length)

    @jax.jit
    def run(u, pos):
        def body(c, _):
            u, pos = c
            un = jax.vmap(search)(paths, tables, pos, u)
            return (un, pos + jax.vmap(lambda p, v: qpath.evaluate(p, v)[1])(paths, un) * 0.1), None

        return jax.lax.scan(body, (u, pos), None, length=STEPS)[0]

    r = jax.block_until_ready(run(u0, pos0))
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        r = jax.block_until_ready(run(u0, pos0))
        times.append(time.perf_counter() - t0)
    print(f"{name:28s} {np.median(times):.3f} s", flush=True)
    return r


def table(path):
    return jnp.concatenate([path.u_waypoints[:, None], path.quad_a, path.quad_b, path.waypoints], axis=1)


def _blend(u, lrow, rrow, mu_r):
    def quad(r):
        s = u - r[0]
        a, b, w = r[1:4], r[4:7], r[7:10]
        return (a * s + b) * s + w, 2.0 * a * s + b, 2.0 * a

    (pl, dl, ddl), (pr, dr, ddr) = quad(lrow), quad(rrow)
    mu_f = 1.0 - mu_r
    return mu_f * pl + mu_r * pr, mu_f * dl + mu_r * dr, mu_f * ddl + mu_r * ddr


def eval_rows(path, u, tab=None):
    """The 2-row window [k, k+1] of the packed table holds every row an evaluation needs."""
    u = jnp.asarray(u, jnp.float32)
    tab = table(path) if tab is None else tab
    n = path.num_waypoints
    k = jnp.clip(jnp.sum(path.u_waypoints <= u) - 1, 0, n - 2)
    rows = jax.lax.dynamic_slice_in_dim(tab, k, 2, axis=0)
    span = rows[1, 0] - rows[0, 0]
    mu_r = jnp.clip((u - rows[0, 0]) / jnp.where(span > 0, span, 1.0), 0.0, 1.0)
    return _blend(u, jnp.where(k >= 1, rows[0], rows[1]), jnp.where(k + 1 <= n - 2, rows[1], rows[0]), mu_r)


def eval_onehot(path, u, tab=None):
    """Rows selected by a one-hot mask and a sum (exact: one non-zero term)."""
    del tab
    u = jnp.asarray(u, jnp.float32)
    tab = table(path)
    n = path.num_waypoints
    k = jnp.clip(jnp.sum(path.u_waypoints <= u) - 1, 0, n - 2)
    idx = jnp.arange(tab.shape[0])

    def pick(j):
        return jnp.sum(jnp.where((idx == j)[:, None], tab, 0.0), axis=0)

    rk, rk1 = pick(k), pick(k + 1)
    span = rk1[0] - rk[0]
    mu_r = jnp.clip((u - rk[0]) / jnp.where(span > 0, span, 1.0), 0.0, 1.0)
    return _blend(u, pick(jnp.clip(k, 1, n - 2)), pick(jnp.clip(k + 1, 1, n - 2)), mu_r)


ref = bench(lambda p, s, t: qpath.evaluate(p, s), "quadjax.path.evaluate")
if "--variants" in sys.argv[1:]:
    tables = jax.vmap(table)(paths)
    for name, fn, tab in (("2-row window, table per call", eval_rows, None),
                          ("2-row window, table stored", eval_rows, tables), ("one-hot selection", eval_onehot, None)):
        got = bench(fn, name, tab)
        print("   bitwise equal:", all(bool(jnp.all(a == b)) for a, b in zip(ref, got, strict=True)))
