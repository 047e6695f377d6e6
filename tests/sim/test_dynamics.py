"""Quadcopter model (thesis 2.1, eq 2.2-2.16; ERRATA "Dynamics") against independent NumPy references."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadjax.sim import dynamics
from quadjax.sim.params import QuadParams

G = 9.81
MASS = 0.5
LINEAR_DRAG_W = 0.3729

derivative_jit = jax.jit(dynamics.derivative)
rk4_step_jit = jax.jit(dynamics.rk4_step)
safe_step_jit = jax.jit(dynamics.safe_step)
rotation_jit = jax.jit(dynamics.rotation_matrix)
wrap_jit = jax.jit(dynamics.wrap_angle)


# --------------------------------------------------------------------------------------------------------
# Independent float64 NumPy transcription of eq 2.2-2.15 (with ERRATA's d_p p|p| rotational drag).
# --------------------------------------------------------------------------------------------------------
def np_rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """Eq 2.2 as R_z(psi) R_y(theta) R_x(phi), built from elementary rotations (eq 2.1)."""

    def rot(axis: np.ndarray, angle: float) -> np.ndarray:
        s = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        return np.eye(3) + np.sin(angle) * s + (1 - np.cos(angle)) * s @ s  # eq 2.1

    ex, ey, ez = np.eye(3)
    return rot(ez, psi) @ rot(ey, theta) @ rot(ex, phi)


def np_euler_rate(phi: float, theta: float) -> np.ndarray:
    """T(Theta), eq 2.6."""
    sf, cf, tt, ct = np.sin(phi), np.cos(phi), np.tan(theta), np.cos(theta)
    return np.array([[1, sf * tt, cf * tt], [0, cf, -sf], [0, sf / ct, cf / ct]])


def np_derivative(state: np.ndarray, thrust: np.ndarray) -> np.ndarray:
    """eta_dot = J nu (eq 2.8); M nu_dot + C + d + g = B u (eq 2.10-2.15), thrust clipped to [-6, 6]."""
    m, g, l, rho = MASS, G, 0.5, 0.08
    ix, iy, iz = 0.005, 0.005, 0.01
    d_lin = np.array([0.3729, 0.3729, 0.3729])
    d_rot = np.array([5.56e-4, 5.56e-4, 5.56e-4])
    phi, theta, psi = state[3:6]
    nu = state[6:12]
    p, q, r = state[9:12]
    u = np.clip(thrust, -6.0, 6.0)
    mass_matrix = np.diag([m, m, m, ix, iy, iz])  # eq 2.11
    coriolis = np.array([0, 0, 0, (iz - iy) * q * r, (ix - iz) * p * r, 0])  # eq 2.12
    drag = np.concatenate([d_lin * nu[:3], d_rot * nu[3:] * np.abs(nu[3:])])  # eq 2.13 + ERRATA
    grav = np.array(
        [
            -m * g * np.sin(theta),
            m * g * np.cos(theta) * np.sin(phi),
            m * g * np.cos(theta) * np.cos(phi),
            0,
            0,
            0,
        ]
    )  # eq 2.14
    b = np.array(
        [[0, 0, 0, 0], [0, 0, 0, 0], [1, 1, 1, 1], [0, -l, 0, l], [-l, 0, l, 0], [-rho, rho, -rho, rho]]
    )  # eq 2.15
    nu_dot = np.linalg.solve(mass_matrix, b @ u - coriolis - drag - grav)
    jac = np.zeros((6, 6))  # eq 2.9
    jac[:3, :3] = np_rotation(phi, theta, psi)
    jac[3:, 3:] = np_euler_rate(phi, theta)
    return np.concatenate([jac @ nu, nu_dot])


def np_rk4(state: np.ndarray, thrust: np.ndarray, h: float) -> np.ndarray:
    k1 = np_derivative(state, thrust)
    k2 = np_derivative(state + 0.5 * h * k1, thrust)
    k3 = np_derivative(state + 0.5 * h * k2, thrust)
    k4 = np_derivative(state + h * k3, thrust)
    return state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def f32(x) -> jax.Array:
    return jnp.asarray(np.asarray(x), jnp.float32)


def angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a - b + np.pi) % (2 * np.pi) - np.pi


LEVEL_AT_REST = np.zeros(12)


# --------------------------------------------------------------------------------------------------------
# Equilibria and simple motions
# --------------------------------------------------------------------------------------------------------
def test_hover_equilibrium(quad):
    """F_i = m g / 4, level, at rest: every derivative is zero and the state does not move."""
    state = LEVEL_AT_REST.copy()
    state[0:3] = [3.0, -2.0, 7.0]
    state[5] = 1.0  # any heading
    hover = np.full(4, MASS * G / 4)
    np.testing.assert_allclose(np.asarray(derivative_jit(f32(state), f32(hover), quad)), 0.0, atol=1e-5)
    after = np.asarray(rk4_step_jit(f32(state), f32(hover), quad, quad.dt_s))
    np.testing.assert_allclose(after, state, atol=1e-5)


@pytest.mark.parametrize("euler", [(0.0, 0.0, 0.0), (0.3, -0.2, 1.0), (-0.7, 0.5, -2.5)])
def test_free_fall_accelerates_at_g_downwards(quad, euler):
    """Zero thrust, at rest: the world-frame acceleration is (0, 0, -g) in any attitude; no rotation."""
    state = LEVEL_AT_REST.copy()
    state[3:6] = euler
    d = np.asarray(derivative_jit(f32(state), jnp.zeros(4), quad))
    rot = np_rotation(*euler)
    np.testing.assert_allclose(rot @ d[6:9], [0.0, 0.0, -G], atol=1e-5)
    np.testing.assert_allclose(d[0:6], 0.0, atol=1e-6)  # at rest: no position/angle rate yet
    np.testing.assert_allclose(d[9:12], 0.0, atol=1e-6)  # no torque
    if euler == (0.0, 0.0, 0.0):
        assert d[8] == pytest.approx(-G, rel=1e-6)  # body z is world z when level


def test_terminal_velocity_under_zero_thrust(quad):
    """Level, zero thrust: w relaxes to -m g / d_w (time constant m/d_w = 1.34 s; 30 s integrated)."""

    @jax.jit
    def fall(state):
        def body(s, _):
            return dynamics.rk4_step(s, jnp.zeros(4), quad, quad.dt_s), None

        return jax.lax.scan(body, state, None, length=3000)[0]

    final = np.asarray(fall(jnp.zeros(12)))
    terminal = -MASS * G / LINEAR_DRAG_W
    vertical_speed = (np_rotation(*final[3:6]) @ final[6:9])[2]
    assert vertical_speed == pytest.approx(terminal, rel=1e-4)
    np.testing.assert_allclose(final[[0, 1, 3, 4, 6, 7, 9, 10, 11]], 0.0, atol=1e-5)
    # Analytic height: z(t) = v_T (t - tau (1 - exp(-t / tau))), tau = m / d_w.
    tau, t = MASS / LINEAR_DRAG_W, 30.0
    assert final[2] == pytest.approx(terminal * (t - tau * (1 - np.exp(-t / tau))), rel=1e-4)


def test_thrust_is_clipped_to_table_limits(quad):
    state = f32(np.linspace(-0.3, 0.3, 12))
    for big, clipped in [(10.0, 6.0), (-10.0, -6.0)]:
        d_big = derivative_jit(state, jnp.full(4, big), quad)
        d_clipped = derivative_jit(state, jnp.full(4, clipped), quad)
        np.testing.assert_array_equal(np.asarray(d_big), np.asarray(d_clipped))
    mixed = f32([100.0, -100.0, 3.0, 7.0])
    np.testing.assert_array_equal(
        np.asarray(derivative_jit(state, mixed, quad)),
        np.asarray(derivative_jit(state, f32([6.0, -6.0, 3.0, 6.0]), quad)),
    )
    np.testing.assert_array_equal(np.asarray(dynamics.clip_thrust(mixed, quad)), [6.0, -6.0, 3.0, 6.0])


def test_single_rotor_torque_signs(quad):
    """Input matrix B (eq 2.15): tau_phi = l (F4 - F2), tau_theta = l (F3 - F1),
    tau_psi = rho (-F1 + F2 - F3 + F4), f_z = sum F."""
    base = np.full(4, 1.0)
    rest = f32(np.zeros(12))
    d0 = np.asarray(derivative_jit(rest, f32(base), quad))
    inertia = np.array([0.005, 0.005, 0.01])
    for rotor, torque in enumerate([(0.0, -0.5, -0.08), (-0.5, 0.0, 0.08), (0.0, 0.5, -0.08), (0.5, 0.0, 0.08)]):
        thrust = base.copy()
        thrust[rotor] += 1.0
        d = np.asarray(derivative_jit(rest, f32(thrust), quad))
        np.testing.assert_allclose(d[9:12] - d0[9:12], np.array(torque) / inertia, rtol=1e-5, atol=1e-4)
        assert d[8] - d0[8] == pytest.approx(1.0 / MASS, rel=1e-5)


state_strategy = st.tuples(
    st.lists(st.floats(-50, 50), min_size=3, max_size=3),  # position
    st.floats(-np.pi, np.pi),  # phi
    st.floats(-1.3, 1.3),  # theta (away from the +-90 deg singularity)
    st.floats(-np.pi, np.pi),  # psi
    st.lists(st.floats(-10, 10), min_size=3, max_size=3),  # u, v, w
    st.lists(st.floats(-8, 8), min_size=3, max_size=3),  # p, q, r (both signs: d_p p|p|)
)
thrust_strategy = st.lists(st.floats(-8, 8), min_size=4, max_size=4)


def build_state(parts) -> np.ndarray:
    pos, phi, theta, psi, vel, rates = parts
    return np.array([*pos, phi, theta, psi, *vel, *rates], dtype=np.float64)


@settings(max_examples=30, deadline=None)
@given(state_strategy, thrust_strategy)
def test_derivative_matches_numpy_transcription(quad, parts, thrust):
    state = build_state(parts)
    thrust = np.array(thrust)
    # Evaluate the reference at the float32-rounded inputs so that only the arithmetic is compared.
    state32, thrust32 = np.float32(state).astype(np.float64), np.float32(thrust).astype(np.float64)
    expected = np_derivative(state32, thrust32)
    got = np.asarray(derivative_jit(f32(state), f32(thrust), quad), np.float64)
    scale = np.maximum(np.abs(expected), 1.0)
    np.testing.assert_allclose(got / scale, expected / scale, atol=2e-5)


@settings(max_examples=20, deadline=None)
@given(state_strategy, thrust_strategy)
def test_rk4_step_matches_numpy_rk4(quad, parts, thrust):
    state = np.float32(build_state(parts)).astype(np.float64)
    thrust = np.float32(np.array(thrust)).astype(np.float64)
    expected = np_rk4(state, thrust, 0.01)
    got = np.asarray(rk4_step_jit(f32(state), f32(thrust), quad, 0.01), np.float64)
    # Euler angles are wrapped to [-pi, pi) after the step (ERRATA).
    assert np.all(got[3:6] >= -np.float32(np.pi)) and np.all(got[3:6] < np.float32(np.pi))
    diff = got - expected
    diff[3:6] = angle_diff(got[3:6], expected[3:6])
    scale = np.maximum(np.abs(expected), 1.0)
    np.testing.assert_allclose(diff / scale, 0.0, atol=2e-5)


def test_rk4_is_fourth_order(quad):
    """Global error against a fine-step float64 reference shrinks ~16x per halving of the step.

    A rotating, precessing, climbing state with constant thrust (I_x = I_y != I_z couples p and q through
    r); float32 rounding (~5e-6 here) stays well below the smallest error compared (~3e-5).
    """
    x0 = np.array([1.0, -2.0, 3.0, 0.4, -0.3, 0.5, 3.0, -2.0, 1.0, 4.0, -5.0, 3.0])
    thrust = np.array([1.35, 1.3, 1.35, 1.3])
    horizon = 1.0
    reference = x0.copy()
    for _ in range(8000):
        reference = np_rk4(reference, thrust, horizon / 8000)

    def error(h: float) -> float:
        x = f32(x0)
        for _ in range(round(horizon / h)):
            x = rk4_step_jit(x, f32(thrust), quad, h)
        d = np.asarray(x, np.float64) - reference
        d[3:6] = angle_diff(np.asarray(x, np.float64)[3:6], reference[3:6])
        return float(np.max(np.abs(d)))

    errors = [error(h) for h in (0.1, 0.05, 0.025)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] > 1e-5, errors  # still above float32 rounding: the ratio is meaningful
    assert np.all((orders > 3.5) & (orders < 4.6)), (errors, orders)


# --------------------------------------------------------------------------------------------------------
# Kinematics helpers
# --------------------------------------------------------------------------------------------------------
@settings(max_examples=30, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(-1.5, 1.5), st.floats(-np.pi, np.pi))
def test_rotation_matrix_orthonormal_and_matches_eq_2_2(phi, theta, psi):
    rot = np.asarray(rotation_jit(f32([phi, theta, psi])), np.float64)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=2e-6)
    assert np.linalg.det(rot) == pytest.approx(1.0, abs=2e-6)
    np.testing.assert_allclose(rot, np_rotation(phi, theta, psi), atol=2e-6)


def test_euler_rate_matrix_matches_eq_2_6():
    for phi, theta in [(0.3, -0.4), (-1.2, 1.1), (2.5, 0.0)]:
        got = np.asarray(dynamics.euler_rate_matrix(f32([phi, theta, 0.7])))
        np.testing.assert_allclose(got, np_euler_rate(phi, theta), rtol=1e-5, atol=1e-6)


def test_mixer_matrix_is_last_four_rows_of_b(quad):
    expected = np.array([[1, 1, 1, 1], [0, -0.5, 0, 0.5], [-0.5, 0, 0.5, 0], [-0.08, 0.08, -0.08, 0.08]])
    np.testing.assert_allclose(np.asarray(dynamics.mixer_matrix(quad)), expected, atol=1e-7)


@settings(max_examples=30, deadline=None)
@given(st.floats(-100.0, 100.0))
def test_wrap_angle_range_and_equivalence(angle):
    wrapped = float(wrap_jit(jnp.float32(angle)))
    assert -np.float32(np.pi) <= wrapped < np.float32(np.pi)
    # Same direction as the input angle (float32 rounding of 100 rad is ~4e-6).
    assert np.cos(wrapped) == pytest.approx(np.cos(angle), abs=2e-5)
    assert np.sin(wrapped) == pytest.approx(np.sin(angle), abs=2e-5)


def test_wrap_angle_boundaries():
    values = f32([np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 0.0, 2 * np.pi, 1.0, -1.0])
    wrapped = np.asarray(wrap_jit(values))
    assert np.all(wrapped >= -np.float32(np.pi)) and np.all(wrapped < np.float32(np.pi))
    np.testing.assert_allclose(wrapped[:4], -np.pi, atol=1e-6)  # +-pi maps to -pi: half-open interval
    np.testing.assert_allclose(wrapped[4:], [0.0, 0.0, 1.0, -1.0], atol=1e-6)


# --------------------------------------------------------------------------------------------------------
# Divergence guard
# --------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("theta_deg", [89.5, 90.0, -90.0, 91.0, -89.9])
def test_safe_step_near_the_euler_singularity(quad, theta_deg):
    state = np.zeros(12)
    state[4] = np.deg2rad(theta_deg)
    state[9:12] = [1.0, 2.0, -1.0]
    new, diverged = safe_step_jit(f32(state), f32(np.full(4, 1.5)), quad, quad.dt_s)
    assert np.all(np.isfinite(np.asarray(new)))
    assert bool(diverged)


def test_safe_step_flags_pitching_through_the_singularity(quad):
    """A fast pitch rate carries theta past 89 deg: the guard fires, and no NaN is ever produced."""
    state = np.zeros(12)
    state[4] = np.deg2rad(85.0)
    state[10] = 20.0  # q [rad/s]

    @jax.jit
    def run(s):
        def body(s, _):
            new, diverged = dynamics.safe_step(s, jnp.full(4, 1.0), quad, quad.dt_s)
            return new, (new, diverged)

        return jax.lax.scan(body, s, None, length=20)[1]

    states, diverged = run(f32(state))
    assert np.all(np.isfinite(np.asarray(states)))
    assert bool(np.any(np.asarray(diverged)))
    assert np.all(np.abs(np.asarray(states)[:, 4]) <= np.pi)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_safe_step_non_finite_thrust(quad, bad):
    state = f32(np.linspace(-0.2, 0.2, 12))
    thrust = f32([1.2, bad, 1.2, 1.2])
    new, diverged = safe_step_jit(state, thrust, quad, quad.dt_s)
    assert np.all(np.isfinite(np.asarray(new)))
    assert bool(diverged)


def test_safe_step_non_finite_state(quad):
    state = np.zeros(12)
    state[7] = np.nan
    new, diverged = safe_step_jit(f32(state), f32(np.full(4, 1.2)), quad, quad.dt_s)
    assert np.all(np.isfinite(np.asarray(new)))
    assert bool(diverged)


def test_safe_step_passes_healthy_steps_through(quad):
    state = f32(np.linspace(-0.2, 0.2, 12))
    thrust = f32([1.2, 1.3, 1.25, 1.2])
    new, diverged = safe_step_jit(state, thrust, quad, quad.dt_s)
    assert not bool(diverged)
    np.testing.assert_array_equal(np.asarray(new), np.asarray(rk4_step_jit(state, thrust, quad, quad.dt_s)))


def test_is_diverged_thresholds():
    ok = np.zeros(12)
    assert not bool(dynamics.is_diverged(f32(ok)))
    for index, value in [(4, np.deg2rad(89.5)), (0, 2e5), (6, 2e3), (11, 2e3), (2, np.inf)]:
        bad = ok.copy()
        bad[index] = value
        assert bool(dynamics.is_diverged(f32(bad))), (index, value)


# --------------------------------------------------------------------------------------------------------
# Transformations
# --------------------------------------------------------------------------------------------------------
def _random_batch(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    states = rng.uniform(-1.0, 1.0, (n, 12)) * np.array([20, 20, 20, 3, 1.2, 3, 5, 5, 5, 4, 4, 4])
    thrusts = rng.uniform(-1.0, 7.0, (n, 4))
    return states.astype(np.float32), thrusts.astype(np.float32)


def test_jit_matches_eager(quad):
    states, thrusts = _random_batch(4)
    for s, t in zip(states, thrusts, strict=True):
        eager = np.asarray(dynamics.rk4_step(jnp.asarray(s), jnp.asarray(t), quad, quad.dt_s))
        jitted = np.asarray(rk4_step_jit(jnp.asarray(s), jnp.asarray(t), quad, quad.dt_s))
        np.testing.assert_allclose(jitted, eager, rtol=1e-6, atol=1e-6)


def test_vmap_matches_loop(quad):
    states, thrusts = _random_batch(16, seed=1)
    batched = jax.jit(jax.vmap(dynamics.safe_step, in_axes=(0, 0, None, None)))
    new_b, div_b = batched(jnp.asarray(states), jnp.asarray(thrusts), quad, quad.dt_s)
    for i in range(len(states)):
        new_i, div_i = safe_step_jit(jnp.asarray(states[i]), jnp.asarray(thrusts[i]), quad, quad.dt_s)
        np.testing.assert_allclose(np.asarray(new_b[i]), np.asarray(new_i), rtol=1e-6, atol=1e-6)
        assert bool(div_b[i]) == bool(div_i)


def test_params_are_traced_not_baked_in():
    """QuadParams is a pytree: a different mass reuses the compiled step and changes the result."""
    heavy = QuadParams.create(mass_kg=1.0)
    light = QuadParams.create()
    hover_light = jnp.full(4, MASS * G / 4)
    d_light = np.asarray(derivative_jit(jnp.zeros(12), hover_light, light))
    d_heavy = np.asarray(derivative_jit(jnp.zeros(12), hover_light, heavy))
    assert abs(d_light[8]) < 1e-5
    assert d_heavy[8] == pytest.approx(MASS * G / 1.0 - G, rel=1e-5)
