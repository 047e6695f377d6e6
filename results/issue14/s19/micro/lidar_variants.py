"""Micro-benchmark (issue 14, session 19): `quadjax.lidar.ray_distances` on dead_end (128 slots, 100 spheres)
against variants of its per-pair work, 512 poses along the approach to the dead end.

    python results/issue14/s19/micro/lidar_variants.py [ROUNDS] [SLOTS]

SLOTS (default 128, dead_end's capacity) holds all 100 spheres of dead_end, or its first 3/4 SLOTS where fewer.

Each variant is vmapped over the poses, repeated 20 times in a scan (the pose nudged each time so nothing is
hoisted), compiled and warmed up; then all are timed in turn ROUNDS times (min and median). Prints each
variant's time and its largest difference from session 18's `ray_distances` (`s18`; inf == inf counts as
equal); "no_sqrt" is a bound on what the square root costs, not a candidate (its numbers are wrong).
"""

from __future__ import annotations

import statistics
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

import quadjax  # noqa: F401  (XLA:CPU options)
from quadjax import lidar
from quadjax import scenarios as qscen
from quadjax.lidar import chunked_min

N, REPS = 512, 20
SLOTS = int(sys.argv[2]) if len(sys.argv) > 2 else qscen.LARGE_OBSTACLE_CAPACITY


def _world():
    c, r = qscen._dead_end_obstacles()
    k = SLOTS
    n = len(c) if k >= len(c) else k - k // 4  # all 100 in 128 slots; 12 in 16
    c, r = c[:n], r[:n]
    centers = np.zeros((k, 3), np.float32)
    radii = np.zeros(k, np.float32)
    mask = np.zeros(k, bool)
    centers[: len(c)], radii[: len(r)], mask[: len(c)] = c, r, True
    return jnp.asarray(centers), jnp.asarray(radii), jnp.asarray(mask)


CENTERS, RADII, MASK = _world()
rng = np.random.default_rng(0)
POS = jnp.asarray(np.stack([rng.uniform(10, 44, N), rng.uniform(-4, 4, N), rng.uniform(-4, 4, N)], 1), jnp.float32)
EUL = jnp.asarray(rng.uniform(-0.3, 0.3, (N, 3)), jnp.float32)


def _s18_projections(p, e, c, r):
    """Session 18's `lidar._ray_projections` over the 197 distinct rays: b and the unmasked |oc|^2 - r^2."""
    rel = lidar.body_frame(p, e, c)
    c2 = rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2] - r**2
    return lidar._projections(rel, lidar._distinct_directions()), c2


def v_current(p, e, c, r, m):
    """quadjax.lidar.ray_distances as it is now (session 19's formulation, = lean2 with the 8/16 grouping)."""
    return lidar.ray_distances(p, e, c, r, m)


def v_s18(p, e, c, r, m):
    """Session 18's ray_distances (commit b3a76c9), the base of this session's change."""
    b, c2 = _s18_projections(p, e, c, r)
    inside = (c2 <= 0.0) & m
    c2 = jnp.where(m & ~inside, c2, jnp.inf)
    disc = b * b - c2[None, :]
    t = jnp.where((disc >= 0.0) & (b >= 0.0), b - jnp.sqrt(jnp.maximum(disc, 0.0)), jnp.inf)
    t = jnp.where(inside[None, :], 0.0, t)
    return lidar._expand_distinct(chunked_min(t))


def _parts(p, e, c, r, m):
    b, c2 = _s18_projections(p, e, c, r)
    inside = (c2 <= 0.0) & m
    c2 = jnp.where(m & ~inside, c2, jnp.inf)
    return b, c2, inside


def v_one_compare(p, e, c, r, m):
    """t = b - sqrt(b^2 - c2) kept where t >= 0 (NaN from a miss or a masked slot fails the compare); inside
    hoisted out of the pair loop."""
    b, c2, inside = _parts(p, e, c, r, m)
    t = b - jnp.sqrt(b * b - c2[None, :])
    t = jnp.where(t >= 0.0, t, jnp.inf)
    d = jnp.minimum(lidar.chunked_min(t), jnp.where(jnp.any(inside), 0.0, jnp.inf))
    return lidar._expand_distinct(d)


