"""Policy network (thesis 3.3.3, Table 3.5; ERRATA "Action, observation"): size, shapes, circular padding."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from flax import linen as nn

from quadjax.agents.networks import ActorCritic, LidarEncoder, StridedConv, circular_pad, example_obs, param_count


def _init(net: nn.Module, obs):
    """The module's parameters, initialised by one compiled program (op by op, the init compiles dozens of
    small programs: most of this file's time on an empty compilation cache)."""
    return jax.jit(net.init)(jax.random.PRNGKey(0), obs)


def _param_shapes(net: nn.Module, obs):
    """The parameters' shapes alone (`jax.eval_shape`: nothing is compiled)."""
    return jax.eval_shape(net.init, jax.random.PRNGKey(0), obs)


def numpy_circular_conv(image: np.ndarray, kernel: np.ndarray, bias: float, stride: int, wrap_rows: bool):
    """Reference: PyTorch Conv2d(1, 1, k, stride, padding=k // 2, padding_mode="circular"), by loops."""
    k = kernel.shape[0]
    p = k // 2
    h, w = image.shape
    out_h, out_w = (h + 2 * p - k) // stride + 1, (w + 2 * p - k) // stride + 1
    out = np.zeros((out_h, out_w))
    for a in range(out_h):
        for b in range(out_w):
            acc = bias
            for i in range(k):
                for j in range(k):
                    r = a * stride + i - p
                    c = (b * stride + j - p) % w  # azimuth always wraps
                    if wrap_rows:
                        r %= h
                    elif not 0 <= r < h:
                        continue
                    acc += kernel[i, j] * image[r, c]
            out[a, b] = acc
    return out


def test_thesis_network_has_34399_parameters():
    # ERRATA: conv (26) + Linear(64->32) (2080) + actor 44-128-64-32-2 (16162) + critic (16129) + log-std (2)
    params = _param_shapes(ActorCritic(), example_obs((1,)))
    assert param_count(params) == 34_399


@pytest.mark.parametrize(
    ("kwargs", "expected"),
    [
        ({"encoder_features": 0}, 26 + 2 * (76 * 128 + 128) + 2 * (128 * 64 + 64 + 64 * 32 + 32) + 66 + 33 + 2),
        ({"share_encoder": False}, 34_399 + 26 + 2080),
        ({"actor_hidden": (64,), "critic_hidden": (64,)}, 26 + 2080 + (44 * 64 + 64) * 2 + 130 + 65 + 2),
        # two conv layers: 15 -> 8 -> 4 (x 8 channels = 128 features) -> Linear(128 -> 32)
        ({"conv_features": (4, 8)}, (25 * 4 + 4) + (25 * 4 * 8 + 8) + (128 * 32 + 32) + 16162 + 16129 + 2),
    ],
)
def test_configurable_sizes(kwargs, expected):
    assert param_count(_param_shapes(ActorCritic(**kwargs), example_obs((1,)))) == expected


@pytest.mark.parametrize("batch", [(), (3,), (2, 5)])
def test_output_shapes_for_any_batch_shape(batch):
    net = ActorCritic()
    params = _init(net, example_obs((1,)))
    obs = {
        "lidar": jax.random.uniform(jax.random.PRNGKey(1), (*batch, 15, 15)),
        "nav": jax.random.normal(jax.random.PRNGKey(2), (*batch, 12)),
    }
    mean, log_std, value = jax.jit(net.apply)(params, obs)
    assert mean.shape == (*batch, 2) and log_std.shape == (2,) and value.shape == batch
    assert np.all(np.abs(np.asarray(mean)) < 0.5)  # policy head starts small (orthogonal gain 0.01)
    np.testing.assert_array_equal(np.asarray(log_std), 0.0)


@pytest.mark.parametrize(("c_in", "features", "as_matmul"), [(2, 3, False), (4, 1, False), (1, 1, True)])
def test_strided_conv_equals_flax_conv(c_in, features, as_matmul):
    x = jax.random.normal(jax.random.PRNGKey(0), (3, 19, 19, c_in))
    conv = StridedConv(features, 5, 2, as_matmul=as_matmul)
    params = conv.init(jax.random.PRNGKey(1), x)
    ref = nn.Conv(features, (5, 5), strides=(2, 2), padding="VALID").apply(params, x)
    np.testing.assert_allclose(np.asarray(conv.apply(params, x)), np.asarray(ref), atol=1e-5)


@pytest.mark.parametrize("wrap_rows", [True, False])
def test_encoder_conv_matches_numpy_circular_conv(wrap_rows):
    """The encoder's conv is PyTorch's circular Conv2d(1, 1, 5, stride 2, padding 2): 15 x 15 -> 8 x 8."""
    enc = LidarEncoder(wrap_elevation=wrap_rows, dense_features=0)
    image = np.asarray(jax.random.uniform(jax.random.PRNGKey(3), (15, 15)))
    params = _init(enc, jnp.asarray(image))
    params = jax.tree.map(lambda x: x, params)
    params["params"]["conv_0"]["bias"] = jnp.asarray([0.3])
    kernel = np.asarray(params["params"]["conv_0"]["kernel"])[:, :, 0, 0]
    out = np.asarray(enc.apply(params, jnp.asarray(image))).reshape(8, 8)
    ref = numpy_circular_conv(image, kernel, 0.3, 2, wrap_rows)
    np.testing.assert_allclose(out, ref, atol=1e-5)


def _conv_only(stride: int = 2, wrap_rows: bool = True):
    enc = LidarEncoder(stride=stride, wrap_elevation=wrap_rows, dense_features=0)
    params = _init(enc, jnp.zeros((15, 15)))
    params["params"]["conv_0"]["kernel"] = jnp.ones((5, 5, 1, 1))  # every tap sees its pixel

    def apply(image):
        side = 8 if stride == 2 else 15
        return np.asarray(enc.apply(params, jnp.asarray(image, jnp.float32))).reshape(side, side)

    return apply


