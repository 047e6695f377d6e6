"""The pursuit waypoint action (quadjax.env.actions.pursuit) against a NumPy transcription of its frame (an
axis-angle rotation, not the module's Rodrigues form), the teacher's inverse, and the invariant it exists for: a
zero action holds the helix where the spherical action's zero drifts off it."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import quadjax.env as qenv
from quadjax.env.actions import pursuit, spherical
from quadjax.sim import path as qpath
from quadjax.training.config import from_dict


def _random_path(seed: int) -> qpath.Path:
    rng = np.random.default_rng(seed)
    wp = np.cumsum(rng.normal(size=(5, 3)) * [6.0, 6.0, 2.0] + [8.0, 0.0, 0.0], axis=0)
    return qpath.path_from_waypoints(jnp.asarray(wp, jnp.float32))


def _numpy_frame(path, u: float, pos: np.ndarray, lookahead: float):
    """(e, h', v'): h, v of the tangent turned about unit(t x e) by the angle between t and e."""
    d1 = np.asarray(qpath.evaluate(path, jnp.float32(u))[1], np.float64)
    t = d1 / np.linalg.norm(d1)
    h = np.cross([0.0, 0.0, 1.0], t)
    h /= np.linalg.norm(h)
    v = np.cross(t, h)
    p_look = np.asarray(qpath.evaluate(path, jnp.float32(min(u + lookahead, float(path.length))))[0], np.float64)
    e = (p_look - pos) / np.linalg.norm(p_look - pos)
    axis = np.cross(t, e)
    angle = np.arctan2(np.linalg.norm(axis), t @ e)
    k = axis / np.linalg.norm(axis)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    rot = np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * kx @ kx
    return e, rot @ h, rot @ v


def test_frame_and_waypoint_match_a_numpy_transcription():
    rng = np.random.default_rng(11)
    path = _random_path(3)
    for _ in range(10):
        u = float(rng.uniform(1.0, float(path.length) - 8.0))
        pos = np.asarray(qpath.evaluate(path, jnp.float32(u))[0]) + rng.normal(size=3) * 2.0
        a = rng.uniform(-1.0, 1.0, size=3)
        e, h, v = _numpy_frame(path, u, pos, 5.0)
        got = pursuit.frame(path, jnp.float32(u), jnp.asarray(pos, jnp.float32), 5.0)
        for g, w in zip(got, (e, h, v), strict=True):
            np.testing.assert_allclose(np.asarray(g), w, atol=2e-5)
        az, el, r = np.pi * a[0], np.pi / 2 * a[1], 5.0 * (a[2] + 1.0) / 2.0
        want = pos + r * (np.cos(el) * np.cos(az) * e + np.cos(el) * np.sin(az) * h + np.sin(el) * v)
        w = spherical.waypoint_in(got, jnp.asarray(pos, jnp.float32), jnp.asarray(a, jnp.float32), 5.0)
        np.testing.assert_allclose(np.asarray(w), want, atol=1e-4)


def test_on_a_straight_path_the_frame_is_the_spherical_one_and_off_it_points_back():
    path = qpath.path_from_waypoints(jnp.asarray([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0], [100.0, 0.0, 0.0]]))
    e, h, v = pursuit.frame(path, jnp.float32(20.0), jnp.array([20.0, 0.0, 0.0]), 5.0)
    np.testing.assert_allclose(np.asarray(e), [1.0, 0.0, 0.0], atol=1e-5)
    np.testing.assert_allclose(np.asarray(h), [0.0, 1.0, 0.0], atol=1e-5)
    np.testing.assert_allclose(np.asarray(v), [0.0, 0.0, 1.0], atol=1e-5)
    e, h, v = pursuit.frame(path, jnp.float32(20.0), jnp.array([20.0, 5.0, 0.0]), 5.0)  # 5 m to the left
    np.testing.assert_allclose(np.asarray(e), np.array([1.0, -1.0, 0.0]) / np.sqrt(2.0), atol=1e-5)
    np.testing.assert_allclose(np.asarray(v), [0.0, 0.0, 1.0], atol=1e-5)  # turned about v: still up
    # the lookahead point where the quadcopter is (the path's end): the path's own frame
    e, _, _ = pursuit.frame(path, jnp.float32(100.0), jnp.array([100.0, 0.0, 0.0]), 5.0)
    np.testing.assert_allclose(np.asarray(e), [1.0, 0.0, 0.0], atol=1e-5)


def test_toward_inverts_the_waypoint_and_a_zero_offset_is_the_zero_action():
    """The teacher's label: its waypoint is the displaced lookahead point (within the radius); on the path with
    no offset the label is (0, 0, 1), flying at full radius straight at the lookahead point."""
    params = qenv.make("beginner", action="pursuit").default_params
    path = _random_path(7)
    rng = np.random.default_rng(5)
    for i in range(8):
        u = jnp.float32(rng.uniform(1.0, float(path.length) - 8.0))
        pos = qpath.evaluate(path, u)[0] + jnp.asarray(rng.normal(size=3) * 1.5, jnp.float32)
        offset = jnp.asarray(rng.normal(size=3) * (1.0 if i % 2 else 4.0), jnp.float32)
        a = pursuit.PursuitAction.toward(path, u, pos, offset, params)
        seg = pursuit.PursuitAction.apply(None, path, u, u, pos, a, params)
        target = qpath.evaluate(path, u + params.lookahead_m)[0] + offset
        d = np.asarray(target - pos)
        want = d * min(1.0, params.waypoint_radius_m / np.linalg.norm(d))
        np.testing.assert_allclose(np.asarray(seg.end - pos), want, atol=2e-3)
    straight = qpath.path_from_waypoints(jnp.asarray([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0], [100.0, 0.0, 0.0]]))
    a = pursuit.PursuitAction.toward(straight, jnp.float32(20.0), jnp.array([20.0, 0.0, 0.0]), jnp.zeros(3), params)
    np.testing.assert_allclose(np.asarray(a), [0.0, 0.0, 1.0], atol=1e-4)


def _zero_action_path_error(kind: str) -> float:
    env = qenv.make("helix", action=kind, controller="dob")
    params = env.default_params
    _, state = env.reset(jax.random.PRNGKey(0), params)

    @jax.jit
    def fly(state):
        def body(s, _):
            _, s, _, _, _, info = env.step_env(jax.random.PRNGKey(1), s, jnp.array([0.0, 0.0, 1.0]), params)
            return s, info["path_error"]

        return jax.lax.scan(body, state, None, length=400)[1]

    return float(np.mean(np.asarray(fly(state))[100:]))  # after the start's transient


@pytest.mark.parametrize("kind, low, high", [("pursuit", 0.0, 0.5), ("spherical", 2.0, np.inf)])
def test_a_zero_action_holds_the_helix_only_in_the_pursuit_frame(kind, low, high):
    """The invariant the action exists for: its zero is pure pursuit of the lookahead point, so it stays on the
    helix (R = 110 m: a 5 m chord cuts 0.1 m); the spherical zero flies the tangent and drifts off by metres."""
    assert low <= _zero_action_path_error(kind) < high


def test_pursuit_contract_config_and_export_meaning():
    env = qenv.make("beginner", action="pursuit")
    assert env.action_space.shape == (3,)
    config = from_dict({"env_overrides": {"action": "pursuit", "reward": {"progress_per_m": 50.0}}, "bc_coef": 1.0})
    assert qenv.observation_options(config.env_overrides) == {"action": "pursuit"}  # travels to evaluation
    scale, shift, name, doc = pursuit.PursuitAction.physical(env.default_params)
    assert name == "waypoint" and "5.0 m ahead" in doc
    np.testing.assert_allclose(scale, (np.pi, np.pi / 2, 2.5), rtol=1e-6)
    np.testing.assert_allclose(shift, (0.0, 0.0, 2.5))
