"""QPMI path (thesis 2.3, eq 2.20-2.28; ERRATA "Path") against the original's vectors and a NumPy reference."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadjax.sim import path as qpath

SMALL_CAPACITY = 8
LARGE_CAPACITY = 32
PADDED_QUERIES = 128  # every batch of u / query points is padded to this length: one compile per function

make_path_jit = jax.jit(qpath.make_path)
evaluate_many = jax.jit(jax.vmap(qpath.evaluate, in_axes=(None, 0)))
frame_many = jax.jit(jax.vmap(qpath.frame, in_axes=(None, 0)))
closest_global_many = jax.jit(jax.vmap(qpath.closest_u_global, in_axes=(None, 0)))
closest_warm_many = jax.jit(jax.vmap(qpath.closest_u, in_axes=(None, 0, 0)))


def build(waypoints, capacity: int) -> qpath.Path:
    padded, n = qpath.pad_waypoints(np.asarray(waypoints, np.float32), capacity)
    return make_path_jit(padded, n)


def _pad(x: np.ndarray) -> tuple[jax.Array, int]:
    x = np.asarray(x, np.float32)
    n = x.shape[0]
    assert n <= PADDED_QUERIES
    pad = np.repeat(x[-1:], PADDED_QUERIES - n, axis=0)
    return jnp.asarray(np.concatenate([x, pad], axis=0)), n


def evaluate_at(path, us) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    u, n = _pad(us)
    return tuple(np.asarray(a, np.float64)[:n] for a in evaluate_many(path, u))


def frame_at(path, us) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    u, n = _pad(us)
    return tuple(np.asarray(a, np.float64)[:n] for a in frame_many(path, u))


def closest_global_at(path, queries) -> np.ndarray:
    q, n = _pad(queries)
    return np.asarray(closest_global_many(path, q), np.float64)[:n]


def closest_warm_at(path, queries, u_prev) -> np.ndarray:
    q, n = _pad(queries)
    u, _ = _pad(u_prev)
    return np.asarray(closest_warm_many(path, q, u), np.float64)[:n]


# --------------------------------------------------------------------------------------------------------
# Independent float64 NumPy QPMI in the thesis's global form (eq 2.22-2.28).
# --------------------------------------------------------------------------------------------------------
class NumpyQPMI:
    def __init__(self, waypoints):
        self.w = np.asarray(waypoints, np.float64)
        n = len(self.w)
        self.u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(self.w, axis=0), axis=1))])
        self.length = self.u[-1]
        # coeffs[m] = (a, b, c) per axis of the quadratic through waypoints m-1, m, m+1 (eq 2.23).
        self.coeffs = {}
        for m in range(1, n - 1):
            vander = np.array([[self.u[j] ** 2, self.u[j], 1.0] for j in (m - 1, m, m + 1)])
            self.coeffs[m] = np.linalg.solve(vander, self.w[m - 1 : m + 2])  # (3, 3): rows a, b, c

    def _poly(self, m: int, u: float):
        a, b, c = self.coeffs[m]
        return a * u**2 + b * u + c, 2 * a * u + b, 2 * a  # eq 2.22, 2.27, 2.28

    def evaluate(self, u: float):
        """Eq 2.25: first stretch x_2, blended interior stretches, last stretch x_{n-1} (1-based)."""
        n = len(self.w)
        k = int(np.clip(np.searchsorted(self.u, u, side="right") - 1, 0, n - 2))
        if k == 0:
            return self._poly(1, u)
        if k == n - 2:
            return self._poly(n - 2, u)
        mu_r = (u - self.u[k]) / (self.u[k + 1] - self.u[k])  # eq 2.26
        mu_f = 1.0 - mu_r
        left, right = self._poly(k, u), self._poly(k + 1, u)
        return tuple(mu_f * lv + mu_r * rv for lv, rv in zip(left, right, strict=True))

    def frame(self, u: float):
        """t = d1/|d1|, n = d2/|d2| re-orthogonalised via b = t x n / |t x n|, n = -t x b (ERRATA)."""
        _, d1, d2 = self.evaluate(u)
        t = d1 / np.linalg.norm(d1)
        n = d2 / np.linalg.norm(d2)
        b = np.cross(t, n)
        b /= np.linalg.norm(b)
        n = -np.cross(t, b)
        return t, n / np.linalg.norm(n), b

    def positions(self, us: np.ndarray) -> np.ndarray:
        return np.array([self.evaluate(u)[0] for u in us])

    def dense_positions(self, us: np.ndarray) -> np.ndarray:
        """Vectorised eq 2.25 at many u."""
        n = len(self.w)
        k = np.clip(np.searchsorted(self.u, us, side="right") - 1, 0, n - 2)
        left = np.clip(k, 1, n - 2)
        right = np.clip(k + 1, 1, n - 2)
        mu_r = np.clip((us - self.u[k]) / (self.u[k + 1] - self.u[k]), 0.0, 1.0)[:, None]
        coeffs = np.stack([self.coeffs[m] for m in range(1, n - 1)])  # (n-2, 3, 3)

        def poly(m):
            a, b, c = coeffs[m - 1, 0, :], coeffs[m - 1, 1, :], coeffs[m - 1, 2, :]
            return a * us[:, None] ** 2 + b * us[:, None] + c

        return (1.0 - mu_r) * poly(left) + mu_r * poly(right)

    def brute_force_closest(self, query: np.ndarray, step: float = 0.01) -> float:
        """Minimum distance from ``query``: a dense grid on [0, L], then a 1e-5 m grid around its best."""
        us = np.linspace(0.0, self.length, int(np.ceil(self.length / step)) + 1)
        u_best = us[np.argmin(np.linalg.norm(self.dense_positions(us) - query, axis=1))]
        fine = np.clip(np.linspace(u_best - 2 * step, u_best + 2 * step, 4001), 0.0, self.length)
        return float(np.min(np.linalg.norm(self.dense_positions(fine) - query, axis=1)))


# --------------------------------------------------------------------------------------------------------
# Strategies
# --------------------------------------------------------------------------------------------------------
@st.composite
def waypoint_sets(draw, max_waypoints: int = SMALL_CAPACITY):
    """3..max waypoints from the origin, segments 20-60 m, azimuth chi_0 +- 60 deg, elevation +- 45 deg."""
    n = draw(st.integers(3, max_waypoints))
    chi0 = draw(st.floats(-np.pi, np.pi))
    points = [np.zeros(3)]
    for _ in range(n - 1):
        d = draw(st.floats(20.0, 60.0))
        chi = chi0 + draw(st.floats(-np.pi / 3, np.pi / 3))
        nu = draw(st.floats(-np.pi / 4, np.pi / 4))
        step = d * np.array([np.cos(chi) * np.cos(nu), np.sin(chi) * np.cos(nu), np.sin(nu)])
        points.append(points[-1] + step)
    return np.array(points)


def path_ids(vectors):
    return [f"{i}-{len(p['waypoints'])}wp" for i, p in enumerate(vectors["paths"])]


# --------------------------------------------------------------------------------------------------------
# Reference vectors (the original implementation)
# --------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("index", range(6))
def test_numpy_reference_reproduces_vectors(qpmi_vectors, index):
    """Sanity check of this file's NumPy reference (float64) against the original's numbers."""
    ref = qpmi_vectors["paths"][index]
    qpmi = NumpyQPMI(ref["waypoints"])
    np.testing.assert_allclose(qpmi.u, ref["u_at_waypoints"], rtol=1e-9, atol=1e-9)
    for sample in ref["samples"][:20]:
        pos, d1, d2 = qpmi.evaluate(sample["u"])
        t, n, b = qpmi.frame(sample["u"])
        for name, value in [("pos", pos), ("d1", d1), ("d2", d2), ("t", t), ("n", n), ("b", b)]:
            np.testing.assert_allclose(value, sample[name], rtol=1e-6, atol=1e-7, err_msg=name)


@pytest.mark.parametrize("index", range(6))
def test_path_matches_vectors(qpmi_vectors, index):
    """pos, d1, d2, t, n, b at every sample of all six paths (incl. 3-waypoint and 26-waypoint helix)."""
    ref = qpmi_vectors["paths"][index]
    path = build(ref["waypoints"], LARGE_CAPACITY)
    n_wp = len(ref["waypoints"])
    assert int(path.num_waypoints) == n_wp
    np.testing.assert_allclose(np.asarray(path.u_waypoints)[:n_wp], ref["u_at_waypoints"], rtol=2e-6)
    assert float(path.length) == pytest.approx(ref["length"], rel=2e-6)

    us = np.array([s["u"] for s in ref["samples"]])
    pos, d1, d2 = evaluate_at(path, us)
    _, t, n, b = frame_at(path, us)
    for name, got in [("pos", pos), ("d1", d1), ("d2", d2), ("t", t), ("n", n), ("b", b)]:
        expected = np.array([s[name] for s in ref["samples"]])
        scale = np.max(np.abs(expected))
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-4 * scale, err_msg=name)


@pytest.mark.parametrize("index", range(6))
def test_closest_point_matches_vectors(qpmi_vectors, index):
    """Global closest point vs the original's dense global search."""
    ref = qpmi_vectors["paths"][index]
    path = build(ref["waypoints"], LARGE_CAPACITY)
    queries = np.array([c["query"] for c in ref["closest"]])
    u = closest_global_at(path, queries)
    pos, _, _ = evaluate_at(path, u)
    distance = np.linalg.norm(pos - queries, axis=1)
    np.testing.assert_allclose(distance, [c["distance"] for c in ref["closest"]], atol=1e-3)
    np.testing.assert_allclose(u, [c["u_closest"] for c in ref["closest"]], atol=2e-2)


