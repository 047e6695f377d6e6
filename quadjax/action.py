"""Waypoint action and the alternative path the controller follows (thesis 3.3.1, eq 3.26-3.27).

The agent places the next waypoint w = p_{T,Delta} + c_n n_{T,Delta} + c_b b_{T,Delta} on the normal/binormal
plane Delta = 5 m ahead of the closest point, with (c_n, c_b) = 10 m * a (ERRATA).

**Alternative path (quadjax's design).** The original rebuilt a QPMI path through the quadcopter's own
position and the new waypoint; because the path then always starts at the quadcopter, the controller saw
almost no position error and the agent drifted (thesis Table 4.2: 3.05 m APE with no obstacles). quadjax
instead follows the original path displaced by a smooth offset field parametrised by the original path's
arc length u:

    A(u) = P(u) + o(u),   o(u) = o_a + (o_t - o_a) S((u - u_a) / B),   S(x) = x (2 - x) on [0, 1],

where u_a is where the quadcopter is on the followed path when the action is taken, o_a the offset the
previous alternative path had there (so A is continuous in time: the quadcopter's own deviation stays a
position error for the PID to correct), o_t = w - p_{T,Delta} the commanded offset and B = u_{T,Delta} - u_a.
A(u) passes through w at u_{T,Delta}, arrives there with zero lateral slope and keeps o_t beyond. With a
zero action and o_a = 0, A is exactly the original path, so the agent's path following is the controller's.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from quadjax import path as qpath


@struct.dataclass
class OffsetPath:
    """Offset field of the alternative path (see module docstring)."""

    u_anchor: jax.Array  # () u_a [m]
    offset_anchor: jax.Array  # (3,) o_a [m], world frame
    offset_target: jax.Array  # (3,) o_t [m], world frame
    blend_m: jax.Array  # () B [m]


def zero_offset() -> OffsetPath:
    z = jnp.zeros(3, jnp.float32)
    return OffsetPath(jnp.zeros((), jnp.float32), z, z, jnp.ones((), jnp.float32))


def offset_at(offset: OffsetPath, u: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """o(u), do/du, d2o/du2."""
    x = (u - offset.u_anchor) / offset.blend_m
    inside = (x > 0.0) & (x < 1.0)
    xc = jnp.clip(x, 0.0, 1.0)
    delta = offset.offset_target - offset.offset_anchor
    o = offset.offset_anchor + delta * (xc * (2.0 - xc))
    d1 = jnp.where(inside, delta * (2.0 - 2.0 * xc) / offset.blend_m, 0.0)
    d2 = jnp.where(inside, delta * (-2.0 / offset.blend_m**2), 0.0)
    return o, d1, d2


def evaluate_alternative(path: qpath.Path, offset: OffsetPath, u: jax.Array):
    """A(u), dA/du, d2A/du2 of the alternative path."""
    p, d1, d2 = qpath.evaluate(path, u)
    o, o1, o2 = offset_at(offset, u)
    return p + o, d1 + o1, d2 + o2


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
    anchor, _, _ = offset_at(offset, u_follow)
    blend = jnp.maximum(u_look - u_follow, 0.5)
    return OffsetPath(u_anchor=u_follow, offset_anchor=anchor, offset_target=target, blend_m=blend)
