"""Path-following controller (thesis 3.2, eq 3.2-3.22; ERRATA "Controller")."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quadjax.sim import controller as qc
from quadjax.sim import dynamics
from quadjax.sim import path as qpath

G = 9.81
MASS = 0.5
ARM = 0.5

control_jit = jax.jit(qc.control)

STRAIGHT_WAYPOINTS = np.array([[0.0, 0.0, 0.0], [50.0, 0.1, 0.0], [100.0, 0.0, 0.0]], np.float32)
CLOSED_LOOP_STEPS = 4000  # 40 s of flight


def f32(x) -> jax.Array:
    return jnp.asarray(np.asarray(x), jnp.float32)


def memory_from(case: dict) -> qc.ControllerState:
    return qc.ControllerState(
        integral=f32(case["integral_in"]),
        prev_error=f32(case["prev_error_in"]),
        prev_a_des=f32(case["prev_a_des_in"]),
    )


@pytest.mark.parametrize("index", range(30))
def test_matches_original_controller_vectors(controller_vectors, quad, gains, index):
    case = controller_vectors["cases"][index]
    thrust, memory = control_jit(
        f32(case["state"]),
        f32(case["path_point"]),
        f32(case["path_d1"]),
        f32(case["path_d2"]),
        memory_from(case),
        gains,
        quad,
    )
    np.testing.assert_allclose(np.asarray(memory.integral), case["integral_out"], rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(np.asarray(memory.prev_a_des), case["a_des_out"], rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(np.asarray(thrust), case["thrust_out"], rtol=1e-4, atol=1e-4)
    # The new previous error is this step's e_p = p_T - p (eq 3.3).
    e_p = np.array(case["path_point"]) - np.array(case["state"][0:3])
    np.testing.assert_allclose(np.asarray(memory.prev_error), e_p, atol=1e-4)
    assert np.all(np.abs(np.asarray(thrust)) <= 6.0)


def test_vector_path_points_lie_on_the_vector_paths(controller_vectors):
    """The cases' closest points/derivatives are QPMI evaluations on their own paths (cross-check)."""
    for case in controller_vectors["cases"][:5]:
        path = qpath.path_from_waypoints(np.array(case["path_waypoints"]), capacity=8)
        pos, d1, d2 = qpath.evaluate(path, jnp.float32(case["u_closest"]))
        np.testing.assert_allclose(np.asarray(pos), case["path_point"], atol=1e-3)
        np.testing.assert_allclose(np.asarray(d1), case["path_d1"], atol=1e-5)
        np.testing.assert_allclose(np.asarray(d2), case["path_d2"], atol=1e-6)


def test_hover_on_a_straight_path(quad, gains):
    """Level, at rest, on a straight path along x: thrusts ~ m g / 4, pitched forward by the velocity term.

    a_vel = K_v (2.5 x_hat) capped at 1 m/s^2, so a_des = (1, 0, 0): f_z = m g (eq 3.12), theta_des =
    1/g (eq 3.19), tau_theta = K_p,theta theta_des = l (F3 - F1), no roll or yaw torque.
    """
    path = qpath.path_from_waypoints(np.array([[0, 0, 0], [50, 0, 0], [100, 0, 0]], np.float32), capacity=8)
    u = jnp.float32(20.0)
    point, d1, d2 = qpath.evaluate(path, u)
    state = jnp.zeros(12).at[0:3].set(point)
    thrust, memory = control_jit(state, point, d1, d2, qc.init_controller(), gains, quad)
    thrust = np.asarray(thrust, np.float64)
    np.testing.assert_allclose(np.asarray(memory.prev_a_des), [1.0, 0.0, 0.0], atol=1e-6)
    assert thrust.sum() == pytest.approx(MASS * G, rel=1e-6)
    np.testing.assert_allclose(thrust, MASS * G / 4, atol=0.05)
    tau_theta = 0.405 * (1.0 / G)
    assert thrust[2] - thrust[0] == pytest.approx(tau_theta / ARM, rel=1e-4)
    assert thrust[1] == pytest.approx(thrust[3], abs=1e-6)  # no roll torque
    assert thrust[0] + thrust[2] == pytest.approx(thrust[1] + thrust[3], abs=1e-6)  # no yaw torque


