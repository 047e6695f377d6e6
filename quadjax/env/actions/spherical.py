"""The spherical waypoint action of the thesis's further work (5.2): a 3-D waypoint around the quadcopter.

The thesis's action (`quadjax.env.actions.offset`) only moves the next waypoint sideways on the plane 5 m ahead, so the
quadcopter always flies on along the path at the controller's speed. Section 5.2 proposes instead a waypoint
given by two angles and a radius around the quadcopter, "so it can slow down, hover and turn back", with a
reward for progress along the path (the path-following reward alone would pay for hovering on the path).

Action a in [-1, 1]^3 (`SPHERICAL_DIM`): azimuth alpha = pi a_0 about the path tangent (0: ahead along the
path, +-pi: back), elevation beta = (pi / 2) a_1 (up +v), radius r = ``waypoint_radius_m`` (a_2 + 1) / 2, all
in the path's world-anchored lateral frame at the quadcopter's closest point (t, h = unit(z x t), v = t x h:
the frame `quadjax.agents.planner` plans in; the Frenet n/b frame can spin by hundreds of degrees per metre):

    w = p + r (cos beta cos alpha t + cos beta sin alpha h + sin beta v).

The controller follows the straight segment from the quadcopter's position when the action is taken to w
(`Segment`): the reference is the segment's point closest to the quadcopter, its tangent the segment's
direction, no curvature feedforward, and the speed command the controller's cruise speed scaled down linearly
over the last ``slow_radius_m`` before w, to 0 at w, so that a waypoint reached is held (hover) and r = 0 is a
hover command. The heading is always the original path's azimuth at the closest point (the offset action's
default, ``EnvParams.heading_along_path``, which this kind does not read), so the LiDAR image keeps its
meaning while the quadcopter backs up.

The reward term it needs is ``RewardParams.progress_per_m`` (`quadjax.env.reward.progress_reward`).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from quadjax.sim import path as qpath
from quadjax.sim import vec3

SPHERICAL_DIM = 3  # (azimuth, elevation, radius), each in [-1, 1]


@struct.dataclass
class Segment:
    """The straight reference of the spherical action: from ``start`` (where the action was taken) to ``end`` (w)."""

    start: jax.Array  # (3,) [m], world frame
    end: jax.Array  # (3,) [m]


def hold(position: jax.Array) -> Segment:
    """A zero-length segment at ``position``: hover there (the state before the first action)."""
    return Segment(start=position, end=position)


def path_frame(path: qpath.Path, u_closest: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(t, h, v): the path's unit tangent at the closest point and its world-anchored lateral axes."""
    _, d1, _ = qpath.evaluate(path, u_closest)
    t = d1 / jnp.maximum(jnp.linalg.norm(d1), 1e-9)
    return (t, *qpath.lateral_frame(t))


Frame = tuple[jax.Array, jax.Array, jax.Array]  # (forward, left, up) unit vectors (3,) each


def waypoint_in(frame: Frame, position: jax.Array, action: jax.Array, radius_m) -> jax.Array:
    """w (3,) for action a in the orthonormal ``frame`` (forward, left, up): azimuth about up from forward,
    elevation toward up, radius (module docstring)."""
    a = jnp.clip(action, -1.0, 1.0)
    t, h, v = frame
    az, el = jnp.pi * a[0], 0.5 * jnp.pi * a[1]
    r = radius_m * 0.5 * (a[2] + 1.0)
    direction = jnp.cos(el) * jnp.cos(az) * t + jnp.cos(el) * jnp.sin(az) * h + jnp.sin(el) * v
    return position + r * direction


def action_in(frame: Frame, position: jax.Array, target: jax.Array, radius_m) -> jax.Array:
    """The action (3,) whose waypoint in ``frame`` is ``target`` (`waypoint_in` inverted): its direction from
    ``position``, the radius min(|target - position|, ``radius_m``) (a target farther away is flown toward at
    full radius)."""
    t, h, v = frame
    d = target - position
    dist = jnp.linalg.norm(d)
    e = d / jnp.maximum(dist, 1e-9)
    az = jnp.arctan2(e @ h, e @ t) / jnp.pi
    el = jnp.arcsin(jnp.clip(e @ v, -1.0, 1.0)) / (0.5 * jnp.pi)
    rad = 2.0 * jnp.minimum(dist, radius_m) / jnp.maximum(radius_m, 1e-6) - 1.0
    action = jnp.stack([az, el, rad])
    action = jnp.where(dist > 1e-6, action, jnp.array([0.0, 0.0, -1.0]))  # at the target: hold (radius 0)
    return jnp.clip(jnp.where(jnp.isfinite(action), action, 0.0), -1.0, 1.0)


