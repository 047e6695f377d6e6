"""3-vector arithmetic written out by component (docs/performance.md).

Under vmap a batch of 3-vectors is an (N, 3) array, and ``jnp.dot``, ``jnp.sum(..., -1)`` or ``jnp.linalg.norm``
over its last axis is a reduction: XLA:CPU makes each reduction the root of its own loop (a separate thunk,
a few microseconds each even for 64 rows), while the same sums written as ``a[0] * b[0] + a[1] * b[1] + ...``
are elementwise and fuse with what surrounds them. These helpers take arrays whose *last* axis has 3 entries.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def dot(a: jax.Array, b: jax.Array) -> jax.Array:
    """a . b over the last axis (3 entries)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def norm(v: jax.Array) -> jax.Array:
    """|v| over the last axis (3 entries)."""
    return jnp.sqrt(dot(v, v))


def cross(a: jax.Array, b: jax.Array) -> jax.Array:
    """a x b over the last axis (3 entries)."""
    return jnp.stack(
        [a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
         a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)
