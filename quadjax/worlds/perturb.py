"""Robustness perturbations as environment parameters: LiDAR noise, wind, model mismatch, moving spheres.

The thesis trained and tested in a perfect world (static spheres, exact sensor and model); its further work
(5.2) names what separates that from a real drone. Here each of these is a field of `Perturbations`, a
(low, high) range sampled uniformly **per episode** at reset, so that one compiled program trains or evaluates
across thousands of perturbed worlds. ``EnvParams.perturb = None`` (the default) compiles none of it: the
thesis configuration is unchanged bit for bit, at its own speed. A `Perturbations` whose ranges are all off
(zero noise, unit scales) gives the same episodes to float32 rounding (about 1e-8 m per step: XLA fuses the
longer program differently), a little slower.

* **LiDAR** (eq 3.30 is applied after the noise): additive Gaussian range noise of standard deviation
  sigma = ``lidar_noise_m`` + ``lidar_noise_frac`` * d on every hit; ``lidar_dropout``: the probability that a
  ray returns nothing (closeness 0); ``lidar_false_return``: the probability that a ray returns a spurious hit
  at a distance uniform in (0, d_max) when that is nearer than the true one.
* **Wind**: the air moves with velocity w = w_mean + g(t) in the world frame, and the linear drag of eq 2.13
  acts on the velocity relative to the air, D (nu - R^T w) (a drone in steady wind drifts with it until the
  controller holds it). w_mean is horizontal, of speed ``wind_mps`` in a random direction, plus a vertical
  component ``wind_vertical_mps`` (signed, up positive; default off); the gust g is an Ornstein-Uhlenbeck process
  per axis with stationary standard deviation ``gust_mps`` and correlation time ``gust_tau_s``, advanced exactly
  every simulation step, seeded per episode. The robustness suite's wind (`quadjax.evaluation.robustness`) makes
  the turbulence grow with the mean: ``gust_mps`` = ``wind_mps`` / 2.
* **Model mismatch**: the dynamics use mass, inertia, linear drag and thrust limits scaled per episode by
  ``mass_scale``, ``inertia_scale``, ``drag_scale``, ``thrust_scale``; the controller keeps the nominal model.
* **Moving spheres**: every sphere of the world moves as c(t) = c_0 + v t + s sin(2 pi t / T), with a
  constant velocity v of speed ``sphere_speed_mps`` and a sway s of amplitude ``sphere_sway_m`` (period
  ``sphere_sway_period_s``), each in a random direction per sphere and episode. LiDAR, collision, reward and the
  privileged planner see the current positions (``state.world.centers`` is kept current).
* **Crossing spheres**: ``sphere_cross_mps`` adds to every sphere a velocity of that speed perpendicular to the
  path at the sphere's closest path point (random direction in the normal plane), timed so that the sphere is
  at its generated position -- on or near the path -- when a quadcopter progressing along the path at
  ``sphere_cross_eta_mps`` reaches that point: c_0 = c_gen - v t_arrive, t_arrive = (u_sphere - u_start) / eta.
  The default eta is the thesis controller's steady progress (ERRATA "Controller": about 1.0 m/s, not the
  2.5 m/s of its velocity reference; the shipped policy flies the 300 m intermediate path in 28,468 simulation
  steps, 1.05 m/s). Unlike a random drift, which mostly carries a sphere off the path, a
  crossing sphere meets the quadcopter where the world put it, coming from the side.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple, Protocol

import jax
import jax.numpy as jnp
from flax import struct

from quadjax.runtime import fields
from quadjax.runtime.fields import check_range
from quadjax.sim import lidar as qlidar
from quadjax.sim import path as qpath
from quadjax.sim.params import QuadParams

Range = tuple[float, float]

#: Perturbations whose range is a probability (in [0, 1]), a non-negative magnitude, or a positive scale.
PROBABILITIES = ("lidar_dropout", "lidar_false_return")
MAGNITUDES = ("lidar_noise_m", "lidar_noise_frac", "wind_mps", "gust_mps", "sphere_speed_mps", "sphere_sway_m",
              "sphere_cross_mps")
SCALES = ("mass_scale", "inertia_scale", "drag_scale", "thrust_scale")
SCALARS = ("gust_tau_s", "sphere_sway_period_s", "sphere_cross_eta_mps")  # single values, not ranges
SIGNED = ("wind_vertical_mps",)  # ranges of a signed quantity, within +-1000


@struct.dataclass
class Perturbations:
    """Per-episode ranges (low, high) of every perturbation; the defaults are off."""

    lidar_noise_m: Range = (0.0, 0.0)  # Gaussian range noise, standard deviation [m]
    lidar_noise_frac: Range = (0.0, 0.0)  # ... plus this fraction of the measured distance
    lidar_dropout: Range = (0.0, 0.0)  # probability that a ray returns nothing
    lidar_false_return: Range = (0.0, 0.0)  # probability that a ray returns a spurious, nearer hit
    wind_mps: Range = (0.0, 0.0)  # mean wind speed (horizontal, random direction) [m/s]
    gust_mps: Range = (0.0, 0.0)  # gusts: stationary standard deviation per axis [m/s]
    gust_tau_s: float = 2.0  # gusts: correlation time [s]
    wind_vertical_mps: Range = (0.0, 0.0)  # mean vertical wind, up positive (signed) [m/s]
    mass_scale: Range = (1.0, 1.0)  # true mass / nominal
    inertia_scale: Range = (1.0, 1.0)
    drag_scale: Range = (1.0, 1.0)  # linear and rotational drag
    thrust_scale: Range = (1.0, 1.0)  # rotor thrust limits
    sphere_speed_mps: Range = (0.0, 0.0)  # constant sphere velocity, random direction [m/s]
    sphere_sway_m: Range = (0.0, 0.0)  # sinusoidal sway amplitude about the centre, random direction [m]
    sphere_sway_period_s: float = 10.0
    sphere_cross_mps: Range = (0.0, 0.0)  # speed across the path, timed to meet the quadcopter [m/s]
    sphere_cross_eta_mps: float = 1.05  # the quadcopter's progress along the path that times the crossing [m/s]

    @classmethod
    def create(cls, **ranges: Any) -> Perturbations:
        """From ``field=(low, high)`` (or a single number for both), coerced to floats and validated; an unknown
        name or a value that is no number is a one-line `ValueError` naming the field."""
        defaults = fields.defaults(cls)
        fields.check_names(ranges, defaults, "perturbation")
        return cls(**{k: _coerce_range(k, v, defaults[k]) for k, v in ranges.items()}).validate()

    def validate(self) -> Perturbations:
        o = "Perturbations"
        for name in PROBABILITIES + MAGNITUDES + SIGNED + SCALES:
            lo, hi = getattr(self, name)
            if name in PROBABILITIES:
                check_range(o, name, (lo, hi), 0.0, 1.0)
            elif name in MAGNITUDES:
                check_range(o, name, (lo, hi), 0.0, 1000.0)
            elif name in SIGNED:
                check_range(o, name, (lo, hi), -1000.0, 1000.0)
            else:
                check_range(o, name, (lo, hi), 0.0, 100.0, low_inclusive=False)
            if isinstance(lo, float) and isinstance(hi, float) and lo > hi:
                raise ValueError(f"{o}.{name} = {(lo, hi)!r}: low must be <= high")
        check_range(o, "gust_tau_s", self.gust_tau_s, 0.0, 1e6, low_inclusive=False)
        check_range(o, "sphere_sway_period_s", self.sphere_sway_period_s, 0.0, 1e6, low_inclusive=False)
        check_range(o, "sphere_cross_eta_mps", self.sphere_cross_eta_mps, 0.0, 100.0, low_inclusive=False)
        return self


def _coerce_range(name: str, value: Any, default: Any) -> Any:
    """A value of `Perturbations` field ``name``: a float for a single value, a (low, high) pair of floats for a
    range (a single number: both)."""
    where = f"Perturbations.{name}"
    if name in SCALARS:
        return fields.coerce(where, value, default)
    plain = fields.plain(value)
    if not isinstance(plain, tuple):
        return (fields.coerce(where, plain, default[0]),) * 2
    pair = fields.coerce(where, plain, default)
    if len(pair) != 2:
        raise ValueError(f"{where} = {value!r}: must be a number or a (low, high) pair")
    return pair


@struct.dataclass
class PerturbState:
    """One episode's draw of the perturbations, and the gust's state."""

    lidar_noise_m: jax.Array
    lidar_noise_frac: jax.Array
    lidar_dropout: jax.Array
    lidar_false_return: jax.Array
    wind: jax.Array  # (3,) mean wind, world frame [m/s]
    gust: jax.Array  # (3,) current gust [m/s]
    gust_mps: jax.Array  # stationary standard deviation of the gust
    quad: QuadParams  # the true model the dynamics integrate
    base_centers: jax.Array  # (K, 3) sphere centres at t = 0
    velocity: jax.Array  # (K, 3)
    sway: jax.Array  # (K, 3) amplitude vectors


def _uniform(key: jax.Array, r: Range) -> jax.Array:
    return jax.random.uniform(key, (), jnp.float32, r[0], r[1])


def _directions(key: jax.Array, n: int) -> jax.Array:
    v = jax.random.normal(key, (n, 3))
    return v / jnp.maximum(jnp.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def scaled_quad(quad: QuadParams, mass: jax.Array, inertia: jax.Array, drag: jax.Array,
                thrust: jax.Array) -> QuadParams:
    """The true model: ``quad`` with mass, inertia, drag and thrust limits scaled."""
    return quad.replace(
        mass_kg=quad.mass_kg * mass,
        inertia_kgm2=tuple(i * inertia for i in quad.inertia_kgm2),
        linear_drag=tuple(d * drag for d in quad.linear_drag),
        rotational_drag=tuple(d * drag for d in quad.rotational_drag),
        thrust_min_n=quad.thrust_min_n * thrust,
        thrust_max_n=quad.thrust_max_n * thrust,
    )


def crossing(key: jax.Array, speed: jax.Array, path: qpath.Path, centers: jax.Array, u_start: jax.Array,
             eta_mps: jax.Array, samples: int = 256) -> tuple[jax.Array, jax.Array]:
    """``(start centres, velocities)`` of spheres that cross the path where the world put them (``centers``),
    at the time a quadcopter progressing from ``u_start`` at ``eta_mps`` reaches their closest path point.
    The direction is uniform in the plane normal to the path tangent there; ``speed``: (K, 1)."""
    u = jax.vmap(lambda c: qpath.closest_u_global(path, c, samples=samples))(centers)
    tangent = jax.vmap(lambda s: qpath.evaluate(path, s)[1])(u)
    tangent = tangent / jnp.maximum(jnp.linalg.norm(tangent, axis=-1, keepdims=True), 1e-9)
    d = _directions(key, centers.shape[0])
    d = d - jnp.sum(d * tangent, axis=-1, keepdims=True) * tangent  # the normal-plane part, renormalised
    d = d / jnp.maximum(jnp.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
    velocity = speed * d
    t_arrive = jnp.maximum(u - u_start, 0.0) / eta_mps
    return centers - velocity * t_arrive[:, None], velocity


def sample(key: jax.Array, p: Perturbations, quad: QuadParams, centers: jax.Array, path: qpath.Path,
           u_start: jax.Array) -> PerturbState:
    """Draw one episode's perturbations (every range uniformly, directions uniformly on the sphere); ``path``
    and ``u_start`` (the start's path parameter) time the crossing spheres (`crossing`)."""
    k = jax.random.split(key, 16)
    heading = jax.random.uniform(k[0], (), jnp.float32, -jnp.pi, jnp.pi)
    speed = _uniform(k[1], p.wind_mps)
    vertical = _uniform(jax.random.fold_in(key, 18), p.wind_vertical_mps)  # its own stream: the others unchanged
    wind = jnp.stack([speed * jnp.cos(heading), speed * jnp.sin(heading), vertical])
    gust_mps = _uniform(k[2], p.gust_mps)
    gust = gust_mps * jax.random.normal(k[3], (3,))  # start in the stationary distribution
    n = centers.shape[0]
    speed = jax.random.uniform(k[4], (n, 1), jnp.float32, *p.sphere_speed_mps)
    sway = jax.random.uniform(k[5], (n, 1), jnp.float32, *p.sphere_sway_m)
    cross = jax.random.uniform(jax.random.fold_in(key, 16), (n, 1), jnp.float32, *p.sphere_cross_mps)
    base, v_cross = crossing(jax.random.fold_in(key, 17), cross, path, centers, u_start, p.sphere_cross_eta_mps)
    velocity = speed * _directions(k[14], n) + v_cross  # crossing off: v_cross = 0 and base = centers exactly
    return PerturbState(
        lidar_noise_m=_uniform(k[6], p.lidar_noise_m),
        lidar_noise_frac=_uniform(k[7], p.lidar_noise_frac),
        lidar_dropout=_uniform(k[8], p.lidar_dropout),
        lidar_false_return=_uniform(k[9], p.lidar_false_return),
        wind=wind,
        gust=gust,
        gust_mps=gust_mps,
        quad=scaled_quad(quad, _uniform(k[10], p.mass_scale), _uniform(k[11], p.inertia_scale),
                         _uniform(k[12], p.drag_scale), _uniform(k[13], p.thrust_scale)),
        base_centers=base,
        velocity=velocity,
        sway=sway * _directions(k[15], n),
    )


def gust_step(key: jax.Array, gust: jax.Array, sigma: jax.Array, dt: float, tau: float) -> jax.Array:
    """Exact Ornstein-Uhlenbeck update over ``dt``: g' = a g + sigma sqrt(1 - a^2) xi, a = exp(-dt / tau)."""
    a = jnp.exp(-dt / tau)
    return a * gust + sigma * jnp.sqrt(1.0 - a * a) * jax.random.normal(key, gust.shape)


def centers_at(s: PerturbState, t: jax.Array, period_s: float) -> jax.Array:
    """Sphere centres at time ``t`` [s]: c_0 + v t + s sin(2 pi t / T)."""
    return s.base_centers + s.velocity * t + s.sway * jnp.sin(2.0 * jnp.pi * t / period_s)


def corrupt_distances(key: jax.Array, distance: jax.Array, s: PerturbState, range_m: float) -> jax.Array:
    """Noise, dropout and false returns applied to ray distances (``inf`` = no hit); returns distances."""
    k_noise, k_drop, k_false, k_where = jax.random.split(key, 4)
    hit = jnp.isfinite(distance)
    sigma = s.lidar_noise_m + s.lidar_noise_frac * jnp.where(hit, distance, 0.0)
    noisy = jnp.where(hit, jnp.maximum(distance + sigma * jax.random.normal(k_noise, distance.shape), 0.0), distance)
    dropped = jax.random.uniform(k_drop, distance.shape) < s.lidar_dropout
    noisy = jnp.where(dropped, jnp.inf, noisy)
    spurious = jax.random.uniform(k_false, distance.shape) < s.lidar_false_return
    fake = jax.random.uniform(k_where, distance.shape, jnp.float32, 0.0, range_m)
    return jnp.where(spurious, jnp.minimum(noisy, fake), noisy)


# ---------------------------------------------------------------------------------------------------------------
# What the environment calls (`quadjax.env.core`). Both implementations of `Perturbation` have the same hooks;
# which one an episode gets is decided in Python at trace time (``EnvParams.perturb`` / ``EnvState.perturb`` is
# None or not), so `NO_PERTURBATION`'s hooks return their inputs and add no operation to the program.

#: The perturbations' random streams: a reset's or an agent step's key folded with these.
DRAW_STREAM = 1  # reset: the episode's draw (`sample`); agent step: the sub-steps' gust noise
LIDAR_STREAM = 2  # the LiDAR noise of the scan the reset or the agent step ends with


class SubstepDisturbance(NamedTuple):
    """What the perturbations do over one simulation step."""

    wind: jax.Array | None  # (3,) the air's velocity during the step, world frame [m/s]; None: still air
    centers: jax.Array  # (K, 3) the sphere centres at the step's end
    gust: jax.Array | None  # (3,) the gust after the step; None: no gust state


class Perturbation(Protocol):
    """The hooks of one episode's perturbations, as the environment's reset and step call them."""

    @property
    def state(self) -> PerturbState | None:
        """``EnvState.perturb``: this episode's draw (None in the perfect world)."""

    @property
    def gust(self) -> jax.Array | None:
        """The gust at the start of the agent step (the sub-steps' carry)."""

    def true_model(self, nominal: QuadParams) -> QuadParams:
        """The model the dynamics integrate (the controller keeps ``nominal``)."""

    def substep_keys(self, key: jax.Array, substeps: int) -> jax.Array | None:
        """One key per simulation step of the agent step whose key is ``key`` (None: no randomness)."""

    def substep(self, key: jax.Array | None, gust: jax.Array | None, sim_step: jax.Array, centers: jax.Array,
                dt: float) -> SubstepDisturbance:
        """The disturbance of the simulation step from ``sim_step`` to ``sim_step + 1``; ``centers`` are the
        world's sphere centres (`scenarios.World.centers`)."""

    def sphere_centers(self, centers: jax.Array, sim_step: jax.Array, dt: float) -> jax.Array:
        """The sphere centres after ``sim_step`` simulation steps (time ``sim_step * dt``)."""

    def after_step(self, gust: jax.Array | None) -> PerturbState | None:
        """``EnvState.perturb`` after an agent step that left the gust at ``gust``."""

    def scan_lidar(self, key: jax.Array, quad: jax.Array, world: Any, range_m: float) -> jax.Array:
        """The LiDAR closeness image (eq 3.30) at ``quad`` in ``world`` (a `scenarios.World`); ``key``: the
        reset's or agent step's key."""


class Unperturbed:
    """The thesis's perfect world: static spheres, still air, the nominal model, an exact LiDAR."""

    state = None
    gust = None

    def true_model(self, nominal: QuadParams) -> QuadParams:
        return nominal

    def substep_keys(self, key: jax.Array, substeps: int) -> None:
        return None

    def substep(self, key: None, gust: None, sim_step: jax.Array, centers: jax.Array,
                dt: float) -> SubstepDisturbance:
        return SubstepDisturbance(wind=None, centers=centers, gust=None)

    def sphere_centers(self, centers: jax.Array, sim_step: jax.Array, dt: float) -> jax.Array:
        return centers

    def after_step(self, gust: None) -> None:
        return None

    def scan_lidar(self, key: jax.Array, quad: jax.Array, world: Any, range_m: float) -> jax.Array:
        return qlidar.scan(quad[0:3], quad[3:6], world.centers, world.radii, world.mask, range_m)


class Perturbed:
    """One episode's draw ``state`` of the ranges ``config``: wind and gusts act on the drag (eq 2.13), the
    spheres move (`centers_at`), the dynamics use the scaled model and the LiDAR is corrupted
    (`corrupt_distances`)."""

    def __init__(self, config: Perturbations, state: PerturbState):
        self.config, self.state = config, state

    @property
    def gust(self) -> jax.Array:
        return self.state.gust

    def true_model(self, nominal: QuadParams) -> QuadParams:
        return self.state.quad

    def substep_keys(self, key: jax.Array, substeps: int) -> jax.Array:
        return jax.random.split(jax.random.fold_in(key, DRAW_STREAM), substeps)

    def substep(self, key: jax.Array, gust: jax.Array, sim_step: jax.Array, centers: jax.Array,
                dt: float) -> SubstepDisturbance:
        return SubstepDisturbance(
            wind=self.state.wind + gust,
            centers=self.sphere_centers(centers, sim_step + 1, dt),
            gust=gust_step(key, gust, self.state.gust_mps, dt, self.config.gust_tau_s),
        )

    def sphere_centers(self, centers: jax.Array, sim_step: jax.Array, dt: float) -> jax.Array:
        return centers_at(self.state, sim_step.astype(jnp.float32) * dt, self.config.sphere_sway_period_s)

    def after_step(self, gust: jax.Array) -> PerturbState:
        return self.state.replace(gust=gust)

    def scan_lidar(self, key: jax.Array, quad: jax.Array, world: Any, range_m: float) -> jax.Array:
        d = qlidar.ray_distances(quad[0:3], quad[3:6], world.centers, world.radii, world.mask)
        d = corrupt_distances(jax.random.fold_in(key, LIDAR_STREAM), d, self.state, range_m)
        return qlidar.closeness(d, range_m)


#: The perfect world's hooks (one instance serves every episode).
NO_PERTURBATION = Unperturbed()


def episode(config: Perturbations | None, state: PerturbState | None) -> Perturbation:
    """The hooks of a running episode: `NO_PERTURBATION` without a draw (``state`` None), else `Perturbed`."""
    if state is None:
        return NO_PERTURBATION
    if config is None:
        raise ValueError("EnvState.perturb is set but EnvParams.perturb is None: reset with the same params")
    return Perturbed(config, state)


def new_episode(config: Perturbations | None, key: jax.Array, nominal: QuadParams, centers: jax.Array,
                path: qpath.Path, u_start: jax.Array) -> Perturbation:
    """The hooks of an episode starting now: its draw (`sample`) from the reset's ``key``, or `NO_PERTURBATION`
    without ``config``."""
    if config is None:
        return NO_PERTURBATION
    return Perturbed(config, sample(jax.random.fold_in(key, DRAW_STREAM), config, nominal, centers, path, u_start))


def from_dict(data: Any) -> Perturbations | None:
    """``None``/`Perturbations` pass through; a mapping becomes `Perturbations.create(**data)`."""
    if data is None or isinstance(data, Perturbations):
        return data
    if not isinstance(data, Mapping):
        raise ValueError(f"perturb = {data!r}: must be a mapping of perturbation ranges")
    return Perturbations.create(**data)