def v_hoist_inside(p, e, c, r, m):
    b, c2, inside = _parts(p, e, c, r, m)
    disc = b * b - c2[None, :]
    t = jnp.where((disc >= 0.0) & (b >= 0.0), b - jnp.sqrt(jnp.maximum(disc, 0.0)), jnp.inf)
    d = jnp.minimum(lidar.chunked_min(t), jnp.where(jnp.any(inside), 0.0, jnp.inf))
    return lidar._expand_distinct(d)


def v_no_sqrt(p, e, c, r, m):
    b, c2, inside = _parts(p, e, c, r, m)
    t = b - (b * b - c2[None, :])
    t = jnp.where(t >= 0.0, t, jnp.inf)
    d = jnp.minimum(lidar.chunked_min(t), jnp.where(jnp.any(inside), 0.0, jnp.inf))
    return lidar._expand_distinct(d)


def _select_min(x, c=lidar.MIN_CHUNK):
    """chunked_min with the groups' minimum as compare-and-select (no NaN handling)."""
    k = x.shape[-1]
    y = x[..., :c]
    for g in range(1, k // c):
        xg = x[..., g * c:(g + 1) * c]
        y = jnp.where(xg < y, xg, y)
    return jnp.min(y, axis=-1, initial=jnp.inf)


def _lean(p, e, c, r, m, barrier, select_min):
    rel = lidar.body_frame(p, e, c)
    c2 = rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2] - r**2
    inside = (c2 <= 0.0) & m
    c2 = jnp.where(m & ~inside, c2, jnp.inf)
    if barrier:
        rel, c2 = jax.lax.optimization_barrier((rel, c2))
    dirs = lidar._distinct_directions()
    b = dirs[:, 0:1] * rel[0] + dirs[:, 1:2] * rel[1] + dirs[:, 2:3] * rel[2]
    t = b - jnp.sqrt(b * b - c2[None, :])
    t = jnp.where(t >= 0.0, t, jnp.inf)
    d = (_select_min if select_min else lidar.chunked_min)(t)
    d = jnp.where(jnp.any(inside), 0.0, d)
    return lidar._expand_distinct(d)


def v_lean(p, e, c, r, m):
    return _lean(p, e, c, r, m, True, True)


def v_lean_nobarrier(p, e, c, r, m):
    return _lean(p, e, c, r, m, False, True)


def v_lean_nanmin(p, e, c, r, m):
    return _lean(p, e, c, r, m, True, False)


def _lean2_general(p, e, c, r, m, chunk, pad_to):
    k = c.shape[0]
    if pad_to > k:
        c = jnp.concatenate([c, jnp.zeros((pad_to - k, 3), c.dtype)])
        r = jnp.concatenate([r, jnp.zeros((pad_to - k,), r.dtype)])
        m = jnp.concatenate([m, jnp.zeros((pad_to - k,), bool)])
    rel = lidar.body_frame(p, e, c)
    terms = jnp.stack([rel[0] * rel[0], rel[1] * rel[1], rel[2] * rel[2], jnp.where(m, -(r**2), jnp.inf)])
    c2 = jnp.sum(terms, axis=0)
    inside = chunked_min(jnp.where(m & (c2 <= 0.0), 0.0, jnp.inf))
    dirs = lidar._distinct_directions()
    b = dirs[:, 0:1] * rel[0] + dirs[:, 1:2] * rel[1] + dirs[:, 2:3] * rel[2]
    t = b - jnp.sqrt(b * b - c2[None, :])
    t = jnp.where(t >= 0.0, t, jnp.inf)
    d = jnp.minimum(_select_min(t, chunk), inside)
    return lidar._expand_distinct(d)


def v_lean2(p, e, c, r, m):
    """c2 as a sum over a stacked axis (what quadjax.lidar.ray_distances does; measured faster, the reason is
    XLA's fusion, not the arithmetic); masked slots c2 = inf; a sphere the quadcopter is inside sets the whole
    scan to 0 afterwards, so the pair loop needs no mask; groups of 16 slots."""
    return _lean2_general(p, e, c, r, m, 16, 0)


