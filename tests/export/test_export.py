"""The ways out of the simulator: ONNX and NumPy export of the actor, TensorBoard logging.

The exported actors are checked against the JAX policy itself (`quadjax.training.ppo.make_policy_apply`) on
observations recorded in real episodes, for the shipped policy, a freshly trained smoke run (conftest's
session-wide ``smoke_run``, also logged to TensorBoard) and a non-default architecture; the TensorBoard
event files are parsed back and compared with metrics.jsonl.
"""

from __future__ import annotations

import importlib.util
import math

import jax
import jax.numpy as jnp
import numpy as np
import onnxruntime as ort
import pytest
from train_support import SMOKE

import quadjax.env as qenv
from quadjax.export import writer as qexport
from quadjax.policies import DEFAULT_POLICY, PACKAGED_POLICIES
from quadjax.training import checkpoint as ckpt
from quadjax.training import ppo
from quadjax.training.config import load_yaml
from quadjax.training.normalization import obs_norm_init
from quadjax.training.run import read_metrics
from quadjax.training.tensorboard import TensorBoardLogger, read_scalars
from quadjax.worlds import scenarios as qscen

OFFSET_POLICY = PACKAGED_POLICIES["offset"]  # the thesis's action: the exports' offset_m output
ATOL = 1e-5


@pytest.fixture(scope="module")
def recorded_obs():
    """320 observations of 8 episodes flown by the packaged offset policy (the first 160 agent steps, every fourth kept)
    in a world with spheres close to the start of the path, so that the LiDAR sees them in most."""
    spec = qscen.fixed_spec([[0, 0, 0], [50, 0.1, 0], [100, 0, 0]], [[9, 2, 0], [15, -3, 2], [22, 1, -3]],
                            [2.0, 3.0, 2.5], start_noise_m=3.0, name="export test world")
    env = qenv.make(spec)
    loaded = ckpt.load_policy(OFFSET_POLICY)
    apply = ppo.make_policy_apply(loaded.config)
    params = env.default_params
    step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))

    @jax.jit
    def run(key):
        obs, state = jax.vmap(env.reset_env, in_axes=(0, None))(jax.random.split(key, 8), params)

        def body(carry, k):
            obs, state = carry
            action = apply(loaded.params, loaded.obs_norm, obs)
            obs2, state2, *_ = step(jax.random.split(k, 8), state, action, params)
            return (obs2, state2), obs

        return jax.lax.scan(body, (obs, state), jax.random.split(key, 160))[1]

    obs = jax.device_get(run(jax.random.PRNGKey(0)))
    obs = {k: v[::4].reshape(-1, *v.shape[2:]) for k, v in obs.items()}
    assert obs["lidar"].shape[0] == 320 and np.mean(obs["lidar"].max(axis=(1, 2)) > 0.3) > 0.5
    return obs


def _jax_actions(source, obs):
    loaded = ckpt.load_policy(source)
    apply = jax.jit(ppo.make_policy_apply(loaded.config))  # one compiled call, not op by op
    return np.asarray(apply(loaded.params, loaded.obs_norm, obs))


