"""A swarm: N quadcopters in one world, each flying its own path with its own controller and its own LiDAR.

The array API, agents on a leading axis (N static, from the shapes of `SwarmParams`), vmappable over worlds::

    env = quadjax.swarm.make("swap", num_agents=8)
    params = env.default_params
    obs, state = env.reset(key, params)                 # obs leaves (N, ...)
    obs, state, rewards, terminated, truncated, info = env.step(key, state, actions, params)  # actions (N, A)

Each agent is the single-agent environment's quadcopter (`quadjax.env.QuadEnv`): its action places its waypoint
(eq 3.26-3.27, or the spherical action of thesis 5.2), its 10 simulation steps run its controller (eq 3.2-3.22 or
the ``"dob"`` kind, ``EnvParams.controller``) and one RK4 step each (eq 2.2-2.16), its reward is eq 3.31 and its
observation eq 3.28-3.30 -- the same functions (`quadjax.env.core.simulation_substep`, ``SubstepConstants``,
``QuadEnv.observe``), so an agent alone in its world steps exactly as `QuadEnv.step_env` does. What the swarm adds:

* **Coupling every simulation step.** The agents' simulation steps run together (one `lax.scan` over the
  substeps, each a `vmap` over the agents of the single-agent substep); after each, every pair of flying agents
  is checked against the separation ``agent_radius_m + EnvParams.safety_radius_m`` (1.5 m by default): the other
  vehicle is a sphere of radius ``agent_radius_m`` (the arm length, 0.5 m) and the sphere rule of the
  single-agent env (collision when |p - c| <= r + safety_radius_m) applies to it. Both agents of such a pair end,
  with the collision reward (eq 3.36), as ``agent_collision``; a static sphere ends one as ``sphere_collision``.
  A collision in the same simulation step as reaching the goal counts as the collision.
* **Perception.** Every agent's LiDAR (eq 3.30, the thesis's 15 x 15 rays) sees the static spheres and each other
  flying agent as a sphere of radius ``agent_bubble_m`` at its current position (an agent never sees itself). The
  bubble is larger than the vehicle: the scan's rays are 24 deg apart in azimuth and 12.9 deg in elevation, so a
  sphere of radius r is guaranteed to meet a ray only out to about r / sin(13.6 deg) = 4.3 r (docs/swarm.md
  measures it); a 0.5 m vehicle would vanish between rays beyond ~2 m. The actor observes nothing else of the
  others: no positions, no velocities -- its observation has the single-agent keys and shapes, so a
  single-agent policy flies every agent as it is.
* **Ends.** An agent ends at its goal (eq 3.40), in a collision, when its simulator diverges, below r_min, or at
  the time limit (truncated). An ended agent leaves the airspace: it no longer appears in the others' scans
  and cannot be collided with (it landed, or fell); its state is frozen. The episode ends when every agent has
  ended; `SwarmEnv.step` then resets the world (the final observation in ``info["final_obs"]``).

``terminated`` and ``truncated`` are sticky: an agent's flag stays set after its end; ``info["active"]`` marks the
agents that acted in the step (the others' rewards are 0 and their observations frozen).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

from quadjax.env import core as qcore
from quadjax.env import spaces as qspaces
from quadjax.env.core import EnvParams, EnvState, QuadEnv, SubstepCarry, SubstepConstants, action_kind
from quadjax.runtime.cond import any_cond, where_tree
from quadjax.runtime.fields import check_range
from quadjax.sim import lidar as qlidar
from quadjax.sim import path as qpath
from quadjax.sim.controller import init_memory
from quadjax.worlds import perturb as qperturb
from quadjax.worlds.scenarios import World

Obs = dict[str, jax.Array]
MAX_AGENTS = 256
#: `SwarmInfo` keys with one value per agent (the others are one value per world).
AGENT_INFO_KEYS = ("success", "sphere_collision", "agent_collision", "diverged", "below_min_reward", "timeout",
                   "done", "active", "progression", "path_error", "ape_m", "episode_return", "episode_length",
                   "sim_steps")


@struct.dataclass
class SwarmParams:
    """One world of N agents: their paths, the static spheres, and how the agents see and meet each other."""

    env: EnvParams  # each agent's env params (action kind, controller, reward, LiDAR range, time limit)
    waypoints: jax.Array  # (N, W, 3) each agent's path waypoints (padded by repeating the last)
    num_waypoints: jax.Array  # (N,) int32
    centers: jax.Array  # (K, 3) static spheres (K >= 1; empty slots masked)
    radii: jax.Array  # (K,)
    mask: jax.Array  # (K,) bool
    agent_bubble_m: float = 2.0  # radius of the sphere each other agent appears as in the LiDAR [m]
    agent_radius_m: float = 0.5  # radius of the sphere each agent is for collisions (the arm length) [m]
    start_noise_m: float = 0.5  # each start is its first waypoint + U(-s, s)^3 [m]
    formation_yaw_rad: float = 0.0  # the formation (paths) is rotated about the world z axis by U(0, this)

    @property
    def num_agents(self) -> int:
        return self.waypoints.shape[-3]

    @property
    def separation_m(self) -> Any:
        """Centre distance at or below which two agents collide: agent_radius_m + EnvParams.safety_radius_m."""
        return self.agent_radius_m + self.env.safety_radius_m

    def validate(self) -> SwarmParams:
        o = "SwarmParams"
        self.env.validate()
        if self.env.perturb is not None:
            raise ValueError("SwarmParams.env.perturb: the swarm runs in the perfect world (perturb must be None)")
        for name in ("lidar_memory", "critic_spheres"):
            if getattr(self.env, name) != 0:
                raise ValueError(f"SwarmParams.env.{name} = {getattr(self.env, name)}: allowed 0 in the swarm")
        if self.waypoints.ndim != 3 or self.waypoints.shape[-1] != 3:
            raise ValueError(f"SwarmParams.waypoints: shape {self.waypoints.shape}, expected (N, W, 3)")
        check_range(o, "num_agents", self.num_agents, 1, MAX_AGENTS)
        if self.centers.ndim != 2 or self.centers.shape[0] < 1:
            raise ValueError(f"SwarmParams.centers: shape {self.centers.shape}, expected (K >= 1, 3)")
        check_range(o, "agent_bubble_m", self.agent_bubble_m, 0.0, 100.0, low_inclusive=False)
        check_range(o, "agent_radius_m", self.agent_radius_m, 0.0, 10.0)
        check_range(o, "start_noise_m", self.start_noise_m, 0.0, 100.0)
        check_range(o, "formation_yaw_rad", self.formation_yaw_rad, 0.0, 7.0)
        return self


@struct.dataclass
class SwarmState:
    agents: EnvState  # each agent's single-agent state, leaves (N, ...); its world: its path and the static spheres
    active: jax.Array  # (N,) bool: still flying
    terminated: jax.Array  # (N,) bool, sticky
    truncated: jax.Array  # (N,) bool, sticky
    success: jax.Array  # (N,) bool: reached its goal (eq 3.40) without a collision
    sphere_collision: jax.Array  # (N,) bool
    agent_collision: jax.Array  # (N,) bool
    diverged: jax.Array  # (N,) bool
    min_distance_m: jax.Array  # () smallest centre distance of two flying agents so far (inf for one agent)


def _constants(fixed: SubstepConstants) -> dict[str, Any]:
    """The per-agent arrays of `SubstepConstants` (everything but the static params, kind and perturbation hooks),
    as a pytree that `vmap` can carry."""
    static = ("params", "kind", "perturbation")
    return {f.name: getattr(fixed, f.name) for f in dataclasses.fields(fixed) if f.name not in static}


def _pairwise_d2(pos: jax.Array, flying: jax.Array) -> jax.Array:
    """(N, N) squared centre distances of the pairs of distinct flying agents, inf elsewhere."""
    rel = pos[:, None, :] - pos[None, :, :]
    d2 = jnp.sum(rel * rel, axis=-1)
    n = pos.shape[0]
    pair = flying[:, None] & flying[None, :] & ~jnp.eye(n, dtype=bool)
    return jnp.where(pair, d2, jnp.inf)


def scan_with_agents(quad: jax.Array, world: World, positions: jax.Array, visible: jax.Array, index: jax.Array,
                     params: SwarmParams) -> jax.Array:
    """Agent ``index``'s LiDAR closeness image (eq 3.30): the static spheres of ``world`` and the agents at
    ``positions`` (N, 3) that are ``visible`` (N,), each a sphere of radius ``agent_bubble_m``, never itself."""
    n = positions.shape[0]
    centers = jnp.concatenate([world.centers, positions], axis=0)
    radii = jnp.concatenate([world.radii, jnp.full((n,), params.agent_bubble_m, world.radii.dtype)])
    mask = jnp.concatenate([world.mask, visible & (jnp.arange(n) != index)])
    return qlidar.scan(quad[0:3], quad[3:6], centers, radii, mask, params.env.lidar_range_m)


def agent_reset(world: World, params: EnvParams, start_noise_m: Any = 0.0) -> EnvState:
    """An agent's state at the start of an episode in ``world``, as `QuadEnv.reset_env` makes it after drawing
    the world (the LiDAR image left empty: the swarm scans with the other agents); the start lies within
    ``start_noise_m`` of the first waypoint."""
    path, pos = world.path, world.start_position
    window = jnp.minimum(path.length, 4.0 * start_noise_m + 20.0)  # a short global search suffices
    u0 = qpath.closest_u_local(lambda s: qpath.evaluate(path, s), pos, 0.0, 0.0, path.length,
                               back_m=0.0, ahead_m=window, samples=32, iterations=3)
    _, d1, _ = qpath.evaluate(path, jnp.zeros(()))
    quad = jnp.zeros(12, jnp.float32).at[0:3].set(pos).at[5].set(qpath.azimuth(d1))
    p_closest = qpath.evaluate(path, u0)[0]
    zero = jnp.zeros((), jnp.float32)
    scan = jnp.zeros((qlidar.NUM_ELEVATION, qlidar.NUM_AZIMUTH), jnp.float32)
    past = None
    if params.lidar_history > 1:  # static
        past = jnp.broadcast_to(scan, (params.lidar_memory_steps, *scan.shape))
    return EnvState(
        world=world, quad=quad, memory=init_memory(params.controller, p_closest - pos),
        offset=action_kind(params).init(pos), u_path=u0, u_follow=u0, lidar=scan,
        sim_step=jnp.zeros((), jnp.int32), agent_step=jnp.zeros((), jnp.int32), episode_return=zero,
        path_error_sum=zero, scenario_index=jnp.zeros((), jnp.int32), lidar_past=past,
    )


class SwarmEnv:
    """N quadcopters in one world (module docstring). Stateless: all state is in `SwarmState`."""

    def __init__(self, default_params: SwarmParams, scenario: str = "custom"):
        self._default_params = default_params.validate()
        self.scenario = scenario
        self.agent_env = QuadEnv(default_params.env)  # the single-agent env whose pieces every agent runs
        self._reset_jit = jax.jit(self.reset_env)

    @property
    def default_params(self) -> SwarmParams:
        return self._default_params

    @property
    def num_agents(self) -> int:
        return self._default_params.num_agents

    @property
    def agent_names(self) -> tuple[str, ...]:
        return tuple(f"agent_{i}" for i in range(self.num_agents))

    @property
    def observation_space(self) -> dict[str, qspaces.Box]:
        """One agent's observation space: the single-agent env's (`quadjax.env.spaces.observation_space`)."""
        return self.agent_env.observation_space

    @property
    def action_space(self) -> qspaces.Box:
        """One agent's action space: the single-agent env's action kind's."""
        return self.agent_env.action_space

    # ----------------------------------------------------------------------------------------------------
    def _observe(self, agents: EnvState, params: SwarmParams) -> Obs:
        return jax.vmap(self.agent_env.observe, in_axes=(0, None))(agents, params.env)

    def _scans(self, agents: EnvState, visible: jax.Array, params: SwarmParams) -> jax.Array:
        n = visible.shape[0]
        positions = agents.quad[:, 0:3]
        return jax.vmap(scan_with_agents, in_axes=(0, 0, None, None, 0, None))(
            agents.quad, agents.world, positions, visible, jnp.arange(n), params)

    def worlds(self, key: jax.Array, params: SwarmParams) -> World:
        """Each agent's world (leaves (N, ...)): its path through its waypoints, the formation rotated about z by
        U(0, formation_yaw_rad), its start U(-s, s)^3 from its first waypoint, and the static spheres."""
        k_yaw, k_start = jax.random.split(key)
        n = params.num_agents
        yaw = jax.random.uniform(k_yaw, (), maxval=1.0) * params.formation_yaw_rad
        c, s = jnp.cos(yaw), jnp.sin(yaw)
        rot = jnp.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], jnp.float32)
        waypoints = params.waypoints @ rot.T
        paths = jax.vmap(qpath.make_path)(waypoints, params.num_waypoints)
        noise = jax.random.uniform(k_start, (n, 3), minval=-1.0, maxval=1.0) * params.start_noise_m
        every = functools.partial(jnp.broadcast_to, shape=(n,))
        return World(
            path=paths,
            centers=jnp.broadcast_to(params.centers, (n, *params.centers.shape)),
            radii=jnp.broadcast_to(params.radii, (n, *params.radii.shape)),
            mask=jnp.broadcast_to(params.mask, (n, *params.mask.shape)),
            start_position=waypoints[:, 0] + noise,
            time_limit_scale=every(jnp.ones((), jnp.float32)),
        )

    def reset_env(self, key: jax.Array, params: SwarmParams) -> tuple[Obs, SwarmState]:
        """New episode: every agent at its start (`worlds`), hovering, its LiDAR seeing the static spheres and the
        others."""
        return self.reset_in(self.worlds(key, params), params)

    def reset_in(self, worlds: World, params: SwarmParams) -> tuple[Obs, SwarmState]:
        """`reset_env` in given worlds (leaves (N, ...)), e.g. a world built by hand."""
        n = worlds.start_position.shape[0]
        agents = jax.vmap(agent_reset, in_axes=(0, None, None))(worlds, params.env, params.start_noise_m)
        active = jnp.ones((n,), bool)
        scans = self._scans(agents, active, params)
        past = None
        if params.env.lidar_history > 1:  # static: before the first step every earlier scan is the first one
            past = jnp.broadcast_to(scans[:, None], (n, params.env.lidar_memory_steps, *scans.shape[1:]))
        agents = agents.replace(lidar=scans, lidar_past=past)
        false = jnp.zeros((n,), bool)
        d2 = _pairwise_d2(agents.quad[:, 0:3], active)
        state = SwarmState(agents=agents, active=active, terminated=false, truncated=false, success=false,
                           sphere_collision=false, agent_collision=false, diverged=false,
                           min_distance_m=jnp.sqrt(jnp.min(d2)))
        return self._observe(agents, params), state

    def step_env(self, key: jax.Array, state: SwarmState, actions: jax.Array, params: SwarmParams
                 ) -> tuple[Obs, SwarmState, jax.Array, jax.Array, jax.Array, dict[str, jax.Array]]:
        """One agent step of every flying agent, without reset (module docstring). ``actions`` (N, A)."""
        del key  # the perfect world: the dynamics are deterministic
        env_p = params.env
        kind = action_kind(env_p)
        hooks = qperturb.NO_PERTURBATION
        agents, active = state.agents, state.active
        actions = jnp.where(jnp.isfinite(actions), actions, 0.0)
        # each agent's action places its waypoint and defines the reference its simulation steps follow
        references = jax.vmap(kind.apply, in_axes=(0, 0, 0, 0, 0, 0, None))(
            agents.offset, agents.world.path, agents.u_path, agents.u_follow, agents.quad[:, 0:3], actions, env_p)
        constants = jax.vmap(lambda s, r: _constants(SubstepConstants.of(s, kind, r, env_p, hooks)))(
            agents, references)

        def agent_substep(const: dict[str, Any], carry: SubstepCarry) -> SubstepCarry:
            fixed = SubstepConstants(params=env_p, kind=kind, perturbation=hooks, **const)
            return qcore.simulation_substep(fixed, carry, None)[0]

        carry0 = jax.vmap(lambda s: SubstepCarry.start(s, hooks))(agents).replace(alive=active)
        sep2 = jnp.square(params.separation_m)

        def substep(c, _):
            carry, hit, d2_min = c
            flying = carry.alive
            new = jax.vmap(agent_substep)(constants, carry)
            d2 = _pairwise_d2(new.quad[:, 0:3], flying)
            hit_now = flying & jnp.any(d2 <= sep2, axis=1)
            # the pair's collision ends both agents with the collision reward (eq 3.36)
            totals = new.totals.replace(reward=new.totals.reward + jnp.where(hit_now, env_p.reward.r_collision, 0.0))
            new = new.replace(alive=new.alive & ~hit_now, totals=totals)
            return (new, hit | hit_now, jnp.minimum(d2_min, jnp.min(d2))), None

        n = params.num_agents
        (carry, hit, d2_min), _ = jax.lax.scan(
            substep, (carry0, jnp.zeros((n,), bool), jnp.square(state.min_distance_m)), None,
            length=env_p.sim_substeps)
        totals = carry.totals
        # each agent's reward and end (as `QuadEnv.step_env`)
        reward = totals.reward / env_p.sim_substeps  # ERRATA: each simulation step's reward / 10, summed
        episode_return = agents.episode_return + reward
        below_min = episode_return < env_p.reward.r_min
        success = totals.success & ~hit
        ended = success | totals.collision | hit | totals.diverged
        time_limit = jnp.round(agents.world.time_limit_scale * env_p.max_sim_steps).astype(jnp.int32)
        terminated_now = active & (ended | below_min)
        truncated_now = active & ~terminated_now & (carry.sim_step >= time_limit)
        still = active & ~terminated_now & ~truncated_now
        moved = agents.replace(
            quad=carry.quad,
            memory=carry.memory,
            offset=references,
            u_path=carry.u_path,
            u_follow=carry.u_follow,
            sim_step=carry.sim_step,
            agent_step=agents.agent_step + 1,
            episode_return=episode_return,
            path_error_sum=agents.path_error_sum + totals.path_error,
            lidar_past=None if agents.lidar_past is None else jnp.concatenate(
                [agents.lidar[:, None], agents.lidar_past[:, :-1]], axis=1),
        )
        # the scans at the new positions: the agents still flying are seen, the ones that just ended are gone
        moved = moved.replace(lidar=self._scans(moved, still, params))
        new_agents = jax.vmap(where_tree)(active, moved, agents)  # an agent that had ended stays as it was
        new_state = SwarmState(
            agents=new_agents,
            active=still,
            terminated=state.terminated | terminated_now,
            truncated=state.truncated | truncated_now,
            success=state.success | (active & success),
            sphere_collision=state.sphere_collision | (active & totals.collision),
            agent_collision=state.agent_collision | (active & hit),
            diverged=state.diverged | (active & totals.diverged),
            min_distance_m=jnp.sqrt(d2_min),
        )
        obs = self._observe(new_agents, params)
        rewards = jnp.where(active, reward, 0.0)
        path = new_agents.world.path
        info = {
            "success": new_state.success,
            "sphere_collision": new_state.sphere_collision,
            "agent_collision": new_state.agent_collision,
            "diverged": new_state.diverged,
            "below_min_reward": new_state.terminated & ~(new_state.success | new_state.sphere_collision
                                                         | new_state.agent_collision | new_state.diverged),
            "timeout": new_state.truncated,
            "done": new_state.terminated | new_state.truncated,
            "active": active,
            "progression": new_agents.u_path / path.length,
            "path_error": jnp.where(active, totals.last_path_error, 0.0),
            "ape_m": new_agents.path_error_sum / jnp.maximum(new_agents.sim_step, 1).astype(jnp.float32),
            "episode_return": new_agents.episode_return,
            "episode_length": new_agents.agent_step,
            "sim_steps": new_agents.sim_step,
            "min_distance_m": new_state.min_distance_m,
            "all_done": ~jnp.any(still),
        }
        return obs, new_state, rewards, new_state.terminated, new_state.truncated, info

    def step(self, key: jax.Array, state: SwarmState, actions: jax.Array, params: SwarmParams
             ) -> tuple[Obs, SwarmState, jax.Array, jax.Array, jax.Array, dict[str, jax.Array]]:
        """`step_env`, then a new episode once every agent has ended (the final observation in
        ``info["final_obs"]``); a branch (`quadjax.runtime.cond.any_cond`, also under `vmap` over worlds), so the
        reset runs only when some episode ended."""
        k_step, k_reset = jax.random.split(key)
        obs, new_state, rewards, terminated, truncated, info = self.step_env(k_step, state, actions, params)
        info["final_obs"] = obs
        obs, new_state = any_cond(info["all_done"], lambda k, o, s, p: self.reset_env(k, p),
                                  lambda k, o, s, p: (o, s), k_reset, obs, new_state, params)
        return obs, new_state, rewards, terminated, truncated, info

    def reset(self, key: jax.Array, params: SwarmParams | None = None) -> tuple[Obs, SwarmState]:
        """`reset_env`, compiled (inlined inside a traced program)."""
        return self._reset_jit(key, self._default_params if params is None else params)
