"""The RL environment (thesis 3.3-3.5): waypoint action, observation, reward, termination, auto-reset.

Functional, gymnax-1.0-style contract, vmappable over environments::

    env = quadjax.env.make("expert")
    params = env.default_params
    obs, state = env.reset(key, params)
    obs, state, reward, terminated, truncated, info = env.step(key, state, action, params)

One agent step, top to bottom (`step_env`): the action places the next waypoint 5 m ahead (eq 3.26-3.27) and
defines the alternative path (`quadjax.env.actions.offset`); 10 simulation steps (a `lax.scan` of
`simulation_substep` over a `SubstepCarry`) each project the quadcopter on the alternative path, run the
controller (eq 3.2-3.22; ``EnvParams.controller`` picks the kind, `quadjax.sim.controller`) and one RK4 step
(eq 2.2-2.16), then project on the original path for the path error, check collision and success, and add the
reward (eq 3.31) to the agent step's `StepTotals`; finally the LiDAR is scanned (eq 3.30) and the observation
(eq 3.28-3.29) built. The collision-avoidance term uses the scan of the observation the action was taken on (as
the original, ERRATA).

Perturbations (`quadjax.worlds.perturb`) enter through the hooks of a `quadjax.worlds.perturb.Perturbation`
(wind and gusts, moving spheres, the true model, LiDAR noise). Without them (``EnvParams.perturb`` None, the
thesis's perfect world) the hooks are `quadjax.worlds.perturb.NO_PERTURBATION`'s, chosen in Python at trace
time, which return their inputs: the program holds no perturbation operation.

`step` auto-resets finished environments (the next episode's first observation is returned and the final
one is in ``info["final_obs"]``). Time-limit cut-off is ``truncated``, never ``terminated``.
`batch_step` is the same for a batch of environments, but only pays world generation when some
environment actually finished (`lax.cond` over the batch), which is the fast path for training.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, TypedDict

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from quadjax import registry as qregistry
from quadjax.env import reward as qreward
from quadjax.env import spaces as qspaces
from quadjax.runtime.cond import any_cond, where_tree
from quadjax.sim import lidar as qlidar
from quadjax.sim import path as qpath
from quadjax.sim import vec3
from quadjax.sim.controller import ControllerState, check_kind, init_memory
from quadjax.sim.controller import command as control_command
from quadjax.sim.dynamics import rotation_matrix, safe_step
from quadjax.sim.params import ControllerGains, DobGains, QuadParams, check_range
from quadjax.worlds import perturb as qperturb
from quadjax.worlds import scenarios as qscen

Obs = dict[str, jax.Array]
MAX_LIDAR_HISTORY = 16  # EnvParams.lidar_history: at most this many stacked scans
#: `EnvParams` fields that define what the policy's actor observes: a trained policy's own values of them
#: travel with it to every evaluation world (`observation_options`). ``critic_spheres`` is not among them: only
#: the value network reads those, and a policy runs without them (`quadjax.agents.networks.ActorCritic`).
OBSERVATION_OPTIONS = ("lidar_history", "lidar_history_stride", "lidar_memory", "lidar_memory_stride")
#: `EnvParams` fields that define what the policy's action means (and the lookahead point its navigation vector
#: points to, and the controller kind that flies it): they travel with it too.
ACTION_OPTIONS = ("action", "waypoint_radius_m", "slow_radius_m", "lookahead_m", "action_scale_m", "controller",
                  "dob")
MAX_LIDAR_MEMORY = 64  # EnvParams.lidar_memory: at most this many registered scans
MEMORY_RETURNS = 64  # lidar_memory: of each scan's 225 returns, the nearest this many are kept
MAX_CRITIC_SPHERES = 64  # EnvParams.critic_spheres: at most this many
CRITIC_CLIP = 4.0  # critic_spheres: body-frame centres beyond 4 lidar ranges (100 m) are clipped there


class StepInfo(TypedDict):
    """What `QuadEnv.step_env` reports besides (obs, state, reward, terminated, truncated); scalars per env.

    `QuadEnv.step` and ``batch_step`` add ``final_obs`` (the observation before an auto-reset)."""

    success: jax.Array  # bool: reached the end of the path (eq 3.40) without crashing
    collision: jax.Array  # bool: within safety_radius_m of a sphere surface
    diverged: jax.Array  # bool: the simulator left its valid range (ends the episode as a failure)
    below_min_reward: jax.Array  # bool: the return fell below r_min (thesis 3.4)
    timeout: jax.Array  # bool: the time limit truncated the episode (not a termination)
    done: jax.Array  # bool: terminated or truncated
    progression: jax.Array  # fraction of the original path's length reached (eq 3.39)
    path_error: jax.Array  # distance to the original path after the last sub-step [m]
    ape_m: jax.Array  # average path error of the episode so far (eq 3.37) [m]
    episode_return: jax.Array  # sum of the agent-step rewards so far
    episode_length: jax.Array  # int32 agent steps so far
    sim_steps: jax.Array  # int32 simulation steps so far
    scenario_index: jax.Array  # int32 which mixture component the episode came from


#: The keys of `StepInfo`, in its order.
INFO_KEYS: tuple[str, ...] = tuple(StepInfo.__annotations__)


@struct.dataclass
class EnvParams:
    """Everything that parametrises the environment. Scenarios are data (a stacked `ScenarioSpec`)."""

    scenarios: qscen.ScenarioSpec  # stacked, leading axis M (M = 1 for a single scenario)
    scenario_weights: jax.Array  # (M,) sampling weights of the mixture
    quad: QuadParams = QuadParams()
    gains: ControllerGains = ControllerGains()
    dob: DobGains = DobGains()  # the "dob" controller kind's gains and limits (unused by the thesis's)
    reward: qreward.RewardParams = qreward.RewardParams()
    lookahead_m: float = 5.0  # Delta (Table 3.4)
    action_scale_m: float = 10.0  # c_n, c_b = 10 m * a (ERRATA)
    lidar_range_m: float = qlidar.RANGE_M  # d_max (Table 3.4)
    safety_radius_m: float = 1.0  # collision when |p - c| <= r + 1 m
    success_radius_m: float = 1.0  # d_accept around the final waypoint
    end_tolerance_m: float = 0.5  # success when progress is within 0.5 m of the end ...
    # ... and the quadcopter within this distance of the path (ERRATA's progress criterion has no such bound; the
    # offset action cannot leave the path by more than ~14 m, the spherical one can: without it a policy that
    # flies 70 m across, past the end's normal plane, would succeed)
    end_offset_max_m: float = 15.0
    max_sim_steps: int = 60_000  # t_max
    heading_along_path: bool = True  # yaw reference: original path's azimuth (False: alternative path's)
    max_offset_feedforward_mps2: float = 1.0  # cap on the alternative path's extra curvature feedforward
    sim_substeps: int = struct.field(pytree_node=False, default=10)
    # LiDAR memory (not in the thesis): the observation adds the K - 1 scans taken lidar_history_stride,
    # 2 lidar_history_stride, ... agent steps ago (``"lidar_past"``, `quadjax.env.spaces.observation_space`).
    # K = 1 (the default) is the thesis's single scan and compiles none of it.
    lidar_history: int = struct.field(pytree_node=False, default=1)
    lidar_history_stride: int = struct.field(pytree_node=False, default=1)
    # Registered LiDAR memory (not in the thesis): the returns of the M scans taken lidar_memory_stride,
    # 2 lidar_memory_stride, ... agent steps ago are kept as world-frame points (``EnvState.scan_points``)
    # and projected into the current body frame's rays (`quadjax.sim.lidar.project_points`): one more closeness
    # image, ``"lidar_past"`` (1, NUM_ELEVATION, NUM_AZIMUTH), of what the earlier scans hit, seen from here.
    # Unlike ``lidar_history``, the image moves with the quadcopter (ego-motion compensated). 0 (the
    # default) compiles none of it; it excludes ``lidar_history`` > 1.
    lidar_memory: int = struct.field(pytree_node=False, default=0)
    lidar_memory_stride: int = struct.field(pytree_node=False, default=1)
    # Privileged critic (not in the thesis): the observation adds the N spheres nearest the quadcopter
    # (``"critic_spheres"``, `critic_spheres`), which only the value network reads (`quadjax.agents.networks`);
    # the actor still sees only the LiDAR and the navigation vector. 0 (the default) compiles none of it.
    critic_spheres: int = struct.field(pytree_node=False, default=0)
    # Domain randomisation (`quadjax.worlds.perturb`): None compiles none of it (the thesis's perfect world;
    # `quadjax.worlds.perturb.NO_PERTURBATION`).
    perturb: qperturb.Perturbations | None = None
    # The action kind (`quadjax.registry.ACTIONS`): "offset", the thesis's waypoint offset 5 m ahead
    # (`quadjax.env.actions.offset`), or "spherical", the 3-D waypoint around the quadcopter of its further work
    # (`quadjax.env.actions.spherical`, up to waypoint_radius_m away, slowing down over the last slow_radius_m).
    action: str = struct.field(pytree_node=False, default="offset")
    waypoint_radius_m: float = 5.0
    slow_radius_m: float = 2.0
    # The controller kind (`quadjax.sim.controller.CONTROLLERS`): "thesis", the thesis's path-following controller
    # (eq 3.2-3.22), or "dob", the disturbance-observer controller (`quadjax.sim.controller.control_dob`, gains
    # ``dob``), which holds the path in wind and under model error.
    controller: str = struct.field(pytree_node=False, default="thesis")

    def validate(self) -> EnvParams:
        o = "EnvParams"
        if self.perturb is not None:
            self.perturb.validate()
        self.quad.validate()
        self.gains.validate()
        self.dob.validate()
        self.reward.validate()
        check_range(o, "lookahead_m", self.lookahead_m, 0.0, 100.0, low_inclusive=False)
        check_range(o, "action_scale_m", self.action_scale_m, 0.0, 100.0)
        check_range(o, "lidar_range_m", self.lidar_range_m, 0.0, 1000.0, low_inclusive=False)
        check_range(o, "safety_radius_m", self.safety_radius_m, 0.0, 100.0)
        check_range(o, "success_radius_m", self.success_radius_m, 0.0, 100.0, low_inclusive=False)
        check_range(o, "end_tolerance_m", self.end_tolerance_m, 0.0, 100.0)
        check_range(o, "end_offset_max_m", self.end_offset_max_m, 0.0, 1000.0, low_inclusive=False)
        check_range(o, "max_sim_steps", self.max_sim_steps, 1, 10**9)
        check_range(o, "max_offset_feedforward_mps2", self.max_offset_feedforward_mps2, 0.0, 100.0)
        check_range(o, "sim_substeps", self.sim_substeps, 1, 1000)
        for name in (*OBSERVATION_OPTIONS, "critic_spheres"):
            if isinstance(getattr(self, name), bool) or not isinstance(getattr(self, name), int):
                raise ValueError(f"EnvParams.{name} = {getattr(self, name)!r}: must be an integer")
        check_range(o, "lidar_history", self.lidar_history, 1, MAX_LIDAR_HISTORY)
        check_range(o, "lidar_history_stride", self.lidar_history_stride, 1, 100)
        check_range(o, "lidar_memory", self.lidar_memory, 0, MAX_LIDAR_MEMORY)
        check_range(o, "lidar_memory_stride", self.lidar_memory_stride, 1, 100)
        if self.lidar_memory > 0 and self.lidar_history > 1:
            raise ValueError(f"EnvParams.lidar_memory = {self.lidar_memory} with lidar_history = "
                             f"{self.lidar_history}: use one of them (lidar_memory 0 or lidar_history 1)")
        check_range(o, "critic_spheres", self.critic_spheres, 0, MAX_CRITIC_SPHERES)
        if self.action not in qregistry.ACTIONS:
            raise ValueError(f"EnvParams.action = {self.action!r}: allowed {', '.join(qregistry.ACTIONS)}")
        check_kind(self.controller)
        check_range(o, "waypoint_radius_m", self.waypoint_radius_m, 0.0, 100.0, low_inclusive=False)
        check_range(o, "slow_radius_m", self.slow_radius_m, 0.0, 100.0, low_inclusive=False)
        w = np.asarray(self.scenario_weights)
        if w.ndim != 1 or w.size < 1 or np.any(~np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
            raise ValueError(f"EnvParams.scenario_weights = {w.tolist()} must be finite, >= 0, not all zero")
        return self

    @property
    def lidar_memory_steps(self) -> int:
        """Scans the state keeps besides the latest: (K - 1) * stride (0 without a LiDAR history)."""
        return (self.lidar_history - 1) * self.lidar_history_stride


@struct.dataclass
class EnvState:
    world: qscen.World
    quad: jax.Array  # (12,) [x, y, z, phi, theta, psi, u, v, w, p, q, r]
    memory: ControllerState
    # the action kind's reference: `quadjax.env.actions.offset.OffsetPath` or `quadjax.env.actions.spherical.Segment`
    offset: Any
    u_path: jax.Array  # closest point on the original path [m]
    u_follow: jax.Array  # closest point on the alternative path (original-path arc length) [m]
    lidar: jax.Array  # (NUM_ELEVATION, NUM_AZIMUTH) closeness of the latest scan
    sim_step: jax.Array  # simulation steps in this episode
    agent_step: jax.Array  # agent steps in this episode
    episode_return: jax.Array
    path_error_sum: jax.Array  # sum over simulation steps of the distance to the original path
    scenario_index: jax.Array  # which mixture component this episode came from
    perturb: qperturb.PerturbState | None = None  # this episode's perturbations (with ``params.perturb``)
    # (EnvParams.lidar_memory_steps, NUM_ELEVATION, NUM_AZIMUTH) earlier scans, the most recent first (with
    # ``params.lidar_history`` > 1; filled with the first scan at reset)
    lidar_past: jax.Array | None = None
    # (EnvParams.lidar_memory, MEMORY_RETURNS, 3) world-frame returns of earlier scans (each scan's nearest),
    # the most recent first, and their (lidar_memory, MEMORY_RETURNS) validity (with ``params.lidar_memory``
    # > 0; filled with the first scan at reset)
    scan_points: jax.Array | None = None
    scan_valid: jax.Array | None = None


def critic_spheres(state: EnvState, params: EnvParams) -> jax.Array:
    """The privileged critic's view, (``params.critic_spheres``, 5): for the spheres whose surfaces are
    nearest the quadcopter (current positions, so moving spheres too), nearest first, the centre in the body
    frame (R^T (c - p)) and the radius, both over ``lidar_range_m`` (the centre clipped to +-CRITIC_CLIP), and
    1; empty slots are all zero."""
    count = params.critic_spheres
    world, pos = state.world, state.quad[0:3]
    gap = jnp.where(world.mask, jnp.linalg.norm(world.centers - pos, axis=-1) - world.radii, jnp.inf)
    k = min(count, gap.shape[0])
    _, idx = jax.lax.top_k(-gap, k)
    rot = rotation_matrix(state.quad[3:6])
    rel = jnp.clip((world.centers[idx] - pos) @ rot / params.lidar_range_m, -CRITIC_CLIP, CRITIC_CLIP)
    valid = world.mask[idx]
    feats = jnp.concatenate([rel, world.radii[idx, None] / params.lidar_range_m, jnp.ones((k, 1))], axis=-1)
    feats = jnp.where(valid[:, None] & jnp.isfinite(feats), feats, 0.0).astype(jnp.float32)
    return jnp.pad(feats, ((0, count - k), (0, 0)))


def _nearest_returns(quad: jax.Array, scan: jax.Array, params: EnvParams) -> tuple[jax.Array, jax.Array]:
    """The MEMORY_RETURNS nearest returns of ``scan`` (taken at ``quad``) as world-frame points and validity."""
    pts, ok = qlidar.hit_points(quad[0:3], quad[3:6], scan, params.lidar_range_m)
    _, idx = jax.lax.top_k(scan.reshape(-1), MEMORY_RETURNS)
    return pts[idx], ok[idx]


def action_kind(params: EnvParams):
    """The registered action kind of ``params.action`` (`quadjax.registry.ACTIONS`)."""
    return qregistry.resolve(qregistry.ACTIONS, params.action, "EnvParams.action")


@struct.dataclass
class StepTotals:
    """What the simulation steps of one agent step add up; a step after the episode ended adds nothing."""

    reward: jax.Array  # sum of the per-simulation-step rewards (eq 3.31)
    path_error: jax.Array  # sum of the distances to the original path [m]
    last_path_error: jax.Array  # the distance after the last applied simulation step [m]
    collision: jax.Array  # bool: a step ended within safety_radius_m of a sphere surface
    diverged: jax.Array  # bool: a step left the simulator's valid range
    success: jax.Array  # bool: a step reached the end of the path (eq 3.40) without crashing

    @classmethod
    def zero(cls) -> StepTotals:
        zero, false = jnp.zeros((), jnp.float32), jnp.zeros((), bool)
        return cls(reward=zero, path_error=zero, last_path_error=zero, collision=false, diverged=false,
                   success=false)

    def add(self, applied: jax.Array, reward: jax.Array, path_error: jax.Array, collided: jax.Array,
            diverged: jax.Array, success: jax.Array) -> StepTotals:
        """These totals with one simulation step's outcome added where ``applied``."""
        return StepTotals(
            reward=self.reward + jnp.where(applied, reward, 0.0),
            path_error=self.path_error + jnp.where(applied, path_error, 0.0),
            last_path_error=jnp.where(applied, path_error, self.last_path_error),
            collision=self.collision | (applied & collided),
            diverged=self.diverged | (applied & diverged),
            success=self.success | (applied & success),
        )


