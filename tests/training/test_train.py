"""Training with the real environment: configs, determinism, checkpoints, train.py (resume, Ctrl-C), learning.

Programs are shared: the smoke config's trainer is built and compiled once per module, and train.py's own
runs hit the persistent compilation cache that conftest.py configures (same directory as train.py's).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import jax
import numpy as np
import pytest
import yaml
from train_support import REPO, SMOKE, train_script

from quadjax.runtime import program_cache
from quadjax.training import checkpoint as ckpt
from quadjax.training import ppo, scaling, task
from quadjax.training import run as training
from quadjax.training.config import ConfigError, TrainConfig, from_dict, load_yaml, parse_train_args, to_dict
from quadjax.training.evaluator import make_policy_evaluator
from quadjax.training.normalization import normalize_obs


def _same_tree(a, b) -> bool:
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    return len(la) == len(lb) and all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(la, lb, strict=True))


def _without_timing(rows):
    return [{k: v for k, v in r.items() if k not in training.TIMING_KEYS} for r in rows]


# ---------------------------------------------------------------------------------------------------------
# configs
# ---------------------------------------------------------------------------------------------------------
def test_shipped_configs_load():
    thesis = load_yaml(REPO / "configs" / "thesis.yaml")
    assert thesis.total_steps == 6_500_000  # 65 M simulation steps
    assert (thesis.learning_rate, thesis.gamma, thesis.gae_lambda, thesis.clip_eps) == (2.5e-4, 0.99, 0.95, 0.2)
    assert (thesis.vf_coef, thesis.ent_coef, thesis.num_steps, thesis.num_envs) == (0.5, 0.001, 1024, 8)
    assert (thesis.num_epochs, thesis.num_minibatches) == (4, 4)
    assert load_yaml(REPO / "configs" / "default.yaml").num_updates >= 100
    assert load_yaml(SMOKE).num_updates == 3
    assert TrainConfig() == thesis.replace(checkpoint_every=10, eval_every=0)  # the thesis is the default


def test_fine_tune_recipes_start_from_spherical_wind():
    """configs/default.yaml and configs/finetune_*.yaml start from the shipped `spherical_wind`: `init_policy_of`
    reads its weights (the network, action kind and parameter shapes are the config's, else a ConfigError) and they
    are the shipped file's."""
    shipped = ckpt.load_policy(ckpt.PACKAGED_POLICY_DIR / "spherical_wind")
    for name in ("default.yaml", "finetune_path.yaml", "finetune_teacher.yaml"):
        config = load_yaml(REPO / "configs" / name)
        assert config.init_policy == "spherical_wind" and config.env_overrides.action == "spherical"
        params, _ = ckpt.init_policy_of(config, task.make_env(config).observation_space)
        jax.tree.map(np.testing.assert_array_equal, params, shipped.params)


def test_cli_overrides_and_coercion(tmp_path):
    args = parse_train_args([
        "--config", str(SMOKE), "--num-envs", "6", "--learning-rate", "1e-3", "--actor-hidden", "256,128",
        "--scenario", "{beginner: 1, expert: 3}", "--env-overrides", "{lookahead_m: 4}", "--seed", "7",
        "--total-steps", "6_000", "--wrap-elevation", "false", "--out", str(tmp_path / "run"),
    ])
    c = args.config
    assert (c.num_envs, c.learning_rate, c.actor_hidden, c.seed, c.total_steps) == (6, 1e-3, (256, 128), 7, 6000)
    assert c.scenario == {"beginner": 1.0, "expert": 3.0} and c.env_overrides.to_dict() == {"lookahead_m": 4.0}
    assert c.env_overrides.lookahead_m == 4.0 and c.env_overrides.action is None  # typed, None: the default
    assert c.wrap_elevation is False and c.num_steps == 64  # the rest from the file
    assert args.run_dir == tmp_path / "run" and not args.resume
    assert from_dict({"adam_eps": "1e-5", "num_steps": 64.0}).adam_eps == 1e-5  # PyYAML reads 1e-5 as text
    default_dir = parse_train_args(["--config", str(SMOKE)]).run_dir
    assert default_dir.parent == Path("runs") and len(default_dir.name) == len("20260101-120000")


@pytest.mark.parametrize(
    ("data", "names"),
    [
        ({"num_env": 8}, ["num_env"]),
        ({"learning_rate": -1.0, "gamma": 1.5}, ["learning_rate", "gamma"]),
        ({"num_envs": 0}, ["num_envs"]),
        ({"num_envs": 3, "num_steps": 5, "num_minibatches": 4, "total_steps": 100}, ["num_minibatches"]),
        ({"total_steps": 10}, ["total_steps"]),
        ({"lr_schedule": "cosine"}, ["lr_schedule"]),
        ({"obs_norm": "lidar"}, ["obs_norm"]),
        ({"activation": "sigmoid"}, ["activation"]),
        ({"conv_kernel": 4}, ["conv_kernel"]),
        ({"num_envs": "many"}, ["num_envs"]),
        ({"num_envs": 2.5}, ["num_envs"]),
        ({"clip_value_loss": "maybe"}, ["clip_value_loss"]),
        ({"scenario": {"beginner": -1.0}}, ["scenario"]),
        ({"seed": -1}, ["seed"]),
        ({"actor_hidden": [128, 0]}, ["actor_hidden"]),
        ({"bc_hard_weight": -0.5}, ["bc_hard_weight"]),
        ({"bc_candidates": True, "bc_teacher": "full"}, ["bc_candidates"]),  # needs a quadrant teacher
    ],
)
def test_bad_config_values_are_rejected_naming_the_field(data, names):
    with pytest.raises(ConfigError) as err:
        from_dict(data)
    for name in names:
        assert name in str(err.value)


def test_bad_values_on_the_command_line_and_in_files(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        parse_train_args(["--config", str(SMOKE), "--num-envs", "0"])
    assert exit_.value.code == 2 and "num_envs = 0" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parse_train_args(["--config", str(SMOKE), "--num-ens", "4"])  # unknown flag (argparse)
    assert "--num-ens" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("num_envs: 4\nlearning_rat: 0.1\n")
    with pytest.raises(ConfigError, match=r"bad.yaml.*learning_rat"):
        load_yaml(bad)


def test_environment_options_are_checked_before_compiling(tmp_path, capsys):
    """env_overrides are checked when the config is parsed (`quadjax.env.options`: the argument parser exits),
    scenario names by quadjax.env.make when the trainer is built; both exit 2 before anything compiles."""
    for flag, value, word in (("--env-overrides", "{lookahed_m: 3}", "lookahed_m"),
                              ("--env-overrides", "{reward: {r_collision: big}}", "reward.r_collision"),
                              ("--scenario", "expertt", "expertt")):
        t0 = time.perf_counter()
        try:
            code = train_script.main(["--config", str(SMOKE), flag, value, "--out", str(tmp_path / word)])
        except SystemExit as exc:
            code = exc.code
        assert code == 2 and word in capsys.readouterr().err
        assert time.perf_counter() - t0 < 20.0  # no compilation happened
        assert not (tmp_path / word / "metrics.jsonl").exists()


# ---------------------------------------------------------------------------------------------------------
# the real training program (smoke config), compiled once
# ---------------------------------------------------------------------------------------------------------
class _OneUpdate:
    """``run_updates(runner, 1, env_params=None)`` of a trainer through train.py's own program: one update of
    `scaling.ScaledTrainer` (one seed, the default mesh), compiled on first use. It computes what
    `Trainer.run_updates` does (train.py's runs are the reference of the bit-identical resume below) and is the
    program the session's smoke run compiled already (persistent cache), so the tests do not compile a second,
    unsharded update program. Other environment parameters (another world) are data of the same program."""

    def __init__(self, trainer):
        self.scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh())
        self.compiled = None

    def run_updates(self, runner, n, env_params=None):
        assert n == 1, "the tests run one update per call (train.py's updates_per_chunk)"
        runner = self.scaled.put_runner(runner)
        if self.compiled is None:
            self.compiled = self.scaled.compile_updates(runner, 1)
        # as host arrays: uncommitted, like what `Trainer.run_updates` returns, so the evaluator of the learning
        # test sees the same argument shardings before and after training and is not compiled a second time
        return jax.device_get(self.compiled(runner, env_params))


@pytest.fixture(scope="module")
def smoke():
    config = load_yaml(SMOKE)
    trainer = task.make_task_trainer(config)
    jitted_init = jax.jit(trainer.init)

    def init(key, env_params=None):
        return jitted_init(key, trainer.env_params if env_params is None else env_params)

    runner = init(ppo.seed_key(config.seed))
    return config, trainer._replace(run_updates=_OneUpdate(trainer).run_updates), init, runner


def test_same_seed_gives_bit_identical_training(smoke):
    config, trainer, init, runner = smoke
    again = init(ppo.seed_key(config.seed))
    assert _same_tree(runner, again)
    a_state, a = trainer.run_updates(runner, 1)
    b_state, b = trainer.run_updates(again, 1)
    assert _same_tree(a, b) and _same_tree(a_state, b_state)
    _, other = trainer.run_updates(init(ppo.seed_key(config.seed + 1)), 1)
    assert not np.array_equal(np.asarray(a["loss_total"]), np.asarray(other["loss_total"]))
    for key in ("loss_total", "loss_value", "reward_mean", "explained_variance"):
        assert np.all(np.isfinite(np.asarray(a[key]))), key


def test_checkpoint_round_trip_and_continuation(smoke, tmp_path):
    config, trainer, _, runner = smoke
    runner, _ = trainer.run_updates(runner, 1)
    path = tmp_path / "checkpoint.msgpack"
    ckpt.save_checkpoint(path, config, runner, time_s=1.5)
    template = jax.eval_shape(trainer.init, ppo.seed_key(config.seed))
    saved_config, restored, meta = ckpt.restore_runner(path, template)
    assert saved_config == config and meta["update"] == 1 and meta["time_s"] == 1.5
    assert _same_tree(runner, restored)
    (_, m1), (_, m2) = trainer.run_updates(runner, 1), trainer.run_updates(restored, 1)
    assert _same_tree(m1, m2)

    # the policy: from the checkpoint, from a policy-only file, and what policy_apply computes
    policy_path = tmp_path / "policy.msgpack"
    ckpt.save_policy(policy_path, config, runner.train_state.params, runner.obs_norm)
    for source in (path, policy_path, tmp_path):
        loaded_config, params, obs_norm = ckpt.load_policy(source)
        assert loaded_config == config and _same_tree(params, runner.train_state.params)
        assert _same_tree(obs_norm, runner.obs_norm)
    loaded = ckpt.load_policy(policy_path)
    action = ppo.make_policy_apply(config)(loaded.params, loaded.obs_norm, runner.obs)
    mean, _, _ = trainer.network.apply(
        runner.train_state.params, normalize_obs(runner.obs_norm, runner.obs, config.obs_norm, config.obs_clip)
    )
    np.testing.assert_array_equal(np.asarray(action), np.clip(np.asarray(mean), -1, 1))
    assert loaded.deterministic_policy_fn()(runner.obs, jax.random.PRNGKey(0)).shape == (config.num_envs, 2)
    with pytest.raises(ckpt.CheckpointError, match="policy file"):
        ckpt.restore_runner(policy_path, template)


def test_checkpoint_mismatch_and_corruption_are_reported(smoke, tmp_path):
    config, trainer, _, runner = smoke
    path = tmp_path / "checkpoint.msgpack"
    ckpt.save_checkpoint(path, config, runner)
    other = task.make_task_trainer(config.replace(num_envs=2, num_minibatches=2, num_steps=8))
    with pytest.raises(ckpt.CheckpointError, match="shape"):
        ckpt.restore_runner(path, jax.eval_shape(other.init, ppo.seed_key(0)))
    path.write_bytes(path.read_bytes()[:1000])
    with pytest.raises(ckpt.CheckpointError):
        ckpt.load_policy(path)
    (tmp_path / "foreign.msgpack").write_bytes(b"\x81\xa1a\x01")  # msgpack {"a": 1}
    with pytest.raises(ckpt.CheckpointError, match="not a quadjax"):
        ckpt.load_policy(tmp_path / "foreign.msgpack")


def test_atomic_write_keeps_the_old_file_when_interrupted(tmp_path, monkeypatch):
    path = tmp_path / "checkpoint.msgpack"
    ckpt.atomic_write_bytes(path, b"good")

    def crash(src, dst):
        raise KeyboardInterrupt  # killed between writing the temporary file and the rename

    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(KeyboardInterrupt):
        ckpt.atomic_write_bytes(path, b"half-written")
    assert path.read_bytes() == b"good"
    assert [p.name for p in tmp_path.iterdir()] == ["checkpoint.msgpack"]  # no temporary file left


# ---------------------------------------------------------------------------------------------------------
# train.py
# ---------------------------------------------------------------------------------------------------------
def test_train_py_writes_a_run_and_resumes_bit_identically(smoke_run, tmp_path, capsys):
    """``full`` is conftest's session-wide smoke run (``train.py --config configs/smoke.yaml``, TensorBoard
    logging too, which writes nothing into metrics.jsonl or the checkpoint), shared with test_export."""
    full, part = smoke_run, tmp_path / "part"
    for name in ("config.yaml", "metrics.jsonl", "checkpoint.msgpack", "policy.msgpack", "learning_curve.png"):
        assert (full / name).exists(), name
    assert (full / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert load_yaml(full / "config.yaml") == load_yaml(SMOKE)
    rows = training.read_metrics(full)
    assert [r["update"] for r in rows] == [1, 2, 3]
    assert [r["agent_steps"] for r in rows] == [1024, 2048, 3072]
    assert rows[0]["sim_steps"] == 10240 and rows[-1]["agent_steps_per_s"] > 0
    # train.py kept its traced update program (quadjax.runtime.program_cache): a rerun reads it instead of tracing
    assert list((Path(jax.config.jax_compilation_cache_dir) / program_cache.SUBDIR).glob("update1-*.jaxexport"))
    assert sum(r["episodes"] for r in rows) > 0 and all(
        k in rows[-1] for k in ("episode_return", "success_rate", "collision_rate", "timeout_rate", "ape_m",
                                "loss_policy", "loss_value", "loss_entropy")
    )

    # a run stopped after 2 updates, then resumed to 3, equals the uninterrupted one
    assert train_script.main(["--config", str(SMOKE), "--out", str(part), "--total-steps", "2048"]) == 0
    assert train_script.main(["--resume", str(part), "--total-steps", "3072"]) == 0
    assert _without_timing(training.read_metrics(part)) == _without_timing(rows)
    assert _same_tree(ckpt.load_policy(part).params, ckpt.load_policy(full).params)
    assert "resuming from update 2" in capsys.readouterr().out

    # refusals
    assert train_script.main(["--config", str(SMOKE), "--out", str(full)]) == 2  # already holds a run
    with pytest.raises(SystemExit):
        parse_train_args(["--resume", str(full), "--num-envs", "8"])  # changes the computation
    assert "num_envs" in capsys.readouterr().err


def test_bench_train_reports_throughput():
    from quadjax.bench.measure import bench_train

    result = bench_train(16, str(SMOKE), updates=1)  # the smoke program: compiled already (cache)
    assert set(result) >= {"agent_steps_per_s", "sim_steps_per_s", "num_envs", "compile_s", "device"}
    assert result["num_envs"] == 16 and result["agent_steps_per_s"] > 0
    assert result["sim_steps_per_s"] == pytest.approx(10 * result["agent_steps_per_s"])
    json.dumps(result)


# ---------------------------------------------------------------------------------------------------------
# learning
# ---------------------------------------------------------------------------------------------------------
def test_ppo_learns_to_avoid_an_obstacle_on_the_path(smoke, tmp_path):
    """A 30 m path with a 3 m sphere across it, 12 m ahead: the untrained policy (mean action ~0, i.e. the
    controller alone) collides every time; within 100 updates (102 k agent steps) of the smoke config the
    deterministic policy flies around it and reaches the end (evaluated every 10 updates; the test stops at the
    first evaluation that passes).

    When it learns depends on float32 rounding, so on the CPU: seed 1 passes after 40 updates on most development
    machines and needs 60 on an AVX2-only AMD EPYC (seeds 2 and 3 there: 20 and 50). A fixed update count would
    test the CPU, not learning.

    The smoke fixture's compiled program is reused: the world is only different environment parameters."""
    config, trainer, init, _ = smoke
    world = tmp_path / "dodge.yaml"
    world.write_text(yaml.safe_dump({
        "waypoints": [[0, 0, 0], [15, 0.5, 0], [30, 0, 0]],
        "obstacles": [{"center": [12, 0, 0], "radius": 3}],
        "start_noise_m": 1.0,
    }))
    dodge = config.replace(scenario=str(world), env_overrides={}, seed=1)
    env_params = task.make_env(dodge).default_params
    evaluate = make_policy_evaluator(trainer, num_episodes=8)

    runner = init(ppo.seed_key(dodge.seed), env_params)
    before = evaluate(runner.train_state.params, runner.obs_norm, env_params)
    assert before["eval_success_rate"] == 0.0 and before["eval_collision_rate"] == 1.0, before

    def learned(result) -> bool:
        return result["eval_success_rate"] >= 0.75 and result["eval_collision_rate"] <= 0.25

    losses, after = [], before
    for update in range(1, 101):
        runner, metrics = trainer.run_updates(runner, 1, env_params)
        losses.append(float(metrics["loss_total"][0]))
        if update % 10 == 0:
            after = evaluate(runner.train_state.params, runner.obs_norm, env_params)
            if learned(after):
                break
    assert learned(after), (len(losses), after)
    assert np.all(np.isfinite(losses))
    assert to_dict(dodge)["scenario"] == str(world)


def test_training_library_calls_every_callback(tmp_path):
    """`quadjax.training.run.train` (what train.py calls): the hooks see every log line, metrics row (as written to
    metrics.jsonl), evaluation and checkpoint of the run."""
    seen: dict[str, list] = {"log": [], "metrics": [], "evaluation": [], "checkpoint": [], "progress": []}
    callbacks = training.Callbacks(
        log=seen["log"].append,
        on_progress=lambda done, rate, row, final: seen["progress"].append((done, final)),
        on_metrics=lambda seed, row: seen["metrics"].append((seed, row)),
        on_evaluation=lambda update, seed, res: seen["evaluation"].append((update, seed, res)),
        on_checkpoint=lambda update, paths: seen["checkpoint"].append((update, [p.name for p in paths])),
    )
    # 8 evaluation episodes: the evaluator program of the learning test below (same network, worlds are data)
    config = load_yaml(SMOKE).replace(total_steps=2048, eval_every=2, eval_episodes=8)
    run = tmp_path / "lib"
    assert training.train(config, run, callbacks=callbacks) == 0
    rows = training.read_metrics(run)
    assert [r for _, r in seen["metrics"]] == rows and [s for s, _ in seen["metrics"]] == [config.seed] * 2
    assert [(u, s) for u, s, _ in seen["evaluation"]] == [(2, config.seed)]
    assert seen["evaluation"][0][2]["eval_success_rate"] == rows[-1]["eval_success_rate"]
    assert seen["checkpoint"][0] == (1, [ckpt.CHECKPOINT_FILE]) and seen["checkpoint"][-1][0] == 2
    assert seen["progress"][-1] == (2, True)
    assert any(line.startswith("run directory:") for line in seen["log"])
    assert (run / ckpt.POLICY_FILE).exists() and (run / training.CURVE_FILE).exists()


def test_default_config_is_the_recipe_of_the_shipped_policy():
    """`python train.py` trains what is shipped: configs/default.yaml equals the shipped run's config (up to the
    fields that do not change the computation), configs/spherical_wind.yaml the run of `spherical_wind` (the policy
    it fine-tunes), and every recipe's teacher preset exists in the planner."""
    from quadjax.agents.planner import DEFAULT, TEACHERS

    for policy, recipe in (("default", "default.yaml"), ("spherical_wind", "spherical_wind.yaml")):
        shipped = load_yaml(REPO / "quadjax" / "policies" / policy / "config.yaml")
        config = load_yaml(REPO / "configs" / recipe)
        same = {f: getattr(shipped, f) for f in ("checkpoint_every", "eval_every", "eval_episodes",
                                                 "updates_per_chunk")}
        assert config.replace(**same) == shipped, recipe
    default = load_yaml(REPO / "configs" / "default.yaml")
    assert set(TEACHERS) == {"local", "full", "quadrant"}
    assert default.bc_teacher in TEACHERS
    assert TEACHERS["full"] == DEFAULT  # the evaluation planner
    assert TEACHERS["quadrant"] == DEFAULT.replace(corner_tolerance_m=1.0)
    for file in sorted((REPO / "configs").glob("*.yaml")):  # every recipe names a teacher that exists
        assert load_yaml(file).bc_teacher in TEACHERS, file.name
    with pytest.raises(ConfigError, match="bc_teacher"):
        from_dict({"bc_teacher": "oracle"})
