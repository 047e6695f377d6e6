"""Physical and controller parameters (thesis Tables 3.1 and 3.2, ERRATA "Dynamics"/"Controller").

Parameters are `flax.struct` dataclasses whose numeric fields are pytree leaves, so they can be passed
through `jax.jit` and even vmapped over (domain randomisation). `create(**overrides)` / `validate()` check
every concrete field and raise a `ValueError` naming the field and its allowed range, before anything is
traced or compiled. The range checks are `quadjax.runtime.fields.check_range` / ``check_length`` (importable from
here too).
"""

from __future__ import annotations

from typing import Any

from flax import struct

from quadjax.runtime.fields import check_length, check_range, is_concrete_number

Vec3 = tuple[float, float, float]


@struct.dataclass
class QuadParams:
    """Quadcopter model parameters, thesis Table 3.1 (eq 2.10-2.16)."""

    gravity_mps2: float = 9.81
    dt_s: float = 0.01
    mass_kg: float = 0.5
    arm_length_m: float = 0.5
    inflow_ratio: float = 0.08
    thrust_min_n: float = -6.0
    thrust_max_n: float = 6.0
    inertia_kgm2: Vec3 = (0.005, 0.005, 0.01)
    linear_drag: Vec3 = (0.3729, 0.3729, 0.3729)
    rotational_drag: Vec3 = (5.56e-4, 5.56e-4, 5.56e-4)

    @classmethod
    def create(cls, **overrides: Any) -> QuadParams:
        """Build from thesis defaults plus overrides, validated (raises `ValueError` naming the field)."""
        return cls(**overrides).validate()

    def validate(self) -> QuadParams:
        """Check every concrete field against its allowed range; returns self."""
        o = "QuadParams"
        check_range(o, "gravity_mps2", self.gravity_mps2, 0.0, 100.0)
        check_range(o, "dt_s", self.dt_s, 0.0, 1.0, low_inclusive=False)
        check_range(o, "mass_kg", self.mass_kg, 0.0, None, low_inclusive=False)
        check_range(o, "arm_length_m", self.arm_length_m, 0.0, None, low_inclusive=False)
        check_range(o, "inflow_ratio", self.inflow_ratio, 0.0, None, low_inclusive=False)
        check_range(o, "thrust_min_n", self.thrust_min_n)
        check_range(o, "thrust_max_n", self.thrust_max_n)
        for name in ("inertia_kgm2", "linear_drag", "rotational_drag"):
            check_length(o, name, getattr(self, name), 3)
        check_range(o, "inertia_kgm2", self.inertia_kgm2, 0.0, None, low_inclusive=False)
        check_range(o, "linear_drag", self.linear_drag, 0.0, None)
        check_range(o, "rotational_drag", self.rotational_drag, 0.0, None)
        lo, hi = self.thrust_min_n, self.thrust_max_n
        if is_concrete_number(lo) and is_concrete_number(hi) and lo >= hi:
            raise ValueError(
                f"QuadParams.thrust_min_n = {lo!r} must be < thrust_max_n = {hi!r} (allowed: min < max)"
            )
        return self


def attitude_gains(inertia: Vec3, natural_frequency: float = 9.0, damping: float = 1.0) -> tuple[Vec3, Vec3]:
    """K_p = I w_n^2, K_d = 2 I xi w_n (thesis eq 3.23-3.25)."""
    kp = tuple(i * natural_frequency**2 for i in inertia)
    kd = tuple(2.0 * i * damping * natural_frequency for i in inertia)
    return kp, kd  # type: ignore[return-value]


