"""LiDAR (thesis 3.3.2, eq 3.30; ERRATA "Action, observation") against NumPy ray intersection and ray march."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from lidar_reference import AZIMUTH_DEG, ELEVATION_DEG, np_rotation

from quadjax.sim import lidar

RANGE_M = 25.0
NUM_SPHERES = 4  # every test pads to this many spheres: one compile

scan_jit = jax.jit(lidar.scan)
distances_jit = jax.jit(lidar.ray_distances)


# --------------------------------------------------------------------------------------------------------
# Independent float64 NumPy references, in the world frame.
# --------------------------------------------------------------------------------------------------------
def np_world_rays(euler) -> np.ndarray:
    """(15, 15, 3) world-frame unit rays: rows elevation, columns azimuth (0 = body x, +90 = body y)."""
    el, az = np.meshgrid(np.deg2rad(ELEVATION_DEG), np.deg2rad(AZIMUTH_DEG), indexing="ij")
    body = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1)
    return body @ np_rotation(*euler).T


def np_closeness(distance: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        c = np.clip(1.0 - distance / RANGE_M, 0.0, 1.0)
    return np.where(np.isfinite(distance), c, 0.0)


def np_analytic_scan(position, euler, centers, radii, mask) -> np.ndarray:
    """Closeness from the smallest root t >= 0 of |p + t d - c|^2 = r^2; 0 inside a sphere."""
    rays = np_world_rays(euler).reshape(-1, 3)
    best = np.full(len(rays), np.inf)
    for c, r, m in zip(centers, radii, mask, strict=True):
        if not m:
            continue
        oc = np.asarray(c, np.float64) - position
        if np.dot(oc, oc) <= r * r:
            best[:] = 0.0
            continue
        b = rays @ oc
        disc = b * b - (np.dot(oc, oc) - r * r)
        with np.errstate(invalid="ignore"):
            t = b - np.sqrt(disc)
        hit = (disc >= 0) & (t >= 0)
        best = np.where(hit, np.minimum(best, t), best)
    return np_closeness(best.reshape(15, 15))


def np_march_scan(position, euler, centers, radii, mask, step_m: float = 0.01) -> np.ndarray:
    """Brute-force ray march: first sample along each ray that lies inside a (masked-in) sphere."""
    rays = np_world_rays(euler).reshape(-1, 3)
    t = np.arange(0.0, RANGE_M + step_m, step_m)
    best = np.full(len(rays), np.inf)
    for c, r, m in zip(centers, radii, mask, strict=True):
        if not m:
            continue
        rel = position - np.asarray(c, np.float64)  # (3,)
        # |rel + t d|^2 for all rays and samples, without materialising the points.
        dist2 = (rel @ rel) + 2.0 * t[None, :] * (rays @ rel)[:, None] + t[None, :] ** 2
        inside = dist2 <= r * r
        first = np.where(inside.any(axis=1), t[np.argmax(inside, axis=1)], np.inf)
        best = np.minimum(best, first)
    return np_closeness(best.reshape(15, 15))


def grazing_rays(position, euler, centers, radii, mask, tol_m: float) -> np.ndarray:
    """Rays passing within tol_m of tangency to some sphere (hit/no-hit is ill-conditioned there)."""
    rays = np_world_rays(euler).reshape(-1, 3)
    out = np.zeros(len(rays), bool)
    for c, r, m in zip(centers, radii, mask, strict=True):
        if not m:
            continue
        oc = np.asarray(c, np.float64) - position
        b = rays @ oc
        perp = np.sqrt(np.maximum(oc @ oc - b * b, 0.0))
        out |= (np.abs(perp - r) < tol_m) & (b > -r)
    return out.reshape(15, 15)


def run_scan(position, euler, centers, radii, mask) -> np.ndarray:
    centers = np.asarray(centers, np.float32).reshape(-1, 3)
    radii = np.asarray(radii, np.float32).reshape(-1)
    mask = np.asarray(mask, bool).reshape(-1)
    k = len(radii)
    assert k <= NUM_SPHERES
    pad = NUM_SPHERES - k
    centers = np.concatenate([centers, np.zeros((pad, 3), np.float32)])
    radii = np.concatenate([radii, np.ones(pad, np.float32)])
    mask = np.concatenate([mask, np.zeros(pad, bool)])
    out = scan_jit(jnp.asarray(position, jnp.float32), jnp.asarray(euler, jnp.float32), centers, radii, mask)
    return np.asarray(out, np.float64)


def body_to_world(position, euler, body_point) -> np.ndarray:
    return np.asarray(position, np.float64) + np_rotation(*euler) @ np.asarray(body_point, np.float64)


# --------------------------------------------------------------------------------------------------------
# Ray grid
# --------------------------------------------------------------------------------------------------------
def test_ray_grid_layout():
    elevation, azimuth = lidar.ray_angles_deg()
    np.testing.assert_allclose(elevation, ELEVATION_DEG)
    np.testing.assert_allclose(azimuth, AZIMUTH_DEG)
    assert elevation[7] == 0.0
    assert azimuth[7] == pytest.approx(-12.0) and azimuth[8] == pytest.approx(12.0)
    dirs = lidar.ray_directions_body()
    assert dirs.shape == (15, 15, 3)
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=-1), 1.0, atol=1e-6)
    np.testing.assert_allclose(dirs, np_world_rays((0.0, 0.0, 0.0)), atol=1e-6)
    # 15 distinct azimuths 24 deg apart: no duplicated +-180 deg column (circular padding wraps correctly).
    horizon = dirs[7]
    cosines = horizon @ horizon.T
    assert np.all(cosines[~np.eye(15, dtype=bool)] < np.cos(np.deg2rad(23.9)))
    np.testing.assert_allclose(np.sum(horizon[:-1] * horizon[1:], axis=1), np.cos(np.deg2rad(24.0)), atol=1e-6)
    assert horizon[-1] @ horizon[0] == pytest.approx(np.cos(np.deg2rad(24.0)), abs=1e-6)


def test_closeness_conversion():
    d = jnp.array([0.0, 12.5, 25.0, 30.0, jnp.inf, 5.0])
    np.testing.assert_allclose(np.asarray(lidar.closeness(d)), [1.0, 0.5, 0.0, 0.0, 0.0, 0.8], atol=1e-7)


# --------------------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------------------
ATTITUDES = [(0.0, 0.0, 0.0), (0.4, -0.3, 1.2), (-2.0, 0.9, -2.8), (np.pi, 0.0, 0.5)]


@pytest.mark.parametrize("euler", ATTITUDES)
def test_sphere_straight_ahead_lights_the_two_centre_columns(euler):
    """Body x: azimuths -12 deg (column 7) and +12 deg (column 8) of the horizontal row 7, nothing else."""
    position = np.array([5.0, -3.0, 2.0])
    center = body_to_world(position, euler, [10.0, 0.0, 0.0])
    image = run_scan(position, euler, [center], [2.5], [True])
    b = 10.0 * np.cos(np.deg2rad(12.0))
    expected_t = b - np.sqrt(b * b - (100.0 - 2.5**2))
    lit = np.argwhere(image > 0)
    np.testing.assert_array_equal(lit, [[7, 7], [7, 8]])
    np.testing.assert_allclose(image[7, 7:9], 1.0 - expected_t / RANGE_M, atol=1e-5)


@pytest.mark.parametrize("euler", ATTITUDES)
def test_sphere_to_the_left_and_behind(euler):
    """Body +y lights azimuth 84 deg (column 11) only; body -x lights azimuth -180 deg (column 0) only.

    Radius 2 m at 10 m subtends 11.5 deg: the ray 6 deg off (column 11) hits, the next rays (>= 12.9 deg
    off) miss.
    """
    position = np.array([0.0, 0.0, 0.0])
    left = body_to_world(position, euler, [0.0, 10.0, 0.0])
    image = run_scan(position, euler, [left], [2.0], [True])
    np.testing.assert_array_equal(np.argwhere(image > 0), [[7, 11]])
    behind = body_to_world(position, euler, [-10.0, 0.0, 0.0])
    image = run_scan(position, euler, [behind], [2.0], [True])
    np.testing.assert_array_equal(np.argwhere(image > 0), [[7, 0]])
    assert image[7, 0] == pytest.approx(1.0 - 8.0 / RANGE_M, abs=1e-5)


@pytest.mark.parametrize("euler", ATTITUDES)
def test_sphere_above_the_body_lights_the_top_rows(euler):
    """Body +z (elevation 90): the whole top row (every azimuth is the same ray) and row 13 (77 deg)."""
    position = np.array([1.0, 2.0, 3.0])
    above = body_to_world(position, euler, [0.0, 0.0, 10.0])
    image = run_scan(position, euler, [above], [3.0], [True])
    np.testing.assert_allclose(image[14], 1.0 - 7.0 / RANGE_M, atol=1e-5)
    assert np.all(image[13] > 0)
    np.testing.assert_array_equal(image[:13], 0.0)


def test_roll_is_not_ignored():
    """Upside down (roll = pi): a sphere below the quadcopter in the world is above it in the body frame."""
    position = np.zeros(3)
    below = np.array([0.0, 0.0, -10.0])
    upright = run_scan(position, (0.0, 0.0, 0.0), [below], [3.0], [True])
    inverted = run_scan(position, (np.pi, 0.0, 0.0), [below], [3.0], [True])
    assert np.all(upright[0] > 0) and np.all(upright[14] == 0)
    assert np.all(inverted[14] > 0) and np.all(inverted[0] == 0)


def test_sphere_behind_the_ray_origin_is_not_hit():
    """Rays pointing away from a sphere (t < 0 roots only) see nothing."""
    image = run_scan(np.zeros(3), (0.0, 0.0, 0.0), [[-10.0, 0.0, 0.0]], [2.0], [True])
    assert image[7, 7] == 0.0 and image[7, 8] == 0.0
    assert np.count_nonzero(image) == 1


def test_inside_a_sphere_every_ray_reads_one():
    image = run_scan(np.array([1.0, 1.0, 1.0]), (0.3, 0.2, 0.1), [[2.0, 1.0, 1.0]], [5.0], [True])
    np.testing.assert_array_equal(image, 1.0)
    distances = distances_jit(
        jnp.array([1.0, 1.0, 1.0]),
        jnp.array([0.3, 0.2, 0.1]),
        jnp.array([[2.0, 1.0, 1.0]]),
        jnp.array([5.0]),
        jnp.array([True]),
    )
    np.testing.assert_array_equal(np.asarray(distances), 0.0)


def test_no_hit_and_masked_spheres_read_zero():
    ahead = [[10.0, 0.0, 0.0]]
    np.testing.assert_array_equal(run_scan(np.zeros(3), (0.0, 0.0, 0.0), ahead, [2.5], [False]), 0.0)
    # Masked-out sphere enclosing the quadcopter, masked-out sphere ahead, one real sphere to the left.
    centers = [[0.0, 0.0, 0.0], [6.0, 0.0, 0.0], [0.0, 10.0, 0.0]]
    image = run_scan(np.zeros(3), (0.0, 0.0, 0.0), centers, [4.0, 3.0, 2.0], [False, False, True])
    np.testing.assert_array_equal(np.argwhere(image > 0), [[7, 11]])
    far = run_scan(np.zeros(3), (0.0, 0.0, 0.0), [[100.0, 0.0, 0.0]], [5.0], [True])
    np.testing.assert_array_equal(far, 0.0)
    distances = np.asarray(
        distances_jit(jnp.zeros(3), jnp.zeros(3), jnp.array([[100.0, 0, 0]]), jnp.array([5.0]), jnp.array([False]))
    )
    assert np.all(np.isinf(distances))


def test_range_clipping_at_25_m():
    """The straight-ahead rays see a sphere whose surface is just inside the range, not one just outside."""
    radius = 8.0
    b = np.cos(np.deg2rad(12.0))

    def centre_ray_t(center_x):  # first root along the rays 12 deg off the sphere's centre
        return center_x * b - np.sqrt((center_x * b) ** 2 - (center_x**2 - radius**2))

    inside_x, outside_x = 30.0, 31.0
    assert centre_ray_t(inside_x) < RANGE_M < centre_ray_t(outside_x)
    near = run_scan(np.zeros(3), (0.0, 0.0, 0.0), [[inside_x, 0.0, 0.0]], [radius], [True])
    np.testing.assert_array_equal(np.argwhere(near > 0), [[7, 7], [7, 8]])
    np.testing.assert_allclose(near[7, 7:9], 1.0 - centre_ray_t(inside_x) / RANGE_M, atol=1e-5)
    assert 0.0 < near[7, 7] < 0.05
    far = run_scan(np.zeros(3), (0.0, 0.0, 0.0), [[outside_x, 0.0, 0.0]], [radius], [True])
    np.testing.assert_array_equal(far, 0.0)
    assert np.all((near >= 0.0) & (near <= 1.0))


# --------------------------------------------------------------------------------------------------------
# Random worlds against the references
# --------------------------------------------------------------------------------------------------------
sphere = st.tuples(
    st.lists(st.floats(-30.0, 30.0), min_size=3, max_size=3),
    st.floats(0.5, 10.0),
    st.booleans(),
)
attitude = st.tuples(st.floats(-np.pi, np.pi), st.floats(-1.4, 1.4), st.floats(-np.pi, np.pi))


@settings(max_examples=30, deadline=None)
@given(st.lists(sphere, min_size=1, max_size=NUM_SPHERES), attitude, st.lists(st.floats(-5, 5), min_size=3, max_size=3))
def test_matches_analytic_numpy_intersection(spheres, euler, position):
    position = np.float32(position).astype(np.float64)
    centers = np.float32([s[0] for s in spheres]).astype(np.float64)
    radii = np.float32([s[1] for s in spheres]).astype(np.float64)
    mask = np.array([s[2] for s in spheres])
    euler = np.float32(euler).astype(np.float64)
    # Starting exactly on a sphere's surface is ill-conditioned (inside: all ones; outside: half the rays).
    assume(np.all(np.abs(np.linalg.norm(centers - position, axis=1) - radii) > 1e-3))
    got = run_scan(position, euler, centers, radii, mask)
    expected = np_analytic_scan(position, euler, centers, radii, mask)
    ok = ~grazing_rays(position, euler, centers, radii, mask, tol_m=1e-3)
    np.testing.assert_allclose(got[ok], expected[ok], atol=5e-5)
    assert np.all((got >= 0.0) & (got <= 1.0))


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_matches_brute_force_ray_march(seed):
    """Random spheres around the quadcopter in a random attitude, against a 1 cm ray march."""
    rng = np.random.default_rng(seed)
    position = np.float32(rng.uniform(-5, 5, 3)).astype(np.float64)
    euler = np.float32([rng.uniform(-np.pi, np.pi), rng.uniform(-1.3, 1.3), rng.uniform(-np.pi, np.pi)])
    euler = euler.astype(np.float64)
    directions = rng.normal(size=(NUM_SPHERES, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    centers = np.float32(position + directions * rng.uniform(8, 22, (NUM_SPHERES, 1))).astype(np.float64)
    radii = np.float32(rng.uniform(2.0, 7.0, NUM_SPHERES)).astype(np.float64)
    mask = np.array([True, True, True, seed % 2 == 0])
    got = run_scan(position, euler, centers, radii, mask)
    marched = np_march_scan(position, euler, centers, radii, mask, step_m=0.01)
    ok = ~grazing_rays(position, euler, centers, radii, mask, tol_m=0.05)
    assert np.count_nonzero(marched[ok]) >= 5  # the worlds are not empty
    np.testing.assert_allclose(got[ok], marched[ok], atol=0.01 / RANGE_M + 1e-5)
    # The march only ever finds the surface late, never early.
    assert np.all(got[ok] >= marched[ok] - 1e-5)


@pytest.mark.parametrize("slots, spheres", [(16, 12), (128, 100)])
def test_many_sphere_slots_match_numpy_and_the_per_pair_minimum(slots, spheres):
    """The slot counts of the named scenarios (16; dead_end's 128), whose minima over the slots run in groups
    (`lidar.chunked_min`, 8 or 16 entries): a random crowd of spheres around the quadcopter, some masked, against
    the float64 analytic scan and, to float32 rounding, against the minimum of the per-pair distances; and a
    quadcopter inside one of the crowd's spheres reads 0 on every ray."""
    rng = np.random.default_rng(slots)
    position = np.float32(rng.uniform(-2, 2, 3)).astype(np.float64)
    euler = np.float32([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-np.pi, np.pi)]).astype(np.float64)
    directions = rng.normal(size=(slots, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    centers = np.float32(position + directions * rng.uniform(6, 24, (slots, 1))).astype(np.float64)
    radii = np.float32(rng.uniform(1.0, 5.0, slots)).astype(np.float64)
    mask = np.zeros(slots, bool)
    mask[rng.choice(slots, spheres, replace=False)] = True  # used slots spread over every group of slots
    args = [jnp.asarray(x, jnp.float32) for x in (position, euler, centers, radii)] + [jnp.asarray(mask)]
    got = np.asarray(distances_jit(*args), np.float64)
    expected = np_analytic_scan(position, euler, centers, radii, mask)
    ok = ~grazing_rays(position, euler, centers, radii, mask, tol_m=1e-3)
    assert np.count_nonzero(expected[ok]) >= 15  # a crowded scan
    np.testing.assert_allclose(np_closeness(got)[ok], expected[ok], atol=5e-5)
    per_pair = np.asarray(jax.jit(lidar.ray_sphere_distances)(*args)).min(axis=1).reshape(15, 15)
    rows = slice(1, -1)  # the pole rows are one ray each in ray_distances (cos 90 deg = -4.4e-8 apart)
    np.testing.assert_allclose(got[rows], per_pair[rows], rtol=1e-5)  # two compilations: float32 rounding
    inside = centers.copy()
    inside[np.flatnonzero(mask)[-1]] = position  # the last used slot
    args_in = [jnp.asarray(x, jnp.float32) for x in (position, euler, inside, radii)] + [jnp.asarray(mask)]
    np.testing.assert_array_equal(np.asarray(distances_jit(*args_in)), 0.0)


def test_vmap_over_quadcopters_matches_loop():
    rng = np.random.default_rng(7)
    positions = rng.uniform(-5, 5, (6, 3)).astype(np.float32)
    eulers = rng.uniform(-1, 1, (6, 3)).astype(np.float32)
    centers = rng.uniform(-15, 15, (NUM_SPHERES, 3)).astype(np.float32)
    radii = rng.uniform(2, 6, NUM_SPHERES).astype(np.float32)
    mask = np.array([True, True, False, True])
    batched = jax.jit(jax.vmap(lidar.scan, in_axes=(0, 0, None, None, None)))(positions, eulers, centers, radii, mask)
    for i in range(6):
        single = scan_jit(positions[i], eulers[i], centers, radii, mask)
        np.testing.assert_allclose(np.asarray(batched[i]), np.asarray(single), atol=1e-6)


# --------------------------------------------------------------------------------------------------------
# Visible spheres (the scan's view of the world; the planner's "visible" teacher)
# --------------------------------------------------------------------------------------------------------
visible_jit = jax.jit(lidar.visible_spheres)


def np_visible(position, euler, centers, radii, mask) -> np.ndarray:
    """Index of each ray's first hit within range (analytic, float64), as a set of seen spheres."""
    rays = np_world_rays(euler).reshape(-1, 3)
    t = np.full((len(rays), len(radii)), np.inf)
    for k, (c, r, m) in enumerate(zip(centers, radii, mask, strict=True)):
        if not m:
            continue
        oc = np.asarray(c, np.float64) - position
        b = rays @ oc
        disc = b * b - (oc @ oc - r * r)
        with np.errstate(invalid="ignore"):
            near = b - np.sqrt(disc)
        t[:, k] = np.where((disc >= 0) & (near >= 0), near, np.inf)
    first = np.argmin(t, axis=1)
    hit = np.min(t, axis=1) <= RANGE_M
    seen = np.zeros(len(radii), bool)
    seen[first[hit]] = True
    return seen


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_visible_spheres_are_the_first_hits_within_range(seed):
    """Random worlds with occluded, out-of-range, between-the-rays and masked spheres against NumPy."""
    rng = np.random.default_rng(100 + seed)
    position = np.float32(rng.uniform(-2, 2, 3)).astype(np.float64)
    euler = np.float32([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-np.pi, np.pi)]).astype(np.float64)
    # A big sphere ahead, a small one straight behind it (occluded), one out of range, one masked.
    ahead = np_world_rays(euler)[7, 7]
    centers = np.float32([position + 10 * ahead, position + 20 * ahead, position + 40 * ahead,
                          position - 8 * ahead]).astype(np.float64)
    radii = np.float32([4.0, 1.0, 5.0, 3.0]).astype(np.float64)
    mask = np.array([True, True, True, False])
    got = np.asarray(visible_jit(*(jnp.asarray(x, jnp.float32) for x in (position, euler, centers, radii)),
                                 jnp.asarray(mask), RANGE_M))
    expected = np_visible(position, euler, centers, radii, mask)
    np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(got, [True, False, False, False])
    # A small sphere between four rays, 15 m out: in range, but no ray hits it.
    between = np_world_rays(euler)[7:9, 7:9].reshape(-1, 3).mean(0)
    between /= np.linalg.norm(between)
    c2 = np.float32([position + 15 * between, position + 40 * ahead, position + 40 * ahead, position + 40 * ahead])
    r2 = np.float32([0.5, 1.0, 1.0, 1.0])
    got2 = np.asarray(visible_jit(jnp.asarray(position, jnp.float32), jnp.asarray(euler, jnp.float32),
                                  jnp.asarray(c2), jnp.asarray(r2), jnp.asarray([True, False, False, False]), RANGE_M))
    assert not got2[0]
