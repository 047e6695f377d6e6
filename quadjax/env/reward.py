"""Reward function (thesis 3.3.4, eq 3.31-3.36; constants of ERRATA "Reward", which fixes Table 3.6).

Per simulation step r = lambda r_pf + (1 - lambda) r_ca + r_collision (eq 3.31); the agent receives the sum
over its 10 simulation steps divided by 10 (ERRATA; eq 3.32 up to that scale). Not in the thesis, both off by
default: a progress term r_p (`progress_reward`) for the spherical action of its further work (5.2), and a
needless-offset term r_o (`needless_offset_penalty`) that charges distance from the path where the path ahead is
clear of spheres (eq 3.33's logarithm barely separates 3 m from 12 m off the path, which a waypoint that can go
anywhere exploits).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from quadjax.sim import path as qpath
from quadjax.sim import vec3
from quadjax.sim.lidar import ray_angles_deg
from quadjax.sim.params import check_range


@struct.dataclass
class RewardParams:
    """Reward constants (ERRATA table). ``r_min`` ends an episode whose return falls below it."""

    weight_lambda: float = 0.5
    d_pf_m: float = 0.1
    eps_c: float = 0.05
    eps_ca: float = 0.05
    gamma_c: float = 12.5
    gamma_ca: float = 20.0
    gamma_v_deg: float = 180.0
    gamma_h_deg: float = 360.0
    r_collision: float = -1000.0
    r_min: float = -20000.0
    # Progress along the path (not in the thesis; 0: off): r_p = progress_per_m * (u_{t+1} - u_t) per
    # simulation step, the term thesis 5.2 says a waypoint that can hover or turn back needs
    # (`quadjax.env.actions.spherical`); negative when the quadcopter backs up.
    progress_per_m: float = 0.0
    # Needless offset (not in the thesis; 0: off, and none of it compiled):
    # r_o = -off_path_per_m * min(max(0, e - off_path_free_m), off_path_cap_m) * clear per simulation step, e the
    # path error and clear in [0, 1] how clear of spheres the path is over the next clear_lookahead_m
    # (`path_clearance`; 0 within clear_margin_lo_m of the safety radius, 1 beyond clear_margin_hi_m). Uses the
    # world's spheres (privileged): only the reward sees them, not the actor.
    off_path_per_m: float = struct.field(pytree_node=False, default=0.0)
    off_path_free_m: float = 1.0
    off_path_cap_m: float = 1000.0  # distance beyond the free band charged at most this far (a wide detour costs
    # per step no more than one of this width, so the return after it need not cut the corner)
    clear_lookahead_m: float = 15.0
    # the way back counts too: clear also requires the straight segment from the quadcopter to its closest path
    # point to be clear of spheres (a detour round a wall is then free until the wall no longer stands between
    # the quadcopter and the path). Static: False compiles none of it.
    clear_way_back: bool = struct.field(pytree_node=False, default=False)
    clear_margin_lo_m: float = 0.5
    clear_margin_hi_m: float = 2.0

    @classmethod
    def create(cls, **overrides: Any) -> RewardParams:
        return cls(**overrides).validate()

    def validate(self) -> RewardParams:
        o = "RewardParams"
        check_range(o, "weight_lambda", self.weight_lambda, 0.0, 1.0)
        check_range(o, "d_pf_m", self.d_pf_m, 0.0, 1.0, low_inclusive=False, high_inclusive=False)
        check_range(o, "eps_c", self.eps_c, 0.0, 1.0, low_inclusive=False)
        check_range(o, "eps_ca", self.eps_ca, 0.0, None)
        check_range(o, "gamma_c", self.gamma_c, 0.0, None, low_inclusive=False)
        check_range(o, "gamma_ca", self.gamma_ca, 0.0, None)
        check_range(o, "gamma_v_deg", self.gamma_v_deg, 0.0, 360.0, low_inclusive=False)
        check_range(o, "gamma_h_deg", self.gamma_h_deg, 0.0, 720.0, low_inclusive=False)
        check_range(o, "r_collision", self.r_collision, None, 0.0)
        check_range(o, "r_min", self.r_min, None, 0.0)
        check_range(o, "progress_per_m", self.progress_per_m, 0.0, 1000.0)
        check_range(o, "off_path_per_m", self.off_path_per_m, 0.0, 100.0)
        check_range(o, "off_path_free_m", self.off_path_free_m, 0.0, 100.0)
        check_range(o, "off_path_cap_m", self.off_path_cap_m, 0.0, 1000.0, low_inclusive=False)
        check_range(o, "clear_lookahead_m", self.clear_lookahead_m, 0.0, 200.0)
        check_range(o, "clear_margin_lo_m", self.clear_margin_lo_m, 0.0, 100.0)
        check_range(o, "clear_margin_hi_m", self.clear_margin_hi_m, 0.0, 100.0, low_inclusive=False)
        if not self.clear_margin_hi_m > self.clear_margin_lo_m:
            raise ValueError(f"RewardParams.clear_margin_hi_m = {self.clear_margin_hi_m}: must exceed "
                             f"clear_margin_lo_m = {self.clear_margin_lo_m}")
        return self


def path_following(distance_m: jax.Array, params: RewardParams) -> jax.Array:
    """r_pf = min(-ln d, -ln d_pf) / (-ln d_pf) (eq 3.33)."""
    neg_log_dpf = -jnp.log(params.d_pf_m)
    d = jnp.maximum(distance_m, 1e-12)
    return jnp.minimum(-jnp.log(d), neg_log_dpf) / neg_log_dpf


def sector_weights(params: RewardParams) -> jax.Array:
    """beta(theta, psi) = (1 - 2|theta|/gamma_v)(1 - 2|psi|/gamma_h) + eps_ca on the ray grid (eq 3.35)."""
    el, az = ray_angles_deg()
    el = jnp.asarray(np.abs(el), jnp.float32)[:, None]
    az = jnp.asarray(np.abs(az), jnp.float32)[None, :]
    return (1.0 - 2.0 * el / params.gamma_v_deg) * (1.0 - 2.0 * az / params.gamma_h_deg) + params.eps_ca


def collision_avoidance(closeness: jax.Array, params: RewardParams) -> jax.Array:
    """r_ca = -2 ln(1 - col), col = -gamma_ca sum((beta / (gamma_c max(1-c, eps_c)^2))^2) / sum(beta).

    The form of the original implementation (ERRATA), which squares each sector term of eq 3.34. With nothing
    in range (c = 0 everywhere) r_ca = -2 ln(1 + 20 sum((beta/12.5)^2) / sum(beta)), about -0.11.
    """
    beta = sector_weights(params)
    denom = params.gamma_c * jnp.maximum(1.0 - closeness, params.eps_c) ** 2
    col = -params.gamma_ca * jnp.sum((beta / denom) ** 2) / jnp.sum(beta)
    return -2.0 * jnp.log(1.0 - col)


def step_reward(
    distance_m: jax.Array, r_ca: jax.Array, collided: jax.Array, params: RewardParams
) -> jax.Array:
    """Per-simulation-step reward r_t = lambda r_pf + (1 - lambda) r_ca + r_c (eq 3.31, 3.36)."""
    lam = params.weight_lambda
    return lam * path_following(distance_m, params) + (1.0 - lam) * r_ca + jnp.where(
        collided, params.r_collision, 0.0
    )


def progress_reward(du_m: jax.Array, params: RewardParams) -> jax.Array:
    """r_p = progress_per_m * du: the arc length gained on the original path in one simulation step (0 with
    the thesis's constants)."""
    return params.progress_per_m * du_m


#: Points of the path ahead at which `path_clearance` measures the spheres.
CLEARANCE_SAMPLES = 6


def path_clearance(path: qpath.Path, u: jax.Array, centers: jax.Array, radii: jax.Array, mask: jax.Array,
                   safety_m: jax.Array | float, lookahead_m: jax.Array | float,
                   position: jax.Array | None = None) -> jax.Array:
    """Smallest free distance min_j min_k (|q_j - c_k| - r_k) - safety over the path points q_j at arc lengths
    u + j lookahead / (CLEARANCE_SAMPLES - 1), j = 0..CLEARANCE_SAMPLES - 1 (clipped to the path's end), and
    the active spheres k; a large number when no sphere is active. With ``position`` (the quadcopter's), the
    points p + i (q_0 - p) / (CLEARANCE_SAMPLES - 1) of the straight way back to the path count too
    (`RewardParams.clear_way_back`)."""
    s = jnp.minimum(u + jnp.linspace(0.0, 1.0, CLEARANCE_SAMPLES) * lookahead_m, path.length)
    points = jax.vmap(lambda si: qpath.evaluate(path, si)[0])(s)  # (J, 3)
    if position is not None:
        t = jnp.linspace(0.0, 1.0, CLEARANCE_SAMPLES)[:-1, None]  # the last point is q_0 itself
        points = jnp.concatenate([points, position[None, :] + t * (points[0] - position)[None, :]])
    gaps = vec3.norm(points[:, None, :] - centers[None, :, :]) - radii[None, :] - safety_m  # (J, K)
    return jnp.min(jnp.where(mask[None, :], gaps, 1e6))


def needless_offset_penalty(path_error_m: jax.Array, clearance_m: jax.Array, params: RewardParams) -> jax.Array:
    """r_o = -off_path_per_m * min(max(0, e - off_path_free_m), off_path_cap_m) * clear, clear = clip((g - lo) /
    (hi - lo), 0, 1) of the path's clearance g (`path_clearance`): distance from a path that is clear is charged
    linearly up to the cap, distance from a path that a sphere blocks is free."""
    clear = jnp.clip((clearance_m - params.clear_margin_lo_m) / (params.clear_margin_hi_m - params.clear_margin_lo_m),
                     0.0, 1.0)
    charged = jnp.clip(path_error_m - params.off_path_free_m, 0.0, params.off_path_cap_m)
    return -params.off_path_per_m * charged * clear
