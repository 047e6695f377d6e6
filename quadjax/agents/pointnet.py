"""PointNet LiDAR encoder (thesis 5.2, further work; Qi et al. 2017): the scan as a body-frame point cloud.

The closeness image c (eq 3.30) is turned back into the returns it came from: ray k with closeness c_k > 0
hit something at range (1 - c_k) d_max along its body-frame direction u_k, so its point, in units of the
LiDAR range, is p_k = (1 - c_k) u_k. A ray that hit nothing (c_k = 0) is *masked*: it carries no point.
Each point (p_k, c_k) goes through the same MLP (shared weights), and a max-pool over the unmasked points
gives a feature vector that does not depend on the order of the points, nor on how many rays missed
(Qi et al.'s symmetric function); an optional Dense + ReLU follows, as after the thesis's CNN. A scan with no
return at all gives the zero vector before that layer.

Selected with ``encoder: pointnet`` (`quadjax.registry.ENCODERS`); ``encoder_options`` set its fields, e.g.
``{point_features: [16, 32]}`` (about the thesis CNN encoder's parameter count, see the tests).
"""

from __future__ import annotations

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np
from flax import linen as nn

from quadjax.agents.networks import orthogonal
from quadjax.sim.lidar import ray_directions_body


def scan_to_points(lidar: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(points (..., K, 4) = [(1 - c) u, c], mask (..., K)) of closeness images (..., rows, cols)."""
    dirs = jnp.asarray(ray_directions_body()).reshape(-1, 3)  # (K, 3), K = rows x cols
    c = lidar.reshape((*lidar.shape[:-2], -1))[..., None]  # (..., K, 1)
    points = jnp.concatenate([(1.0 - c) * dirs, c], axis=-1)
    return points, c[..., 0] > 0.0


class PointNetEncoder(nn.Module):
    """Shared per-point MLP (``point_features`` widths, ReLU) + masked max-pool (+ Dense ``dense_features``)."""

    point_features: Sequence[int] = (32, 64)
    dense_features: int = 32

    def encode_points(self, points: jax.Array, mask: jax.Array) -> jax.Array:
        """Features of point clouds ``points (..., K, D)`` with validity ``mask (..., K)``: symmetric in K."""
        x = points
        for i, width in enumerate(self.point_features):
            x = nn.relu(nn.Dense(width, kernel_init=orthogonal(np.sqrt(2.0)), name=f"point_{i}")(x))
        pooled = jnp.max(jnp.where(mask[..., None], x, -jnp.inf), axis=-2)
        pooled = jnp.where(jnp.any(mask, axis=-1)[..., None], pooled, 0.0)
        if self.dense_features > 0:
            pooled = nn.relu(nn.Dense(self.dense_features, kernel_init=orthogonal(np.sqrt(2.0)), name="dense")(pooled))
        return pooled

    @nn.compact
    def __call__(self, lidar: jax.Array, points: jax.Array | None = None, mask: jax.Array | None = None):
        """LiDAR images (..., rows, cols) -> features (..., F); or given ``points``/``mask``, those clouds."""
        if points is None:
            points, mask = scan_to_points(lidar)
        return self.encode_points(points, mask)