# --------------------------------------------------------------------------------------------------------
# Random paths against the NumPy reference
# --------------------------------------------------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(waypoint_sets(), st.integers(0, 2**31 - 1))
def test_random_paths_match_numpy_reference(waypoints, seed):
    path = build(waypoints, SMALL_CAPACITY)
    qpmi = NumpyQPMI(np.float32(waypoints))
    us = np.random.default_rng(seed).uniform(0.0, qpmi.length, 40)
    pos, d1, d2 = evaluate_at(path, us)
    ref = [qpmi.evaluate(u) for u in us]
    np.testing.assert_allclose(pos, [r[0] for r in ref], atol=2e-4 * max(1.0, qpmi.length / 100))
    np.testing.assert_allclose(d1, [r[1] for r in ref], atol=2e-5)
    np.testing.assert_allclose(d2, [r[2] for r in ref], atol=2e-6)


@settings(max_examples=25, deadline=None)
@given(waypoint_sets())
def test_passes_through_waypoints_with_g1_g2_continuity(waypoints):
    path = build(waypoints, SMALL_CAPACITY)
    u_wp = np.asarray(path.u_waypoints, np.float64)[: len(waypoints)]
    pos, d1, d2 = evaluate_at(path, u_wp)
    np.testing.assert_allclose(pos, waypoints, atol=1e-4 * max(1.0, u_wp[-1] / 50))

    interior = u_wp[1:-1]
    eps = 1e-4  # a few float32 ulps of u at 500 m
    _, d1_left, d2_left = evaluate_at(path, interior - eps)
    _, d1_right, d2_right = evaluate_at(path, interior + eps)
    # G1 / G2 of the thesis derivatives (eq 2.27, 2.28 inserted into eq 2.25): continuous across waypoints
    # (d1 may change by |d2| * 2 eps ~ 1e-5 across the gap; a G1 break would be O(0.1)).
    np.testing.assert_allclose(d1_left, d1_right, atol=5e-5)
    np.testing.assert_allclose(d2_left, d2_right, atol=1e-6)
    np.testing.assert_allclose(d1_left, d1[1:-1], atol=5e-5)
    np.testing.assert_allclose(d2_left, d2[1:-1], atol=1e-6)

    # G1 of the curve itself: second-order one-sided difference quotients of P(u) (each side is a smooth
    # cubic blend) agree with d1 at the waypoint, from the left and from the right.
    h = 0.25
    p_m1, p_m2, p_p1, p_p2 = (evaluate_at(path, interior + k * h)[0] for k in (-1, -2, 1, 2))
    left_slope = (3 * pos[1:-1] - 4 * p_m1 + p_m2) / (2 * h)
    right_slope = (-3 * pos[1:-1] + 4 * p_p1 - p_p2) / (2 * h)
    np.testing.assert_allclose(left_slope, d1[1:-1], atol=2e-3)
    np.testing.assert_allclose(right_slope, d1[1:-1], atol=2e-3)


