"""PointNet LiDAR encoder (quadjax/agents/pointnet.py, thesis 5.2) and the encoder registry."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from flax import linen as nn

from quadjax import registry
from quadjax.agents.networks import example_obs, param_count
from quadjax.agents.pointnet import PointNetEncoder, scan_to_points
from quadjax.sim import lidar as qlidar
from quadjax.training import ppo
from quadjax.training.config import ConfigError, TrainConfig, from_dict

ENC = PointNetEncoder(point_features=(16, 32), dense_features=8)
RNG = np.random.default_rng(0)


def _cloud(n: int = 40):
    points = jnp.asarray(RNG.normal(size=(3, n, 4)), jnp.float32)
    mask = jnp.asarray(RNG.random((3, n)) < 0.6)
    return points, mask


PARAMS = ENC.init(jax.random.PRNGKey(0), None, *_cloud())
encode = jax.jit(lambda p, m: ENC.apply(PARAMS, None, p, m))


def test_scan_to_points_inverts_the_closeness_of_eq_3_30():
    """A return at distance d along ray k: closeness 1 - d / d_max, point (d / d_max) u_k; misses are masked."""
    dist = RNG.uniform(1.0, 30.0, size=(qlidar.NUM_ELEVATION, qlidar.NUM_AZIMUTH))
    dist[RNG.random(dist.shape) < 0.3] = np.inf
    image = np.asarray(qlidar.closeness(jnp.asarray(dist, jnp.float32), 25.0))
    points, mask = map(np.asarray, scan_to_points(jnp.asarray(image)))
    hit = np.isfinite(dist) & (dist < 25.0)
    np.testing.assert_array_equal(mask, hit.ravel())
    u = qlidar.ray_directions_body().reshape(-1, 3)
    expected = (dist.ravel() / 25.0)[:, None] * u
    np.testing.assert_allclose(points[mask, :3], expected[mask], atol=1e-5)
    np.testing.assert_allclose(points[:, 3], image.ravel(), atol=0)


def test_features_are_invariant_to_the_order_of_the_points():
    points, mask = _cloud()
    perm = RNG.permutation(points.shape[1])
    np.testing.assert_allclose(np.asarray(encode(points, mask)), np.asarray(encode(points[:, perm], mask[:, perm])),
                               rtol=1e-6, atol=1e-6)


def test_masked_points_are_ignored_and_an_empty_scan_gives_the_bias_features():
    points, mask = _cloud()
    moved = jnp.where(mask[..., None], points, 1e3 * jnp.ones_like(points))  # garbage where masked
    np.testing.assert_array_equal(np.asarray(encode(points, mask)), np.asarray(encode(moved, mask)))
    # Dropping a masked point from the cloud changes nothing either; dropping a valid one may.
    k = int(np.argmin(np.asarray(mask[0])))
    keep = np.arange(points.shape[1]) != k
    dropped = np.asarray(encode(points[:, keep], mask[:, keep]))[0]
    np.testing.assert_allclose(np.asarray(encode(points, mask))[0], dropped, atol=1e-6)
    empty = np.asarray(encode(points, jnp.zeros_like(mask)))
    bias = np.asarray(PARAMS["params"]["dense"]["bias"])
    np.testing.assert_allclose(empty, np.maximum(bias, 0.0)[None].repeat(3, 0), atol=1e-6)  # relu(W 0 + b)


def test_the_max_pool_is_a_max_over_points_of_a_shared_mlp():
    """NumPy reference of the per-point MLP and the masked max."""
    points, mask = _cloud(12)
    p = PARAMS["params"]
    x = np.asarray(points, np.float64)
    for i in range(2):
        x = np.maximum(x @ np.asarray(p[f"point_{i}"]["kernel"]) + np.asarray(p[f"point_{i}"]["bias"]), 0.0)
    pooled = np.where(np.asarray(mask)[..., None], x, -np.inf).max(axis=1)
    ref = np.maximum(pooled @ np.asarray(p["dense"]["kernel"]) + np.asarray(p["dense"]["bias"]), 0.0)
    np.testing.assert_allclose(np.asarray(encode(points, mask)), ref, rtol=1e-5, atol=1e-5)


def test_registry_selects_the_encoder_and_a_budget_option_matches_the_thesis_cnn():
    def encoder_params(config):
        params = ppo.make_network(config).init(jax.random.PRNGKey(0), example_obs((1,)))["params"]
        return {k: v for k, v in params.items() if "encoder" in k}

    cnn = encoder_params(TrainConfig().validate())
    small = encoder_params(TrainConfig(encoder="pointnet", encoder_options={"point_features": [16, 32]}).validate())
    assert set(small["encoder"]) == {"point_0", "point_1", "dense"}
    assert abs(param_count(small) - param_count(cnn)) <= 0.25 * param_count(cnn)  # 1,680 vs 2,106
    assert registry.resolve(registry.ENCODERS, "pointnet") is PointNetEncoder
    with pytest.raises(ConfigError, match="encoder_options.*unknown option"):
        from_dict({"encoder": "pointnet", "encoder_options": {"width": 3}})
    with pytest.raises(ConfigError, match="encoder = 'resnet'"):
        from_dict({"encoder": "resnet"})


def test_a_pointnet_run_directory_loads_as_an_evaluation_policy(tmp_path):
    """What evaluate.py --policy RUN_DIR does with a pointnet run: the config in the policy file rebuilds the
    encoder, and the loaded policy's actions are the network's (clipped) means on real observations."""
    from quadjax.policies import load_policy_fn
    from quadjax.training import checkpoint as ckpt
    from quadjax.training.normalization import normalize_obs, obs_norm_init

    config = TrainConfig(encoder="pointnet", encoder_options={"point_features": [8, 16]}, log_std_init=-1.0).validate()
    network = ppo.make_network(config)
    params = network.init(jax.random.PRNGKey(3), example_obs((1,)))
    params = jax.tree.map(lambda x: x + 0.3 * jax.random.normal(jax.random.PRNGKey(4), x.shape), params)
    run = tmp_path / "pointnet_run"
    run.mkdir()
    ckpt.save_policy(run / ckpt.POLICY_FILE, config, params, obs_norm_init(), update=1, agent_steps=1)
    _, policy = load_policy_fn(str(run))
    image = RNG.random((5, qlidar.NUM_ELEVATION, qlidar.NUM_AZIMUTH)) * (RNG.random((5, 15, 15)) < 0.5)
    obs = {"lidar": jnp.asarray(image, jnp.float32), "nav": jnp.asarray(RNG.normal(size=(5, 12)), jnp.float32)}
    mean, _, _ = network.apply(params, normalize_obs(obs_norm_init(), obs, config.obs_norm, config.obs_clip))
    np.testing.assert_allclose(np.asarray(policy(obs, jax.random.PRNGKey(0))), np.clip(np.asarray(mean), -1, 1),
                               rtol=1e-6, atol=1e-6)
    assert "point_0" in params["params"]["encoder"]


class MeanPool(nn.Module):
    """README's third-party encoder: row means of the scan, then a Dense layer."""

    dense_features: int = 32

    @nn.compact
    def __call__(self, lidar):
        return nn.relu(nn.Dense(self.dense_features)(lidar.mean(axis=-1)))


def test_a_third_party_encoder_needs_one_module_and_one_registry_line(monkeypatch):
    monkeypatch.setitem(registry.ENCODERS, "meanpool", "test_pointnet:MeanPool")
    config = from_dict({"encoder": "meanpool", "encoder_options": {"dense_features": 16}})
    params = ppo.make_network(config).init(jax.random.PRNGKey(0), example_obs((1,)))["params"]
    assert params["encoder"]["Dense_0"]["kernel"].shape == (qlidar.NUM_ELEVATION, 16)
    with pytest.raises(ConfigError, match="allowed: dense_features"):
        from_dict({"encoder": "meanpool", "encoder_options": {"width": 16}})