def test_anti_windup_gates_integration_per_axis(quad, gains):
    """The integral accumulates e_p h only on axes where the previous |a_des| < 0.5 (ERRATA)."""
    state = jnp.zeros(12)
    point = f32([0.2, -0.3, 0.1])
    memory = qc.ControllerState(integral=f32([1.0, 2.0, 3.0]), prev_error=point, prev_a_des=f32([0.4, -0.6, 0.49]))
    _, new = control_jit(state, point, f32([1.0, 0.0, 0.0]), jnp.zeros(3), memory, gains, quad)
    expected = np.array([1.0 + 0.2 * 0.01, 2.0, 3.0 + 0.1 * 0.01])
    np.testing.assert_allclose(np.asarray(new.integral), expected, rtol=1e-6)


def test_heading_error_turns_the_short_way(quad, gains):
    """psi = 170 deg, path azimuth -170 deg: the yaw torque turns through 180 deg (+20 deg), not -340 deg."""
    path_d1 = f32([np.cos(np.deg2rad(-170.0)), np.sin(np.deg2rad(-170.0)), 0.0])
    state = jnp.zeros(12).at[5].set(np.deg2rad(170.0))
    thrust, _ = control_jit(state, jnp.zeros(3), path_d1, jnp.zeros(3), qc.init_controller(), gains, quad)
    thrust = np.asarray(thrust, np.float64)
    tau_psi = 0.08 * (-thrust[0] + thrust[1] - thrust[2] + thrust[3])
    assert tau_psi == pytest.approx(0.81 * np.deg2rad(20.0), rel=1e-3)


# --------------------------------------------------------------------------------------------------------
# Closed loop: controller + RK4 dynamics on the straight 3-waypoint path
# --------------------------------------------------------------------------------------------------------
@jax.jit
def fly_straight_path(start_state, quad, gains):
    path = qpath.path_from_waypoints(STRAIGHT_WAYPOINTS, capacity=8)
    u0 = qpath.closest_u_global(path, start_state[0:3])
    memory = qc.init_controller(qpath.evaluate(path, u0)[0] - start_state[0:3])

    def step(carry, _):
        state, memory, u = carry
        u = qpath.closest_u(path, state[0:3], u)
        point, d1, d2 = qpath.evaluate(path, u)
        thrust, memory = qc.control(state, point, d1, d2, memory, gains, quad)
        state, diverged = dynamics.safe_step(state, thrust, quad, quad.dt_s)
        distance = jnp.linalg.norm(qpath.evaluate(path, qpath.closest_u(path, state[0:3], u))[0] - state[0:3])
        return (state, memory, u), (state, u, distance, diverged)

    return jax.lax.scan(step, (start_state, memory, u0), None, length=CLOSED_LOOP_STEPS)[1]


def world_velocity(states: np.ndarray) -> np.ndarray:
    return np.asarray(jax.vmap(lambda s: dynamics.rotation_matrix(s[3:6]) @ s[6:9])(jnp.asarray(states)))


def test_closed_loop_tracks_a_straight_path(quad, gains):
    """From rest on the path: stays within 0.1 m, steady speed ~1 m/s (P-only velocity loop, ERRATA)."""
    states, u, distance, diverged = (np.asarray(a) for a in fly_straight_path(jnp.zeros(12), quad, gains))
    assert not diverged.any()
    assert np.all(np.isfinite(states))
    assert distance.max() < 0.1
    assert np.all(np.diff(u) >= -1e-4)  # progress never goes backwards
    speed = np.linalg.norm(world_velocity(states[2000:]), axis=1)
    assert np.all((speed > 0.9) & (speed < 1.2)), (speed.min(), speed.max())
    assert np.ptp(speed) < 0.02  # steady
    # 40 s at ~1 m/s (with a few seconds of acceleration): between 35 and 45 m along the path.
    assert 35.0 < u[-1] < 45.0
    # Heading follows the path azimuth (~0), attitude stays near hover.
    assert np.max(np.abs(states[:, 3:5])) < 0.15
    assert np.max(np.abs(states[1000:, 5])) < 0.01


def test_closed_loop_converges_from_off_the_path(quad, gains):
    start = jnp.zeros(12).at[0:3].set(f32([0.0, 2.0, -1.5]))
    states, _, distance, diverged = (np.asarray(a) for a in fly_straight_path(start, quad, gains))
    assert not diverged.any()
    assert distance[0] > 2.0
    assert distance[-1000:].max() < 0.1
    speed = np.linalg.norm(world_velocity(states[-500:]), axis=1)
    assert np.all((speed > 0.9) & (speed < 1.2))
