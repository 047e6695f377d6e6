"""Generalisation worlds (`evaluate.py --suite novel`): seeded world families no training mixture draws from.

Each family is a host-side NumPy generator: ``family_specs(name, seed, count)`` draws ``count`` fixed worlds
(a gently curving 4-segment path and its spheres) from ``numpy.random.default_rng(seed)``; an evaluation row
is the uniform mixture of those worlds (``quadjax.env.make_params(family_specs(name, seed))``).
None of them is a `quadjax.worlds.scenarios.SCENARIOS`
name, so a training config cannot select them, and no training world comes from the same generator.

* ``wall_gap`` -- a wall of overlapping spheres (r 2.5-3 m) across the path at its middle waypoint, a disk
  of 21 m radius in the path's normal plane, with **one opening** of free radius at least 2-3 m (beyond the
  1 m safety radius) whose centre lies 6.5-9.5 m off the path (always far enough that the sphere on the path
  stays): the path itself is blocked, the opening is within the action's reach.
* ``forest`` -- 40-55 small spheres (r 0.8-2 m) in a 12 m tube around the path between 15 m after the start
  and 10 m before the end, every two at least 4 m apart surface to surface (passages stay open).
* ``slalom`` -- 5 spheres (r 4-6 m) every 20-26 m, each covering the path from alternating sides (centre
  1.5-3 m short of its radius off the path, the side flipping by 180 degrees +- 30 from one to the next).
* ``chicane`` -- two detours in opposite directions in quick succession: 2 spheres (r 4.5-6.5 m) around the path's
  middle, each covering the path by 2-3.5 m from opposite sides (180 degrees +- 20), the second placed where the
  passage between their surfaces is 2.5-5 m beyond both safety radii.
* ``open_clutter`` -- 25-40 spheres (r 1-3 m) in a 12 m tube around the path whose surfaces stay at least 2.5 m from
  the waypoint polyline (about 1.5 m from the QPMI path, which bends off it by up to ~1 m), beyond the 1 m safety
  radius: the path is clear and needs no detour (a follower that leaves it only pays).
"""

from __future__ import annotations

import numpy as np

from quadjax.worlds import scenarios as qscen

FAMILIES = ("wall_gap", "forest", "slalom", "chicane", "open_clutter")
NOVEL_CAPACITY = 64  # obstacle slots: up to 58 fixed spheres
SEGMENT_M = 30.0
NUM_SEGMENTS = 4
WALL_RADIUS_M = 21.0  # wall_gap: sphere centres within this radius of the path (reach: 14 m at the corners)


def _path(rng: np.random.Generator) -> np.ndarray:
    """5 waypoints from the origin: heading U(-pi, pi), each 30 m segment turning U(-20, 20) deg in azimuth
    from the previous one and climbing U(-10, 10) deg."""
    chi = rng.uniform(-np.pi, np.pi)
    pts = [np.zeros(3)]
    for _ in range(NUM_SEGMENTS):
        chi += np.deg2rad(rng.uniform(-20.0, 20.0))
        nu = np.deg2rad(rng.uniform(-10.0, 10.0))
        pts.append(pts[-1] + SEGMENT_M * np.array([np.cos(chi) * np.cos(nu), np.sin(chi) * np.cos(nu), np.sin(nu)]))
    return np.asarray(pts)


