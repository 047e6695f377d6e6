"""Parameter defaults (thesis Tables 3.1, 3.2; ERRATA "Controller") and validation."""

from __future__ import annotations

import math

import pytest

from quadjax.sim.params import ControllerGains, QuadParams

# Thesis Table 3.1, transcribed.
TABLE_3_1 = {
    "gravity_mps2": 9.81,
    "dt_s": 0.01,
    "mass_kg": 0.5,
    "arm_length_m": 0.5,
    "inflow_ratio": 0.08,
    "thrust_min_n": -6.0,
    "thrust_max_n": 6.0,
    "inertia_kgm2": (0.005, 0.005, 0.01),
    "linear_drag": (0.3729, 0.3729, 0.3729),
    "rotational_drag": (5.56e-4, 5.56e-4, 5.56e-4),
}

# Thesis Table 3.2, transcribed; attitude gains also follow from w_n = 9 rad/s, xi = 1 (eq 3.25).
TABLE_3_2 = {
    "kp_pos": (3.0, 3.0, 6.0),
    "ki_pos": (0.01, 0.01, 0.01),
    "kd_pos": (1.0, 1.0, 1.0),
    "kv": (0.5, 0.5, 0.5),
    "kp_att": (0.405, 0.405, 0.81),
    "kd_att": (0.09, 0.09, 0.18),
}


def test_quad_defaults_match_table_3_1():
    quad = QuadParams.create()
    for name, expected in TABLE_3_1.items():
        assert getattr(quad, name) == pytest.approx(expected, rel=1e-12), name


def test_controller_defaults_match_table_3_2():
    gains = ControllerGains.create()
    for name, expected in TABLE_3_2.items():
        assert getattr(gains, name) == pytest.approx(expected, rel=1e-12), name
    # ERRATA "Controller": v_des = 2.5 m/s, |a_pos| <= 1.5, |a_vel| <= 1.0, anti-windup threshold 0.5.
    assert gains.speed_des_mps == 2.5
    assert gains.a_pos_max == 1.5
    assert gains.a_vel_max == 1.0
    assert gains.anti_windup_mps2 == 0.5


def test_attitude_gains_follow_from_natural_frequency_and_damping():
    quad = QuadParams.create()
    gains = ControllerGains.create()
    wn, xi = 9.0, 1.0
    kp = tuple(i * wn**2 for i in quad.inertia_kgm2)
    kd = tuple(2.0 * i * xi * wn for i in quad.inertia_kgm2)
    assert gains.kp_att == pytest.approx(kp, rel=1e-12)
    assert gains.kd_att == pytest.approx(kd, rel=1e-12)


def test_create_applies_overrides():
    quad = QuadParams.create(mass_kg=0.7, dt_s=0.005)
    assert quad.mass_kg == 0.7 and quad.dt_s == 0.005
    assert quad.arm_length_m == TABLE_3_1["arm_length_m"]
    gains = ControllerGains.create(speed_des_mps=1.0)
    assert gains.speed_des_mps == 1.0
    # validate() returns the instance itself, so it can be chained.
    assert quad.validate() is quad


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"mass_kg": -0.5}, "mass_kg"),
        ({"mass_kg": 0.0}, "mass_kg"),
        ({"mass_kg": math.nan}, "mass_kg"),
        ({"mass_kg": math.inf}, "mass_kg"),
        ({"dt_s": 0.0}, "dt_s"),
        ({"dt_s": -0.01}, "dt_s"),
        ({"dt_s": math.nan}, "dt_s"),
        ({"gravity_mps2": -9.81}, "gravity_mps2"),
        ({"arm_length_m": 0.0}, "arm_length_m"),
        ({"inflow_ratio": -0.08}, "inflow_ratio"),
        ({"thrust_min_n": 6.0, "thrust_max_n": 6.0}, "thrust_min_n"),
        ({"thrust_min_n": 7.0, "thrust_max_n": 6.0}, "thrust_min_n"),
        ({"thrust_max_n": math.nan}, "thrust_max_n"),
        ({"inertia_kgm2": (0.005, 0.005)}, "inertia_kgm2"),
        ({"inertia_kgm2": (0.005, 0.005, 0.01, 0.01)}, "inertia_kgm2"),
        ({"inertia_kgm2": (0.005, -0.005, 0.01)}, "inertia_kgm2"),
        ({"inertia_kgm2": (0.005, math.nan, 0.01)}, "inertia_kgm2"),
        ({"linear_drag": (0.3729, 0.3729)}, "linear_drag"),
        ({"linear_drag": (-1.0, 0.3729, 0.3729)}, "linear_drag"),
        ({"rotational_drag": (5.56e-4,) * 4}, "rotational_drag"),
        ({"rotational_drag": (5.56e-4, 5.56e-4, math.nan)}, "rotational_drag"),
    ],
)
def test_invalid_quad_params_raise_naming_the_field(overrides, field):
    with pytest.raises(ValueError, match=field):
        QuadParams.create(**overrides)
    # validate() on a directly constructed instance checks the same things.
    with pytest.raises(ValueError, match=field):
        QuadParams(**overrides).validate()


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"kp_pos": (3.0, 3.0)}, "kp_pos"),
        ({"kp_pos": (3.0, -3.0, 6.0)}, "kp_pos"),
        ({"ki_pos": (0.01, 0.01, math.nan)}, "ki_pos"),
        ({"kd_pos": (1.0, 1.0, 1.0, 1.0)}, "kd_pos"),
        ({"kv": (0.5,)}, "kv"),
        ({"kp_att": (0.405, 0.405, -0.81)}, "kp_att"),
        ({"kd_att": (math.inf, 0.09, 0.18)}, "kd_att"),
        ({"speed_des_mps": -1.0}, "speed_des_mps"),
        ({"speed_des_mps": math.nan}, "speed_des_mps"),
        ({"a_pos_max": 0.0}, "a_pos_max"),
        ({"a_vel_max": -1.0}, "a_vel_max"),
        ({"anti_windup_mps2": -0.5}, "anti_windup_mps2"),
    ],
)
def test_invalid_controller_gains_raise_naming_the_field(overrides, field):
    with pytest.raises(ValueError, match=field):
        ControllerGains.create(**overrides)
