"""Path-following controller (thesis 3.2, eq 3.2-3.22; ERRATA "Controller").

Position PID with conditional-integration anti-windup (eq 3.3-3.6), velocity term along the path tangent
(eq 3.7-3.9), second-derivative feedforward (eq 3.10), small-angle thrust/attitude inversion (eq 3.12-3.19),
attitude PD (eq 3.20-3.22) and mixer inversion (eq 3.2). Controller memory is explicit state.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from quadjax.sim import vec3
from quadjax.sim.dynamics import body_to_world, clip_thrust, wrap_angle
from quadjax.sim.params import ControllerGains, QuadParams


@struct.dataclass
class ControllerState:
    """Controller memory: accumulated position error (eq 3.4), previous error (eq 3.5), previous a_des."""

    integral: jax.Array  # (3,)
    prev_error: jax.Array  # (3,)
    prev_a_des: jax.Array  # (3,)


def init_controller(position_error: jax.Array | None = None) -> ControllerState:
    """Fresh controller memory. Passing the initial position error makes the first derivative term zero."""
    zero = jnp.zeros(3, jnp.float32)
    prev = zero if position_error is None else jnp.asarray(position_error, jnp.float32)
    return ControllerState(integral=zero, prev_error=prev, prev_a_des=zero)


def cap_norm(v: jax.Array, limit) -> jax.Array:
    """v scaled down to norm ``limit`` if it is longer (the caps of eq 3.6 and 3.9)."""
    norm = vec3.norm(v) if v.shape == (3,) else jnp.linalg.norm(v)
    return jnp.where(norm > limit, v * (limit / jnp.maximum(norm, 1e-12)), v)


def desired_acceleration(
    state: jax.Array,
    path_point: jax.Array,
    path_d1: jax.Array,
    path_d2: jax.Array,
    memory: ControllerState,
    gains: ControllerGains,
    dt,
    speed_scale: jax.Array | None = None,
) -> tuple[jax.Array, ControllerState]:
    """a_des = a_pos + a_vel + d2P/du2 (eq 3.3-3.10) and the updated controller memory.

    ``speed_scale`` (not in the thesis; None: 1) multiplies the cruise speed of eq 3.7: the spherical action
    (`quadjax.env.actions.spherical`) slows down to its waypoint and holds it."""
    pos = state[0:3]
    e_p = path_point - pos  # eq 3.3
    gate = (jnp.abs(memory.prev_a_des) < gains.anti_windup_mps2).astype(e_p.dtype)
    integral = memory.integral + e_p * gate * dt  # eq 3.4 with conditional integration
    e_p_dot = (e_p - memory.prev_error) / dt  # eq 3.5
    a_pos = jnp.asarray(gains.kp_pos) * e_p + jnp.asarray(gains.ki_pos) * integral
    a_pos = cap_norm(a_pos + jnp.asarray(gains.kd_pos) * e_p_dot, gains.a_pos_max)  # eq 3.6
    tangent = path_d1 / jnp.maximum(vec3.norm(path_d1), 1e-9)
    vel_world = body_to_world(state[3:6], state[6:9])
    speed = gains.speed_des_mps if speed_scale is None else gains.speed_des_mps * speed_scale
    e_v = speed * tangent - vel_world  # eq 3.7-3.8
    a_vel = cap_norm(jnp.asarray(gains.kv) * e_v, gains.a_vel_max)  # eq 3.9
    a_des = a_pos + a_vel + path_d2  # eq 3.10
    return a_des, ControllerState(integral=integral, prev_error=e_p, prev_a_des=a_des)


def thrust_from_acceleration(
    state: jax.Array, a_des: jax.Array, psi_des: jax.Array, gains: ControllerGains, quad: QuadParams
) -> jax.Array:
    """Rotor thrusts realising a_des with heading psi_des (eq 3.12, 3.18-3.22, 3.2), clipped per rotor."""
    m, g = quad.mass_kg, quad.gravity_mps2
    du, dv, dw = quad.linear_drag
    u, v, w = state[6], state[7], state[8]
    f_z = m * (a_des[2] + g) + dw * w  # eq 3.12
    den_x = a_des[2] + g + (dw * w - du * u) / m
    den_y = a_des[2] + g + (dw * w - dv * v) / m
    ax = a_des[0] / den_x
    ay = a_des[1] / den_y
    s, c = jnp.sin(psi_des), jnp.cos(psi_des)
    phi_des = ax * s - ay * c  # eq 3.18
    theta_des = ax * c + ay * s  # eq 3.19
    euler_des = jnp.stack([phi_des, theta_des, psi_des])
    # eq 3.20; wrapped to [-pi, pi) so that the heading turns the short way (as the original does)
    e_att = wrap_angle(euler_des - state[3:6])
    e_rate = -state[9:12]  # eq 3.21
    tau = jnp.asarray(gains.kp_att) * e_att + jnp.asarray(gains.kd_att) * e_rate  # eq 3.22
    return clip_thrust(invert_mixer(f_z, tau, quad), quad)


def invert_mixer(f_z: jax.Array, tau: jax.Array, quad: QuadParams) -> jax.Array:
    """Rotor forces from [f_z, tau_phi, tau_theta, tau_psi] by inverting the last four rows of B (eq 3.2).

    Closed form of ``solve(mixer_matrix(quad), wrench)``: with A = F1 + F3 and S = F2 + F4,
    f_z = A + S, tau_psi / rho = S - A, tau_theta / l = F3 - F1, tau_phi / l = F4 - F2.
    """
    l, rho = quad.arm_length_m, quad.inflow_ratio
    a = 0.5 * (f_z - tau[2] / rho)
    s = 0.5 * (f_z + tau[2] / rho)
    return jnp.stack(
        [0.5 * (a - tau[1] / l), 0.5 * (s - tau[0] / l), 0.5 * (a + tau[1] / l), 0.5 * (s + tau[0] / l)]
    )


def control(
    state: jax.Array,
    path_point: jax.Array,
    path_d1: jax.Array,
    path_d2: jax.Array,
    memory: ControllerState,
    gains: ControllerGains,
    quad: QuadParams,
    psi_des: jax.Array | None = None,
    speed_scale: jax.Array | None = None,
) -> tuple[jax.Array, ControllerState]:
    """One controller step: rotor thrusts (4,) and the updated memory.

    ``path_point``, ``path_d1``, ``path_d2`` are the closest point on the followed path and the path's first
    and second derivative with respect to arc length there. psi_des defaults to the followed path's azimuth
    (eq 3.13); ``speed_scale`` scales the cruise speed (`desired_acceleration`).
    """
    a_des, memory = desired_acceleration(state, path_point, path_d1, path_d2, memory, gains, quad.dt_s, speed_scale)
    if psi_des is None:
        psi_des = jnp.arctan2(path_d1[1], path_d1[0])
    return thrust_from_acceleration(state, a_des, psi_des, gains, quad), memory
