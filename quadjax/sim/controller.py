"""Path-following controllers: the thesis's (thesis 3.2, eq 3.2-3.22; ERRATA "Controller") and a
disturbance-rejecting one. `EnvParams.controller` picks the kind (`CONTROLLERS`); `init_memory` and `command`
dispatch on it in Python, at trace time.

``"thesis"`` (the default): position PID with conditional-integration anti-windup (eq 3.3-3.6), velocity term
along the path tangent (eq 3.7-3.9), second-derivative feedforward (eq 3.10), small-angle thrust/attitude
inversion (eq 3.12-3.19), attitude PD (eq 3.20-3.22) and mixer inversion (eq 3.2).

``"dob"`` (not in the thesis; `control_dob`): the same reference (closest path point, tangent, eq 3.3 and 3.7)
flown by a cascade in the manner of PX4's multicopter position controller, with a disturbance observer in the
manner of INDI / Neural-Fly's adaptive term. It sees what a flight controller sees: the state vector, the nominal
``params.quad`` and its own last command; never the wind or the perturbed model.

* Nominal world-frame acceleration of the model of eq 2.8-2.15 under collective thrust f (still air):
  a_nom(x, f) = R(Theta) (omega x nu) + (f / m) R e3 - (1 / m) R D nu - g e3
  (d/dt of the world velocity R nu, eq 2.2 and 2.10; the first term is R-dot nu, as eq 2.10 has no omega x nu).
* Disturbance observer, per simulation step k (h = dt): the measured velocity change against the model's
  prediction with the last command f_{k-1} (trapezoidal over the step),
  r_k = (v_k - v_{k-1}) / h - (a_nom(x_{k-1}, f_{k-1}) + a_nom(x_k, f_{k-1})) / 2,
  d_k = d_{k-1} + beta (r_k - d_{k-1}), beta = h / (tau + h): a first-order low-pass of the residual. In a steady
  wind w, d -> m^-1 R D R^T w (= D w / m for the isotropic drag of Table 3.1); with a model error it also
  takes up the error's effect (e.g. f (1 / m_true - 1 / m)).
* Position loop (P, capped) to a velocity set point, velocity loop (P) to an acceleration, and the estimate fed
  forward outside any cap: v_sp = s V t' + cap(K_p e_p, v_c), a = K_v (v_sp - v) + d2P/du2 - d (e_p, V, s as
  eq 3.3 and 3.7, the feedforward unscaled as eq 3.10's), the along-path part of K_v (v_sp - v) capped at
  ``along_accel_max_mps2``. t' is the unit tangent made normal to e_p, t - e_p (e_p . t) / (|e_p|^2 + (1 cm)^2):
  path_d1 (eq 2.25 with eq 2.27-2.28 inserted) leaves out the membership functions' derivative and is up to ~15 deg
  off the path's true direction, to which the error to the closest point is normal.
* Thrust vector with the nominal drag and the yaw-rate part of R-dot nu compensated -- together with d, the drag
  on the air-relative velocity: F = m (a + g e3 - R (r e3 x nu)) + R D nu (the roll- and pitch-rate parts would
  feed the rates back into the attitude set point: a negative damping above |nu| ~ 2 g xi / w_n). F is saturated
  to the vehicle's limits: vertical part in [0.1 m g, c 4 F_max], horizontal part at most tan(tilt_max) times the
  vertical one and within the thrust budget c 4 F_max (c = ``thrust_margin``), the along-path term last
  (`saturate_thrust_vector`: in a gust the quadcopter slows down rather than leaves the path).
* Attitude from the thrust direction b = F / |F| and the heading psi (ZYX, exact rather than eq 3.18-3.19's small
  angles): phi = asin(b_x sin psi - b_y cos psi), theta = atan2(b_x cos psi + b_y sin psi, b_z); collective
  f = F . R e3 (the current thrust axis); attitude PD (eq 3.20-3.22) on the Euler error mapped to a body rotation,
  T(Theta)^-1 e (eq 2.6), with gains from eq 3.23-3.25 at ``attitude_frequency_radps``; mixer inversion (eq 3.2),
  clipped per rotor.

Controller memory is explicit state (`ControllerState`); the "dob" kind's fields are None for the thesis kind,
so the thesis's memory, inside `quadjax.env.EnvState` and every checkpoint, is what it was.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import serialization, struct

from quadjax.sim import vec3
from quadjax.sim.dynamics import body_to_world, clip_thrust, rotation_rows, wrap_angle
from quadjax.sim.params import ControllerGains, DobGains, QuadParams, attitude_gains

#: The controller kinds (`EnvParams.controller`): the thesis's, and the disturbance-observer one (`control_dob`).
CONTROLLERS: tuple[str, ...] = ("thesis", "dob")
#: "dob": below this position error [m] the tangent's part along the error is kept (`control_dob`).
TANGENT_FADE_M = 0.01


@struct.dataclass
class ControllerState:
    """Controller memory: accumulated position error (eq 3.4), previous error (eq 3.5), previous a_des; and, for
    the "dob" kind only (None for the thesis's), the observer's memory (`control_dob`)."""

    integral: jax.Array  # (3,)
    prev_error: jax.Array  # (3,)
    prev_a_des: jax.Array  # (3,)
    disturbance: jax.Array | None = None  # (3,) estimated external acceleration d, world frame [m/s^2]
    prev_velocity: jax.Array | None = None  # (3,) world-frame velocity at the previous step [m/s]
    prev_accel: jax.Array | None = None  # (3,) a_nom(x_{k-1}, f_{k-1}) [m/s^2]
    prev_thrust: jax.Array | None = None  # () the previous step's collective thrust f_{k-1} [N]
    ready: jax.Array | None = None  # () 0 before the first step (no previous step to compare with), then 1


#: The optional fields of `ControllerState` (None for the thesis kind).
OPTIONAL_FIELDS = ("disturbance", "prev_velocity", "prev_accel", "prev_thrust", "ready")


def _to_state_dict(memory: ControllerState) -> dict:
    """Serialised without the None fields: a thesis-kind memory is stored as before they existed."""
    return {name: serialization.to_state_dict(getattr(memory, name)) for name in ControllerState.__dataclass_fields__
            if not (name in OPTIONAL_FIELDS and getattr(memory, name) is None)}


def _from_state_dict(memory: ControllerState, state: dict) -> ControllerState:
    """Restores the fields present; an optional field that is None in ``memory`` and absent from ``state`` (a
    checkpoint written before it existed) stays None."""
    state = dict(state)
    updates = {}
    for name in ControllerState.__dataclass_fields__:
        value = getattr(memory, name)
        if name not in state:
            if name in OPTIONAL_FIELDS and value is None:
                continue
            raise ValueError(f"Missing field {name} in state dict while restoring an instance of ControllerState, "
                             f"at path {serialization.current_path()}")
        updates[name] = serialization.from_state_dict(value, state.pop(name), name=name)
    if state:
        raise ValueError(f'Unknown field(s) "{",".join(state)}" in state dict while restoring an instance of '
                         f"ControllerState at path {serialization.current_path()}")
    return memory.replace(**updates)


serialization.register_serialization_state(ControllerState, _to_state_dict, _from_state_dict, override=True)


def check_kind(kind: str, where: str = "EnvParams.controller") -> str:
    """``kind`` if it is one of `CONTROLLERS`, else a one-line `ValueError` naming the allowed ones."""
    if kind not in CONTROLLERS:
        raise ValueError(f"{where} = {kind!r}: allowed {', '.join(CONTROLLERS)}")
    return kind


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


# ---------------------------------------------------------------------------------------------------------------
# The disturbance-observer kind ("dob", module docstring) and the dispatch on the kind
# ---------------------------------------------------------------------------------------------------------------
def init_memory(kind: str, position_error: jax.Array | None = None) -> ControllerState:
    """Fresh memory of controller ``kind`` (`CONTROLLERS`): `init_controller`, plus for "dob" a zero estimate and
    ``ready`` 0 (the first step has no previous step: the estimate starts to move at the second)."""
    memory = init_controller(position_error)
    if check_kind(kind) == "thesis":
        return memory
    zero, zero3 = jnp.zeros((), jnp.float32), jnp.zeros(3, jnp.float32)
    return memory.replace(disturbance=zero3, prev_velocity=zero3, prev_accel=zero3, prev_thrust=zero, ready=zero)


def _times(rows, v: jax.Array) -> jax.Array:
    """(3,) product of a 3 x 3 matrix given as rows of scalars and ``v``, written out (`quadjax.sim.dynamics`)."""
    return jnp.stack([r[0] * v[0] + r[1] * v[1] + r[2] * v[2] for r in rows])


def nominal_terms(state: jax.Array, quad: QuadParams, rows=None) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(world velocity R nu, drift, thrust axis R e3) of ``state``, with a_nom(x, f) = drift + (f / m) R e3 and
    drift = R (omega x nu - D nu / m) - g e3 (module docstring); ``rows``: R's rows if already computed."""
    euler, nu, omega = state[3:6], state[6:9], state[9:12]
    rows = rotation_rows(euler) if rows is None else rows
    du, dv, dw = quad.linear_drag
    m, g = quad.mass_kg, quad.gravity_mps2
    body = vec3.cross(omega, nu) - jnp.stack([du * nu[0], dv * nu[1], dw * nu[2]]) / m
    drift = _times(rows, body) - jnp.stack([0.0 * g, 0.0 * g, g])
    axis = jnp.stack([rows[0][2], rows[1][2], rows[2][2]])
    return _times(rows, nu), drift, axis


def nominal_acceleration(state: jax.Array, thrust_z: jax.Array, quad: QuadParams) -> jax.Array:
    """a_nom(x, f): the world-frame acceleration d(R nu)/dt of the nominal model (eq 2.2, 2.8-2.15) in still air
    under collective thrust ``thrust_z`` (module docstring)."""
    _, drift, axis = nominal_terms(state, quad)
    return drift + (thrust_z / quad.mass_kg) * axis


def observe_disturbance(state: jax.Array, memory: ControllerState, dob: DobGains, quad: QuadParams,
                        terms: tuple[jax.Array, jax.Array, jax.Array] | None = None) -> jax.Array:
    """The updated estimate d_k of the external acceleration (module docstring: r_k and the low-pass);
    ``terms``: `nominal_terms` of ``state`` if already computed."""
    h = quad.dt_s
    velocity, drift, axis = nominal_terms(state, quad) if terms is None else terms
    predicted = 0.5 * (memory.prev_accel + drift + (memory.prev_thrust / quad.mass_kg) * axis)
    residual = (velocity - memory.prev_velocity) / h - predicted
    beta = memory.ready * (h / (dob.observer_tau_s + h))
    d = memory.disturbance + beta * (residual - memory.disturbance)
    return cap_norm(d, dob.disturbance_max_mps2)


def saturate_thrust_vector(force: jax.Array, along: jax.Array, dob: DobGains, quad: QuadParams) -> jax.Array:
    """The world-frame thrust vector ``force + along`` within the vehicle's limits (module docstring): the vertical
    part first, then the horizontal part within the tilt limit and the thrust budget -- ``force`` (hold the path
    against the disturbance) before ``along`` (the along-path speed's term, scaled down to what is left)."""
    budget = dob.thrust_margin * 4.0 * quad.thrust_max_n
    f_up = jnp.clip(force[2] + along[2], 0.1 * quad.mass_kg * quad.gravity_mps2, budget)
    limit = jnp.minimum(f_up * jnp.tan(jnp.deg2rad(dob.tilt_max_deg)),
                        jnp.sqrt(jnp.maximum(budget * budget - f_up * f_up, 0.0)))
    # written out, not cap_norm's linalg.norm: a reduction under vmap would be a loop of its own (quadjax.sim.vec3)
    norm = jnp.sqrt(force[0] * force[0] + force[1] * force[1])
    base = force[0:2] * jnp.minimum(1.0, limit / jnp.maximum(norm, 1e-12))
    extra = along[0:2]
    # the largest s in [0, 1] with |base + s extra| <= limit
    bb = base[0] * base[0] + base[1] * base[1]
    be = base[0] * extra[0] + base[1] * extra[1]
    ee = extra[0] * extra[0] + extra[1] * extra[1]
    s = (jnp.sqrt(jnp.maximum(be * be - ee * (bb - limit * limit), 0.0)) - be) / jnp.maximum(ee, 1e-12)
    f_xy = base + jnp.clip(s, 0.0, 1.0) * extra
    return jnp.stack([f_xy[0], f_xy[1], f_up])


def attitude_from_thrust(direction: jax.Array, psi_des: jax.Array) -> jax.Array:
    """ZYX Euler angles (phi, theta, psi_des) whose body z axis R e3 is the unit vector ``direction``."""
    s, c = jnp.sin(psi_des), jnp.cos(psi_des)
    bx, by, bz = direction[0], direction[1], direction[2]
    phi = jnp.arcsin(jnp.clip(bx * s - by * c, -1.0, 1.0))
    theta = jnp.arctan2(bx * c + by * s, bz)
    return jnp.stack([phi, theta, psi_des])


def control_dob(
    state: jax.Array,
    path_point: jax.Array,
    path_d1: jax.Array,
    path_d2: jax.Array,
    memory: ControllerState,
    gains: ControllerGains,
    dob: DobGains,
    quad: QuadParams,
    psi_des: jax.Array | None = None,
    speed_scale: jax.Array | None = None,
) -> tuple[jax.Array, ControllerState]:
    """One step of the "dob" kind (module docstring): rotor thrusts (4,) and the updated memory. The arguments
    are `control`'s, with the kind's gains ``dob``; ``memory`` must come from ``init_memory("dob", ...)``."""
    if psi_des is None:
        psi_des = jnp.arctan2(path_d1[1], path_d1[0])
    m, g = quad.mass_kg, quad.gravity_mps2
    euler, nu, omega = state[3:6], state[6:9], state[9:12]
    rows = rotation_rows(euler)
    velocity, drift, thrust_axis = terms = nominal_terms(state, quad, rows)
    d = observe_disturbance(state, memory, dob, quad, terms)
    # position loop -> velocity set point -> acceleration (eq 3.3, 3.7 for the reference)
    e_p = path_point - state[0:3]
    tangent = path_d1 / jnp.maximum(vec3.norm(path_d1), 1e-9)
    # the tangent made normal to e_p: the closest point's error is normal to the path's true tangent, and path_d1
    # (eq 2.27-2.28 inserted into eq 2.25) leaves out the membership functions' derivative, up to ~15 deg off it
    tangent = tangent - e_p * (vec3.dot(e_p, tangent) / (vec3.dot(e_p, e_p) + TANGENT_FADE_M**2))
    speed = gains.speed_des_mps if speed_scale is None else gains.speed_des_mps * speed_scale
    v_sp = speed * tangent + cap_norm(jnp.asarray(dob.kp_pos) * e_p, dob.correction_max_mps)
    a_fb = jnp.asarray(dob.kv) * (v_sp - velocity)
    # the along-path part of the feedback: capped (gentle speed changes), and last in the tilt's priority
    a_along = vec3.dot(a_fb, tangent) / jnp.maximum(vec3.dot(tangent, tangent), 1e-12) * tangent
    a_across = a_fb - a_along
    a_along = cap_norm(a_along, dob.along_accel_max_mps2)
    a_des = a_across + a_along + path_d2 - d  # eq 3.10's feedforward, unscaled as there
    # thrust vector: drag (on the ground velocity; with d, on the air-relative one) and R (r e3 x nu) compensated
    du, dv, dw = quad.linear_drag
    yaw_rate = jnp.stack([0.0 * omega[2], 0.0 * omega[2], omega[2]])
    drag_body = jnp.stack([du * nu[0], dv * nu[1], dw * nu[2]]) - m * vec3.cross(yaw_rate, nu)
    force = m * (a_across + path_d2 - d + jnp.stack([0.0 * g, 0.0 * g, g])) + _times(rows, drag_body)
    force = saturate_thrust_vector(force, m * a_along, dob, quad)
    euler_des = attitude_from_thrust(force / jnp.maximum(vec3.norm(force), 1e-9), psi_des)
    f_z = jnp.maximum(vec3.dot(force, thrust_axis), 0.0)
    kp_att, kd_att = attitude_gains(quad.inertia_kgm2, dob.attitude_frequency_radps, dob.attitude_damping)
    e_att = wrap_angle(euler_des - euler)  # eq 3.20
    # the Euler-angle error as a body-frame rotation, T(Theta)^-1 e (eq 2.6), exact beyond eq 3.20's small angles
    sf, cf = jnp.sin(euler[0]), jnp.cos(euler[0])
    st, ct = jnp.sin(euler[1]), jnp.cos(euler[1])
    e_body = jnp.stack([e_att[0] - st * e_att[2], cf * e_att[1] + sf * ct * e_att[2],
                        cf * ct * e_att[2] - sf * e_att[1]])
    tau = jnp.asarray(kp_att) * e_body - jnp.asarray(kd_att) * omega  # eq 3.21-3.22
    thrust = clip_thrust(invert_mixer(f_z, tau, quad), quad)
    f_applied = thrust[0] + thrust[1] + thrust[2] + thrust[3]
    return thrust, memory.replace(
        prev_error=e_p, prev_a_des=a_des, disturbance=d, prev_velocity=velocity,
        prev_accel=drift + (f_applied / m) * thrust_axis, prev_thrust=f_applied,
        ready=jnp.ones_like(memory.ready),
    )


def command(
    kind: str,
    state: jax.Array,
    path_point: jax.Array,
    path_d1: jax.Array,
    path_d2: jax.Array,
    memory: ControllerState,
    gains: ControllerGains,
    dob: DobGains,
    quad: QuadParams,
    psi_des: jax.Array | None = None,
    speed_scale: jax.Array | None = None,
) -> tuple[jax.Array, ControllerState]:
    """One step of controller ``kind`` (`CONTROLLERS`): `control` for "thesis", `control_dob` for "dob"."""
    if check_kind(kind) == "thesis":
        return control(state, path_point, path_d1, path_d2, memory, gains, quad, psi_des, speed_scale)
    return control_dob(state, path_point, path_d1, path_d2, memory, gains, dob, quad, psi_des, speed_scale)
