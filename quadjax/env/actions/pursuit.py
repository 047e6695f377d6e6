"""The pursuit waypoint: the spherical waypoint of the thesis's further work (5.2) aimed from the line of sight
to the path's lookahead point, so that a zero action steers back onto the path.

In the spherical action (`quadjax.env.actions.spherical`) a zero azimuth and elevation fly along the path's
tangent at the closest point: nothing pulls the quadcopter back onto the path, so any bias of the policy
integrates into a steady offset (metres on the helix, where nothing needs a detour), and after a detour the
policy itself has to aim back. The thesis's offset action (eq 3.26-3.27) is anchored on the path instead: its
zero is the path itself, which is why it flies precisely (0.2-1.9 m APE), but it always flies on at cruise
speed and cannot slow, climb steeply or turn back (it fails the dead end). This kind keeps the spherical
action's waypoint around the quadcopter -- it can still hover, back up and climb -- and takes its forward axis
from the path instead:

    e = unit(p_{T,Delta} - p),   p_{T,Delta} the path's point ``lookahead_m`` (Delta, Table 3.4) ahead of the
    closest point (the point of the observation's last three entries, eq 3.28),

the direction of pure pursuit. The lateral axes are the spherical action's world-anchored (h, v) of the path
tangent t at the closest point, turned by the smallest rotation that takes t onto e (Rodrigues; e . t > 0
wherever the path bends less than 90 degrees over Delta, and the frame falls back to (t, h, v) where the
lookahead point is within a millimetre). Then, as in the spherical action, a = (azimuth, elevation, radius)
in [-1, 1]^3 gives

    w = p + r (cos beta cos alpha e + cos beta sin alpha h' + sin beta v'),

flown by the controller as the straight segment from p to w (`quadjax.env.actions.spherical.Segment`). A
constant angle bias b of the policy now holds the quadcopter about Delta tan(b) off the path (0.3 m for
3.5 degrees) instead of drifting; a detour of d metres needs about atan(d / Delta) of azimuth.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from quadjax.env.actions import spherical
from quadjax.sim import path as qpath
from quadjax.sim import vec3

PURSUIT_DIM = spherical.SPHERICAL_DIM  # (azimuth, elevation, radius), each in [-1, 1]


def rotate_onto(t: jax.Array, e: jax.Array, x: jax.Array) -> jax.Array:
    """x turned by the smallest rotation that takes unit t onto unit e (Rodrigues, for t . e > -1):
    R x = c x + w x x + w (w . x) / (1 + c), w = t x e, c = t . e."""
    w = vec3.cross(t, e)
    c = vec3.dot(t, e)
    return c * x + vec3.cross(w, x) + w * vec3.dot(w, x) / jnp.maximum(1.0 + c, 1e-6)


def lookahead_point(path: qpath.Path, u_closest: jax.Array, lookahead_m) -> jax.Array:
    """p_{T,Delta} (3,): the path's point ``lookahead_m`` ahead of the closest point (at most its end)."""
    return qpath.evaluate(path, jnp.minimum(u_closest + lookahead_m, path.length))[0]


def frame_at(path: qpath.Path, u_closest: jax.Array, position: jax.Array, p_look: jax.Array) -> spherical.Frame:
    """(e, h', v') for the lookahead point ``p_look``: the line of sight to it and the path frame's lateral axes
    turned onto it (module docstring)."""
    t, h, v = spherical.path_frame(path, u_closest)
    d = p_look - position
    dist = jnp.linalg.norm(d)
    e = jnp.where(dist > 1e-3, d / jnp.maximum(dist, 1e-9), t)
    e = jnp.where(vec3.dot(t, e) > -0.999, e, t)  # a lookahead point straight behind: keep the path's frame
    return e, rotate_onto(t, e, h), rotate_onto(t, e, v)


def frame(path: qpath.Path, u_closest: jax.Array, position: jax.Array, lookahead_m) -> spherical.Frame:
    """(e, h', v'): the line of sight to the lookahead point and the turned lateral axes (module docstring)."""
    return frame_at(path, u_closest, position, lookahead_point(path, u_closest, lookahead_m))


class PursuitAction:
    """The pursuit waypoint as a registered action kind (`quadjax.registry.ACTIONS` "pursuit"; the interface of
    `quadjax.env.actions.spherical.SphericalAction`). Reads ``EnvParams.lookahead_m``, ``waypoint_radius_m`` and
    ``slow_radius_m``."""

    dim = PURSUIT_DIM
    init = staticmethod(spherical.hold)
    follow = staticmethod(spherical.SphericalAction.follow)

    @staticmethod
    def apply(ref: spherical.Segment, path: qpath.Path, u_path: jax.Array, u_follow: jax.Array,
              position: jax.Array, action: jax.Array, params) -> spherical.Segment:
        del ref, u_follow
        axes = frame(path, u_path, position, params.lookahead_m)
        end = spherical.waypoint_in(axes, position, action, params.waypoint_radius_m)
        return spherical.Segment(start=position, end=end)

    @staticmethod
    def physical(params) -> tuple[tuple[float, ...], tuple[float, ...], str, str]:
        """What the action means in physical units, for export: ``action * scale + shift``, its name and doc."""
        half = 0.5 * float(params.waypoint_radius_m)
        return ((float(jnp.pi), 0.5 * float(jnp.pi), half), (0.0, 0.0, half), "waypoint",
                "waypoint around the quadcopter (pursuit frame): azimuth [rad] about v' from e, elevation [rad] "
                f"toward v', radius [m]; e = unit(p_look - p), p_look the path's point {float(params.lookahead_m)} m "
                "ahead of the closest point, (h', v') the lateral axes (h = unit(z x t), v = t x h) of the path "
                "tangent t there turned by the smallest rotation taking t onto e; the controller flies the "
                "straight segment to it")

    @staticmethod
    def toward(path: qpath.Path, u_path: jax.Array, position: jax.Array, offset: jax.Array, params) -> jax.Array:
        """The action toward the lookahead point displaced by the world-frame ``offset`` (3,) (a teacher's label,
        `quadjax.agents.planner`): zero for a zero offset and a target beyond the radius."""
        p_look = lookahead_point(path, u_path, params.lookahead_m)
        axes = frame_at(path, u_path, position, p_look)
        return spherical.action_in(axes, position, p_look + offset, params.waypoint_radius_m)
