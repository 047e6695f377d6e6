"""Path-following controller (thesis 3.2, eq 3.2-3.22; ERRATA "Controller")."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quadjax.sim import controller as qc
from quadjax.sim import dynamics
from quadjax.sim import path as qpath
from quadjax.sim.params import DobGains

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


# --------------------------------------------------------------------------------------------------------
# The disturbance-observer kind ("dob", quadjax.sim.controller.control_dob)
# --------------------------------------------------------------------------------------------------------
DRAG = 0.3729


def np_rotation(euler) -> np.ndarray:
    """R = R_z(psi) R_y(theta) R_x(phi) (eq 2.2), as three NumPy matrices multiplied."""
    phi, theta, psi = (float(a) for a in euler)
    rx = np.array([[1, 0, 0], [0, np.cos(phi), -np.sin(phi)], [0, np.sin(phi), np.cos(phi)]])
    ry = np.array([[np.cos(theta), 0, np.sin(theta)], [0, 1, 0], [-np.sin(theta), 0, np.cos(theta)]])
    rz = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
    return rz @ ry @ rx


def np_nominal_acceleration(state, f, m=MASS, drag=DRAG, g=G) -> np.ndarray:
    """d(R nu)/dt of the thesis model in still air, float64: R (omega x nu) + R (f e3 - D nu) / m - g e3."""
    state = np.asarray(state, np.float64)
    r = np_rotation(state[3:6])
    nu, omega = state[6:9], state[9:12]
    return r @ np.cross(omega, nu) + r @ (np.array([0.0, 0.0, f]) - drag * nu) / m - np.array([0.0, 0.0, g])


def np_observer(state, prev_velocity, prev_accel, prev_thrust, d, ready, tau, h=0.01) -> np.ndarray:
    """The observer's update (module docstring of quadjax.sim.controller), transcribed in NumPy."""
    v = np_rotation(np.asarray(state)[3:6]) @ np.asarray(state, np.float64)[6:9]
    residual = (v - prev_velocity) / h - 0.5 * (prev_accel + np_nominal_acceleration(state, prev_thrust))
    return d + ready * h / (tau + h) * (residual - d)


def test_nominal_acceleration_is_the_derivative_of_the_world_velocity(quad):
    """a_nom = d(R nu)/dt of `dynamics.derivative` (chain rule through the Euler rates), and its NumPy transcription."""
    rng = np.random.default_rng(0)
    for _ in range(5):
        state = np.concatenate([rng.normal(size=3), rng.uniform(-0.6, 0.6, 3), rng.normal(size=3), rng.normal(size=3)])
        thrust = rng.uniform(0.5, 3.0, 4)
        f = thrust.sum()
        ours = np.asarray(qc.nominal_acceleration(f32(state), jnp.float32(f), quad))
        np.testing.assert_allclose(ours, np_nominal_acceleration(state, f), rtol=1e-4, atol=1e-4)
        # the same from the simulator: d/dt (R(eta) nu) = dR/deta eta_dot nu + R nu_dot
        dx = np.asarray(dynamics.derivative(f32(state), f32(thrust), quad), np.float64)
        eps = 1e-4
        dr = (np_rotation(state[3:6] + eps * dx[3:6]) - np_rotation(state[3:6] - eps * dx[3:6])) / (2 * eps)
        reference = dr @ state[6:9] + np_rotation(state[3:6]) @ dx[6:9]
        np.testing.assert_allclose(ours, reference, rtol=1e-3, atol=1e-3)


def test_observer_update_matches_numpy_transcription(quad):
    rng = np.random.default_rng(1)
    dob = DobGains.create(observer_tau_s=0.07, disturbance_max_mps2=1000.0)
    for ready in (0.0, 1.0):
        state = np.concatenate([rng.normal(size=3), rng.uniform(-0.5, 0.5, 3), rng.normal(size=3), rng.normal(size=3)])
        prev_v, prev_a, d = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        memory = qc.init_memory("dob", jnp.zeros(3)).replace(
            disturbance=f32(d), prev_velocity=f32(prev_v), prev_accel=f32(prev_a), prev_thrust=jnp.float32(4.0),
            ready=jnp.float32(ready))
        ours = np.asarray(qc.observe_disturbance(f32(state), memory, dob, quad))
        np.testing.assert_allclose(ours, np_observer(state, prev_v, prev_a, 4.0, d, ready, 0.07), rtol=1e-4, atol=1e-3)
    assert ready == 1.0 and not np.allclose(ours, d)