def _numpy_module(directory):
    spec = importlib.util.spec_from_file_location("exported_policy_numpy", directory / qexport.NUMPY_FORWARD_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _check_exports(source, obs, tmp_path, scale_m=10.0):
    reference = _jax_actions(source, obs)
    assert np.abs(reference).max() > 0.05  # the policy does act on these observations
    onnx_file = tmp_path / "policy.onnx"
    assert qexport.main([str(source), "--format", "onnx", "--out", str(onnx_file)]) == 0
    session = ort.InferenceSession(str(onnx_file))
    assert [i.name for i in session.get_inputs()] == ["lidar", "nav"]
    assert [o.name for o in session.get_outputs()] == ["action", "offset_m"]
    action, offset = session.run(None, {"lidar": obs["lidar"], "nav": obs["nav"]})
    assert np.abs(action - reference).max() <= ATOL
    assert np.abs(offset - scale_m * reference).max() <= ATOL * scale_m
    assert qexport.main([str(source), "--format", "numpy", "--out", str(tmp_path / "np")]) == 0
    forward = _numpy_module(tmp_path / "np")  # imports NumPy only
    weights = forward.load(str(tmp_path / "np" / qexport.NUMPY_WEIGHTS_FILE))
    action_np, offset_np = forward.act(weights, obs["lidar"], obs["nav"])
    assert action_np.dtype == np.float32 and np.abs(action_np - reference).max() <= ATOL
    assert np.abs(offset_np - scale_m * reference).max() <= ATOL * scale_m
    return session


def test_offset_policy_exports_match_jax(recorded_obs, tmp_path):
    session = _check_exports(OFFSET_POLICY, recorded_obs, tmp_path)
    # the documented interface travels with the model
    meta = session.get_modelmeta().custom_metadata_map
    assert float(meta["action_scale_m"]) == 10.0 and meta["lidar_shape"] == "[15, 15]"


def test_shipped_spherical_policy_exports_its_waypoint(recorded_obs, tmp_path):
    """The shipped (spherical) student, `export default`: ``action`` (N, 3) and, in place of ``offset_m``, the
    ``waypoint`` (azimuth pi a_0, elevation pi / 2 a_1 [rad], radius 5 m (a_2 + 1) / 2), in ONNX and NumPy alike.
    Its observations are the thesis's, so the offset policy's recorded ones serve."""
    source = DEFAULT_POLICY
    reference = _jax_actions(source, recorded_obs)
    assert reference.shape == (320, 3) and np.abs(reference).max() > 0.05
    want = reference * np.array([np.pi, np.pi / 2, 2.5], np.float32) + np.array([0.0, 0.0, 2.5], np.float32)
    onnx_file = tmp_path / "spherical.onnx"
    assert qexport.main(["default", "--format", "onnx", "--out", str(onnx_file)]) == 0
    session = ort.InferenceSession(str(onnx_file))
    assert [o.name for o in session.get_outputs()] == ["action", "waypoint"]
    action, waypoint = session.run(None, {"lidar": recorded_obs["lidar"], "nav": recorded_obs["nav"]})
    assert np.abs(action - reference).max() <= ATOL and np.abs(waypoint - want).max() <= 4 * ATOL
    assert session.get_modelmeta().custom_metadata_map["action"] == '"spherical"'
    assert qexport.main([str(source), "--format", "numpy", "--out", str(tmp_path / "np")]) == 0
    forward = _numpy_module(tmp_path / "np")
    action_np, waypoint_np = forward.act(forward.load(str(tmp_path / "np" / qexport.NUMPY_WEIGHTS_FILE)),
                                         recorded_obs["lidar"], recorded_obs["nav"])
    assert np.abs(action_np - reference).max() <= ATOL and np.abs(waypoint_np - want).max() <= 4 * ATOL


def test_fresh_smoke_run_exports_match_jax(smoke_run, recorded_obs, tmp_path):
    _check_exports(smoke_run, recorded_obs, tmp_path)


def test_other_architecture_exports_match_jax(recorded_obs, tmp_path):
    """Two conv layers of several channels, stride 1, zero-padded rows, a shared encoder, ReLU MLP, no dense
    layer, every observation normalised, random weights and statistics: every branch of both exporters."""
    config = load_yaml(SMOKE).replace(conv_features=(3, 4), conv_stride=1, conv_kernel=3, wrap_elevation=False,
                                      share_encoder=True, encoder_features=0, activation="relu", obs_norm="all",
                                      actor_hidden=(16,))
    network = ppo.make_network(config)

    def random_params():  # one compiled program (op by op, init and noise compile ~100 small ones)
        params = network.init(jax.random.PRNGKey(1), {k: v[:1] for k, v in recorded_obs.items()})
        return jax.tree.map(lambda x: x + 0.1 * jax.random.normal(jax.random.PRNGKey(2), x.shape), params)

    params = jax.jit(random_params)()
    norm = obs_norm_init({k: v.shape[1:] for k, v in recorded_obs.items()})
    rng = np.random.default_rng(0)
    norm = norm.replace(mean={k: jnp.asarray(rng.normal(0, 0.2, v.shape), jnp.float32) for k, v in norm.mean.items()},
                        var={k: jnp.asarray(rng.uniform(0.2, 2.0, v.shape), jnp.float32) for k, v in norm.var.items()})
    source = tmp_path / "policy.msgpack"
    ckpt.save_policy(source, config, params, norm)
    _check_exports(source, recorded_obs, tmp_path)


def test_onnx_closed_loop_matches_the_jax_policy(tmp_path):
    """The exported model flown by onnxruntime in a host loop over the simulator (as on a flight computer):
    the same states as the JAX policy, step for step, to float32 rounding."""
    onnx_file = tmp_path / "p.onnx"
    qexport.export(OFFSET_POLICY, "onnx", onnx_file)
    session = ort.InferenceSession(str(onnx_file))
    loaded = ckpt.load_policy(OFFSET_POLICY)
    apply = jax.jit(lambda li, na: ppo.make_policy_apply(loaded.config)(loaded.params, loaded.obs_norm,
                                                                        {"lidar": li, "nav": na}))
    env = qenv.make("intermediate")
    key = jax.random.PRNGKey(5)
    by_onnx = qexport.fly_host_policy(env, lambda li, na: session.run(["action"], {"lidar": li, "nav": na})[0],
                                      key, 2, max_steps=250)
    by_jax = qexport.fly_host_policy(env, lambda li, na: np.asarray(apply(li, na)), key, 2, max_steps=250)
    assert np.array_equal(by_onnx["steps"], by_jax["steps"])
    assert np.abs(by_onnx["position"] - by_jax["position"]).max() < 1e-2
    assert np.linalg.norm(by_jax["position"], axis=-1).min() > 10.0  # it flew


def test_bad_export_arguments(tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        qexport.main(["default", "--format", "tflite", "--out", str(tmp_path / "x")])
    assert err.value.code == 2 and "tflite" in capsys.readouterr().err
    assert qexport.main([str(tmp_path / "missing_run"), "--out", str(tmp_path / "x.onnx")]) == 2
    assert "missing_run" in capsys.readouterr().err
    config = load_yaml(SMOKE).replace(encoder="pointnet")
    obs = {k: v.zeros((1,)) for k, v in qenv.make("beginner").observation_space.items()}
    params = ppo.make_network(config).init(jax.random.PRNGKey(0), obs)
    ckpt.save_policy(tmp_path / "pn.msgpack", config, params, obs_norm_init())
    assert qexport.main([str(tmp_path / "pn.msgpack"), "--out", str(tmp_path / "pn.onnx")]) == 2
    assert "encoder 'pointnet' cannot be exported" in capsys.readouterr().err
    assert not (tmp_path / "pn.onnx").exists() and not (tmp_path / "x.onnx").exists()


# ---------------------------------------------------------------------------------------------------------
# TensorBoard
# ---------------------------------------------------------------------------------------------------------
def test_tensorboard_scalars_equal_metrics_jsonl(smoke_run):
    rows = read_metrics(smoke_run)
    scalars = read_scalars(smoke_run)
    assert len(rows) == 3 and "loss_value" in scalars and "success_rate" in scalars
    expected = 0
    for row in rows:
        for key, value in row.items():
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                assert key not in scalars or all(s != row["agent_steps"] for s, _ in scalars[key])
                continue
            hits = [v for s, v in scalars[key] if s == row["agent_steps"]]
            assert len(hits) == 1, (key, row["agent_steps"])
            assert hits[0] == pytest.approx(value, rel=1e-6, abs=1e-30)  # stored as float32
            expected += 1
    assert sum(len(v) for v in scalars.values()) == expected  # nothing else was written


def test_tensorboard_resume_replaces_and_seeds_are_runs(tmp_path):
    """A resumed run (a new logger whose first row is an earlier step) replaces the events from there on, as
    metrics.jsonl is truncated; rows of a multi-seed run go to their seed's directory."""
    first = TensorBoardLogger(tmp_path)
    for update in range(1, 6):
        first.on_metrics(0, {"update": update, "agent_steps": 100 * update, "loss": float(update)})
    first.close()
    second = TensorBoardLogger(tmp_path)
    for update in range(3, 8):
        second.on_metrics(0, {"update": update, "agent_steps": 100 * update, "loss": 10.0 * update, "ape": None})
    second.close()
    got = read_scalars(tmp_path)
    assert got["loss"] == [(100, 1.0), (200, 2.0)] + [(100 * u, 10.0 * u) for u in range(3, 8)]
    assert "ape" not in got
    multi = TensorBoardLogger(tmp_path / "multi")
    for seed in (3, 4):
        multi.on_metrics(seed, {"seed": seed, "update": 1, "agent_steps": 64, "loss": float(seed)})
    multi.close()
    assert read_scalars(tmp_path / "multi" / "seed_3")["loss"] == [(64, 3.0)]
    assert read_scalars(tmp_path / "multi" / "seed_4")["loss"] == [(64, 4.0)]
    assert "seed" not in read_scalars(tmp_path / "multi" / "seed_4")