@struct.dataclass
class SubstepCarry:
    """The `lax.scan` carry over the simulation steps of one agent step."""

    quad: jax.Array  # (12,) quadcopter state
    memory: ControllerState
    u_path: jax.Array  # closest point on the original path [m]
    u_follow: jax.Array  # closest point on the alternative path (original-path arc length) [m]
    sim_step: jax.Array  # int32 simulation steps in this episode
    alive: jax.Array  # bool: the episode has not ended in an earlier step (the later ones change nothing)
    totals: StepTotals
    gust: jax.Array | None  # (3,) the gust (`quadjax.worlds.perturb`; None without gusts)

    @classmethod
    def start(cls, state: EnvState, perturbation: qperturb.Perturbation) -> SubstepCarry:
        return cls(quad=state.quad, memory=state.memory, u_path=state.u_path, u_follow=state.u_follow,
                   sim_step=state.sim_step, alive=jnp.ones((), bool), totals=StepTotals.zero(),
                   gust=perturbation.gust)


@dataclasses.dataclass(frozen=True)
class SubstepConstants:
    """What holds over the simulation steps of one agent step (closed over by the `lax.scan`, not carried)."""

    params: EnvParams
    kind: Any  # the action kind (`action_kind`)
    reference: Any  # what the action set (`EnvState.offset`): the alternative path or the waypoint segment
    perturbation: qperturb.Perturbation
    true_quad: QuadParams  # the model the dynamics integrate (the controller keeps params.quad)
    path: qpath.Path  # the original path
    end_point: jax.Array  # (3,) its final waypoint
    centers: jax.Array  # (K, 3) the sphere centres at the agent step's start
    reach2: jax.Array  # (K,) (r + safety_radius_m)^2 per sphere slot, -inf for an empty slot
    r_ca: jax.Array  # the collision-avoidance term of eq 3.31, of the scan the action was taken on (ERRATA)
    time_limit: jax.Array  # int32 simulation steps this episode may last
    # the path's clearance ahead of the agent step's start (`quadjax.env.reward.path_clearance`); None when the
    # needless-offset term is off (RewardParams.off_path_per_m = 0)
    path_clearance: jax.Array | None = None

    @classmethod
    def of(cls, state: EnvState, kind: Any, reference: Any, params: EnvParams,
           perturbation: qperturb.Perturbation) -> SubstepConstants:
        world = state.world
        return cls(
            params=params,
            kind=kind,
            reference=reference,
            perturbation=perturbation,
            true_quad=perturbation.true_model(params.quad),
            path=world.path,
            end_point=world.path.waypoints[world.path.num_waypoints - 1],
            centers=world.centers,
            reach2=jnp.where(world.mask, jnp.square(world.radii + params.safety_radius_m), -jnp.inf),
            r_ca=qreward.collision_avoidance(state.lidar, params.reward),
            time_limit=jnp.round(world.time_limit_scale * params.max_sim_steps).astype(jnp.int32),
            path_clearance=None if not params.reward.off_path_per_m else qreward.path_clearance(
                world.path, state.u_path, world.centers, world.radii, world.mask, params.safety_radius_m,
                params.reward.clear_lookahead_m, state.quad[0:3] if params.reward.clear_way_back else None),
        )