def rk4_with_force(state, thrust, quad, dt, force, wind):
    """RK4 of the thesis model plus a constant world-frame external force (added to nu_dot as R^T F / m)."""
    def f(x):
        dx = dynamics.derivative(x, thrust, quad, wind)
        return dx.at[6:9].add(dynamics.world_to_body(x[3:6], force) / quad.mass_kg)

    k1 = f(state)
    k2 = f(state + 0.5 * dt * k1)
    k3 = f(state + 0.5 * dt * k2)
    k4 = f(state + dt * k3)
    new = state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return new.at[3:6].set(dynamics.wrap_angle(new[3:6]))


@functools.partial(jax.jit, static_argnames=("kind", "steps"))
def hover(kind, quad, true_quad, gains, dob, wind, force, steps=3000):
    """Hold the origin (speed scale 0) for ``steps`` simulation steps in ``wind`` plus ``force`` [N]."""
    memory = qc.init_memory(kind, jnp.zeros(3))
    target, tangent = jnp.zeros(3), jnp.array([1.0, 0.0, 0.0])

    def step(carry, _):
        state, memory = carry
        thrust, memory = qc.command(kind, state, target, tangent, jnp.zeros(3), memory, gains, dob, quad,
                                    jnp.float32(0.0), jnp.float32(0.0))
        state = rk4_with_force(state, thrust, true_quad, quad.dt_s, force, wind)
        d = jnp.zeros(3) if memory.disturbance is None else memory.disturbance
        return (state, memory), (state, d)

    return jax.lax.scan(step, (jnp.zeros(12, jnp.float32), memory), None, length=steps)[1]


def test_observer_estimates_a_known_constant_force_in_still_air(quad, gains):
    """F = (0.6, -0.4, 0.3) N on 0.5 kg: the estimate converges to F / m within 1 % (and the position holds)."""
    force = f32([0.6, -0.4, 0.3])
    states, d = (np.asarray(a) for a in hover("dob", quad, quad, gains, DobGains(), jnp.zeros(3), force))
    expected = np.asarray(force) / MASS
    np.testing.assert_allclose(d[-500:], np.broadcast_to(expected, (500, 3)), rtol=0.01, atol=0.01 * 1.2)
    assert np.abs(d[-1] - expected).max() < 0.01 * np.abs(expected).max()
    assert np.linalg.norm(states[-500:, 0:3], axis=1).max() < 1e-3


def test_observer_estimate_in_steady_wind_is_the_drag_of_the_wind(quad, gains):
    """Wind w: the external acceleration is m^-1 D w = 0.7458 w (Table 3.1's isotropic drag)."""
    wind = f32([3.0, -4.0, 0.0])
    _, d = (np.asarray(a) for a in hover("dob", quad, quad, gains, DobGains(), wind, jnp.zeros(3)))
    np.testing.assert_allclose(d[-1], DRAG / MASS * np.asarray(wind), rtol=0.01, atol=1e-3)


@pytest.mark.parametrize("speed", [2.0, 8.0])
def test_dob_holds_hover_in_a_steady_wind_where_the_thesis_controller_drifts(quad, gains, speed):
    """Steady error < 0.01 m at 2 and 8 m/s (the thesis's controller: 0.7 m at 2 m/s, blown away at 8), tilted as
    the force balance D w = m g tan(tilt) says."""
    wind = f32([0.0, speed, 0.0])
    dob_states, _ = (np.asarray(a) for a in hover("dob", quad, quad, gains, DobGains(), wind, jnp.zeros(3)))
    thesis_states, _ = (np.asarray(a) for a in hover("thesis", quad, quad, gains, DobGains(), wind, jnp.zeros(3)))
    dob_error = np.linalg.norm(dob_states[-1000:, 0:3], axis=1)
    thesis_error = np.linalg.norm(thesis_states[-1000:, 0:3], axis=1)
    assert dob_error.max() < 0.01
    assert thesis_error.mean() > (0.5 if speed == 2.0 else 50.0)
    tilt = np.arccos(np.cos(dob_states[-1, 3]) * np.cos(dob_states[-1, 4]))
    assert tilt == pytest.approx(np.arctan(DRAG * speed / (MASS * G)), abs=1e-3)


