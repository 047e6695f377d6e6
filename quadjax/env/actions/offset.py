"""Waypoint action and the alternative path the controller follows (thesis 3.3.1, eq 3.26-3.27).

The agent places the next waypoint w = p_{T,Delta} + c_n n_{T,Delta} + c_b b_{T,Delta} on the normal/binormal
plane Delta = 5 m ahead of the closest point, with (c_n, c_b) = 10 m * a (ERRATA).

**Alternative path (quadjax's design).** The original rebuilt a QPMI path through the quadcopter's own
position and the new waypoint; because the path then always starts at the quadcopter, the controller saw
almost no position error and the agent drifted (thesis Table 4.2: 3.05 m APE with no obstacles). quadjax
instead follows the original path displaced by a smooth offset field parametrised by the original path's
arc length u:

    A(u) = P(u) + o(u),   o on [u_a, u_a + B] = cubic Hermite from (o_a, m_a) to (o_t, 0),

where u_a is where the quadcopter is on the followed path when the action is taken, o_a and m_a the offset
and offset slope the previous alternative path had there (so A is continuous *and* has a continuous tangent
from one action to the next: the heading command never jumps, and the quadcopter's own deviation stays a
position error for the PID to correct), o_t = w - p_{T,Delta} the commanded offset and B = u_{T,Delta} - u_a.
Before u_a the offset continues as the Hermite's second-order Taylor expansion (position, slope and
curvature continuous at the quadcopter), beyond u_a + B it stays o_t. A(u) passes through w
at u_{T,Delta}. With a zero action and o_a = m_a = 0, A is exactly the original path, so the agent's path
following is the controller's.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from quadjax.sim import path as qpath
from quadjax.sim.controller import cap_norm

ACTION_DIM = 2  # a = (c_n, c_b) / action scale (eq 3.27)
BEHIND_M = 1.0  # how far behind the anchor the offset's Taylor expansion is used [m]
MAX_SLOPE = 4.0  # bound on |do/du| carried from one alternative path to the next


@struct.dataclass
class OffsetPath:
    """Offset field of the alternative path (see module docstring)."""

    u_anchor: jax.Array  # () u_a [m]
    offset_anchor: jax.Array  # (3,) o_a [m], world frame
    offset_target: jax.Array  # (3,) o_t [m], world frame
    slope_anchor: jax.Array  # (3,) m_a = do/du at u_a
    blend_m: jax.Array  # () B [m]


def zero_offset() -> OffsetPath:
    z = jnp.zeros(3, jnp.float32)
    return OffsetPath(jnp.zeros((), jnp.float32), z, z, z, jnp.ones((), jnp.float32))


def offset_at(offset: OffsetPath, u: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """o(u), do/du, d2o/du2 of the offset field (cubic Hermite on [u_a, u_a + B], C1 everywhere)."""
    b = offset.blend_m
    x = (u - offset.u_anchor) / b
    xc = jnp.clip(x, 0.0, 1.0)
    oa, ot, ma = offset.offset_anchor, offset.offset_target, offset.slope_anchor * b  # slope per unit x
    x2, x3 = xc * xc, xc * xc * xc
    h00, h10, h01 = 2 * x3 - 3 * x2 + 1, x3 - 2 * x2 + xc, -2 * x3 + 3 * x2
    d00, d10, d01 = 6 * x2 - 6 * xc, 3 * x2 - 4 * xc + 1, -6 * x2 + 6 * xc
    e00, e10, e01 = 12 * xc - 6, 6 * xc - 4, -12 * xc + 6
    o = h00 * oa + h10 * ma + h01 * ot
    d1 = (d00 * oa + d10 * ma + d01 * ot) / b
    d2 = (e00 * oa + e10 * ma + e01 * ot) / (b * b)
    # Before the anchor: the second-order Taylor expansion at u_a, so that position, slope *and* curvature
    # (the controller's feedforward) are continuous where the quadcopter is when the action is taken.
    # The expansion is used at most BEHIND_M behind the anchor and held constant further back, so a
    # projection that slides backwards can never feed a growing offset into the next action's anchor.
    before = x < 0.0
    after = x >= 1.0
    s = jnp.maximum(u - offset.u_anchor, -BEHIND_M)
    curv0 = (-6.0 * oa - 4.0 * ma + 6.0 * ot) / (b * b)
    o_before = oa + offset.slope_anchor * s + 0.5 * curv0 * s * s
    o = jnp.where(before, o_before, jnp.where(after, ot, o))
    far_behind = u - offset.u_anchor < -BEHIND_M
    d1 = jnp.where(before, jnp.where(far_behind, 0.0, offset.slope_anchor + curv0 * s), jnp.where(after, 0.0, d1))
    d2 = jnp.where(before, jnp.where(far_behind, 0.0, curv0), jnp.where(after, 0.0, d2))
    return o, d1, d2


def evaluate_alternative(path: qpath.Path, offset: OffsetPath, u: jax.Array):
    """A(u), dA/du, d2A/du2 of the alternative path."""
    p, d1, d2 = qpath.evaluate(path, u)
    o, o1, o2 = offset_at(offset, u)
    return p + o, d1 + o1, d2 + o2


def controller_reference(path: qpath.Path, offset: OffsetPath, u: jax.Array, max_feedforward_mps2):
    """What the controller follows at u: (A(u), dA/du, feedforward, heading).

    The feedforward is d2P/du2 plus the offset's curvature capped at ``max_feedforward_mps2`` (the offset's
    curvature is a planning artefact of up to several m/s^2, not an acceleration the quadcopter must fly);
    the heading is the original path's azimuth, so the quadcopter keeps facing along the path while it
    sidesteps (a steep alternative path would otherwise swing the yaw reference, and the LiDAR with it).
    """
    p, d1, d2 = qpath.evaluate(path, u)
    o, o1, o2 = offset_at(offset, u)
    o2 = cap_norm(o2, max_feedforward_mps2)
    return p + o, d1 + o1, d2 + o2, qpath.azimuth(d1)


def waypoint_offset(
    path: qpath.Path, u_closest: jax.Array, action: jax.Array, lookahead_m, action_scale_m
) -> tuple[jax.Array, jax.Array]:
    """(u_{T,Delta}, o_t) for action a: o_t = scale (a_0 n + a_1 b) at the lookahead point (eq 3.27)."""
    u_look = jnp.minimum(u_closest + lookahead_m, path.length)
    _, _, n, b = qpath.frame(path, u_look)
    a = jnp.clip(action, -1.0, 1.0)
    return u_look, action_scale_m * (a[0] * n + a[1] * b)


def apply_action(
    path: qpath.Path,
    offset: OffsetPath,
    u_closest: jax.Array,
    u_follow: jax.Array,
    action: jax.Array,
    lookahead_m,
    action_scale_m,
) -> OffsetPath:
    """New alternative path after action a (continuous with the previous one at the quadcopter)."""
    u_look, target = waypoint_offset(path, u_closest, action, lookahead_m, action_scale_m)
    anchor, slope, _ = offset_at(offset, u_follow)
    # Keep the anchor within what actions can command (|o| <= sqrt(2) * scale) and the slope bounded.
    anchor = cap_norm(anchor, jnp.sqrt(2.0) * action_scale_m)
    slope = cap_norm(slope, MAX_SLOPE)
    blend = jnp.maximum(u_look - u_follow, 0.5)
    return OffsetPath(u_anchor=u_follow, offset_anchor=anchor, offset_target=target, slope_anchor=slope, blend_m=blend)


class OffsetAction:
    """The thesis's action as a registered action kind (`quadjax.registry.ACTIONS` "offset"): what
    `quadjax.env.QuadEnv` asks of every kind -- its dimension, the reference before the first action, the
    reference after an action, and what the controller follows in each simulation step."""

    dim = ACTION_DIM

    @staticmethod
    def init(position: jax.Array) -> OffsetPath:
        del position
        return zero_offset()

    @staticmethod
    def apply(ref: OffsetPath, path: qpath.Path, u_path: jax.Array, u_follow: jax.Array, position: jax.Array,
              action: jax.Array, params) -> OffsetPath:
        del position
        return apply_action(path, ref, u_path, u_follow, action, params.lookahead_m, params.action_scale_m)

    @staticmethod
    def physical(params) -> tuple[tuple[float, ...], tuple[float, ...], str, str]:
        """What the action means in physical units, for export: ``action * scale + shift``, its name and doc."""
        scale = float(params.action_scale_m)
        return ((scale, scale), (0.0, 0.0), "offset_m",
                "lateral offset [m] of the waypoint at the lookahead point along the path's normal n and binormal b "
                "there (eq 3.26-3.27): action * action_scale_m")

    @staticmethod
    def toward(path: qpath.Path, u_path: jax.Array, position: jax.Array, offset: jax.Array, params) -> jax.Array:
        """The action whose waypoint is the lookahead point displaced by the world-frame ``offset`` (..., 3): eq
        3.27 inverted, (offset . n, offset . b) / scale at the lookahead point, clipped to [-1, 1] (a teacher's
        label, `quadjax.agents.planner`)."""
        del position
        u_look = jnp.minimum(u_path + params.lookahead_m, path.length)
        _, _, n, b = qpath.frame(path, u_look)
        scale = jnp.maximum(params.action_scale_m, 1e-6)
        action = jnp.stack([offset @ n, offset @ b], axis=-1) / scale
        return jnp.clip(jnp.where(jnp.isfinite(action), action, 0.0), -1.0, 1.0)

    @staticmethod
    def follow(ref: OffsetPath, path: qpath.Path, position: jax.Array, u_path: jax.Array, u_follow: jax.Array,
               params):
        """(u_follow, reference point, dA/du, feedforward, heading, speed scale (None: cruise))."""
        del u_path
        u_follow = qpath.closest_u_local(lambda s: evaluate_alternative(path, ref, s), position, u_follow, 0.0,
                                         path.length)
        pa, da1, ff, heading = controller_reference(path, ref, u_follow, params.max_offset_feedforward_mps2)
        psi_des = jnp.where(params.heading_along_path, heading, qpath.azimuth(da1))
        return u_follow, pa, da1, ff, psi_des, None