@settings(max_examples=20, deadline=None)
@given(waypoint_sets())
def test_capacity_does_not_change_the_path(waypoints):
    small = build(waypoints, SMALL_CAPACITY)
    large = build(waypoints, LARGE_CAPACITY)
    assert float(small.length) == pytest.approx(float(large.length), rel=1e-6)
    us = np.linspace(-5.0, float(small.length) + 5.0, 101)  # includes extrapolation at both ends
    for a, b in zip(evaluate_at(small, us), evaluate_at(large, us), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-5)
    q = np.asarray(small.waypoints)[1] + np.array([1.0, -2.0, 0.5])
    u_small = closest_global_at(small, q[None])
    u_large = closest_global_at(large, q[None])
    np.testing.assert_allclose(u_small, u_large, atol=1e-2)


@settings(max_examples=25, deadline=None)
@given(waypoint_sets(), st.integers(0, 2**31 - 1))
def test_frame_is_orthonormal_and_right_handed(waypoints, seed):
    path = build(waypoints, SMALL_CAPACITY)
    us = np.random.default_rng(seed).uniform(0.0, float(path.length), 40)
    _, d1, d2 = evaluate_at(path, us)
    _, t, n, b = frame_at(path, us)
    for name, v in [("t", t), ("n", n), ("b", b)]:
        np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-5, err_msg=name)
    np.testing.assert_allclose(np.sum(t * n, axis=1), 0.0, atol=1e-5)
    np.testing.assert_allclose(np.sum(t * b, axis=1), 0.0, atol=1e-5)
    np.testing.assert_allclose(np.sum(n * b, axis=1), 0.0, atol=1e-5)
    np.testing.assert_allclose(np.cross(t, n), b, atol=1e-5)
    np.testing.assert_allclose(t, d1 / np.linalg.norm(d1, axis=1, keepdims=True), atol=1e-5)
    # n points to the side of d2 (the curvature side), b is perpendicular to d2.
    curved = np.linalg.norm(np.cross(t, d2), axis=1) > 1e-4
    assert np.all(np.sum(n * d2, axis=1)[curved] > 0)
    np.testing.assert_allclose(np.sum(b * d2, axis=1)[curved], 0.0, atol=1e-6)


