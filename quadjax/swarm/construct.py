"""Building a swarm: `make` and `make_params` from a scenario name, the number of agents and named options.

Options of the swarm (checked here, before anything is traced): the scenario's geometry (``radius_m``,
``lane_m``, ``sphere_radius_m``: `quadjax.swarm.scenarios`), ``agent_bubble_m``, ``agent_radius_m``,
``start_noise_m``, ``formation_yaw_rad`` (`quadjax.swarm.core.SwarmParams`) and ``time_limit_s``. Every other option
is an option of each agent's env (`quadjax.env.make_params`: ``controller``, ``action``, ``reward={...}``,
``lidar_range_m``, ...). The controller defaults to the disturbance-observer kind (``controller="dob"``; the
thesis's is ``controller="thesis"``); the time limit to three times the longest path at the cruise speed.
"""

from __future__ import annotations

import math
from typing import Any

import jax.numpy as jnp
import numpy as np

import quadjax.env as qenv
from quadjax.runtime.fields import check_range, coerce
from quadjax.sim import path as qpath
from quadjax.swarm import scenarios as qswarm
from quadjax.swarm.core import MAX_AGENTS, SwarmEnv, SwarmParams
from quadjax.worlds.scenarios import WAYPOINT_CAPACITY

#: Swarm options and their defaults (the kinds values are coerced to).
SWARM_OPTIONS: dict[str, Any] = {
    "radius_m": 20.0,
    "lane_m": 4.0,
    "sphere_radius_m": 3.0,
    "agent_bubble_m": 2.0,
    "agent_radius_m": 0.5,
    "start_noise_m": 0.5,
    "formation_yaw_rad": 2.0 * math.pi,
    "time_limit_s": 0.0,  # 0: three times the longest path at the cruise speed
}
TIME_LIMIT_FACTOR = 3.0  # the default time limit: this times the longest path over the cruise speed


def _swarm_options(options: dict[str, Any]) -> dict[str, Any]:
    values = {}
    for name, default in SWARM_OPTIONS.items():
        values[name] = coerce(name, options.pop(name), default) if name in options else default
    check_range("swarm", "radius_m", values["radius_m"], 0.0, 10_000.0, low_inclusive=False)
    check_range("swarm", "lane_m", values["lane_m"], 0.0, 1_000.0, low_inclusive=False)
    check_range("swarm", "sphere_radius_m", values["sphere_radius_m"], 0.0, 1_000.0, low_inclusive=False)
    check_range("swarm", "time_limit_s", values["time_limit_s"], 0.0, 1e6)
    return values


def make_params(scenario: str = "swap", num_agents: int = 8, **options: Any) -> SwarmParams:
    """Validated `SwarmParams` of ``scenario`` (`quadjax.swarm.scenarios.SCENARIOS`) for ``num_agents`` agents;
    ``options``: see the module docstring. Bad input raises a one-line `ValueError` naming the field."""
    if scenario not in qswarm.SCENARIOS:
        raise ValueError(f"swarm scenario = {scenario!r}: allowed {', '.join(qswarm.SCENARIOS)}")
    if isinstance(num_agents, bool) or not isinstance(num_agents, int | np.integer):
        raise ValueError(f"num_agents = {num_agents!r}: must be an integer in [1, {MAX_AGENTS}]")
    check_range("swarm", "num_agents", int(num_agents), 1, MAX_AGENTS)
    options = dict(options)
    swarm = _swarm_options(options)
    geometry = qswarm.layout(scenario, int(num_agents), swarm["radius_m"], swarm["lane_m"], swarm["sphere_radius_m"])
    options.setdefault("controller", "dob")
    env = qenv.make_params("beginner", **options)  # each agent's env; its scenario is never drawn
    if "max_sim_steps" not in options:
        limit_s = swarm["time_limit_s"]
        if not limit_s:
            longest = float(np.max(np.sum(np.linalg.norm(np.diff(geometry.waypoints, axis=1), axis=-1), axis=1)))
            limit_s = TIME_LIMIT_FACTOR * longest / max(float(env.gains.speed_des_mps), 0.1)
        env = env.replace(max_sim_steps=max(1, round(limit_s / float(env.quad.dt_s)))).validate()
    # two starts closer than the separation plus the start noise could begin in a collision
    separation = swarm["agent_radius_m"] + float(env.safety_radius_m)
    spacing, noise = qswarm.start_spacing(geometry), swarm["start_noise_m"]
    needed = separation + 2.0 * math.sqrt(3.0) * noise
    if spacing <= needed:
        raise ValueError(f"radius_m = {swarm['radius_m']} (lane_m = {swarm['lane_m']}): the {num_agents} starts are "
                         f"{spacing:.2f} m apart; allowed > {needed:.2f} m (separation {separation:g} m plus twice "
                         f"the start noise's reach); raise radius_m or lane_m")
    waypoints = np.stack([np.asarray(qpath.pad_waypoints(w, WAYPOINT_CAPACITY)[0]) for w in geometry.waypoints])
    k = max(1, len(geometry.radii))
    centers, radii, mask = np.zeros((k, 3)), np.ones((k,)), np.zeros((k,), bool)
    centers[: len(geometry.radii)] = geometry.centers
    radii[: len(geometry.radii)] = geometry.radii
    mask[: len(geometry.radii)] = True
    params = SwarmParams(
        env=env,
        waypoints=jnp.asarray(waypoints, jnp.float32),
        num_waypoints=jnp.full((int(num_agents),), geometry.waypoints.shape[1], jnp.int32),
        centers=jnp.asarray(centers, jnp.float32),
        radii=jnp.asarray(radii, jnp.float32),
        mask=jnp.asarray(mask),
        agent_bubble_m=swarm["agent_bubble_m"],
        agent_radius_m=swarm["agent_radius_m"],
        start_noise_m=swarm["start_noise_m"],
        formation_yaw_rad=swarm["formation_yaw_rad"],
    )
    return params.validate()


def make(scenario: str = "swap", num_agents: int = 8, **options: Any) -> SwarmEnv:
    """A `SwarmEnv` with validated default params for ``scenario`` and ``num_agents`` (`make_params`)."""
    return SwarmEnv(make_params(scenario, num_agents, **options), scenario)
