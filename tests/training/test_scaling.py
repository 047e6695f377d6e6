"""Scaling out (quadjax.training.scaling, train.py --num-seeds/--devices/--coordinator): several seeds vmapped in one
program equal the seeds run one by one; the env batch sharded over 2 (forced host) devices equals one device;
a two-process ``jax.distributed`` run on loopback completes and agrees. Multi-device checks run in
subprocesses (XLA_FLAGS must be set before JAX starts) so the rest of the suite keeps one device.

The multi-device and the two-process training checks compile several programs in subprocesses (2-5 minutes
each on a 2-core machine): they are ``slow`` (``pytest -m slow`` or ``QUADJAX_RUN_SLOW=1``), outside the default
suite that CI runs; the multi-seed run and the two-process resume refusal stay in it.
"""

from __future__ import annotations

import json
import os
import random
import signal
import socket
import subprocess
import sys
import textwrap
import time

import jax
import numpy as np
import pytest
from train_support import REPO, SMOKE, train_script

from quadjax.training import checkpoint as ckpt
from quadjax.training import run as training

TWO_UPDATES = ["--config", str(SMOKE), "--total-steps", "2048"]




def _close_trees(a, b, rtol=1e-4, atol=1e-5) -> None:
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    assert len(la) == len(lb)
    for x, y in zip(la, lb, strict=True):
        np.testing.assert_allclose(np.asarray(x, np.float64), np.asarray(y, np.float64), rtol=rtol, atol=atol)


def _numbers(rows, keys=("loss_total", "loss_value", "reward_mean", "explained_variance")):
    return np.asarray([[r[k] for k in keys] for r in rows], np.float64)


def _env(devices: int | None = None) -> dict:
    env = {**os.environ, "PYTHONPATH": str(REPO), "QUADJAX_JAX_CACHE": str(REPO / ".jax_cache")}
    env.pop("XLA_FLAGS", None)
    if devices:
        env["XLA_FLAGS"] = f"--xla_force_host_platform_device_count={devices}"
    return env


def test_multi_seed_run_equals_the_seeds_one_by_one(tmp_path):
    multi, one = tmp_path / "multi", tmp_path / "one"
    assert train_script.main([*TWO_UPDATES, "--num-seeds", "2", "--out", str(multi)]) == 0
    assert (multi / "learning_curve.png").read_bytes()[:4] == b"\x89PNG"
    assert train_script.main([*TWO_UPDATES, "--seed", "1", "--out", str(one)]) == 0
    rows = training.read_metrics(multi / "seed_1")
    assert [r["seed"] for r in rows] == [1, 1] and [r["update"] for r in rows] == [1, 2]
    np.testing.assert_allclose(_numbers(rows), _numbers(training.read_metrics(one)), rtol=1e-4, atol=1e-5)
    policy = ckpt.load_policy(multi / "seed_1" / ckpt.POLICY_FILE)
    assert policy.config.seed == 1
    _close_trees(policy.params, ckpt.load_policy(one).params)
    assert ckpt.load_policy(multi / "seed_0").config.seed == 0


def test_sigterm_saves_every_seeds_checkpoint_and_the_run_resumes(tmp_path):
    """SIGTERM (what a scheduler sends before it kills a job; Ctrl-C's SIGINT takes the same path, tested in
    the (slow) two-process test below) stops a two-seed run after the current chunk with both seeds'
    checkpoints at the same update; --resume finds the two seeds and continues both."""
    run = tmp_path / "run"
    # the two-seed smoke program of the test above (XLA's compilation cache has it): the budget and the checkpoint
    # interval are not part of the compiled update
    cmd = [sys.executable, str(REPO / "train.py"), "--config", str(SMOKE), "--out", str(run),
           "--total-steps", str(1024 * 10_000), "--checkpoint-every", "0", "--num-seeds", "2"]
    env = {**os.environ, "QUADJAX_JAX_CACHE": jax.config.jax_compilation_cache_dir or ""}
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 180
        while len(training.read_metrics(run / "seed_1")) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "train.py did not start training"
            time.sleep(0.2)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "checkpoint saved" in out and "SIGTERM" in err and "Traceback" not in err
    metas = [ckpt.read(run / f"seed_{s}")["meta"] for s in (0, 1)]
    done = metas[0]["update"]
    assert done >= 2 and metas[1]["update"] == done
    for s in (0, 1):
        assert [r["update"] for r in training.read_metrics(run / f"seed_{s}")][-1] == done
    assert train_script.main(["--resume", str(run), "--total-steps", str(1024 * (done + 1))]) == 0
    for s in (0, 1):
        rows = training.read_metrics(run / f"seed_{s}")
        assert [r["update"] for r in rows] == list(range(1, done + 2)) and {r["seed"] for r in rows} == {s}
        assert ckpt.read(run / f"seed_{s}")["meta"]["update"] == done + 1