def simulation_substep(fixed: SubstepConstants, carry: SubstepCarry,
                       key: jax.Array | None) -> tuple[SubstepCarry, None]:
    """One simulation step (dt_s) of an agent step, the body of its `lax.scan`; ``key``: the perturbations'
    (`quadjax.worlds.perturb.Perturbation.substep_keys`, None in the perfect world). Once the episode has
    ended (``carry.alive`` false) the step is still computed but changes nothing."""
    params, path, dt = fixed.params, fixed.path, fixed.params.quad.dt_s
    disturbance = fixed.perturbation.substep(key, carry.gust, carry.sim_step, fixed.centers, dt)
    # waypoint reference: the closest point on the action's reference path, and the path there
    u_follow, p_ref, d_ref, feedforward, heading, speed = fixed.kind.follow(
        fixed.reference, path, carry.quad[0:3], carry.u_path, carry.u_follow, params)
    # controller (eq 3.2-3.22, or the kind params.controller, `quadjax.sim.controller`) with the nominal model
    thrust, memory = control_command(params.controller, carry.quad, p_ref, d_ref, feedforward, carry.memory,
                                     params.gains, params.dob, params.quad, heading, speed)
    # one RK4 step (eq 2.2-2.16) of the true model, the drag acting on the velocity relative to the air
    quad, diverged = safe_step(carry.quad, thrust, fixed.true_quad, dt, disturbance.wind)
    # projection on the original path: progress and path error
    pos = quad[0:3]
    u_path = qpath.closest_u(path, pos, carry.u_path)
    path_error = vec3.norm(qpath.evaluate(path, u_path)[0] - pos)
    # collision: |c - p| - r <= safety  <=>  |c - p|^2 <= (r + safety)^2 (no square root per sphere slot)
    rel = disturbance.centers - pos
    collided = qlidar.chunked_min(vec3.dot(rel, rel) - fixed.reach2) <= 0.0
    # success (eq 3.40): at the final waypoint, or at the path's end and near the path
    success = (vec3.norm(pos - fixed.end_point) < params.success_radius_m) | (
        (u_path >= path.length - params.end_tolerance_m) & (path_error <= params.end_offset_max_m)
    )
    crashed = collided | diverged
    # reward (eq 3.31, 3.36) and the progress term (0 with the thesis's constants)
    reward = qreward.step_reward(path_error, fixed.r_ca, crashed, params.reward)
    reward = reward + qreward.progress_reward(u_path - carry.u_path, params.reward)
    if fixed.path_clearance is not None:
        reward = reward + qreward.needless_offset_penalty(path_error, fixed.path_clearance, params.reward)
    # the step applies only while the episode runs
    alive = carry.alive
    sim_step = carry.sim_step + alive.astype(jnp.int32)
    return SubstepCarry(
        quad=jnp.where(alive, quad, carry.quad),
        memory=where_tree(alive, memory, carry.memory),
        u_path=jnp.where(alive, u_path, carry.u_path),
        u_follow=jnp.where(alive, u_follow, carry.u_follow),
        sim_step=sim_step,
        alive=alive & ~(crashed | success) & (sim_step < fixed.time_limit),
        totals=carry.totals.add(alive, reward, path_error, collided, diverged, success & ~crashed),
        gust=where_tree(alive, disturbance.gust, carry.gust),
    ), None


