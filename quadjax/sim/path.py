"""QPMI path: quadratic polynomial interpolation with membership blending (thesis 2.3, eq 2.20-2.28).

A path is built from a fixed-capacity, padded array of waypoints (``(W, 3)``, the first ``num_waypoints``
rows valid) so that one compiled program serves paths of 3, 7 or 26 waypoints. The path parameter u is the
cumulative chord length between waypoints (ERRATA "Path").

Each interior waypoint j owns a quadratic q_j through waypoints j-1, j, j+1 (eq 2.22-2.23). We store it in
*local* form ``q_j(s) = a_j s^2 + b_j s + w_j`` with ``s = u - u_j``, which is well conditioned in float32
even on the 1.4 km helix (the global form of eq 2.22 loses centimetres to u^2 ~ 1e6). Between waypoints the
two neighbouring quadratics are blended with the linear membership functions (eq 2.25-2.26); derivatives are
obtained, as in the thesis and the original, by inserting eq 2.27/2.28 into eq 2.25 (the membership
functions are not differentiated), which makes first and second derivative continuous at every waypoint.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from quadjax.sim import vec3


@struct.dataclass
class Path:
    """A QPMI path over padded waypoints. All fields are arrays (vmappable)."""

    waypoints: jax.Array  # (W, 3); rows >= num_waypoints repeat the last waypoint
    u_waypoints: jax.Array  # (W,) cumulative chord length; padded rows = length
    quad_a: jax.Array  # (W, 3) local quadratic coefficient a_j (valid for interior j)
    quad_b: jax.Array  # (W, 3) local quadratic coefficient b_j
    num_waypoints: jax.Array  # () int32
    length: jax.Array  # () total length [m]
    segments: jax.Array  # (W, SEGMENT_ROW) what an evaluation in segment k reads (`segment_table`)

    @property
    def capacity(self) -> int:
        return self.waypoints.shape[-2]


# One row of `Path.segments`: u_k, 1 / (u_{k+1} - u_k), then (u_j, a_j, b_j, w_j) of the left and right
# quadratics (`QUADRATIC` entries each, at `_LEFT` and `_RIGHT`).
QUADRATIC = 10
SEGMENT_ROW = 2 + 2 * QUADRATIC
_LEFT = slice(2, 2 + QUADRATIC)
_RIGHT = slice(2 + QUADRATIC, SEGMENT_ROW)


def segment_table(waypoints: jax.Array, u: jax.Array, a: jax.Array, b: jax.Array, n: jax.Array) -> jax.Array:
    """Row k holds everything `evaluate` reads for u in segment k: its start u_k, the inverse of its length (1 for
    an empty padded segment) and the two quadratics blended there (j = clip(k, 1, n - 2) and clip(k + 1, 1,
    n - 2), eq 2.25), so that an evaluation gathers one row instead of ten separate values: under vmap each
    gather is its own XLA:CPU thunk, and at 64 environments a simulation step is bound by the number of thunks,
    not by arithmetic (docs/performance.md). The inverse turns the membership's division into a product, which XLA
    repeats in every fusion that needs it instead of computing a divide in a fusion of its own."""
    capacity = waypoints.shape[0]
    k = jnp.arange(capacity)
    nxt = jnp.clip(k + 1, 0, capacity - 1)
    left = jnp.clip(k, 1, n - 2)
    right = jnp.clip(k + 1, 1, n - 2)

    def quadratic(j):
        return jnp.concatenate([u[j][:, None], a[j], b[j], waypoints[j]], axis=1)

    span = u[nxt] - u
    inv_span = 1.0 / jnp.where(span > 0, span, 1.0)
    return jnp.concatenate([u[:, None], inv_span[:, None], quadratic(left), quadratic(right)], axis=1)


def pad_waypoints(waypoints: jax.Array, capacity: int) -> tuple[jax.Array, jax.Array]:
    """Pad ``(n, 3)`` waypoints to ``(capacity, 3)`` by repeating the last one; returns (padded, n)."""
    waypoints = jnp.asarray(waypoints, jnp.float32)
    n = waypoints.shape[0]
    if n < 3:
        raise ValueError(f"a QPMI path needs at least 3 waypoints, got {n}")
    if n > capacity:
        raise ValueError(f"{n} waypoints exceed the path capacity of {capacity}")
    pad = jnp.repeat(waypoints[-1:], capacity - n, axis=0)
    return jnp.concatenate([waypoints, pad], axis=0), jnp.asarray(n, jnp.int32)


def make_path(waypoints: jax.Array, num_waypoints: jax.Array | int) -> Path:
    """Build the QPMI path through the first ``num_waypoints`` rows of padded ``waypoints`` (eq 2.23).

    Jittable and vmappable; ``num_waypoints`` may be traced.
    """
    waypoints = jnp.asarray(waypoints, jnp.float32)
    capacity = waypoints.shape[0]
    n = jnp.asarray(num_waypoints, jnp.int32)
    idx = jnp.arange(capacity)
    valid = idx < n
    last = waypoints[n - 1]
    wp = jnp.where(valid[:, None], waypoints, last)
    chords = jnp.linalg.norm(jnp.diff(wp, axis=0), axis=-1)
    u = jnp.concatenate([jnp.zeros((1,), wp.dtype), jnp.cumsum(chords)])

    # Local quadratic through (u_{j-1}, w_{j-1}), (u_j, w_j), (u_{j+1}, w_{j+1}) in s = u - u_j.
    jm = jnp.clip(idx - 1, 0, capacity - 1)
    jp = jnp.clip(idx + 1, 0, capacity - 1)
    h0 = (u - u[jm])[:, None]
    h1 = (u[jp] - u)[:, None]
    safe_h0 = jnp.where(h0 > 0, h0, 1.0)
    safe_h1 = jnp.where(h1 > 0, h1, 1.0)
    d0 = (wp[jm] - wp) / safe_h0
    d1 = (wp[jp] - wp) / safe_h1
    a = (d0 + d1) / jnp.where(h0 + h1 > 0, h0 + h1, 1.0)
    b = d1 - a * h1
    interior = ((idx >= 1) & (idx <= n - 2))[:, None]
    a = jnp.where(interior, a, 0.0)
    b = jnp.where(interior, b, 0.0)
    return Path(waypoints=wp, u_waypoints=u, quad_a=a, quad_b=b, num_waypoints=n, length=u[-1],
                segments=segment_table(wp, u, a, b, n))


def path_from_waypoints(waypoints, capacity: int = 32) -> Path:
    """Convenience: unpadded ``(n, 3)`` waypoints -> `Path` with the given capacity."""
    padded, n = pad_waypoints(waypoints, capacity)
    return make_path(padded, n)


def _quadratic(row: jax.Array, u: jax.Array):
    """q_j(u), q_j'(u), q_j''(u) of the local quadratic stored in ``row`` = (u_j, a_j, b_j, w_j) (eq 2.23)."""
    s = u - row[0]
    a, b, w = row[1:4], row[4:7], row[7:10]
    return (a * s + b) * s + w, 2.0 * a * s + b, 2.0 * a


