"""Observation normalisation: running mean and variance of each observation entry (Chan et al.'s parallel
update), as Stable-Baselines3's ``VecNormalize``. The statistics belong to the training runner state and to
the checkpoint (PureJaxRL issue 21), never to the environment state.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from quadjax.env.spaces import zeros_obs

Obs = dict[str, jax.Array]


@struct.dataclass
class ObsNorm:
    """Running mean and (population) variance of each observation entry, over ``count`` samples."""

    mean: Obs
    var: Obs
    count: jax.Array  # float32 (); starts at 1e-4 like Stable-Baselines3's RunningMeanStd


def obs_norm_init(shapes: dict[str, tuple[int, ...]] | None = None) -> ObsNorm:
    obs = zeros_obs() if shapes is None else {k: jnp.zeros(s, jnp.float32) for k, s in shapes.items()}
    return ObsNorm(
        mean={k: jnp.zeros_like(v) for k, v in obs.items()},
        var={k: jnp.ones_like(v) for k, v in obs.items()},
        count=jnp.asarray(1e-4, jnp.float32),
    )


def obs_norm_update(norm: ObsNorm, batch: Obs, include: jax.Array | None = None) -> ObsNorm:
    """Merge a batch (leading axis = samples) into the running statistics (Chan et al. parallel update).

    ``include`` (bool per sample; static None: all) merges only those samples (none: the statistics stay)."""
    if include is None:
        n = jnp.asarray(jax.tree.leaves(batch)[0].shape[0], jnp.float32)
    else:
        n = jnp.sum(include.astype(jnp.float32))
    total = norm.count + n
    mean, var = {}, {}
    for k, x in batch.items():
        if include is None:
            b_mean = jnp.mean(x, axis=0)
            b_var = jnp.var(x, axis=0)
        else:
            w = include.reshape((-1,) + (1,) * (x.ndim - 1))
            b_mean = jnp.sum(jnp.where(w, x, 0.0), axis=0) / jnp.maximum(n, 1.0)
            b_var = jnp.sum(jnp.where(w, jnp.square(x - b_mean), 0.0), axis=0) / jnp.maximum(n, 1.0)
        delta = b_mean - norm.mean[k]
        mean[k] = norm.mean[k] + delta * (n / total)
        m2 = norm.var[k] * norm.count + b_var * n + jnp.square(delta) * (norm.count * n / total)
        var[k] = m2 / total
    return ObsNorm(mean=mean, var=var, count=total)


def normalize_obs(norm: ObsNorm, obs: Obs, mode: str, clip: float) -> Obs:
    """(x - mean) / sqrt(var + 1e-8), clipped to [-clip, clip], for the entries ``mode`` selects.

    ``mode``: "none", "nav" (navigation values only; the LiDAR closeness is already in [0, 1] and sparse) or
    "all". Works on any leading batch shape.
    """
    keys = {"none": (), "nav": ("nav",), "all": tuple(obs)}[mode]
    return {
        k: jnp.clip((x - norm.mean[k]) / jnp.sqrt(norm.var[k] + 1e-8), -clip, clip) if k in keys else x
        for k, x in obs.items()
    }