class QuadEnv:
    """Quadcopter path following with LiDAR collision avoidance. Stateless: all state is in `EnvState`."""

    def __init__(self, default_params: EnvParams, scenario_names: tuple[str, ...] = ()):
        self._default_params = default_params
        self.scenario_names = scenario_names
        self._reset_jit = jax.jit(self.reset_env)

    # ----------------------------------------------------------------------------------------------------
    @property
    def default_params(self) -> EnvParams:
        return self._default_params

    @property
    def num_sim_substeps(self) -> int:
        return self._default_params.sim_substeps

    @property
    def observation_space(self) -> dict[str, qspaces.Box]:
        """The declared observation space (`quadjax.env.spaces.observation_space` of the default params)."""
        p = self._default_params
        return qspaces.observation_space(p.lidar_history, p.critic_spheres, p.lidar_memory)

    @property
    def action_space(self) -> qspaces.Box:
        """The declared action space of the default params' action kind (`quadjax.env.spaces.action_space`)."""
        return qspaces.action_space(self._default_params.action)

    @property
    def action_shape(self) -> tuple[int, ...]:
        return self.action_space.shape

    @property
    def observation_shapes(self) -> dict[str, tuple[int, ...]]:
        return {k: box.shape for k, box in self.observation_space.items()}

    # ----------------------------------------------------------------------------------------------------
    def observe(self, state: EnvState, params: EnvParams) -> Obs:
        """o = [o_n, o_l] (eq 3.28-3.29): attitude/pi, n, b and p_Delta - p in the body frame (R^T), LiDAR
        (in the order of `quadjax.env.spaces.NAV_FIELDS`)."""
        path = state.world.path
        u_look = jnp.minimum(state.u_path + params.lookahead_m, path.length)
        p_look, _, n, b = qpath.frame(path, u_look)
        rot = rotation_matrix(state.quad[3:6])
        nav = jnp.concatenate(
            [state.quad[3:6] / jnp.pi, n @ rot, b @ rot, (p_look - state.quad[0:3]) @ rot]
        ).astype(jnp.float32)
        nav = jnp.where(jnp.isfinite(nav), nav, 0.0)
        obs = {"lidar": state.lidar.astype(jnp.float32), "nav": nav}
        if params.lidar_history > 1:  # static
            stride = params.lidar_history_stride
            obs["lidar_past"] = state.lidar_past[stride - 1 :: stride].astype(jnp.float32)
        if params.lidar_memory > 0:  # static
            image = qlidar.project_points(state.quad[0:3], state.quad[3:6], state.scan_points, state.scan_valid,
                                          params.lidar_range_m)
            obs["lidar_past"] = jnp.where(jnp.isfinite(image), image, 0.0).astype(jnp.float32)[None]
        if params.critic_spheres > 0:  # static
            obs["critic_spheres"] = critic_spheres(state, params)
        return obs

    def _remember(self, state: EnvState, params: EnvParams) -> dict[str, jax.Array | None]:
        """The memory ring after an agent step: the scan ``state`` observed (taken at ``state.quad``) joins it
        as world-frame points when its agent step is a multiple of ``lidar_memory_stride``."""
        if params.lidar_memory == 0:  # static
            return {"scan_points": None, "scan_valid": None}
        pts, ok = _nearest_returns(state.quad, state.lidar, params)
        push = (state.agent_step % params.lidar_memory_stride) == 0
        points = jnp.where(push, jnp.concatenate([pts[None], state.scan_points[:-1]], axis=0), state.scan_points)
        valid = jnp.where(push, jnp.concatenate([ok[None], state.scan_valid[:-1]], axis=0), state.scan_valid)
        return {"scan_points": points, "scan_valid": valid}

    def reset_env(self, key: jax.Array, params: EnvParams) -> tuple[Obs, EnvState]:
        """New episode: draw a scenario of the mixture, its world and the start state."""
        k_mix, k_world = jax.random.split(key)
        weights = params.scenario_weights
        index = jax.random.choice(k_mix, weights.shape[0], p=weights / jnp.sum(weights))
        spec = qscen.select_spec(params.scenarios, index)
        world = qscen.generate_world(k_world, spec)
        path = world.path
        pos = world.start_position
        # The start lies within start_noise_m of the first waypoint: a short global search suffices.
        window = jnp.minimum(path.length, 4.0 * spec.start_noise_m + 20.0)
        u0 = qpath.closest_u_local(
            lambda s: qpath.evaluate(path, s), pos, 0.0, 0.0, path.length,
            back_m=0.0, ahead_m=window, samples=32, iterations=3,
        )
        p0, d1, _ = qpath.evaluate(path, jnp.zeros(()))
        quad = jnp.zeros(12, jnp.float32).at[0:3].set(pos).at[5].set(qpath.azimuth(d1))
        p_closest = qpath.evaluate(path, u0)[0]
        zero = jnp.zeros((), jnp.float32)
        sim_step = jnp.zeros((), jnp.int32)
        # the perturbations draw from keys folded from ``key``: the worlds stay those of the perfect env
        perturbation = qperturb.new_episode(params.perturb, key, params.quad, world.centers, path, u0)
        world = world.replace(centers=perturbation.sphere_centers(world.centers, sim_step, params.quad.dt_s))
        scan = perturbation.scan_lidar(key, quad, world, params.lidar_range_m)
        past = None
        if params.lidar_history > 1:  # static: before the first step every earlier scan is the first one
            past = jnp.broadcast_to(scan, (params.lidar_memory_steps, *scan.shape))
        points = valid = None
        if params.lidar_memory > 0:  # static: before the first step every earlier scan is the first one
            pts, ok = _nearest_returns(quad, scan, params)
            points = jnp.broadcast_to(pts, (params.lidar_memory, *pts.shape))
            valid = jnp.broadcast_to(ok, (params.lidar_memory, *ok.shape))
        state = EnvState(
            world=world,
            quad=quad,
            memory=init_memory(params.controller, p_closest - pos),
            offset=action_kind(params).init(pos),
            u_path=u0,
            u_follow=u0,
            lidar=scan,
            sim_step=sim_step,
            agent_step=jnp.zeros((), jnp.int32),
            episode_return=zero,
            path_error_sum=zero,
            scenario_index=index.astype(jnp.int32),
            perturb=perturbation.state,
            lidar_past=past,
            scan_points=points,
            scan_valid=valid,
        )
        return self.observe(state, params), state

    def step_env(
        self, key: jax.Array, state: EnvState, action: jax.Array, params: EnvParams
    ) -> tuple[Obs, EnvState, jax.Array, jax.Array, jax.Array, StepInfo]:
        """One agent step without auto-reset (see module docstring)."""
        # the dynamics are deterministic; ``key`` drives only the perturbations (gusts, LiDAR noise)
        perturbation = qperturb.episode(params.perturb, state.perturb)
        world, path = state.world, state.world.path
        # the action places the next waypoint and defines the reference the simulation steps follow
        kind = action_kind(params)
        action = jnp.where(jnp.isfinite(action), action, 0.0)
        reference = kind.apply(state.offset, path, state.u_path, state.u_follow, state.quad[0:3], action, params)
        fixed = SubstepConstants.of(state, kind, reference, params, perturbation)
        # the simulation steps
        n = params.sim_substeps
        carry0 = SubstepCarry.start(state, perturbation)
        carry, _ = jax.lax.scan(functools.partial(simulation_substep, fixed), carry0, perturbation.substep_keys(key, n),
                                length=n)
        totals, quad, sim_step = carry.totals, carry.quad, carry.sim_step
        # the spheres where they are now (they move only with perturbations)
        world = world.replace(centers=perturbation.sphere_centers(world.centers, sim_step, params.quad.dt_s))
        # the agent step's reward and the episode's end
        reward = totals.reward / n  # ERRATA: each simulation step's reward / 10, summed
        episode_return = state.episode_return + reward
        below_min = episode_return < params.reward.r_min
        ended = totals.success | totals.collision | totals.diverged
        terminated = ended | below_min
        truncated = ~terminated & (sim_step >= fixed.time_limit)
        new_state = EnvState(
            world=world,
            quad=quad,
            memory=carry.memory,
            offset=fixed.reference,
            u_path=carry.u_path,
            u_follow=carry.u_follow,
            lidar=perturbation.scan_lidar(key, quad, world, params.lidar_range_m),
            sim_step=sim_step,
            agent_step=state.agent_step + 1,
            episode_return=episode_return,
            path_error_sum=state.path_error_sum + totals.path_error,
            scenario_index=state.scenario_index,
            perturb=perturbation.after_step(carry.gust),
            lidar_past=None if state.lidar_past is None else jnp.concatenate(
                [state.lidar[None], state.lidar_past[:-1]], axis=0
            ),
            **self._remember(state, params),
        )
        obs = self.observe(new_state, params)
        info = StepInfo(
            success=totals.success,
            collision=totals.collision,
            diverged=totals.diverged,
            below_min_reward=below_min & ~ended,
            timeout=truncated,
            done=terminated | truncated,
            progression=carry.u_path / path.length,
            path_error=totals.last_path_error,
            ape_m=new_state.path_error_sum / jnp.maximum(sim_step, 1).astype(jnp.float32),
            episode_return=episode_return,
            episode_length=new_state.agent_step,
            sim_steps=sim_step,
            scenario_index=state.scenario_index,
        )
        return obs, new_state, reward, terminated, truncated, info

    def step(
        self, key: jax.Array, state: EnvState, action: jax.Array, params: EnvParams
    ) -> tuple[Obs, EnvState, jax.Array, jax.Array, jax.Array, StepInfo]:
        """`step_env` with auto-reset of a finished episode (final observation in ``info["final_obs"]``)."""
        k_step, k_reset = jax.random.split(key)
        obs, new_state, reward, terminated, truncated, info = self.step_env(k_step, state, action, params)
        done = terminated | truncated
        obs_reset, state_reset = self.reset_env(k_reset, params)
        info["final_obs"] = obs
        state = where_tree(done, state_reset, new_state)
        obs = where_tree(done, obs_reset, obs)
        return obs, state, reward, terminated, truncated, info

    def reset(self, key: jax.Array, params: EnvParams) -> tuple[Obs, EnvState]:
        """`reset_env`, compiled: inside a traced program (jit, vmap, scan) the call is inlined as usual, and an
        eager call (or an eager vmap of it) runs one compiled program instead of dispatching the world
        generation op by op (~1.5 s per call, ~12 s for the first, on the development machine)."""
        return self._reset_jit(key, params)

    # ----------------------------------------------------------------------------------------------------
    def batch_reset(self, keys: jax.Array, params: EnvParams) -> tuple[Obs, EnvState]:
        """`reset` vmapped over keys (N, 2)."""
        return jax.vmap(self.reset_env, in_axes=(0, None))(keys, params)

    def batch_step(
        self, keys: jax.Array, states: EnvState, actions: jax.Array, params: EnvParams
    ) -> tuple[Obs, EnvState, jax.Array, jax.Array, jax.Array, StepInfo]:
        """Same result as ``vmap(step)`` but world generation runs only when some environment finished."""
        split = jax.vmap(jax.random.split)(keys)
        k_step, k_reset = split[:, 0], split[:, 1]
        obs, new_states, reward, terminated, truncated, info = jax.vmap(self.step_env, in_axes=(0, 0, 0, None))(
            k_step, states, actions, params
        )
        done = terminated | truncated
        info["final_obs"] = obs

        def do_reset(obs, new_states, done, k_reset, params):
            obs_r, states_r = self.batch_reset(k_reset, params)
            sel = jax.vmap(where_tree)
            return sel(done, obs_r, obs), sel(done, states_r, new_states)

        # a branch even with the seeds of a training program vmapped (`quadjax.runtime.cond`)
        obs, new_states = any_cond(jnp.any(done), do_reset, lambda o, s, *_: (o, s), obs, new_states, done, k_reset,
                                   params)
        return obs, new_states, reward, terminated, truncated, info
