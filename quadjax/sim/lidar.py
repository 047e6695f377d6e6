"""Simulated 360-degree LiDAR (thesis 3.3.2, eq 3.30; ERRATA "Action, observation").

15 x 15 body-frame rays: rows are elevations linspace(-90, 90, 15) deg, columns azimuths -180 + 24 k deg
(k = 0..14, no duplicated +-180 deg column, so circular padding wraps correctly). Each ray is intersected
*exactly* with every sphere of a padded, masked obstacle array; the measurement is converted to
closeness c = clip(1 - d / d_max, 0, 1), and 0 where nothing is hit within range.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from quadjax.sim.dynamics import rotation_matrix, world_to_body

NUM_ELEVATION = 15
NUM_AZIMUTH = 15
RANGE_M = 25.0


def ray_angles_deg() -> tuple[np.ndarray, np.ndarray]:
    """(elevations, azimuths) in degrees: linspace(-90, 90, 15) and -180 + 24 k."""
    elevation = np.linspace(-90.0, 90.0, NUM_ELEVATION)
    azimuth = -180.0 + (360.0 / NUM_AZIMUTH) * np.arange(NUM_AZIMUTH)
    return elevation, azimuth


def ray_directions_body() -> np.ndarray:
    """Unit ray directions in the body frame, shape (15, 15, 3) = (elevation, azimuth, xyz).

    Azimuth 0 is the body x axis (the heading the controller aligns with the path), elevation +90 is body z.
    """
    el, az = np.deg2rad(ray_angles_deg()[0]), np.deg2rad(ray_angles_deg()[1])
    el, az = np.meshgrid(el, az, indexing="ij")
    return np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1).astype(np.float32)


def body_frame(position: jax.Array, euler: jax.Array, points: jax.Array) -> jax.Array:
    """R^T (p - position) of world-frame ``points`` (K, 3), as its three body-frame components: (3, K)."""
    return world_to_body(euler, (points - position).T)


MIN_CHUNK = 16  # `chunked_min`: the sphere slots are reduced in groups of at most this many


def chunked_min(x: jax.Array, nan_free: bool = False, chunk: int = MIN_CHUNK) -> jax.Array:
    """``jnp.min(x, axis=-1, initial=inf)``, the same numbers, computed as the elementwise minimum of groups of
    ``chunk`` entries and then a minimum over ``chunk``. XLA:CPU rewrites a reduction over more than 32 entries
    into a reduce-window and a reduce that no longer fuse with the elementwise work producing ``x`` (and folds
    a reduction of a reshape back into one): for the LiDAR over 128 sphere slots a plain minimum writes the
    (rays, slots) array out and reads it back. A minimum is exact in any order.

    ``nan_free=True`` promises that ``x`` holds no NaN: the groups are then combined by compare-and-select,
    which compiles to one vector minimum instruction, where XLA's NaN-propagating minimum takes three more
    (a compare for NaN, a blend, a move) on the chain of dependent minima."""
    k = x.shape[-1]
    if k <= chunk:
        return jnp.min(x, axis=-1, initial=jnp.inf)
    groups = -(-k // chunk)
    pad = groups * chunk - k
    if pad:
        x = jnp.concatenate([x, jnp.full((*x.shape[:-1], pad), jnp.inf, x.dtype)], axis=-1)
    y = x[..., :chunk]
    for g in range(1, groups):
        xg = x[..., g * chunk:(g + 1) * chunk]
        y = jnp.where(xg < y, xg, y) if nan_free else jnp.minimum(y, xg)
    return jnp.min(y, axis=-1, initial=jnp.inf)


def ray_sphere_distances(
    position: jax.Array,
    euler: jax.Array,
    centers: jax.Array,
    radii: jax.Array,
    mask: jax.Array,
) -> jax.Array:
    """Distance along each ray to each sphere's surface, (225, K); ``inf`` where the ray misses it.

    Rays start at the quadcopter's centre; a ray starting inside a sphere measures 0.
    """
    b, c2 = _ray_projections(position, euler, centers, radii, mask)  # an empty slot: c2 = inf, never hit
    disc = b * b - c2[None, :]
    t_near = b - jnp.sqrt(jnp.maximum(disc, 0.0))
    hit = (disc >= 0.0) & (t_near >= 0.0)
    return jnp.where(c2[None, :] <= 0.0, 0.0, jnp.where(hit, t_near, jnp.inf))


def _distinct_directions() -> np.ndarray:
    """The scan's 197 distinct ray directions: one ray at each pole (elevation +-90 deg, where all 15 azimuth
    columns point the same way) and the 13 x 15 rays between them, in that order (`_expand_distinct`)."""
    dirs = ray_directions_body()
    return np.concatenate([dirs[0, :1], dirs[1:-1].reshape(-1, 3), dirs[-1, :1]], axis=0)


def _expand_distinct(d: jax.Array) -> jax.Array:
    """(197,) per distinct ray -> the (15, 15) image (each pole's value in all of its row's columns)."""
    rows = d[1:-1].reshape(NUM_ELEVATION - 2, NUM_AZIMUTH)
    return jnp.concatenate([jnp.broadcast_to(d[0], (1, NUM_AZIMUTH)), rows,
                            jnp.broadcast_to(d[-1], (1, NUM_AZIMUTH))], axis=0)


def _projections(rel: jax.Array, dirs: np.ndarray) -> jax.Array:
    """(R, K) projections b of body-frame points ``rel`` (3 components, K) on the rays ``dirs`` (R, 3)."""
    # broadcast products: a dot here is a separate XLA:CPU thunk that writes the (R, K) array out, where these
    # products fuse into the loop that reduces it
    return dirs[:, 0:1] * rel[0] + dirs[:, 1:2] * rel[1] + dirs[:, 2:3] * rel[2]


def _sq_clearance(rel: jax.Array, radii: jax.Array, mask: jax.Array) -> jax.Array:
    """(K,) c2 = |oc|^2 - r^2 of body-frame centres ``rel`` (3 components, K): <= 0 inside a sphere, inf for an
    empty slot (so no ray hits it). Written as a sum over a stacked axis rather than as the plain expression: the
    same sum, and XLA:CPU then compiles `ray_distances`' pair loop about 1.2x faster (16 and 128 slots,
    `scripts/trace_fusions.py`; docs/performance.md)."""
    return jnp.sum(jnp.stack([rel[0] * rel[0], rel[1] * rel[1], rel[2] * rel[2],
                              jnp.where(mask, -(radii**2), jnp.inf)]), axis=0)


def _ray_projections(position: jax.Array, euler: jax.Array, centers: jax.Array, radii: jax.Array,
                     mask: jax.Array, dirs: np.ndarray | None = None) -> tuple[jax.Array, jax.Array]:
    """(R, K) projections b of the spheres' centres on the rays ``dirs`` (R, 3) (default: all 225 of the scan)
    and (K,) `_sq_clearance`."""
    dirs = ray_directions_body().reshape(-1, 3) if dirs is None else dirs  # a NumPy constant
    rel = body_frame(position, euler, centers)  # (K, 3 components)
    return _projections(rel, dirs), _sq_clearance(rel, radii, mask)


def ray_distances(
    position: jax.Array,
    euler: jax.Array,
    centers: jax.Array,
    radii: jax.Array,
    mask: jax.Array,
) -> jax.Array:
    """Distance along each ray to the first sphere surface, (15, 15); ``inf`` where nothing is hit.

    The minimum over spheres of `ray_sphere_distances` (the same up to float32 rounding of differently fused
    products) with less work per (ray, sphere) pair: t = b - sqrt(b^2 - c2) is kept where t >= 0.
    That one compare is the whole hit test for a sphere outside the quadcopter (c2 > 0): a line that misses it
    gives sqrt of a negative number, NaN, which fails the compare; a sphere behind (b < 0) gives t <= b < 0;
    and for b >= 0, sqrt of the rounded b^2 - c2 <= b^2 is at most |b| (sqrt is monotone and exact on b^2), so
    t >= 0. An empty slot gets c2 = inf, hence NaN, hence no hit. A sphere the quadcopter is inside (c2 <= 0)
    makes every ray read 0, which is applied to the per-ray minimum rather than to every pair. The rays are the
    197 distinct directions (`_distinct_directions`; at each pole the 15 columns are one ray, up to float32's
    cos(90 deg) = -4.4e-8), 12 % fewer pairs.
    """
    b, c2 = _ray_projections(position, euler, centers, radii, mask, _distinct_directions())
    inside = chunked_min(jnp.where(mask & (c2 <= 0.0), 0.0, jnp.inf))  # 0 inside some sphere, else inf
    t = b - jnp.sqrt(b * b - c2[None, :])
    t = jnp.where(t >= 0.0, t, jnp.inf)
    # groups of 8 for 16 slots, of 16 above: the grouping LLVM vectorises best at each size (scripts/trace_fusions.py)
    chunk = 8 if t.shape[-1] <= MIN_CHUNK else MIN_CHUNK
    return _expand_distinct(jnp.minimum(chunked_min(t, nan_free=True, chunk=chunk), inside))


def visible_spheres(
    position: jax.Array,
    euler: jax.Array,
    centers: jax.Array,
    radii: jax.Array,
    mask: jax.Array,
    range_m: float = RANGE_M,
) -> jax.Array:
    """(K,) bool: the spheres that are the first hit of at least one ray within ``range_m`` -- what this scan
    shows of the world (a sphere between two rays, behind another sphere or out of range is not seen)."""
    t = ray_sphere_distances(position, euler, centers, radii, mask)
    first = chunked_min(t)[:, None]
    return jnp.any((t <= first) & (t <= range_m), axis=0) & mask


def closeness(distance: jax.Array, range_m: float = RANGE_M) -> jax.Array:
    """c(d) = clip(1 - d / d_max, 0, 1) (eq 3.30); 0 for no hit (d = inf)."""
    return jnp.where(jnp.isfinite(distance), jnp.clip(1.0 - distance / range_m, 0.0, 1.0), 0.0)


def scan(
    position: jax.Array,
    euler: jax.Array,
    centers: jax.Array,
    radii: jax.Array,
    mask: jax.Array,
    range_m: float = RANGE_M,
) -> jax.Array:
    """LiDAR closeness image (15, 15) in [0, 1] for spheres ``centers (K, 3)``, ``radii (K,)``, ``mask (K,)``."""
    return closeness(ray_distances(position, euler, centers, radii, mask), range_m)


def hit_points(position: jax.Array, euler: jax.Array, image: jax.Array,
               range_m: float = RANGE_M) -> tuple[jax.Array, jax.Array]:
    """The world-frame points a closeness image (15, 15) returned, inverting eq 3.30: ray i hit
    p + R dir_i d_i with d_i = (1 - c_i) d_max wherever c_i > 0. Returns ((225, 3) points, (225,) valid)."""
    dirs = jnp.asarray(ray_directions_body()).reshape(-1, 3)
    c = image.reshape(-1)
    d = (1.0 - c) * range_m
    points = position + (dirs * d[:, None]) @ rotation_matrix(euler).T
    return points, c > 0.0


def project_points(position: jax.Array, euler: jax.Array, points: jax.Array, valid: jax.Array,
                   range_m: float = RANGE_M) -> jax.Array:
    """A closeness image (15, 15) of world-frame points seen from the pose (``position``, ``euler``): each
    valid point within range lands in the ray of nearest elevation and nearest azimuth, with closeness
    1 - |p - position| / d_max (eq 3.30); a cell keeps its largest. The rows at elevation +-90 deg are one
    direction each (every azimuth column of the scan reads the same ray there), so they take their row's
    maximum. Registers earlier scans into the current body frame (`quadjax.env.EnvParams.lidar_memory`).
    ``points`` (..., 3) and ``valid`` (...) may have any leading shape.

    The nearest elevation (azimuth) is the one of largest cosine of the angle between them, a sum of
    products with the point's direction: no arcsin or arctan2, which on CPU cost more than the rest."""
    pts = points.reshape(-1, 3)
    ok = valid.reshape(-1)
    x, y, z = body_frame(position, euler, pts)  # broadcast products (a batched 3x3 matmul is slow on CPU)
    horizontal = jnp.sqrt(x * x + y * y)
    dist = jnp.sqrt(horizontal * horizontal + z * z)
    el, az = (np.deg2rad(a).astype(np.float32) for a in ray_angles_deg())
    row = jnp.argmax(horizontal[:, None] * np.cos(el) + z[:, None] * np.sin(el), axis=-1)
    col = jnp.argmax(x[:, None] * np.cos(az) + y[:, None] * np.sin(az), axis=-1)
    c = jnp.where(ok & (dist < range_m), jnp.clip(1.0 - dist / range_m, 0.0, 1.0), 0.0)
    image = jnp.zeros(NUM_ELEVATION * NUM_AZIMUTH, c.dtype).at[row * NUM_AZIMUTH + col].max(c)
    image = image.reshape(NUM_ELEVATION, NUM_AZIMUTH)
    poles = jnp.max(image[jnp.array([0, NUM_ELEVATION - 1])], axis=1)
    return image.at[0].set(poles[0]).at[NUM_ELEVATION - 1].set(poles[1])