def test_frame_on_a_straight_path_is_finite_and_orthonormal():
    """Collinear waypoints: d2 = 0, the normal falls back to a horizontal direction."""
    for waypoints in ([[0, 0, 0], [50, 0, 0], [100, 0, 0]], [[0, 0, 0], [0, 0, 50], [0, 0, 100]]):
        path = build(waypoints, SMALL_CAPACITY)
        _, t, n, b = frame_at(path, np.linspace(0.0, 100.0, 11))
        assert np.all(np.isfinite(t)) and np.all(np.isfinite(n)) and np.all(np.isfinite(b))
        np.testing.assert_allclose(np.cross(t, n), b, atol=1e-6)
        np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6)
        np.testing.assert_allclose(np.sum(t * n, axis=1), 0.0, atol=1e-6)


# --------------------------------------------------------------------------------------------------------
# Closest point against brute force
# --------------------------------------------------------------------------------------------------------
def _queries_near(qpmi: NumpyQPMI, seed: int, count: int, max_offset_m: float):
    rng = np.random.default_rng(seed)
    u0 = rng.uniform(0.0, qpmi.length, count)
    offsets = rng.normal(size=(count, 3))
    offsets *= (rng.uniform(0.0, max_offset_m, count) / np.linalg.norm(offsets, axis=1))[:, None]
    return u0, qpmi.positions(u0) + offsets


