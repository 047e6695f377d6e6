"""Quadcopter rigid-body model and RK4 integrator (thesis 2.1, eq 2.2-2.16; ERRATA "Dynamics").

State layout (ERRATA): ``[x, y, z, phi, theta, psi, u, v, w, p, q, r]`` -- world position (z up), ZYX Euler
angles, body-frame linear velocity and body-frame angular rate.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from quadjax.sim.params import QuadParams

# A state is declared diverged beyond these magnitudes (or when non-finite).
MAX_PITCH_RAD = np.float32(np.deg2rad(89.0))  # a NumPy constant: importing must not start a JAX backend
MAX_POSITION_M = 1.0e5
MAX_SPEED_MPS = 1.0e3
MAX_RATE_RADPS = 1.0e3


def rotation_matrix(euler: jax.Array) -> jax.Array:
    """Body-to-world rotation R(Theta) = R_z(psi) R_y(theta) R_x(phi) (eq 2.2)."""
    return jnp.array(rotation_rows(euler))


def _rows_times(rows, v: jax.Array) -> jax.Array:
    """(3,) matrix-vector product of a 3 x 3 matrix given as nested tuples of scalars, written out as products
    and sums: under vmap, a batch of tiny matrices built and multiplied as arrays costs XLA:CPU concatenations
    and a batched dot thunk, while these scalar expressions fuse into the surrounding loop."""
    return jnp.stack([r[0] * v[0] + r[1] * v[1] + r[2] * v[2] for r in rows])


def rotation_rows(euler: jax.Array):
    """The entries of R(Theta) (eq 2.2) as nested tuples of scalars (rows)."""
    phi, theta, psi = euler[0], euler[1], euler[2]
    cf, sf = jnp.cos(phi), jnp.sin(phi)
    ct, st = jnp.cos(theta), jnp.sin(theta)
    cp, sp = jnp.cos(psi), jnp.sin(psi)
    return (
        (ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp),
        (ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp),
        (-st, sf * ct, cf * ct),
    )


def body_to_world(euler: jax.Array, v: jax.Array) -> jax.Array:
    """R(Theta) v (eq 2.2) for a body-frame vector ``v`` (3,), the same as ``rotation_matrix(euler) @ v``."""
    return _rows_times(rotation_rows(euler), v)


def world_to_body(euler: jax.Array, v: jax.Array) -> jax.Array:
    """R(Theta)^T v for a world-frame vector ``v`` (3, ...) (components first), as ``rotation_matrix(euler).T @ v``."""
    rows = rotation_rows(euler)
    return _rows_times(tuple(zip(*rows, strict=True)), v)


def _euler_rate_rows(euler: jax.Array):
    phi, theta = euler[0], euler[1]
    cf, sf = jnp.cos(phi), jnp.sin(phi)
    ct = jnp.cos(theta)
    ct = jnp.where(jnp.abs(ct) < 1e-6, jnp.where(ct < 0, -1e-6, 1e-6), ct)
    st = jnp.sin(theta)
    tt = st / ct
    return ((1.0, sf * tt, cf * tt), (0.0, cf, -sf), (0.0, sf / ct, cf / ct))


def euler_rate_matrix(euler: jax.Array) -> jax.Array:
    """T(Theta) mapping body rates to Euler-angle rates (eq 2.6). Singular at theta = +-90 deg.

    cos(theta) is kept away from zero (|cos| >= 1e-6) so that the matrix stays finite; states that get near
    the singularity are flagged by `is_diverged` and ended by the caller.
    """
    return jnp.array(_euler_rate_rows(euler))


def mixer_matrix(quad: QuadParams) -> jax.Array:
    """Last four rows of the input matrix B (eq 2.15): [f_z, tau_phi, tau_theta, tau_psi] = B4 F."""
    l, rho = quad.arm_length_m, quad.inflow_ratio
    return jnp.array(
        [
            [1.0, 1.0, 1.0, 1.0],
            [0.0, -l, 0.0, l],
            [-l, 0.0, l, 0.0],
            [-rho, rho, -rho, rho],
        ]
    )


def clip_thrust(thrust: jax.Array, quad: QuadParams) -> jax.Array:
    """Per-rotor thrust saturation to [F_min, F_max] (Table 3.1)."""
    return jnp.clip(thrust, quad.thrust_min_n, quad.thrust_max_n)


def derivative(state: jax.Array, thrust: jax.Array, quad: QuadParams, wind: jax.Array | None = None) -> jax.Array:
    """Time derivative of the 12-state (eq 2.8 kinematics, eq 2.10 kinetics).

    eta_dot = J(eta) nu (eq 2.8-2.9); M nu_dot = B u - C(nu) - d(nu) - g(eta) (eq 2.10-2.15), with the
    rotational drag d_p p|p| of ERRATA. Thrust is clipped per rotor before it is applied. With ``wind`` (the
    air's velocity, world frame; `quadjax.worlds.perturb`) the linear drag acts on the velocity relative to the air,
    D (nu - R^T w); ``None`` is still air (the thesis).
    """
    euler = state[3:6]
    vel = state[6:9]
    rates = state[9:12]
    f1, f2, f3, f4 = (clip_thrust(thrust, quad)[i] for i in range(4))
    l, rho = quad.arm_length_m, quad.inflow_ratio
    # mixer_matrix(quad) @ F, written out: [f_z, tau_phi, tau_theta, tau_psi] (eq 2.15)
    force = jnp.stack([f1 + f2 + f3 + f4, l * (f4 - f2), l * (f3 - f1), rho * (f2 - f1 + f4 - f3)])

    m, g = quad.mass_kg, quad.gravity_mps2
    ix, iy, iz = quad.inertia_kgm2
    du, dv, dw = quad.linear_drag
    dp, dq, dr = quad.rotational_drag
    phi, theta = euler[0], euler[1]
    p, q, r = rates[0], rates[1], rates[2]

    pos_dot = body_to_world(euler, vel)
    euler_dot = _rows_times(_euler_rate_rows(euler), rates)

    # g(eta), eq 2.14 (moved to the left-hand side of eq 2.10)
    grav = jnp.stack(
        [-m * g * jnp.sin(theta), m * g * jnp.cos(theta) * jnp.sin(phi), m * g * jnp.cos(theta) * jnp.cos(phi)]
    )
    air = vel if wind is None else vel - world_to_body(euler, wind)  # body-frame velocity through the air
    lin_drag = jnp.stack([du * air[0], dv * air[1], dw * air[2]])
    thrust_body = jnp.stack([0.0 * force[0], 0.0 * force[0], force[0]])
    vel_dot = (thrust_body - grav - lin_drag) / m

    coriolis = jnp.stack([(iz - iy) * q * r, (ix - iz) * p * r, 0.0 * r])  # eq 2.12
    rot_drag = jnp.stack([dp * p * jnp.abs(p), dq * q * jnp.abs(q), dr * r * jnp.abs(r)])  # eq 2.13 (ERRATA)
    inertia = jnp.stack([ix, iy, iz])
    rates_dot = (force[1:] - coriolis - rot_drag) / inertia

    return jnp.concatenate([pos_dot, euler_dot, vel_dot, rates_dot])


def wrap_angle(angle: jax.Array) -> jax.Array:
    """Wrap to [-pi, pi)."""
    return jnp.mod(angle + jnp.pi, 2.0 * jnp.pi) - jnp.pi


def rk4_step(state: jax.Array, thrust: jax.Array, quad: QuadParams, dt: float | jax.Array,
             wind: jax.Array | None = None) -> jax.Array:
    """One classical 4th-order Runge-Kutta step with zero-order-hold thrust (and wind); Euler angles wrapped
    (ERRATA)."""
    k1 = derivative(state, thrust, quad, wind)
    k2 = derivative(state + 0.5 * dt * k1, thrust, quad, wind)
    k3 = derivative(state + 0.5 * dt * k2, thrust, quad, wind)
    k4 = derivative(state + dt * k3, thrust, quad, wind)
    new = state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return new.at[3:6].set(wrap_angle(new[3:6]))


def is_diverged(state: jax.Array) -> jax.Array:
    """True when the state is non-finite, near the Euler singularity (|theta| > 89 deg) or absurdly large."""
    finite = jnp.all(jnp.isfinite(state))
    bounded = (
        (jnp.abs(state[4]) < MAX_PITCH_RAD)
        & (jnp.max(jnp.abs(state[0:3])) < MAX_POSITION_M)
        & (jnp.max(jnp.abs(state[6:9])) < MAX_SPEED_MPS)
        & (jnp.max(jnp.abs(state[9:12])) < MAX_RATE_RADPS)
    )
    return ~(finite & bounded)


def safe_step(
    state: jax.Array, thrust: jax.Array, quad: QuadParams, dt: float | jax.Array, wind: jax.Array | None = None
) -> tuple[jax.Array, jax.Array]:
    """RK4 step that never emits NaN: returns ``(new_state, diverged)``.

    If the integrated state diverges, or the thrust is not finite, the previous (finite) state is returned
    and ``diverged`` is True; the caller must end the episode as a failure.
    """
    bad_thrust = ~jnp.all(jnp.isfinite(thrust))
    thrust = jnp.where(jnp.isfinite(thrust), thrust, 0.0)
    new = rk4_step(state, thrust, quad, dt, wind)
    diverged = is_diverged(new) | is_diverged(state) | bad_thrust
    safe_prev = jnp.where(jnp.isfinite(state), state, 0.0)
    return jnp.where(diverged, safe_prev, new), diverged