def _polyline(waypoints: np.ndarray, samples: int = 2000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense samples of the waypoint polyline: points, unit tangents, arc length (a close stand-in for the
    QPMI path, which passes through every waypoint)."""
    seg = np.diff(waypoints, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    s = np.linspace(0.0, cum[-1], samples)
    idx = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    frac = (s - cum[idx]) / lengths[idx]
    pts = waypoints[idx] + frac[:, None] * seg[idx]
    return pts, seg[idx] / lengths[idx, None], s


def _normal_plane(tangent: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    h = np.cross([0.0, 0.0, 1.0], tangent)
    h /= np.linalg.norm(h)
    v = np.cross(tangent, h)
    return h, v / np.linalg.norm(v)


def _at(waypoints: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray]:
    pts, tan, s = _polyline(waypoints)
    i = int(np.clip(np.searchsorted(s, u), 0, len(s) - 1))
    return pts[i], tan[i]


def wall_gap(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    wp = _path(rng)
    base, tan = _at(wp, 0.5 * SEGMENT_M * NUM_SEGMENTS)
    # The wall is normal to the *middle waypoint's* chord so it stays square to the path there.
    h, v = _normal_plane(tan)
    r = rng.uniform(2.5, 3.0)
    spacing = 1.9 * r  # neighbouring spheres overlap: no gap between them
    k = int(np.ceil(WALL_RADIUS_M / spacing))
    gx, gy = np.meshgrid(np.arange(-k, k + 1) * spacing, np.arange(-k, k + 1) * spacing, indexing="ij")
    cells = np.stack([gx.ravel(), gy.ravel()], 1)
    cells = cells[np.linalg.norm(cells, axis=1) <= WALL_RADIUS_M]  # a disk beyond the action's reach
    free = rng.uniform(2.0, 3.0)  # free radius of the opening beyond the safety radius
    removed = free + 1.0 + r  # spheres whose centres lie this close to the opening's centre go
    angle = rng.uniform(0.0, 2.0 * np.pi)
    # the opening's centre lies far enough off the path that the sphere on the path stays
    hole = rng.uniform(removed + 1.0, 9.5) * np.array([np.cos(angle), np.sin(angle)])
    keep = np.linalg.norm(cells - hole, axis=1) > removed
    cells = cells[keep]
    if len(cells) > NOVEL_CAPACITY - qscen.RANDOM_SLOTS:  # farthest spheres first to go
        cells = cells[np.argsort(np.linalg.norm(cells, axis=1))[: NOVEL_CAPACITY - qscen.RANDOM_SLOTS]]
    centers = base + cells[:, :1] * h + cells[:, 1:] * v
    return wp, centers, np.full(len(centers), r)


def _scatter(rng: np.random.Generator, wp: np.ndarray, count: tuple[int, int], gap_m: float, draw) -> tuple[
        np.ndarray, np.ndarray, np.ndarray]:
    """U{count} spheres between 15 m after the path's start and 10 m before its end, by rejection: ``draw(rng,
    point, h, v)`` proposes (centre, radius) around a path point (or None), and a proposal closer than ``gap_m``
    (surface to surface) to a sphere already placed is drawn again (4000 proposals at most)."""
    pts, tan, s = _polyline(wp)
    length = s[-1]
    target = int(rng.integers(*count))
    centers: list[np.ndarray] = []
    radii: list[float] = []
    for _ in range(4000):
        if len(centers) >= target:
            break
        i = int(np.clip(np.searchsorted(s, rng.uniform(15.0, length - 10.0)), 0, len(s) - 1))
        h, v = _normal_plane(tan[i])
        proposal = draw(rng, pts, pts[i], h, v)
        if proposal is None:
            continue
        c, r = proposal
        if centers and np.min(np.linalg.norm(np.asarray(centers) - c, axis=1) - np.asarray(radii)) < r + gap_m:
            continue
        centers.append(c)
        radii.append(r)
    return wp, np.asarray(centers), np.asarray(radii)


def forest(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    def draw(rng, pts, point, h, v):
        rho, phi = 12.0 * np.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * np.pi)
        return point + rho * (np.cos(phi) * h + np.sin(phi) * v), rng.uniform(0.8, 2.0)

    return _scatter(rng, _path(rng), (40, 56), 4.0, draw)


def slalom(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    wp = _path(rng)
    pts, tan, s = _polyline(wp)
    u = rng.uniform(18.0, 24.0)
    side = rng.uniform(0.0, 2.0 * np.pi)
    centers, radii = [], []
    for _ in range(5):
        i = int(np.clip(np.searchsorted(s, u), 0, len(s) - 1))
        h, v = _normal_plane(tan[i])
        r = rng.uniform(4.0, 6.0)
        d = r - rng.uniform(1.5, 3.0)
        centers.append(pts[i] + d * (np.cos(side) * h + np.sin(side) * v))
        radii.append(r)
        side += np.pi + np.deg2rad(rng.uniform(-30.0, 30.0))
        u += rng.uniform(20.0, 26.0)
        if u > s[-1] - 12.0:
            break
    return wp, np.asarray(centers), np.asarray(radii)


def chicane(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    wp = _path(rng)
    pts, tan, s = _polyline(wp)
    r = rng.uniform(4.5, 6.5, size=2)
    d = r - rng.uniform(2.0, 3.5, size=2)  # centre distance from the path
    reach = r[0] + r[1] + 2.0 + rng.uniform(2.5, 5.0)  # surface-to-surface passage beyond both safety radii
    u = rng.uniform(0.4, 0.5) * s[-1]
    us = [u, u + np.sqrt(max(reach**2 - (d[0] + d[1]) ** 2, 1.0))]
    side = rng.uniform(0.0, 2.0 * np.pi)
    sides = [side, side + np.pi + np.deg2rad(rng.uniform(-20.0, 20.0))]
    centers = []
    for ui, di, si in zip(us, d, sides, strict=True):
        i = int(np.clip(np.searchsorted(s, ui), 0, len(s) - 1))
        h, v = _normal_plane(tan[i])
        centers.append(pts[i] + di * (np.cos(si) * h + np.sin(si) * v))
    return wp, np.asarray(centers), r


def open_clutter(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    def draw(rng, pts, point, h, v):
        r = rng.uniform(1.0, 3.0)
        rho, phi = max(12.0 * np.sqrt(rng.uniform()), r + 2.5), rng.uniform(0.0, 2.0 * np.pi)
        c = point + rho * (np.cos(phi) * h + np.sin(phi) * v)
        if np.min(np.linalg.norm(pts - c, axis=1)) - r < 2.5:  # a bend brought the path closer
            return None
        return c, r

    return _scatter(rng, _path(rng), (25, 41), 2.5, draw)


GENERATORS = {"wall_gap": wall_gap, "forest": forest, "slalom": slalom, "chicane": chicane,
              "open_clutter": open_clutter}


def family_specs(name: str, seed: int, count: int) -> list[qscen.ScenarioSpec]:
    """``count`` seeded worlds of family ``name`` as fixed `ScenarioSpec` s (obstacle capacity 64)."""
    if name not in GENERATORS:
        raise ValueError(f"unknown world family {name!r}; known: {', '.join(FAMILIES)}")
    if not 1 <= count <= 10_000:
        raise ValueError(f"count = {count}: allowed 1..10000 worlds")
    rng = np.random.default_rng(seed)
    specs = []
    for i in range(count):
        wp, centers, radii = GENERATORS[name](rng)
        specs.append(qscen.fixed_spec(wp, centers, radii, start_noise_m=1.0, obstacle_capacity=NOVEL_CAPACITY,
                                      name=f"{name} world {i}"))
    return specs