@settings(max_examples=15, deadline=None)
@given(waypoint_sets(), st.integers(0, 2**31 - 1))
def test_closest_u_global_matches_brute_force(waypoints, seed):
    path = build(waypoints, SMALL_CAPACITY)
    qpmi = NumpyQPMI(np.float32(waypoints))
    _, queries = _queries_near(qpmi, seed, 6, max_offset_m=4.0)
    u = closest_global_at(path, queries)
    assert np.all((u >= 0.0) & (u <= float(path.length)))
    distance = np.linalg.norm(qpmi.positions(u) - queries, axis=1)
    brute = np.array([qpmi.brute_force_closest(q) for q in queries])
    np.testing.assert_allclose(distance, brute, atol=1e-3)


@settings(max_examples=15, deadline=None)
@given(waypoint_sets(), st.integers(0, 2**31 - 1))
def test_closest_u_warm_started_matches_brute_force(waypoints, seed):
    """Warm start within the search window [u_prev - 1, u_prev + 3] finds the true closest point."""
    path = build(waypoints, SMALL_CAPACITY)
    qpmi = NumpyQPMI(np.float32(waypoints))
    rng = np.random.default_rng(seed)
    u_true = rng.uniform(2.0, qpmi.length - 2.0, 6)
    _, _, n, b = frame_at(path, u_true)
    # Offsets in the normal plane of the thesis frame: the closest point stays close to u_true.
    angle = rng.uniform(0, 2 * np.pi, 6)[:, None]
    queries = qpmi.positions(u_true) + rng.uniform(0.0, 2.0, 6)[:, None] * (np.cos(angle) * n + np.sin(angle) * b)
    u_prev = u_true + rng.uniform(-2.0, 0.5, 6)
    u = closest_warm_at(path, queries, u_prev)
    distance = np.linalg.norm(qpmi.positions(u) - queries, axis=1)
    brute = np.array([qpmi.brute_force_closest(q) for q in queries])
    np.testing.assert_allclose(distance, brute, atol=1e-3)


def test_warm_started_projection_never_jumps_turns_on_the_helix(qpmi_vectors):
    """Walk a point along the helix with small offsets; the projection follows it and never jumps to
    the other turn (25 m away in z but ~690 m away in u)."""
    ref = qpmi_vectors["paths"][5]
    assert len(ref["waypoints"]) == 26
    path = build(ref["waypoints"], LARGE_CAPACITY)
    step_m = 0.4
    num = int(float(path.length) / step_m) - 1

    @jax.jit
    def walk(path):
        u_start = qpath.closest_u_global(path, path.waypoints[0] + jnp.array([0.5, 0.0, 0.3]))

        def body(u_est, i):
            u_true = i * step_m
            p, t, n, b = qpath.frame(path, u_true)
            # Offset in the normal plane, radius 0..2.5 m, rotating around the path.
            radius = 1.25 + 1.25 * jnp.sin(0.05 * i)
            query = p + radius * (jnp.cos(0.11 * i) * n + jnp.sin(0.11 * i) * b)
            u_est = qpath.closest_u(path, query, u_est)
            return u_est, (u_est, u_true, jnp.linalg.norm(qpath.evaluate(path, u_est)[0] - query))

        return jax.lax.scan(body, u_start, jnp.arange(1, num, dtype=jnp.float32))[1]

    u_est, u_true, distance = (np.asarray(a, np.float64) for a in walk(path))
    assert np.max(np.abs(u_est - u_true)) < 0.1
    assert np.all(np.diff(u_est) > 0)
    assert np.max(distance) < 2.6


