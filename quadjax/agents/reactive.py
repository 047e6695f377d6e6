"""LiDAR-reactive baseline (`evaluate.py --policy reactive`): steer the waypoint away from what the LiDAR sees.

A potential-field heuristic that sees exactly what the learned agent sees (the 15 x 15 closeness image and
the navigation vector, eq 3.28-3.30) and nothing else:

    w = sum_i c_i^2 d_i            over the rays i within ``cone_deg`` of the body x axis (the heading,
                                   which the controller keeps along the path)
    l = (w . n, w . b)             the obstacle direction on the waypoint's n/b plane (n, b from o_n, in the
                                   body frame)
    a = -unit(l) * clip(gain * max_i c_i, 0, 1)

Straight ahead (|l| < 0.05 |w|) the push defaults to +n, so a sphere dead ahead is not a stalemate.
No obstacle in the cone: a = 0, the controller returns to the path.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from quadjax.sim import lidar as qlidar


def reactive_action(
    lidar: jax.Array, nav: jax.Array, gain: float = 2.5, cone_deg: float = 70.0, power: float = 2.0
) -> jax.Array:
    """One observation's action: ``lidar`` closeness image and ``nav`` vector (`quadjax.env.spaces`) -> a in
    [-1, 1]^2."""
    dirs = jnp.asarray(qlidar.ray_directions_body())  # (15, 15, 3)
    ahead = dirs[..., 0] >= np.cos(np.deg2rad(cone_deg))
    c = jnp.where(ahead, lidar, 0.0)
    w = jnp.sum((c**power)[..., None] * dirs, axis=(0, 1))
    n_body, b_body = nav[3:6], nav[6:9]
    lateral = jnp.stack([w @ n_body, w @ b_body])
    size = jnp.linalg.norm(lateral)
    dead_ahead = size < 0.05 * jnp.linalg.norm(w)
    away = jnp.where(dead_ahead, jnp.array([-1.0, 0.0]), lateral / jnp.maximum(size, 1e-9))
    strength = jnp.clip(gain * jnp.max(c), 0.0, 1.0)
    return jnp.clip(-away * strength, -1.0, 1.0)


def reactive_policy(obs: dict[str, jax.Array], key: jax.Array) -> jax.Array:
    """`quadjax.evaluation.episodes.PolicyFn` over a batch of observations."""
    del key
    return jax.vmap(reactive_action)(obs["lidar"], obs["nav"])