def test_azimuth_wraps_column_0_reaches_last_output_column():
    """Output column 7 is centred on azimuth column 14; its window 12..16 reaches column 0 only by wrapping."""
    conv = _conv_only()
    image = np.zeros((15, 15))
    image[7, 0] = 1.0
    out = conv(image)
    assert out[3, 7] > 0.5 and out[3, 0] > 0.5  # seen at both ends of the azimuth axis
    image = np.zeros((15, 15))
    image[7, 7] = 1.0  # the middle column is not seen at the edges
    assert conv(image)[3, 7] == 0.0 and conv(image)[3, 0] == 0.0


def test_elevation_wraps_by_default_and_can_be_zero_padded():
    image = np.zeros((15, 15))
    image[0, 7] = 1.0  # lowest elevation row
    assert _conv_only(wrap_rows=True)(image)[7, 3] > 0.5  # reaches the top output row by wrapping
    assert _conv_only(wrap_rows=False)(image)[7, 3] == 0.0


def test_rotating_the_scan_in_azimuth_rotates_the_features():
    """A yaw of 2 columns (48 deg) shifts the stride-2 feature map by one column -- including the windows that
    cross the +-180 deg seam, which match only with circular padding. (A 1-column roll is not an exact
    symmetry of a stride-2 conv on 15 columns; with stride 1 it is, shown below.)"""
    image = np.asarray(jax.random.uniform(jax.random.PRNGKey(5), (15, 15)))
    conv = _conv_only()
    out, rolled = conv(image), conv(np.roll(image, 2, axis=1))
    np.testing.assert_allclose(rolled[:, 1:], out[:, :-1], atol=1e-5)
    conv1 = _conv_only(stride=1)
    np.testing.assert_allclose(conv1(np.roll(image, 1, axis=1)), np.roll(conv1(image), 1, axis=1), atol=1e-5)


def test_zero_padding_would_break_the_rotation_test():
    """Control for the test above: a zero-padded conv fails the same seam comparison."""
    image = np.asarray(jax.random.uniform(jax.random.PRNGKey(5), (15, 15)))
    padded = np.pad(image, 2)  # zeros
    kernel = np.ones((5, 5))

    def valid(img):
        return np.array([[np.sum(img[2 * a : 2 * a + 5, 2 * b : 2 * b + 5] * kernel) for b in range(8)]
                         for a in range(8)])

    out, rolled = valid(padded), valid(np.pad(np.roll(image, 2, axis=1), 2))
    assert not np.allclose(rolled[:, 1:], out[:, :-1], atol=1e-5)


def test_circular_pad_layout():
    x = jnp.arange(15 * 15, dtype=jnp.float32).reshape(1, 15, 15, 1)
    p = np.asarray(circular_pad(x, 2))[0, :, :, 0]
    assert p.shape == (19, 19)
    np.testing.assert_array_equal(p[2:-2, 0], np.asarray(x)[0, :, 13, 0])  # left pad = last columns
    np.testing.assert_array_equal(p[0, 2:-2], np.asarray(x)[0, 13, :, 0])  # top pad = last rows


def test_gradients_reach_every_parameter():
    net = ActorCritic()
    obs = {
        "lidar": jax.random.uniform(jax.random.PRNGKey(1), (4, 15, 15)),
        "nav": jax.random.normal(jax.random.PRNGKey(2), (4, 12)),
    }
    params = _init(net, obs)

    def loss(p):
        mean, log_std, value = net.apply(p, obs)
        return jnp.sum(mean) + jnp.sum(value) + jnp.sum(log_std)

    grads = jax.jit(jax.grad(loss))(params)
    for path, g in jax.tree_util.tree_flatten_with_path(grads)[0]:
        assert np.any(np.asarray(g) != 0.0), jax.tree_util.keystr(path)


VMAPPED_INIT = """
import jax, jax.numpy as jnp, numpy as np
from quadjax.agents.networks import orthogonal
init = orthogonal(np.sqrt(2.0))
def three(key):  # three independent QRs per seed: deadlocks with flax's initializer on a 2-thread CPU pool
    return [init(k, (64, 64)) for k in jax.random.split(key, 3)]
keys = jax.random.split(jax.random.PRNGKey(0), 2)
for _ in range(10):
    batched = jax.jit(jax.vmap(three))(keys)
nested = jax.jit(jax.vmap(jax.vmap(three)))(keys[None])
for i in range(2):
    for a, b, c in zip(batched, three(keys[i]), nested):
        assert np.array_equal(np.asarray(a[i]), np.asarray(b)) and np.array_equal(np.asarray(c[0, i]), np.asarray(b))
        q = np.asarray(b, np.float64) / np.sqrt(2.0)
        assert np.allclose(q.T @ q, np.eye(64), atol=1e-5)
print("OK")
"""


def test_orthogonal_init_under_vmap_finishes_and_equals_seed_by_seed():
    """Several seeds initialised at once (``jax.vmap(make_train(config, env))(keys)``) must neither hang (jaxlib's
    batched CPU QR deadlocks when two run at once; run in a subprocess so a regression fails, not hangs) nor
    change the weights: each seed's are bit-identical to its own initialisation, and orthogonal."""
    import os
    import subprocess
    import sys

    env = {**os.environ}
    env.pop("XLA_FLAGS", None)
    result = subprocess.run([sys.executable, "-c", VMAPPED_INIT], capture_output=True, text=True, timeout=120,
                            env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "OK" in result.stdout