def test_dob_rejects_a_thirty_percent_model_error(quad, gains):
    """True mass +30 %, drag -30 %, inertia +30 %, in 6 m/s of wind: the hover still holds within 0.01 m."""
    true_quad = quad.replace(mass_kg=1.3 * MASS, linear_drag=(0.7 * DRAG,) * 3, inertia_kgm2=(0.0065, 0.0065, 0.013))
    states, d = (np.asarray(a) for a in hover("dob", quad, true_quad, gains, DobGains(), f32([6.0, 0, 0]),
                                              jnp.zeros(3)))
    assert np.linalg.norm(states[-1000:, 0:3], axis=1).max() < 0.01
    assert np.all(np.isfinite(d))


def test_dob_keeps_the_tilt_limit_beyond_the_physical_wind_limit(quad, gains):
    """With a 45 deg limit (PX4's default) the physical limit is m g tan 45 / D = 13.2 m/s; 16 m/s needs
    atan(D w / m g) = 50.6 deg: the tilt stays at the limit and the wind wins."""
    states, _ = (np.asarray(a) for a in hover("dob", quad, quad, gains, DobGains(tilt_max_deg=45.0),
                                              f32([16.0, 0, 0]), jnp.zeros(3)))
    tilt = np.rad2deg(np.arccos(np.cos(states[:, 3]) * np.cos(states[:, 4])))
    assert tilt.max() < 46.0 and tilt[-1] == pytest.approx(45.0, abs=0.5)
    assert states[-1, 0] > 10.0  # blown downwind


def test_dob_in_still_air_cruises_at_the_reference_speed_on_the_path(quad, gains):
    """No disturbance: the estimate stays ~0; with the drag compensated the speed reaches V = 2.5 m/s (eq 3.7)."""
    path = qpath.path_from_waypoints(STRAIGHT_WAYPOINTS, capacity=8)
    dob = DobGains()

    @jax.jit
    def fly():
        def step(carry, _):
            state, memory, u = carry
            u = qpath.closest_u(path, state[0:3], u)
            point, d1, d2 = qpath.evaluate(path, u)
            thrust, memory = qc.control_dob(state, point, d1, d2, memory, gains, dob, quad)
            state, _ = dynamics.safe_step(state, thrust, quad, quad.dt_s)
            distance = jnp.linalg.norm(qpath.evaluate(path, qpath.closest_u(path, state[0:3], u))[0] - state[0:3])
            return (state, memory, u), (state, distance, memory.disturbance)

        carry = (jnp.zeros(12), qc.init_memory("dob", jnp.zeros(3)), jnp.float32(0.0))
        return jax.lax.scan(step, carry, None, length=3000)[1]

    states, distance, d = (np.asarray(a) for a in fly())
    assert np.abs(d).max() < 0.05  # the model is exact up to the integrator
    assert distance.max() < 0.1
    speed = np.linalg.norm(world_velocity(states[1500:]), axis=1)
    assert np.all(np.abs(speed - 2.5) < 0.02), (speed.min(), speed.max())


def test_controller_kinds_and_the_thesis_memory_pytree():
    """The thesis's memory has its three arrays only (the dob fields are None) and serialises as before."""
    from flax import serialization

    thesis = qc.init_memory("thesis", f32([1.0, 2.0, 3.0]))
    assert len(jax.tree.leaves(thesis)) == 3
    assert jax.tree.structure(thesis) == jax.tree.structure(qc.init_controller(f32([1.0, 2.0, 3.0])))
    state = serialization.to_state_dict(thesis)
    assert set(state) == {"integral", "prev_error", "prev_a_des"}
    restored = serialization.from_state_dict(thesis, {k: np.asarray(v) + 1.0 for k, v in state.items()})
    np.testing.assert_allclose(np.asarray(restored.prev_error), [2.0, 3.0, 4.0])
    dob = qc.init_memory("dob")
    assert len(jax.tree.leaves(dob)) == 8
    back = serialization.from_state_dict(dob, serialization.to_state_dict(dob))
    assert jax.tree.structure(back) == jax.tree.structure(dob)
    with pytest.raises(ValueError, match="Missing field disturbance"):
        serialization.from_state_dict(dob, state)
    with pytest.raises(ValueError, match=r"EnvParams.controller = 'pid': allowed thesis, dob") as err:
        qc.init_memory("pid")
    assert "\n" not in str(err.value)