@struct.dataclass
class ControllerGains:
    """Path-following controller gains and limits, thesis Table 3.2 and eq 3.3-3.22 (ERRATA "Controller")."""

    kp_pos: Vec3 = (3.0, 3.0, 6.0)
    ki_pos: Vec3 = (0.01, 0.01, 0.01)
    kd_pos: Vec3 = (1.0, 1.0, 1.0)
    kv: Vec3 = (0.5, 0.5, 0.5)
    kp_att: Vec3 = (0.405, 0.405, 0.81)
    kd_att: Vec3 = (0.09, 0.09, 0.18)
    speed_des_mps: float = 2.5
    a_pos_max: float = 1.5
    a_vel_max: float = 1.0
    anti_windup_mps2: float = 0.5

    @classmethod
    def create(cls, **overrides: Any) -> ControllerGains:
        """Build from thesis defaults plus overrides, validated (raises `ValueError` naming the field)."""
        return cls(**overrides).validate()

    def validate(self) -> ControllerGains:
        """Check every concrete field against its allowed range; returns self."""
        o = "ControllerGains"
        for name in ("kp_pos", "ki_pos", "kd_pos", "kv", "kp_att", "kd_att"):
            check_length(o, name, getattr(self, name), 3)
            check_range(o, name, getattr(self, name), 0.0, None)
        check_range(o, "speed_des_mps", self.speed_des_mps, 0.0, 50.0)
        check_range(o, "a_pos_max", self.a_pos_max, 0.0, None, low_inclusive=False)
        check_range(o, "a_vel_max", self.a_vel_max, 0.0, None, low_inclusive=False)
        check_range(o, "anti_windup_mps2", self.anti_windup_mps2, 0.0, None)
        return self


@struct.dataclass
class DobGains:
    """Gains and limits of the disturbance-observer controller (`quadjax.sim.controller`, kind ``"dob"``).

    Not in the thesis. The cruise speed is the thesis's ``ControllerGains.speed_des_mps`` (eq 3.7); everything
    else the kind uses is here. The limits come from the vehicle (tilt, rotor thrust), not fixed accelerations.
    """

    observer_tau_s: float = 0.05  # time constant of the disturbance observer's low-pass [s]
    kp_pos: Vec3 = (1.6, 1.6, 1.6)  # position error -> velocity correction [1/s]
    kv: Vec3 = (5.0, 5.0, 5.0)  # velocity error -> acceleration [1/s]
    correction_max_mps: float = 3.0  # cap on the position loop's velocity correction [m/s]
    along_accel_max_mps2: float = 3.0  # cap on the along-path part of the velocity loop's acceleration [m/s^2]
    tilt_max_deg: float = 70.0  # maximum tilt of the thrust axis from the vertical (collective m g / cos 70 = 2.9 m g)
    thrust_margin: float = 0.9  # fraction of 4 F_max the collective thrust may use (the rest is for torque)
    attitude_frequency_radps: float = 18.0  # attitude PD: K_p = I w_n^2, K_d = 2 I xi w_n (eq 3.23-3.25)
    attitude_damping: float = 1.0
    disturbance_max_mps2: float = 30.0  # the estimate is clipped to this norm [m/s^2]

    @classmethod
    def create(cls, **overrides: Any) -> DobGains:
        """Build from the defaults plus overrides, validated (raises `ValueError` naming the field)."""
        return cls(**overrides).validate()

    def validate(self) -> DobGains:
        """Check every concrete field against its allowed range; returns self."""
        o = "DobGains"
        check_range(o, "observer_tau_s", self.observer_tau_s, 0.0, 100.0)
        for name in ("kp_pos", "kv"):
            check_length(o, name, getattr(self, name), 3)
            check_range(o, name, getattr(self, name), 0.0, None)
        check_range(o, "correction_max_mps", self.correction_max_mps, 0.0, 100.0)
        check_range(o, "along_accel_max_mps2", self.along_accel_max_mps2, 0.0, 100.0)
        check_range(o, "tilt_max_deg", self.tilt_max_deg, 0.0, 80.0, low_inclusive=False)
        check_range(o, "thrust_margin", self.thrust_margin, 0.0, 1.0, low_inclusive=False)
        check_range(o, "attitude_frequency_radps", self.attitude_frequency_radps, 0.0, 1000.0, low_inclusive=False)
        check_range(o, "attitude_damping", self.attitude_damping, 0.0, 100.0, low_inclusive=False)
        check_range(o, "disturbance_max_mps2", self.disturbance_max_mps2, 0.0, 1000.0)
        return self