SHARDED = textwrap.dedent("""
    import json, sys
    import jax, numpy as np
    from quadjax.training import scaling, task
    from quadjax.training.config import ConfigError, load_yaml
    assert jax.device_count() == 2, jax.devices()
    config = load_yaml(sys.argv[1])
    trainer = task.make_task_trainer(config)
    out = {}
    for n in (1, 2):
        scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(n))
        runner = scaled.init()
        runner, metrics = scaled.compile_updates(runner, 2)(runner)
        if n == 2:
            assert len(runner.obs["nav"].sharding.device_set) == 2
        out[n] = scaling.to_host((runner.train_state.params, metrics["loss_total"]))
    for a, b in zip(jax.tree.leaves(out[1]), jax.tree.leaves(out[2])):
        np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-5)
    odd = task.make_task_trainer(config.replace(num_envs=15, num_minibatches=1))
    try:
        scaling.ScaledTrainer(odd, 1, scaling.make_mesh(2))
    except ConfigError as err:
        assert "num_envs 15" in str(err) and "2 devices" in str(err), err
    else:
        raise AssertionError("num_envs 15 over 2 devices accepted")
    print("OK", json.dumps([float(x) for x in out[2][1]]))
""")


@pytest.mark.slow  # subprocesses that compile multi-device programs: minutes on a 2-core CI machine
def test_sharded_training_over_two_devices_equals_one_device(tmp_path):
    result = subprocess.run([sys.executable, "-c", SHARDED, str(SMOKE)], env=_env(2), capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "OK" in result.stdout


EVALUATE_SHARDED = textwrap.dedent("""
    import json, sys
    import jax, numpy as np
    from quadjax.cli import evaluate
    import quadjax.env as qenv
    from quadjax.runtime import devices as qdev
    from quadjax.evaluation import episodes as evaluation
    from quadjax.worlds import scenarios as qscen
    from quadjax.policies import load_policy_fn
    assert jax.device_count() == 2, jax.devices()
    world, out = sys.argv[2], sys.argv[3]
    _, policy = load_policy_fn(None)  # the shipped policy: a network under the sharded loop
    env = qenv.make(qscen.load_world_file(world), **policy.env_options)  # in its own action (spherical)
    key = jax.random.PRNGKey(7)
    one = evaluation.make_episode_runner(env, policy, 5)(key, env.default_params)
    two = evaluation.make_episode_runner(env, policy, 5, mesh=qdev.make_mesh(2))(key, env.default_params)
    for k in evaluation.OUTCOME_KEYS:  # 5 episodes padded to 6 over 2 devices: the same 5 episodes
        a, b = np.asarray(one[k]), np.asarray(two[k])
        assert a.shape == b.shape == (5,), (k, a.shape, b.shape)
        np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-4, err_msg=k)
    assert np.asarray(one["sim_steps"]).min() > 100  # the episodes really flew
    assert len(two["success"].sharding.device_set) == 2
    args = ["--suite", "custom", "--scenario-file", world, "--episodes", "5", "--seed", "7"]
    assert evaluate.main([*args, "--devices", "2", "--json", out]) == 0
    data = json.load(open(out))
    assert data["devices"] == "2 x cpu", data["devices"]
    assert evaluate.main([*args, "--devices", "3"]) == 2
    print("OK")
""")


@pytest.mark.slow  # subprocesses that compile multi-device programs: minutes on a 2-core CI machine
def test_sharded_evaluation_over_two_devices_equals_one_device(tmp_path, capsys):
    world = tmp_path / "short.json"
    world.write_text(json.dumps({"waypoints": [[0, 0, 0], [12, 0.5, 0], [24, 0, 0]],
                                 "obstacles": [{"center": [12, 1, 0], "radius": 3}], "start_noise_m": 1}))
    result = subprocess.run([sys.executable, "-c", EVALUATE_SHARDED, str(REPO), str(world), str(tmp_path / "r.json")],
                            env=_env(2), capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "OK" in result.stdout
    assert "--devices 3: must be in [1, 2]" in result.stderr


def _free_port() -> int:
    """A free port below Linux's ephemeral range (32768-60999). A port from the ephemeral range (what binding
    port 0 returns) can be taken, before process 0 listens on it, by the local end of another connection --
    even process 1's own connection attempt to it (a TCP self-connect): process 0 then cannot bind and
    process 1 waits on itself."""
    rng = random.Random()
    for _ in range(200):
        port = rng.randrange(20_000, 32_000)
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    raise RuntimeError("no free port in 20000-32000")


def _launch_two_processes(args: list[str]) -> list[subprocess.Popen]:
    cmd = [sys.executable, str(REPO / "train.py"), *args, "--coordinator", f"127.0.0.1:{_free_port()}",
           "--num-processes", "2"]
    return [subprocess.Popen([*cmd, "--process-id", str(i)], env=_env(), stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True) for i in range(2)]


def _wait_all(procs: list[subprocess.Popen], timeout: float = 300) -> list[str]:
    logs = []
    for p in procs:
        try:
            logs.append(p.communicate(timeout=timeout)[0])
        except subprocess.TimeoutExpired:
            for q in procs:
                q.kill()
            raise
    return logs


@pytest.mark.slow  # subprocesses that compile multi-device programs: minutes on a 2-core CI machine
def test_two_process_run_stops_together_resumes_and_agrees_with_one_process(tmp_path):
    """Two ``jax.distributed`` processes on loopback train one run; Ctrl-C reaching only process 1 stops
    both after the same update with a checkpoint (no process left waiting in a collective); both resume it;
    the result equals one process running the same number of updates."""
    out = tmp_path / "dist"
    procs = _launch_two_processes([*TWO_UPDATES, "--total-steps", str(1024 * 10_000), "--checkpoint-every", "0",
                                   "--out", str(out)])
    try:
        deadline = time.monotonic() + 240
        while not training.read_metrics(out):
            if any(p.poll() is not None for p in procs):
                raise AssertionError("a process ended before training:\n" + "\n----\n".join(
                    x[-3000:] for x in _wait_all(procs)))
            if time.monotonic() > deadline:
                for p in procs:
                    p.kill()
                raise AssertionError("the two processes did not start training:\n" + "\n----\n".join(
                    x[-3000:] for x in _wait_all(procs)))
            time.sleep(0.2)
        procs[1].send_signal(signal.SIGINT)
        logs = _wait_all(procs, timeout=120)
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
    assert [p.returncode for p in procs] == [130, 130], "\n----\n".join(x[-3000:] for x in logs)
    assert "2 device(s) cpu over 2 processes" in logs[0] and "checkpoint saved" in logs[0]
    done = ckpt.read(out)["meta"]["update"]
    assert done >= 1 and [r["update"] for r in training.read_metrics(out)][-1] == done

    total = ["--total-steps", str(1024 * (done + 1))]
    procs = _launch_two_processes(["--resume", str(out), *total])
    logs = _wait_all(procs)
    assert all(p.returncode == 0 for p in procs), "\n----\n".join(x[-3000:] for x in logs)
    assert f"resuming from update {done}" in logs[0]
    single = tmp_path / "single"
    assert train_script.main([*TWO_UPDATES, *total, "--out", str(single)]) == 0
    rows = training.read_metrics(out)
    assert [r["update"] for r in rows] == list(range(1, done + 2))
    np.testing.assert_allclose(_numbers(rows), _numbers(training.read_metrics(single)), rtol=1e-4, atol=1e-5)
    _close_trees(ckpt.load_policy(out).params, ckpt.load_policy(single).params)


@pytest.mark.slow  # two processes coordinating through jax.distributed (a multi-process run)
def test_two_process_resume_refuses_a_run_directory_only_one_process_sees(tmp_path):
    """Multi-process --resume needs the run directory on a shared file system: when process 1 does not see the
    checkpoint that process 0 sees, both stop with the reason (instead of process 1 starting afresh and the
    two waiting on each other in different programs)."""
    seen, unseen = tmp_path / "seen", tmp_path / "unseen"
    assert train_script.main([*TWO_UPDATES, "--total-steps", "1024", "--out", str(seen)]) == 0
    unseen.mkdir()
    (unseen / "config.yaml").write_text((seen / "config.yaml").read_text())
    port = _free_port()
    procs = [subprocess.Popen([sys.executable, str(REPO / "train.py"), "--resume", str(d), "--total-steps", "2048",
                               "--coordinator", f"127.0.0.1:{port}", "--num-processes", "2", "--process-id", str(i)],
                              env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for i, d in enumerate((seen, unseen))]
    logs = _wait_all(procs, timeout=240)
    assert [p.returncode for p in procs] == [2, 2], "\n----\n".join(x[-3000:] for x in logs)
    for log in logs:
        assert "process(es) [1] do not see the checkpoints" in log and "shares" in log


def test_train_py_imports_start_no_jax_backend():
    """jax.distributed.initialize must run before any backend starts: importing what train.py imports and
    parsing its arguments must not start one (a module-level jnp constant once did)."""
    code = textwrap.dedent(f"""
        import sys
        from jax._src import xla_bridge
        from quadjax.cli import train  # noqa: F401  (imports what the command imports)
        from quadjax.training.config import parse_train_args
        parse_train_args(["--config", {str(SMOKE)!r}, "--encoder", "pointnet"])
        sys.exit(1 if xla_bridge._backends else 0)
    """)
    assert subprocess.run([sys.executable, "-c", code], cwd=REPO).returncode == 0