def v_lean3(p, e, c, r, m):
    """lean2 with c2 written as a plain expression (no stack and sum)."""
    rel = lidar.body_frame(p, e, c)
    c2 = rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2] - r**2
    inside = chunked_min(jnp.where(m & (c2 <= 0.0), 0.0, jnp.inf))
    c2 = jnp.where(m, c2, jnp.inf)
    dirs = lidar._distinct_directions()
    b = dirs[:, 0:1] * rel[0] + dirs[:, 1:2] * rel[1] + dirs[:, 2:3] * rel[2]
    t = b - jnp.sqrt(b * b - c2[None, :])
    t = jnp.where(t >= 0.0, t, jnp.inf)
    d = jnp.minimum(_select_min(t), inside)
    return lidar._expand_distinct(d)


def v_lean2_c8(p, e, c, r, m):
    """lean2 with groups of 8 slots."""
    return _lean2_general(p, e, c, r, m, 8, 0)


def v_lean2_pad32(p, e, c, r, m):
    """lean2 with the slots padded (masked) to at least 32."""
    return _lean2_general(p, e, c, r, m, 16, 32)


def _loop(p, e, c, r, m, groups):
    """The pair loop inside a scan over ``groups`` groups of rays: a loop body does not fuse with what is
    outside it, so the per-slot rel and c2 are computed once per slot and only loaded in the pair loop."""
    rel = lidar.body_frame(p, e, c)
    c2 = rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2] - r**2
    inside = chunked_min(jnp.where(m & (c2 <= 0.0), 0.0, jnp.inf))
    c2 = jnp.where(m, c2, jnp.inf)
    dirs = lidar._distinct_directions()
    n = dirs.shape[0]
    per = -(-n // groups)
    dirs = np.concatenate([dirs, np.repeat(dirs[-1:], groups * per - n, 0)]).reshape(groups, per, 3)

    def body(_, d):
        b = d[:, 0:1] * rel[0] + d[:, 1:2] * rel[1] + d[:, 2:3] * rel[2]
        t = b - jnp.sqrt(b * b - c2[None, :])
        t = jnp.where(t >= 0.0, t, jnp.inf)
        return None, _select_min(t)

    _, out = jax.lax.scan(body, None, jnp.asarray(dirs))
    d = jnp.minimum(out.reshape(-1)[:n], inside)
    return lidar._expand_distinct(d)


def v_loop2(p, e, c, r, m):
    return _loop(p, e, c, r, m, 2)


def v_loop4(p, e, c, r, m):
    return _loop(p, e, c, r, m, 4)


VARIANTS = {k[2:]: v for k, v in globals().items() if k.startswith("v_")}


def program(fn):
    f = jax.vmap(fn, in_axes=(0, 0, None, None, None))

    @jax.jit
    def run(pos, eul):
        def body(acc, i):
            d = f(pos + 1e-3 * i, eul, CENTERS, RADII, MASK)
            return acc + jnp.sum(jnp.where(jnp.isfinite(d), d, 0.0)), d
        return jax.lax.scan(body, 0.0, jnp.arange(REPS, dtype=jnp.float32))

    jax.block_until_ready(run(POS, EUL))
    return run


def main() -> None:
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    progs = {k: program(v) for k, v in VARIANTS.items()}
    ref = np.asarray(progs["s18"](POS, EUL)[1])
    for k, run in progs.items():
        out = np.asarray(run(POS, EUL)[1])
        same = (out == ref) | (np.isinf(out) & np.isinf(ref))
        diff = np.where(same, 0.0, np.abs(out - ref))
        print(f"{k:14s} max |diff| {np.nanmax(diff):.3g}  differing {int((~same).sum())} of {ref.size}")
    times = {k: [] for k in progs}
    for _ in range(rounds):
        for k, run in progs.items():
            t0 = time.perf_counter()
            jax.block_until_ready(run(POS, EUL))
            times[k].append(time.perf_counter() - t0)
    for k, ts in times.items():
        print(f"{k:14s} min {min(ts) * 1e3:7.1f} ms  median {statistics.median(ts) * 1e3:7.1f} ms"
              f"  ({N * REPS / min(ts):,.0f} scans/s)")


if __name__ == "__main__":
    main()
