"""Actor-critic policy network (thesis 3.3.3, Figures 3.3 and 3.5, Table 3.5; ERRATA "Action, observation").

The thesis network, which is the default here:

    LiDAR (15 x 15 closeness) -> Conv(1 -> 1, 5 x 5, stride 2, circular padding 2) -> 8 x 8 -> flatten
                              -> Linear(64 -> 32) + ReLU                       (ERRATA: in the original)
    concat(lidar features, 12 navigation values) = 44 features, shared by
      actor:  tanh MLP [128, 64, 32] -> Linear(2)  (action mean)  + a state-independent log-std (2)
      critic: tanh MLP [128, 64, 32] -> Linear(1)  (value)

which has 34,399 parameters, as the original Stable-Baselines3 policy (shared feature extractor).

Circular padding: the 15 columns of the scan are azimuths -180 + 24 k deg, so column 0 and column 14 are
neighbours and the padding must wrap them. PyTorch's ``padding_mode="circular"`` (what the original used)
wraps *both* axes, so the rows (elevations -90 ... +90 deg) also wrap by default; ``wrap_elevation=False``
zero-pads the rows instead, which is the physically sensible choice researchers may want to try.

Everything is a configurable attribute (conv channels and layers, encoder width, MLP widths, activation) so
larger encoders can be tried; all inputs may carry any number of leading batch dimensions.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import linen as nn

from quadjax.env.actions.offset import ACTION_DIM
from quadjax.env.spaces import CRITIC_SPHERE_FEATURES, Box, zeros_obs

ACTIVATIONS: dict[str, Callable[[jax.Array], jax.Array]] = {
    "tanh": jnp.tanh,
    "relu": nn.relu,
    "elu": nn.elu,
    "gelu": nn.gelu,
    "silu": nn.silu,
}


def orthogonal(scale: float) -> nn.initializers.Initializer:
    """Orthogonal weights with gain ``scale`` (the Stable-Baselines3 / PureJaxRL initialisation).

    Flax's initializer (QR of a Gaussian matrix) with one change: under ``vmap`` (several seeds initialised
    at once, e.g. ``jax.vmap(make_train(config, env))(keys)``) the QR factorisations run one seed after another
    (``lax.map``) instead of as one batched LAPACK call. On CPU, jaxlib 0.10.2's batched QR splits its batch
    over the intra-op thread pool and waits for it; two such QRs running concurrently on a 2-thread pool
    wait for each other forever (three vmapped 64 x 64 QRs in one jit reproduce it). Sequential QRs give the
    same matrices, bit for bit, as initialising each seed alone, and cost nothing measurable.
    """
    base = nn.initializers.orthogonal(scale)

    def init(key: jax.Array, shape, dtype=jnp.float32) -> jax.Array:
        @jax.custom_batching.custom_vmap
        def one(k):
            return base(k, shape, dtype)

        @one.def_vmap
        def _seed_by_seed(axis_size, in_batched, k):
            del axis_size
            if not in_batched[0]:
                return one(k), False
            return jax.lax.map(one, k), True

        return one(key)

    return init


def circular_pad(x: jax.Array, pad: int, wrap_rows: bool = True) -> jax.Array:
    """Pad a ``(batch, rows, cols, channels)`` image by ``pad`` on each side of rows and columns.

    Columns (azimuth) always wrap around; rows (elevation) wrap when ``wrap_rows`` (as PyTorch's
    ``padding_mode="circular"``), otherwise they are zero-padded.
    """
    x = jnp.pad(x, ((0, 0), (0, 0), (pad, pad), (0, 0)), mode="wrap")
    return jnp.pad(x, ((0, 0), (pad, pad), (0, 0), (0, 0)), mode="wrap" if wrap_rows else "constant")


def tap_selection(height: int, width: int, k: int, s: int) -> np.ndarray:
    """(k k, height width, rows cols) 0/1 matrices: entry [t, p, q] = 1 where kernel tap t = (i, j) reads
    input pixel p for output pixel q of a VALID, stride-s conv (`StridedConv.as_matmul`)."""
    rows, cols = (height - k) // s + 1, (width - k) // s + 1
    select = np.zeros((k * k, height * width, rows * cols), np.float32)
    for i in range(k):
        for j in range(k):
            for r in range(rows):
                for c in range(cols):
                    select[i * k + j, (s * r + i) * width + s * c + j, r * cols + c] = 1.0
    return select


class StridedConv(nn.Module):
    """VALID 2-D convolution, computed as a sum of ``kernel_size**2`` strided slices times the kernel taps.

    Same result (and parameter layout ``kernel (k, k, C_in, C_out)``, ``bias (C_out,)``) as
    ``nn.Conv(padding="VALID")``, but on CPU several times faster for these tiny single-channel images: XLA
    fuses the sum into one pass instead of running a generic convolution (or materialising im2col patches).
    """

    features: int
    kernel_size: int = 5
    stride: int = 2
    # One input and one output channel only: the conv as one matmul, x (B, H W) @ W (H W, rows cols) with W =
    # sum over taps of kernel tap x a fixed 0/1 tap-selection matrix. The same linear map (to float32
    # rounding); on CPU a large batch (the K scans of a LiDAR history) runs several times faster this way.
    as_matmul: bool = False

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        k, s = self.kernel_size, self.stride
        c_in = x.shape[-1]
        kernel = self.param("kernel", orthogonal(np.sqrt(2.0)), (k, k, c_in, self.features))
        bias = self.param("bias", nn.initializers.zeros, (self.features,))
        rows = (x.shape[1] - k) // s + 1
        cols = (x.shape[2] - k) // s + 1
        if self.as_matmul and c_in == 1 and self.features == 1:
            select = tap_selection(x.shape[1], x.shape[2], k, s)  # (k k, H W, rows cols), a constant
            weights = jnp.tensordot(kernel.reshape(k * k), select, axes=1)
            out = x.reshape((x.shape[0], -1)) @ weights + bias[0]
            return out.reshape((x.shape[0], rows, cols, 1))
        out = bias
        for i in range(k):
            for j in range(k):
                tap = x[:, i : i + s * (rows - 1) + 1 : s, j : j + s * (cols - 1) + 1 : s, :]
                if c_in == 1 and self.features == 1:
                    out = out + tap * kernel[i, j, 0, 0]
                else:
                    out = out + tap @ kernel[i, j]
        return out


class LidarEncoder(nn.Module):
    """Circular-padded conv stack on the LiDAR image, flattened, optionally followed by Linear + ReLU.

    ``conv_features`` lists the output channels of each conv layer (thesis: one layer, one channel); layers
    after the first are preceded by ``conv_activation``. ``dense_features = 0`` skips the dense layer (the
    thesis text's network, 64 LiDAR features); the ERRATA default 32 is the original code's.
    """

    conv_features: Sequence[int] = (1,)
    kernel_size: int = 5
    stride: int = 2
    wrap_elevation: bool = True
    conv_activation: str = "relu"
    dense_features: int = 32

    @nn.compact
    def __call__(self, lidar: jax.Array, past: jax.Array | None = None) -> jax.Array:
        """``lidar`` (..., rows, cols); ``past`` (..., K - 1, rows, cols), the LiDAR history of
        `quadjax.env.EnvParams.lidar_history`: every scan goes through the same conv stack (one scan at a
        time: on CPU the single-channel conv is one fused pass, several input channels cost 4x more), and the
        dense layer reads the K scans' conv features side by side (current scan first)."""
        batch_shape = lidar.shape[:-2]
        x = lidar.reshape((-1, *lidar.shape[-2:], 1))
        frames = 1
        if past is not None:
            frames = 1 + past.shape[-3]
            past = past.reshape((-1, *past.shape[-3:]))  # (B, K - 1, rows, cols)
            x = jnp.concatenate([x[:, None, :, :, 0], past], axis=1).reshape((-1, *lidar.shape[-2:], 1))
        for i, features in enumerate(self.conv_features):
            if i > 0:
                x = ACTIVATIONS[self.conv_activation](x)
            x = circular_pad(x, self.kernel_size // 2, self.wrap_elevation)
            x = StridedConv(features, self.kernel_size, self.stride, as_matmul=frames > 1, name=f"conv_{i}")(x)
        x = x.reshape((x.shape[0] // frames, -1))  # (B, K * conv features): scan k's features in block k
        if self.dense_features > 0:
            x = nn.relu(
                nn.Dense(self.dense_features, kernel_init=orthogonal(np.sqrt(2.0)), name="dense")(x)
            )
        return x.reshape((*batch_shape, x.shape[-1]))


class MLP(nn.Module):
    """Hidden layers with ``activation``, then a linear head (initial gain ``out_scale``)."""

    hidden: Sequence[int]
    out_features: int
    out_scale: float
    activation: str = "tanh"

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        act = ACTIVATIONS[self.activation]
        for i, width in enumerate(self.hidden):
            x = act(nn.Dense(width, kernel_init=orthogonal(np.sqrt(2.0)), name=f"hidden_{i}")(x))
        return nn.Dense(self.out_features, kernel_init=orthogonal(self.out_scale), name="head")(x)


class ActorCritic(nn.Module):
    """Gaussian actor and value critic on ``{"lidar": (..., NUM_ELEVATION, NUM_AZIMUTH), "nav": (..., NAV_DIM)}``
    observations (`quadjax.env.spaces`), plus ``"lidar_past"`` (..., K - 1, NUM_ELEVATION, NUM_AZIMUTH) with a
    LiDAR history (each scan through the cnn encoder's conv, the features side by side) and
    ``"critic_spheres"`` (..., N, 5) for a privileged critic (flattened into the value network's input only;
    the actor never reads it).

    Returns ``(action_mean (..., action_dim), log_std (action_dim,), value (...))``. The log-std is a free,
    state-independent parameter (Stable-Baselines3's ``DiagGaussianDistribution``). With
    ``share_encoder`` (the SB3 default) actor and critic read the same LiDAR features.
    """

    conv_features: Sequence[int] = (1,)
    kernel_size: int = 5
    stride: int = 2
    wrap_elevation: bool = True
    conv_activation: str = "relu"
    encoder_features: int = 32
    share_encoder: bool = True
    actor_hidden: Sequence[int] = (128, 64, 32)
    critic_hidden: Sequence[int] = (128, 64, 32)
    activation: str = "tanh"
    action_dim: int = ACTION_DIM
    log_std_init: float = 0.0
    encoder: str = "cnn"  # `quadjax.registry.ENCODERS` name
    # privileged critic: the value network's input also holds this many spheres (`quadjax.env.critic_spheres`);
    # an observation without ``"critic_spheres"`` (the thesis's, at evaluation) gives it zeros instead: the
    # actor never reads them, so the policy's actions are exact, only the value is not meaningful then
    critic_spheres: int = 0
    encoder_options: tuple[tuple[str, Any], ...] = ()  # (field, value) pairs of the selected encoder

    def _encoder(self, name: str) -> nn.Module:
        from quadjax import registry

        cls = registry.resolve(registry.ENCODERS, self.encoder)
        fields = registry.option_names(cls)
        options = {"dense_features": self.encoder_features} if "dense_features" in fields else {}
        if self.encoder == "cnn":  # the thesis encoder keeps its own config fields
            options |= dict(conv_features=tuple(self.conv_features), kernel_size=self.kernel_size,
                            stride=self.stride, wrap_elevation=self.wrap_elevation,
                            conv_activation=self.conv_activation)
        options |= dict(self.encoder_options)
        return cls(**options, name=name)

    def _encode(self, name: str, lidar: jax.Array, past: jax.Array | None) -> jax.Array:
        if past is None:
            return self._encoder(name)(lidar)
        if self.encoder != "cnn":
            raise ValueError(f"encoder = {self.encoder!r} does not take a LiDAR history (lidar_history > 1): "
                             "allowed with encoder 'cnn'")
        return self._encoder(name)(lidar, past)

    @nn.compact
    def __call__(self, obs: dict[str, jax.Array]) -> tuple[jax.Array, jax.Array, jax.Array]:
        lidar, nav, past = obs["lidar"], obs["nav"], obs.get("lidar_past")
        if self.share_encoder:
            features = self._encode("encoder", lidar, past)
            actor_in = critic_in = jnp.concatenate([features, nav], axis=-1)
        else:
            actor_in = jnp.concatenate([self._encode("actor_encoder", lidar, past), nav], axis=-1)
            critic_in = jnp.concatenate([self._encode("critic_encoder", lidar, past), nav], axis=-1)
        spheres = obs.get("critic_spheres")
        if spheres is None and self.critic_spheres > 0:
            spheres = jnp.zeros((*nav.shape[:-1], self.critic_spheres, CRITIC_SPHERE_FEATURES), nav.dtype)
        if spheres is not None:  # privileged critic: the value network alone reads the spheres
            critic_in = jnp.concatenate([critic_in, spheres.reshape((*spheres.shape[:-2], -1))], axis=-1)
        mean = MLP(tuple(self.actor_hidden), self.action_dim, 0.01, self.activation, name="actor")(actor_in)
        value = MLP(tuple(self.critic_hidden), 1, 1.0, self.activation, name="critic")(critic_in)[..., 0]
        log_std = self.param("log_std", nn.initializers.constant(self.log_std_init), (self.action_dim,))
        return mean, log_std, value


def example_obs(batch_shape: tuple[int, ...] = (), space: dict[str, Box] | None = None) -> dict[str, jax.Array]:
    """Zero observation of the declared observation space (default: the env's) for ``init``."""
    return zeros_obs(space, batch_shape)


def param_count(params) -> int:
    """Number of scalar parameters in a pytree."""
    return int(sum(np.prod(np.shape(x)) for x in jax.tree_util.tree_leaves(params)))