def evaluate(path: Path, u: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Position P(u), first derivative dP/du and second derivative d2P/du2 (eq 2.25, 2.27, 2.28).

    Outside [0, length] the first/last quadratic is extrapolated. The segment k holding u is found by a count
    over the waypoints; everything else comes from one row of `Path.segments`.
    """
    u = jnp.asarray(u, jnp.float32)
    k = jnp.clip(jnp.sum(path.u_waypoints <= u) - 1, 0, path.num_waypoints - 2)
    row = path.segments[k]
    mu_r = jnp.clip((u - row[0]) * row[1], 0.0, 1.0)
    pl, dl, ddl = _quadratic(row[_LEFT], u)
    pr, dr, ddr = _quadratic(row[_RIGHT], u)
    mu_f = 1.0 - mu_r
    return mu_f * pl + mu_r * pr, mu_f * dl + mu_r * dr, mu_f * ddl + mu_r * ddr


def frame_from_derivatives(d1: jax.Array, d2: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Unit tangent, normal and binormal from dP/du, d2P/du2 (thesis 3.3.1; ERRATA re-orthogonalisation).

    b = t x n / |t x n|, n = -t x b / |t x b|. On a straight stretch (d2 ~ 0 or parallel to t) the normal is
    taken as the horizontal direction left of the tangent (or world y if the tangent is vertical), so the
    frame is always orthonormal and finite.
    """
    eps = 1e-9
    t = d1 / jnp.maximum(vec3.norm(d1), eps)
    n_raw = d2 / jnp.maximum(vec3.norm(d2), eps)
    tn = vec3.cross(t, n_raw)
    degenerate = vec3.norm(tn) < 1e-6
    # fallback normal: horizontal, perpendicular to t
    horiz = jnp.array([-t[1], t[0], 0.0])
    horiz = jnp.where(vec3.norm(horiz) < 1e-6, jnp.array([0.0, 1.0, 0.0]), horiz)
    n_raw = jnp.where(degenerate, horiz / jnp.maximum(vec3.norm(horiz), eps), n_raw)
    tn = vec3.cross(t, n_raw)
    b = tn / jnp.maximum(vec3.norm(tn), eps)
    tb = vec3.cross(t, b)
    n = -tb / jnp.maximum(vec3.norm(tb), eps)
    return t, n, b


def frame(path: Path, u: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """(P(u), t, n, b) at u."""
    pos, d1, d2 = evaluate(path, u)
    t, n, b = frame_from_derivatives(d1, d2)
    return pos, t, n, b


def azimuth(d1: jax.Array) -> jax.Array:
    """Path azimuth chi_p = atan2(t_y, t_x) (eq 3.13)."""
    return jnp.arctan2(d1[1], d1[0])


# --------------------------------------------------------------------------------------------------------
# Closest point
# --------------------------------------------------------------------------------------------------------
def _newton(eval_fn, position: jax.Array, u: jax.Array, lo, hi, iterations: int) -> jax.Array:
    """Safeguarded Newton steps on f(u) = |P(u) - x|^2 / 2, clipped to [lo, hi].

    The derivatives are those of the blended position P(u) itself (forward-mode autodiff through
    ``eval_fn(u)[0]``), not ``eval_fn``'s d1/d2: eq 2.27/2.28 inserted into eq 2.25 leave out the
    derivatives of the membership functions, so r . d1 = 0 is not the closest point (up to ~1 m off in u).
    """

    def pos_fn(s):
        return eval_fn(s)[0]

    def pos_d1_fn(s):
        return jax.jvp(pos_fn, (s,), (jnp.ones_like(s),))

    def body(_, u):
        # one nested jvp gives P, P' (its primal) and P'' (its tangent): the path is gathered and evaluated
        # once per step, where a jvp for (P, P') beside another for P'' would trace the evaluation twice
        (pos, d1), (_, d2) = jax.jvp(pos_d1_fn, (u,), (jnp.ones_like(u),))
        r = pos - position
        g = jnp.dot(r, d1)
        h = jnp.dot(d1, d1) + jnp.dot(r, d2)
        # Fall back to a Gauss-Newton step where the Hessian is not positive.
        h = jnp.where(h > 1e-6, h, jnp.maximum(jnp.dot(d1, d1), 1e-6))
        step = jnp.clip(g / h, -2.0, 2.0)
        return jnp.clip(u - step, lo, hi)

    return jax.lax.fori_loop(0, iterations, body, u, unroll=True)


def nearest_sample(us: jax.Array, d2: jax.Array) -> jax.Array:
    """``us[argmin(d2)]`` for a handful of samples (the first of equal minima), as a chain of comparisons and
    selects: under vmap XLA:CPU runs an argmin (a reduction over (value, index) pairs) several times slower
    than these elementwise operations, which fuse with their neighbours."""
    best_u, best_d = us[0], d2[0]
    for i in range(1, us.shape[0]):
        better = d2[i] < best_d
        best_u = jnp.where(better, us[i], best_u)
        best_d = jnp.where(better, d2[i], best_d)
    return best_u


def closest_u_global(path: Path, position: jax.Array, samples: int = 256, iterations: int = 3) -> jax.Array:
    """Global closest point: dense sampling over the whole path, then Newton refinement.

    Used at reset (no previous estimate). Cost O(samples).
    """
    us = jnp.linspace(0.0, 1.0, samples) * path.length
    pts = jax.vmap(lambda s: evaluate(path, s)[0])(us)
    d2 = jnp.sum((pts - position) ** 2, axis=-1)
    u0 = us[jnp.argmin(d2)]
    return _newton(lambda s: evaluate(path, s), position, u0, 0.0, path.length, iterations)


def closest_u_local(
    eval_fn,
    position: jax.Array,
    u_prev: jax.Array,
    lo,
    hi,
    back_m: float = 1.0,
    ahead_m: float = 3.0,
    samples: int = 5,
    iterations: int = 2,
) -> jax.Array:
    """Warm-started closest point on any path given by ``eval_fn(u) -> (P, dP, d2P)``.

    Samples a short window ``[u_prev - back_m, u_prev + ahead_m]``, picks the nearest sample and refines it
    with safeguarded Newton steps. The search never leaves the window around the previous estimate, so it
    cannot jump to a far branch of the path (e.g. the other turn of a helix), and it costs a handful of path
    evaluations instead of the bounded scalar minimiser of the original.
    """
    offsets = jnp.linspace(-back_m, ahead_m, samples)
    us = jnp.clip(u_prev + offsets, lo, hi)
    pts = jax.vmap(lambda s: eval_fn(s)[0])(us)
    u0 = nearest_sample(us, jnp.sum((pts - position) ** 2, axis=-1))
    wlo = jnp.maximum(lo, u_prev - back_m)
    whi = jnp.minimum(hi, u_prev + ahead_m)
    return _newton(eval_fn, position, u0, wlo, whi, iterations)


def closest_u(path: Path, position: jax.Array, u_prev: jax.Array, **kwargs) -> jax.Array:
    """Warm-started closest point on `path` (see `closest_u_local`)."""
    return closest_u_local(lambda s: evaluate(path, s), position, u_prev, 0.0, path.length, **kwargs)


def random_waypoints(
    key: jax.Array,
    num_waypoints: int = 7,
    segment_m: float = 50.0,
    max_azimuth_rad: float = jnp.pi / 4,
    max_elevation_rad: float = jnp.pi / 4,
) -> jax.Array:
    """Random waypoints (eq 3.1, ERRATA "Path"): start at the origin; chi_0 ~ U(-pi, pi) drawn once, each
    segment's azimuth chi_0 + U(-pi/4, pi/4) and elevation U(-pi/4, pi/4) (not cumulative)."""
    k0, k1, k2 = jax.random.split(key, 3)
    chi0 = jax.random.uniform(k0, (), minval=-jnp.pi, maxval=jnp.pi)
    chi = chi0 + jax.random.uniform(k1, (num_waypoints - 1,), minval=-max_azimuth_rad, maxval=max_azimuth_rad)
    nu = jax.random.uniform(k2, (num_waypoints - 1,), minval=-max_elevation_rad, maxval=max_elevation_rad)
    steps = segment_m * jnp.stack([jnp.cos(chi) * jnp.cos(nu), jnp.sin(chi) * jnp.cos(nu), jnp.sin(nu)], -1)
    return jnp.concatenate([jnp.zeros((1, 3)), jnp.cumsum(steps, axis=0)], axis=0)


def lateral_frame(tangent: jax.Array) -> tuple[jax.Array, jax.Array]:
    """World-anchored lateral axes (h, v) of the plane normal to ``tangent``: h = unit(z x t), v = t x h.

    Falls back to h = world y when the tangent is vertical (random paths climb at most 45 degrees)."""
    z = jnp.array([0.0, 0.0, 1.0], tangent.dtype)
    h = vec3.cross(z, tangent)
    norm = vec3.norm(h)
    h = jnp.where(norm > 1e-6, h / jnp.maximum(norm, 1e-9), jnp.array([0.0, 1.0, 0.0], tangent.dtype))
    v = vec3.cross(tangent, h)
    return h, v / jnp.maximum(vec3.norm(v), 1e-9)
