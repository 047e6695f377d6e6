"""Swarm scenarios: where N agents start, where they fly, and the static spheres between them.

Every agent's path is the QPMI path (eq 2.20-2.28) through three collinear waypoints -- its start, the middle of
its way and its goal -- i.e. a straight line, flown at the controller's cruise speed (2.5 m/s). All in the
horizontal plane z = 0:

* ``swap``: the N agents evenly on a circle of radius ``radius_m`` (agent i at angle 2 pi i / N), each flying to
  the antipodal point, through the centre: every path meets every other one there, at the same time.
* ``crossing``: two streams crossing at right angles. ceil(N / 2) agents fly along +x from x = -radius_m to
  +radius_m, in parallel lanes ``lane_m`` apart centred on y = 0; the others along +y, in lanes centred on x = 0.
  Each agent of one stream crosses every lane of the other in the square around the centre.
* ``swap-spheres``: ``swap`` with static spheres in the middle: one of radius ``sphere_radius_m`` at the centre
  (on every path) and four of half that radius on a circle of radius radius_m / 2 at 45, 135, 225, 315 deg.

The formation (the paths, not the spheres) is turned about z by a random angle each episode
(`quadjax.swarm.core.SwarmParams.formation_yaw_rad`), and each start is jittered by ``start_noise_m``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

SCENARIOS = ("swap", "crossing", "swap-spheres")


class Layout(NamedTuple):
    """A scenario's geometry, in NumPy: waypoints (N, 3, 3) (start, middle, goal of each agent) and the static
    spheres (K, 3) and (K,) (K may be 0)."""

    waypoints: np.ndarray
    centers: np.ndarray
    radii: np.ndarray


def swap(num_agents: int, radius_m: float = 20.0) -> Layout:
    """N agents on a circle of radius ``radius_m``, each flying through the centre to the antipodal point."""
    angle = 2.0 * np.pi * np.arange(num_agents) / num_agents
    start = radius_m * np.stack([np.cos(angle), np.sin(angle), np.zeros(num_agents)], axis=-1)
    waypoints = np.stack([start, np.zeros_like(start), -start], axis=1)
    return Layout(waypoints, np.zeros((0, 3)), np.zeros((0,)))


def lanes(count: int, lane_m: float) -> np.ndarray:
    """``count`` lane offsets ``lane_m`` apart, centred on 0."""
    return (np.arange(count) - 0.5 * (count - 1)) * lane_m


def crossing(num_agents: int, radius_m: float = 20.0, lane_m: float = 4.0) -> Layout:
    """Two streams at right angles: ceil(N / 2) agents along +x in lanes along y, the rest along +y."""
    n_x = math.ceil(num_agents / 2)
    n_y = num_agents - n_x
    rows = []
    for y in lanes(n_x, lane_m):
        rows.append([[-radius_m, y, 0.0], [0.0, y, 0.0], [radius_m, y, 0.0]])
    for x in lanes(n_y, lane_m):
        rows.append([[x, -radius_m, 0.0], [x, 0.0, 0.0], [x, radius_m, 0.0]])
    return Layout(np.asarray(rows, np.float64), np.zeros((0, 3)), np.zeros((0,)))


def swap_spheres(num_agents: int, radius_m: float = 20.0, sphere_radius_m: float = 3.0) -> Layout:
    """`swap` with a sphere of ``sphere_radius_m`` at the centre and four of half that radius around it."""
    base = swap(num_agents, radius_m)
    angle = np.deg2rad([45.0, 135.0, 225.0, 315.0])
    ring = 0.5 * radius_m * np.stack([np.cos(angle), np.sin(angle), np.zeros(4)], axis=-1)
    centers = np.concatenate([np.zeros((1, 3)), ring])
    radii = np.array([sphere_radius_m] + [0.5 * sphere_radius_m] * 4)
    return Layout(base.waypoints, centers, radii)


def layout(name: str, num_agents: int, radius_m: float = 20.0, lane_m: float = 4.0,
           sphere_radius_m: float = 3.0) -> Layout:
    """The `Layout` of scenario ``name`` (`SCENARIOS`)."""
    if name == "swap":
        return swap(num_agents, radius_m)
    if name == "crossing":
        return crossing(num_agents, radius_m, lane_m)
    if name == "swap-spheres":
        return swap_spheres(num_agents, radius_m, sphere_radius_m)
    raise ValueError(f"swarm scenario = {name!r}: allowed {', '.join(SCENARIOS)}")


def start_spacing(geometry: Layout) -> float:
    """The smallest distance between two agents' nominal starts (inf for one agent) [m]."""
    start = geometry.waypoints[:, 0]
    if len(start) < 2:
        return math.inf
    d = np.linalg.norm(start[:, None] - start[None, :], axis=-1)
    return float(np.min(d[~np.eye(len(start), dtype=bool)]))
