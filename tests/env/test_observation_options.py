"""Observation options beyond the thesis (`quadjax.env.OBSERVATION_OPTIONS`): the LiDAR history
(`EnvParams.lidar_history`: the earlier scans in the observation, their encoder channels, the policy's history
reaching every evaluation env) and the privileged critic's spheres (`EnvParams.critic_spheres`).

For the history, the reference is the thesis env itself: flown with the same keys and actions it produces
the same scans, so the history env's ``"lidar_past"`` must be exactly the thesis env's ``"lidar"`` of
``stride``, ``2 stride``, ... agent steps before (the first scan before the episode has that many).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from lidar_reference import AZIMUTH_DEG, ELEVATION_DEG, np_rotation  # the LiDAR's NumPy geometry

from quadjax import env as qenv
from quadjax.agents.networks import LidarEncoder, example_obs
from quadjax.sim import lidar as qlidar
from quadjax.training import ppo, task
from quadjax.training.config import ConfigError, TrainConfig
from quadjax.worlds import scenarios as qscen

K, STRIDE = 3, 2
# A straight path past two spheres 6-20 m ahead: the scan changes at every agent step.
WORLD = qscen.fixed_spec([[0, 0, 0], [30, 0, 0], [60, 0, 0]], [[12.0, 6.0, 0.0], [22.0, -5.0, 2.0]], [2.0, 3.0], 0.0)
PLAIN = qenv.make(WORLD)
HIST = qenv.make(WORLD, lidar_history=K, lidar_history_stride=STRIDE)


def _fly(env, steps: int = 9, max_sim_steps: int | None = None):
    params = env.default_params if max_sim_steps is None else env.default_params.replace(max_sim_steps=max_sim_steps)
    key = jax.random.PRNGKey(5)
    obs, state = env.reset(key, params)
    step = jax.jit(env.step)
    out = [obs]
    for t in range(steps):
        action = jnp.asarray([0.8 * np.sin(0.7 * t), -0.5])
        obs, state, *_ = step(jax.random.fold_in(key, t), state, action, params)
        out.append(obs)
    return out


def test_history_frames_are_the_scans_stride_steps_apart_and_the_rest_unchanged():
    plain, hist = _fly(PLAIN), _fly(HIST)
    scans = [np.asarray(o["lidar"]) for o in plain]
    assert len({s.tobytes() for s in scans}) == len(scans)  # every scan differs: the check below can fail
    for t, (p, h) in enumerate(zip(plain, hist, strict=True)):
        assert "lidar_past" not in p
        np.testing.assert_array_equal(h["lidar"], p["lidar"])
        np.testing.assert_array_equal(h["nav"], p["nav"])
        expected = np.stack([scans[max(t - STRIDE * j, 0)] for j in range(1, K)])
        np.testing.assert_array_equal(np.asarray(h["lidar_past"]), expected)
    assert HIST.observation_shapes == {"lidar": (15, 15), "nav": (12,), "lidar_past": (K - 1, 15, 15)}
    assert PLAIN.observation_shapes == {"lidar": (15, 15), "nav": (12,)}
    _, state = PLAIN.reset(jax.random.PRNGKey(0), PLAIN.default_params)
    assert state.lidar_past is None  # the thesis env carries none of it


def test_auto_reset_restarts_the_history_from_the_new_first_scan():
    """max_sim_steps 20 (2 agent steps): every second step is a time-out and an auto-reset."""
    for t, obs in enumerate(_fly(HIST, steps=6, max_sim_steps=20)):
        since_reset = t % 2
        past = np.asarray(obs["lidar_past"])
        if since_reset == 0:  # a fresh episode: every earlier scan is its first
            np.testing.assert_array_equal(past, np.broadcast_to(np.asarray(obs["lidar"]), past.shape))


@pytest.mark.parametrize(("overrides", "field"), [
    ({"lidar_history": 0}, "lidar_history"),
    ({"lidar_history": 17}, "lidar_history"),
    ({"lidar_history": 2.5}, "lidar_history"),
    ({"lidar_history": 2, "lidar_history_stride": 0}, "lidar_history_stride"),
])
def test_bad_history_options_name_the_field(overrides, field):
    with pytest.raises(ValueError, match=field):
        qenv.make_params("intermediate", **overrides)


def test_the_encoder_convolves_every_scan_alike_and_the_dense_layer_reads_them_side_by_side():
    """Each earlier scan goes through the same conv as the current one (the thesis's single-channel conv);
    the conv features of the K scans are concatenated, current scan first, before the dense layer, so with
    the dense weights of the earlier scans zeroed the encoder is the single-scan encoder, and changing an
    earlier scan changes the features."""
    enc = LidarEncoder()
    rng = np.random.default_rng(0)
    scan = jnp.asarray(rng.random((4, 15, 15)), jnp.float32)
    past = jnp.asarray(rng.random((4, K - 1, 15, 15)), jnp.float32)
    params = enc.init(jax.random.PRNGKey(0), scan, past)
    assert params["params"]["conv_0"]["kernel"].shape == (5, 5, 1, 1)
    dense = params["params"]["dense"]["kernel"]
    assert dense.shape == (K * 64, 32)
    only_now = jax.tree.map(lambda x: x, params)
    only_now["params"]["dense"]["kernel"] = dense.at[64:].set(0.0)
    single = jax.tree.map(lambda x: x, params)
    single["params"]["dense"]["kernel"] = dense[:64]
    np.testing.assert_allclose(enc.apply(only_now, scan, past), enc.apply(single, scan), rtol=1e-6, atol=1e-6)
    conv_only = LidarEncoder(dense_features=0)
    conv_params = {"params": {"conv_0": params["params"]["conv_0"]}}
    features = np.asarray(conv_only.apply(conv_params, scan, past)).reshape(4, K, 64)
    for k, frame in enumerate([scan, past[:, 0], past[:, 1]]):
        np.testing.assert_allclose(features[:, k], np.asarray(conv_only.apply(conv_params, frame)), atol=1e-6)
    moved = enc.apply(params, scan, past.at[:, 1].set(0.0))
    assert np.max(np.abs(np.asarray(moved - enc.apply(params, scan, past)))) > 1e-3


def test_a_history_policy_trains_loads_and_is_given_its_history_at_evaluation(tmp_path):
    """The run's config carries the history; `load_policy_fn` hands it to evaluate.py's envs
    (`policy.env_options`), and the policy's actions are the network's on history observations."""
    from quadjax.policies import load_policy_fn
    from quadjax.training import checkpoint as ckpt
    from quadjax.training.normalization import normalize_obs, obs_norm_init

    overrides = {"lidar_history": K, "lidar_history_stride": STRIDE}
    config = TrainConfig(env_overrides=overrides, log_std_init=-1.0).validate()
    env = task.make_env(config)
    assert env.observation_shapes["lidar_past"] == (K - 1, 15, 15)
    network = ppo.make_network(config)
    params = network.init(jax.random.PRNGKey(3), example_obs((1,), env.observation_space))
    run = tmp_path / "history_run"
    run.mkdir()
    ckpt.save_policy(run / ckpt.POLICY_FILE, config, params, obs_norm_init(env.observation_shapes), update=1,
                     agent_steps=1)
    _, policy = load_policy_fn(str(run))
    assert policy.env_options == overrides
    obs = _fly(qenv.make("intermediate", **policy.env_options), steps=1)[-1]
    mean, _, _ = network.apply(params, normalize_obs(obs_norm_init(env.observation_shapes), obs, config.obs_norm,
                                                     config.obs_clip))
    np.testing.assert_allclose(np.asarray(policy(obs, jax.random.PRNGKey(0))), np.clip(np.asarray(mean), -1, 1),
                               rtol=1e-6, atol=1e-6)
    _, thesis_policy = load_policy_fn("offset")  # the packaged offset policy observes the thesis's single scan
    assert thesis_policy.env_options == {}
    # the shipped one: its action and controller kind travel with it
    assert load_policy_fn(None)[1].env_options == {"action": "spherical", "controller": "dob"}


def test_only_the_cnn_encoder_takes_a_history():
    with pytest.raises(ConfigError, match="encoder"):
        TrainConfig(encoder="pointnet", env_overrides={"lidar_history": 2}).validate()


def test_critic_spheres_are_the_nearest_surfaces_in_the_body_frame_against_numpy():
    """`quadjax.env.critic_spheres` against a brute-force NumPy sort of every sphere by surface distance."""
    env = qenv.make("expert", critic_spheres=8)
    for seed in range(3):
        obs, state = env.reset(jax.random.PRNGKey(seed), env.default_params)
        obs, state, *_ = jax.jit(env.step)(jax.random.PRNGKey(9), state, jnp.asarray([0.4, -0.3]),
                                           env.default_params)
        w = state.world
        c, r, m = np.asarray(w.centers, np.float64), np.asarray(w.radii, np.float64), np.asarray(w.mask)
        p, euler = np.asarray(state.quad[0:3], np.float64), np.asarray(state.quad[3:6], np.float64)
        phi, theta, psi = euler
        rz = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
        ry = np.array([[np.cos(theta), 0, np.sin(theta)], [0, 1, 0], [-np.sin(theta), 0, np.cos(theta)]])
        rx = np.array([[1, 0, 0], [0, np.cos(phi), -np.sin(phi)], [0, np.sin(phi), np.cos(phi)]])
        rot = rz @ ry @ rx  # body to world (eq 2.2)
        order = [i for i in np.argsort(np.linalg.norm(c - p, axis=1) - r) if m[i]][:8]
        expected = np.zeros((8, 5))
        for row, i in enumerate(order):
            expected[row, :3] = np.clip(rot.T @ (c[i] - p) / 25.0, -4.0, 4.0)
            expected[row, 3:] = r[i] / 25.0, 1.0
        assert len(order) == int(m.sum()) == 6  # expert: six spheres, two empty slots
        np.testing.assert_allclose(np.asarray(obs["critic_spheres"]), expected, atol=2e-5)


def test_only_the_value_network_reads_the_critic_spheres():
    config = TrainConfig(env_overrides={"critic_spheres": 4}).validate()
    env = task.make_env(config)
    network = ppo.make_network(config)
    params = network.init(jax.random.PRNGKey(0), example_obs((1,), env.observation_space))
    obs, _ = env.reset(jax.random.PRNGKey(1), env.default_params)
    mean, _, value = network.apply(params, obs)
    moved = dict(obs, critic_spheres=obs["critic_spheres"] + 0.5)
    mean2, _, value2 = network.apply(params, moved)
    np.testing.assert_array_equal(np.asarray(mean), np.asarray(mean2))  # the actor: LiDAR and nav only
    assert abs(float(value - value2)) > 1e-4
    assert params["params"]["critic"]["hidden_0"]["kernel"].shape[0] == 32 + 12 + 4 * 5
    with pytest.raises(ValueError, match="critic_spheres"):
        qenv.make_params("intermediate", critic_spheres=-1)


def test_a_privileged_critic_policy_acts_on_the_thesis_observation(tmp_path):
    """Evaluation worlds keep the thesis's observation: a policy trained with ``critic_spheres`` gets no
    spheres there (its critic input is zero-filled) and acts exactly as on the training env's observation."""
    from quadjax.policies import load_policy_fn
    from quadjax.training import checkpoint as ckpt
    from quadjax.training.normalization import obs_norm_init

    config = TrainConfig(env_overrides={"critic_spheres": 4}, log_std_init=-1.0).validate()
    env = task.make_env(config)
    network = ppo.make_network(config)
    params = network.init(jax.random.PRNGKey(3), example_obs((1,), env.observation_space))
    params = jax.tree.map(lambda x: x + 0.3 * jax.random.normal(jax.random.PRNGKey(4), x.shape), params)
    run = tmp_path / "pcritic_run"
    run.mkdir()
    ckpt.save_policy(run / ckpt.POLICY_FILE, config, params, obs_norm_init(env.observation_shapes), update=1,
                     agent_steps=1)
    _, policy = load_policy_fn(str(run))
    assert policy.env_options == {}  # evaluate.py builds the thesis's envs for it
    obs, _ = env.reset(jax.random.PRNGKey(1), env.default_params)
    thesis_obs = {k: v for k, v in obs.items() if k != "critic_spheres"}
    with_spheres = np.asarray(policy(obs, jax.random.PRNGKey(0)))
    np.testing.assert_array_equal(np.asarray(policy(thesis_obs, jax.random.PRNGKey(0))), with_spheres)
    assert np.max(np.abs(with_spheres)) > 1e-3


# ----------------------------------------------------------------------------------------------------------
# The registered LiDAR memory (EnvParams.lidar_memory)
# ----------------------------------------------------------------------------------------------------------
M, MSTRIDE = 3, 2
MEM = qenv.make(WORLD, lidar_memory=M, lidar_memory_stride=MSTRIDE)


def _np_project(position, euler, points, valid, range_m=25.0):
    """Brute force: angles by arcsin / arctan2, the nearest ray row and column by rounding in degrees (with the
    +-180 deg wrap), a Python loop keeping each cell's largest closeness; the pole rows take their maximum."""
    rel = (np.asarray(points, np.float64) - position) @ np_rotation(*np.asarray(euler, np.float64))
    image = np.zeros((15, 15))
    for (x, y, z), ok in zip(rel, valid, strict=True):
        d = np.sqrt(x * x + y * y + z * z)
        if not ok or d >= range_m:
            continue
        row = int(np.clip(np.round((np.degrees(np.arcsin(z / d)) + 90.0) / (180.0 / 14)), 0, 14))
        col = int(np.round((np.degrees(np.arctan2(y, x)) + 180.0) / 24.0)) % 15
        image[row, col] = max(image[row, col], 1.0 - d / range_m)
    image[0], image[14] = image[0].max(), image[14].max()
    return image


def test_project_points_against_a_brute_force_numpy_binning():
    rng = np.random.default_rng(7)
    for _ in range(3):
        position, euler = rng.normal(size=3) * 3.0, rng.normal(size=3) * 0.4
        points = position + rng.normal(size=(300, 3)) * 12.0
        valid = rng.random(300) > 0.2
        got = qlidar.project_points(jnp.asarray(position, jnp.float32), jnp.asarray(euler, jnp.float32),
                                    jnp.asarray(points, jnp.float32), jnp.asarray(valid))
        expected = _np_project(position, euler, points, valid)
        assert np.count_nonzero(expected) > 50  # many cells filled: the comparison can fail
        np.testing.assert_allclose(np.asarray(got), expected, atol=2e-5)


def test_a_scan_projected_from_its_own_pose_is_the_scan():
    """Every return lies on its own ray, so the returns of a scan registered into the pose it was taken from
    give the scan back (the pole rows as their maximum): the inversion of eq 3.30 and the binning agree."""
    spec = qscen.named_spec("dead_end", 128)
    world = jax.jit(lambda key: qscen.generate_world(key, spec))(jax.random.PRNGKey(0))

    @jax.jit  # one program each (op by op, the world, the scan and the projection compile ~160 small ones)
    def scan_and_projection(pos, euler):
        scan = qlidar.scan(pos, euler, world.centers, world.radii, world.mask)
        return scan, qlidar.project_points(pos, euler, *qlidar.hit_points(pos, euler, scan))

    rng = np.random.default_rng(1)
    for _ in range(3):
        pos = jnp.asarray([30.0, 0.5, 0.0] + rng.normal(size=3), jnp.float32)
        euler = jnp.asarray(rng.normal(size=3) * 0.3, jnp.float32)
        scan, image = scan_and_projection(pos, euler)
        assert int(jnp.sum(scan > 0)) > 8
        image, s = np.asarray(image), np.asarray(scan)
        np.testing.assert_allclose(image[1:-1], s[1:-1], atol=1e-5)
        np.testing.assert_allclose(image[[0, -1], 0], s[[0, -1]].max(axis=1), atol=1e-5)


def test_the_memory_is_the_earlier_scans_nearest_returns_seen_from_the_current_pose():
    """Reference: the memory env's own scans and poses (those of the thesis env flown with the same keys and
    actions); the memory image at step t is the brute-force projection, from pose t, of the MEMORY_RETURNS
    nearest returns of the scans taken at the last M multiples of the stride before t (the first scan standing in
    for the steps before the episode)."""
    key = jax.random.PRNGKey(5)
    params, mparams = PLAIN.default_params, MEM.default_params
    obs, state = PLAIN.reset(key, params)
    mobs, mstate = MEM.reset(key, mparams)
    scans, poses = [np.asarray(obs["lidar"])], [np.asarray(state.quad)]
    step, mstep = jax.jit(PLAIN.step), jax.jit(MEM.step)
    el, az = np.meshgrid(np.deg2rad(ELEVATION_DEG), np.deg2rad(AZIMUTH_DEG), indexing="ij")
    dirs = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], -1).reshape(-1, 3)

    def returns(t):
        c, quad = scans[t].reshape(-1), poses[t]
        idx = np.argsort(-c, kind="stable")[: qenv.MEMORY_RETURNS]
        pts = quad[:3] + (dirs[idx] * ((1 - c[idx]) * 25.0)[:, None]) @ np_rotation(*quad[3:6]).T
        return pts, c[idx] > 0

    filled, differs = 0, False
    for t in range(1, 9):
        action = jnp.asarray([0.8 * np.sin(0.7 * t), -0.5])
        obs, state, *_ = step(jax.random.fold_in(key, t), state, action, params)
        mobs, mstate, *_ = mstep(jax.random.fold_in(key, t), mstate, action, mparams)
        scans.append(np.asarray(mobs["lidar"]))
        poses.append(np.asarray(mstate.quad))
        # the memory changes nothing else (two programs: equal up to their rounding)
        np.testing.assert_allclose(mobs["lidar"], obs["lidar"], atol=1e-5)
        pushed = [s for s in range(t) if s % MSTRIDE == 0][::-1][:M]
        pushed += [0] * (M - len(pushed))
        pts, ok = (np.concatenate(x) for x in zip(*(returns(s) for s in pushed), strict=True))
        expected = _np_project(poses[t][:3], poses[t][3:6], pts, ok)
        np.testing.assert_allclose(np.asarray(mobs["lidar_past"][0]), expected, atol=1e-4)
        filled += np.count_nonzero(expected)
        differs |= not np.allclose(expected, scans[t], atol=1e-3)
    assert filled > 8 and differs  # the memory holds returns, not only the current scan's: the check can fail
    assert MEM.observation_shapes["lidar_past"] == (1, 15, 15)


@pytest.mark.parametrize(("overrides", "field"), [
    ({"lidar_memory": -1}, "lidar_memory"),
    ({"lidar_memory": 65}, "lidar_memory"),
    ({"lidar_memory": 4, "lidar_memory_stride": 0}, "lidar_memory_stride"),
    ({"lidar_memory": 4, "lidar_history": 2}, "lidar_memory"),
])
def test_bad_memory_options_name_the_field(overrides, field):
    with pytest.raises(ValueError, match=field):
        qenv.make_params("intermediate", **overrides)


def test_only_the_cnn_encoder_takes_a_memory_and_it_travels_to_evaluation():
    with pytest.raises(ConfigError, match="encoder"):
        TrainConfig(encoder="pointnet", env_overrides={"lidar_memory": 4}).validate()
    assert qenv.observation_options({"lidar_memory": 4, "lidar_memory_stride": 3, "critic_spheres": 8}) == {
        "lidar_memory": 4, "lidar_memory_stride": 3}