def waypoint(path: qpath.Path, u_closest: jax.Array, position: jax.Array, action: jax.Array,
             radius_m) -> jax.Array:
    """w (3,) for action a (module docstring), around ``position`` in the frame at the closest point."""
    return waypoint_in(path_frame(path, u_closest), position, action, radius_m)


def apply_action(path: qpath.Path, u_closest: jax.Array, position: jax.Array, action: jax.Array,
                 radius_m) -> Segment:
    """The new reference after action a: the segment from the quadcopter to its waypoint."""
    return Segment(start=position, end=waypoint(path, u_closest, position, action, radius_m))


def reference(segment: Segment, position: jax.Array, slow_radius_m) -> tuple[jax.Array, jax.Array, jax.Array]:
    """What the controller follows: (the segment's point closest to ``position``, the unit direction (zero
    for a zero-length segment: hold), the speed scale in [0, 1]: min(1, distance left / slow_radius_m))."""
    d = segment.end - segment.start
    length = vec3.norm(d)  # written out: it runs every simulation step (quadjax.sim.vec3)
    e = jnp.where(length > 1e-6, d / jnp.maximum(length, 1e-12), 0.0)
    s = jnp.clip(vec3.dot(position - segment.start, e), 0.0, length)
    point = segment.start + s * e
    scale = jnp.clip((length - s) / jnp.maximum(slow_radius_m, 1e-6), 0.0, 1.0)
    return point, e, scale


def action_toward(path: qpath.Path, u_closest: jax.Array, position: jax.Array, target: jax.Array,
                  radius_m) -> jax.Array:
    """The action (3,) whose waypoint is ``target`` (`waypoint` inverted, `action_in` in the frame at the
    closest point)."""
    return action_in(path_frame(path, u_closest), position, target, radius_m)


class SphericalAction:
    """The spherical waypoint as a registered action kind (`quadjax.registry.ACTIONS` "spherical"; the
    interface of `quadjax.env.actions.offset.OffsetAction`).
    Reads ``EnvParams.waypoint_radius_m`` and ``slow_radius_m``."""

    dim = SPHERICAL_DIM

    @staticmethod
    def init(position: jax.Array) -> Segment:
        return hold(position)

    @staticmethod
    def apply(ref: Segment, path: qpath.Path, u_path: jax.Array, u_follow: jax.Array, position: jax.Array,
              action: jax.Array, params) -> Segment:
        del ref, u_follow
        return apply_action(path, u_path, position, action, params.waypoint_radius_m)

    @staticmethod
    def physical(params) -> tuple[tuple[float, ...], tuple[float, ...], str, str]:
        """What the action means in physical units, for export: ``action * scale + shift``, its name and doc."""
        half = 0.5 * float(params.waypoint_radius_m)
        return ((float(jnp.pi), 0.5 * float(jnp.pi), half), (0.0, 0.0, half), "waypoint",
                "waypoint around the quadcopter (thesis 5.2): azimuth [rad] about the path tangent t (0 ahead, +-pi "
                "back), elevation [rad] toward v, radius [m], in the path's lateral frame at the closest point "
                "(t, h = unit(z x t), v = t x h); the controller flies the straight segment to it")

    @staticmethod
    def toward(path: qpath.Path, u_path: jax.Array, position: jax.Array, offset: jax.Array, params) -> jax.Array:
        """The action toward the lookahead point displaced by the world-frame ``offset`` (3,) (the offset
        action's waypoint, eq 3.27, here reached in a straight line: a teacher's label, `quadjax.agents.planner`)."""
        u_look = jnp.minimum(u_path + params.lookahead_m, path.length)
        target = qpath.evaluate(path, u_look)[0] + offset
        return action_toward(path, u_path, position, target, params.waypoint_radius_m)

    @staticmethod
    def follow(ref: Segment, path: qpath.Path, position: jax.Array, u_path: jax.Array, u_follow: jax.Array,
               params):
        """(u_follow (unused, passed on), reference point, direction, zero feedforward, the original path's
        azimuth at the closest point, speed scale)."""
        point, e, scale = reference(ref, position, params.slow_radius_m)
        heading = qpath.azimuth(qpath.evaluate(path, u_path)[1])
        return u_follow, point, e, jnp.zeros_like(e), heading, scale