def test_global_projection_on_the_helix_picks_the_right_turn(qpmi_vectors):
    """Points beside the first and second turn (same x, y; 25 m apart in z) project onto their own turn."""
    ref = qpmi_vectors["paths"][5]
    path = build(ref["waypoints"], LARGE_CAPACITY)
    qpmi = NumpyQPMI(ref["waypoints"])
    u_first = np.array([100.0, 300.0, 500.0])
    u_second = u_first + 0.5 * qpmi.length  # one full turn later
    points = np.concatenate([qpmi.positions(u_first), qpmi.positions(u_second)])
    queries = points * np.array([1.02, 1.02, 1.0])  # 2 % further out, same height
    u = closest_global_at(path, queries)
    np.testing.assert_allclose(u, np.concatenate([u_first, u_second]), atol=1.0)


# --------------------------------------------------------------------------------------------------------
# Construction helpers
# --------------------------------------------------------------------------------------------------------
def test_pad_waypoints_repeats_the_last_and_rejects_bad_sizes():
    wp = np.array([[0, 0, 0], [1, 0, 0], [2, 1, 0]], np.float32)
    padded, n = qpath.pad_waypoints(wp, 5)
    assert int(n) == 3
    np.testing.assert_array_equal(np.asarray(padded), np.concatenate([wp, wp[-1:], wp[-1:]]))
    with pytest.raises(ValueError, match="at least 3"):
        qpath.pad_waypoints(wp[:2], 5)
    with pytest.raises(ValueError, match="capacity"):
        qpath.pad_waypoints(wp, 2)


def test_make_path_vmaps_over_paths_with_different_waypoint_counts():
    a = np.array([[0, 0, 0], [40, 5, 0], [80, 0, 5]], np.float32)
    b = np.array([[0, 0, 0], [30, 0, 0], [60, 10, 0], [90, 10, 10], [120, 0, 0]], np.float32)
    padded = jnp.stack([qpath.pad_waypoints(a, SMALL_CAPACITY)[0], qpath.pad_waypoints(b, SMALL_CAPACITY)[0]])
    paths = jax.jit(jax.vmap(qpath.make_path))(padded, jnp.array([3, 5]))
    for i, wp in enumerate((a, b)):
        single = build(wp, SMALL_CAPACITY)
        us = np.linspace(0.0, float(single.length), 23)
        expected = evaluate_at(single, us)[0]
        got = np.asarray(jax.vmap(lambda u, i=i: qpath.evaluate(jax.tree.map(lambda x: x[i], paths), u)[0])(us))
        np.testing.assert_allclose(got, expected, atol=1e-4)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_waypoints_follow_errata(seed):
    """7 waypoints from the origin, 50 m apart, azimuths within chi_0 +- 45 deg, elevations within +- 45 deg."""
    wp = np.asarray(qpath.random_waypoints(jax.random.key(seed)), np.float64)
    assert wp.shape == (7, 3)
    np.testing.assert_array_equal(wp[0], 0.0)
    steps = np.diff(wp, axis=0)
    np.testing.assert_allclose(np.linalg.norm(steps, axis=1), 50.0, rtol=1e-5)
    elevation = np.arcsin(steps[:, 2] / 50.0)
    assert np.all(np.abs(elevation) <= np.pi / 4 + 1e-5)
    azimuth = np.arctan2(steps[:, 1], steps[:, 0])
    spread = np.angle(np.exp(1j * (azimuth[:, None] - azimuth[None, :])))  # pairwise differences
    assert np.max(np.abs(spread)) <= np.pi / 2 + 1e-5
