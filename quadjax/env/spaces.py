"""The environment's declared contract: observation and action spaces (thesis 3.3.1-3.3.2, eq 3.26-3.30).

Everything that needs an observation or action shape -- networks, PPO, the Gymnasium wrapper, rollout,
evaluation, the benchmarks -- reads it from here (or from `quadjax.env.QuadEnv.observation_space` /
``action_space``, which return these), never from a literal:

* ``"lidar"``: the (NUM_ELEVATION, NUM_AZIMUTH) closeness image of `quadjax.sim.lidar`, in [0, 1] (eq 3.30);
* ``"nav"``: the NAV_DIM navigation values of eq 3.28-3.29, in the order of `NAV_FIELDS`, unbounded;
* ``"lidar_past"`` (only with ``EnvParams.lidar_history`` = K > 1, not in the thesis): the K - 1 earlier
  closeness images (K - 1, NUM_ELEVATION, NUM_AZIMUTH), ``lidar_history_stride`` agent steps apart, the most
  recent first (`quadjax.env.QuadEnv.observe`); with ``EnvParams.lidar_memory`` > 0 instead, one frame: the
  returns of earlier scans registered into the current body frame (`quadjax.sim.lidar.project_points`);
* ``"critic_spheres"`` (only with ``EnvParams.critic_spheres`` = N > 0, not in the thesis): the N spheres
  nearest the quadcopter, (N, CRITIC_SPHERE_FEATURES), read by the value network only (a privileged critic);
* action: (c_n, c_b) / action scale in [-1, 1]^ACTION_DIM (eq 3.26-3.27, `quadjax.env.actions.offset`), or with
  ``EnvParams.action = "spherical"`` (azimuth, elevation, radius) in [-1, 1]^3 (`quadjax.env.actions.spherical`).
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from quadjax.sim.lidar import NUM_AZIMUTH, NUM_ELEVATION

#: The navigation vector o_n (eq 3.28-3.29), field by field: (name, length).
NAV_FIELDS: tuple[tuple[str, int], ...] = (
    ("attitude_over_pi", 3),  # (phi, theta, psi) / pi
    ("normal_body", 3),  # n at the lookahead point, in the body frame
    ("binormal_body", 3),  # b at the lookahead point, in the body frame
    ("lookahead_body", 3),  # p_Delta - p in the body frame [m]
)
NAV_DIM = sum(n for _, n in NAV_FIELDS)


@dataclass(frozen=True)
class Box:
    """A box of ``shape`` with elementwise bounds [low, high] (infinite where unbounded) and a dtype."""

    shape: tuple[int, ...]
    low: float
    high: float
    dtype: str = "float32"

    def zeros(self, batch_shape: tuple[int, ...] = ()) -> jax.Array:
        return jnp.zeros((*batch_shape, *self.shape), self.dtype)

    def contains(self, x) -> bool:
        """Whether ``x`` (with any leading batch axes) has this trailing shape and lies within the bounds."""
        x = np.asarray(x)
        n = len(self.shape)
        return bool(x.shape[x.ndim - n :] == self.shape and np.all((x >= self.low) & (x <= self.high)))


CRITIC_SPHERE_FEATURES = 5  # body-frame centre (3), radius, 1 (`quadjax.env.critic_spheres`)


def observation_space(lidar_history: int = 1, critic_spheres: int = 0, lidar_memory: int = 0) -> dict[str, Box]:
    """Observation space of `quadjax.env.QuadEnv` with ``lidar_history`` stacked scans (1: the thesis's),
    ``critic_spheres`` privileged spheres for the value network (0: none) and, with ``lidar_memory`` > 0,
    the registered memory image as the one frame of ``"lidar_past"``."""
    space = {
        "lidar": Box((NUM_ELEVATION, NUM_AZIMUTH), 0.0, 1.0),
        "nav": Box((NAV_DIM,), -np.inf, np.inf),
    }
    frames = lidar_history - 1 + (1 if lidar_memory > 0 else 0)
    if frames > 0:
        space["lidar_past"] = Box((frames, NUM_ELEVATION, NUM_AZIMUTH), 0.0, 1.0)
    if critic_spheres > 0:
        space["critic_spheres"] = Box((critic_spheres, CRITIC_SPHERE_FEATURES), -np.inf, np.inf)
    return space


#: Observation space of the thesis's `quadjax.env.QuadEnv`: one `Box` per observation key.
OBSERVATION_SPACE: dict[str, Box] = observation_space(1)


def action_space(kind: str = "offset") -> Box:
    """Action space of an action kind of `quadjax.registry.ACTIONS` ([-1, 1] in each of its dimensions)."""
    from quadjax import registry  # the kinds' modules load only when named

    return Box((registry.resolve(registry.ACTIONS, kind, "action").dim,), -1.0, 1.0)


#: Action space of the thesis's `quadjax.env.QuadEnv` (the waypoint's lateral offset over the action scale).
ACTION_SPACE = action_space("offset")


def zeros_obs(space: dict[str, Box] | None = None, batch_shape: tuple[int, ...] = ()) -> dict[str, jax.Array]:
    """A zero observation of ``space`` (default `OBSERVATION_SPACE`) with leading ``batch_shape``."""
    space = OBSERVATION_SPACE if space is None else space
    return {k: box.zeros(batch_shape) for k, box in space.items()}
