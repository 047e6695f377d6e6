"""How far the LiDAR sees another agent: the detection of a sphere of radius r by the 15 x 15 scan (eq 3.30).

A ray at angle a from the direction of a sphere's centre, at distance D, meets the sphere iff D sin a <= r. The
scan's rays are 24 deg apart in azimuth and 180/14 = 12.86 deg in elevation, so a centre can lie up to 12 deg
from the nearest ray in the horizontal plane (where the elevation-0 row lies) and up to about 13.6 deg in
general (the middle of a cell): a sphere of radius r is always seen out to ``r / sin(12 deg) = 4.8 r`` in the
horizontal plane and ``r / sin(13.6 deg) = 4.3 r`` at any bearing, and beyond that only at lucky bearings.
`detection` measures it with the LiDAR itself (`quadjax.sim.lidar.scan`), the other agent at random bearings.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from quadjax.sim import lidar as qlidar


def guaranteed_range_m(radius_m: float, horizontal: bool = True) -> float:
    """The distance out to which a sphere of ``radius_m`` meets a ray at every bearing: in the horizontal plane
    (``horizontal``) r / sin(12 deg), at any bearing r / sin of the largest angle to the nearest ray."""
    az_half = math.radians(180.0 / qlidar.NUM_AZIMUTH)
    if horizontal:
        return radius_m / math.sin(az_half)
    el_half = math.radians(90.0 / (qlidar.NUM_ELEVATION - 1))
    worst = math.acos(math.cos(az_half) * math.cos(el_half))  # the middle of a cell at the equator
    return radius_m / math.sin(worst)


def detection(radius_m: float, distances_m: np.ndarray, bearings: int = 2000, max_elevation_deg: float = 0.0,
              seed: int = 0, range_m: float = qlidar.RANGE_M) -> np.ndarray:
    """The fraction of ``bearings`` random bearings (azimuth uniform, elevation uniform within
    +-``max_elevation_deg``) at which a sphere of ``radius_m`` whose centre lies at each of ``distances_m`` from a
    level quadcopter shows in its scan (some ray returns it), (len(distances_m),)."""
    k_az, k_el = jax.random.split(jax.random.PRNGKey(seed))
    az = jax.random.uniform(k_az, (bearings,), minval=-jnp.pi, maxval=jnp.pi)
    el = jnp.deg2rad(max_elevation_deg) * jax.random.uniform(k_el, (bearings,), minval=-1.0, maxval=1.0)
    direction = jnp.stack([jnp.cos(el) * jnp.cos(az), jnp.cos(el) * jnp.sin(az), jnp.sin(el)], axis=-1)
    zero, radii, mask = jnp.zeros(3), jnp.full((1,), radius_m), jnp.ones((1,), bool)

    @jax.jit
    def seen(distance):
        def one(d):
            image = qlidar.scan(zero, zero, (distance * d)[None], radii, mask, range_m)
            return jnp.any(image > 0.0)

        return jnp.mean(jax.vmap(one)(direction).astype(jnp.float32))

    return np.asarray([float(seen(jnp.float32(d))) for d in np.asarray(distances_m, np.float64)])


def detection_table(radii_m=(0.5, 1.0, 1.5, 2.0, 2.5, 3.0), max_elevation_deg: float = 0.0, bearings: int = 2000,
                    step_m: float = 0.25) -> list[dict]:
    """Per radius: the guaranteed ranges and the measured ranges at which the sphere is seen at every sampled
    bearing (``seen_all_m``), at half of them (``seen_half_m``) and at least once (``seen_any_m``)."""
    distances = np.arange(step_m, qlidar.RANGE_M + 1e-9, step_m)

    def last(ok: np.ndarray, radius: float) -> float:
        """The largest distance before the first one (outside the sphere) where ``ok`` fails."""
        miss = np.nonzero((distances > radius) & ~ok)[0]
        return float(distances[miss[0] - 1]) if len(miss) else float(distances[-1])

    rows = []
    for r in radii_m:
        frac = detection(r, distances, bearings, max_elevation_deg)
        rows.append({
            "radius_m": r,
            "guaranteed_horizontal_m": round(guaranteed_range_m(r, True), 2),
            "guaranteed_any_bearing_m": round(guaranteed_range_m(r, False), 2),
            "seen_all_m": last(frac >= 1.0, r),
            "seen_half_m": last(frac >= 0.5, r),
            "seen_any_m": last(frac > 0.0, r),
        })
    return rows
