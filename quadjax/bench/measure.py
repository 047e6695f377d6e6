"""Throughput measurements behind ``python -m quadjax.bench``: simulator, environment, full training.

Each measurement compiles once, warms up (the first call, excluded from the timing), then times a fixed
number of compiled calls, ``repeats`` times, and reports the median; compilation time is reported separately.
Figures are steps per second of wall-clock time on the device each result names.
"""

from __future__ import annotations

import time
from typing import Any

import jax
import numpy as np

import quadjax.env as qenv
from quadjax.runtime import devices as qdev


def _device() -> str:
    """The device the single-device measurements run on (``"1 x cpu"``)."""
    return qdev.describe(qdev.make_mesh(1))


def _time_scan(fn, carry, repeats: int) -> tuple[float, float, Any]:
    """(compile + first call [s], median seconds per call over ``repeats`` timed calls, carry)."""
    t0 = time.perf_counter()
    carry = jax.block_until_ready(fn(carry))  # compile + first run: the warm-up
    compile_s = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        carry = jax.block_until_ready(fn(carry))
        times.append(time.perf_counter() - t0)
    return compile_s, float(np.median(times)), carry


def bench_sim(num_envs: int, scenario: str = "expert", agent_steps: int = 100, repeats: int = 3, seed: int = 0,
              controller: str = "thesis"):
    """Simulator alone: RK4 + controller (kind ``controller``) + path projections + LiDAR at the agent rate, zero
    action, no reset."""
    env = qenv.make(scenario, controller=controller)
    params = env.default_params
    _, state = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(seed), num_envs), params)
    step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
    keys = jax.random.split(jax.random.PRNGKey(seed + 1), num_envs)
    actions = env.action_space.zeros((num_envs,))

    @jax.jit
    def run(state):
        def body(s, _):
            return step(keys, s, actions, params)[1], None

        return jax.lax.scan(body, state, None, length=agent_steps)[0]

    compile_s, dt, _ = _time_scan(run, state, repeats)
    sim_steps = num_envs * agent_steps * env.num_sim_substeps
    return {
        "sim_steps_per_s": sim_steps / dt,
        "agent_steps_per_s": num_envs * agent_steps / dt,
        "num_envs": num_envs,
        "scenario": scenario,
        "controller": controller,
        "compile_s": compile_s,
        "device": _device(),
    }


def bench_env(
    num_envs: int, scenario: str = "expert", agent_steps: int = 100, repeats: int = 3, seed: int = 0,
    batched_reset: bool = True, controller: str = "thesis",
):
    """Full environment: uniform random actions, auto-reset on (``batch_step``, or ``vmap(step)``); controller
    kind ``controller``."""
    env = qenv.make(scenario, controller=controller)
    params = env.default_params
    _, state = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(seed), num_envs), params)
    step = env.batch_step if batched_reset else jax.vmap(env.step, in_axes=(0, 0, 0, None))

    @jax.jit
    def run(carry):
        def body(c, _):
            s, key = c
            key, k_a, k_s = jax.random.split(key, 3)
            a = jax.random.uniform(k_a, (num_envs, *env.action_space.shape), minval=-1.0, maxval=1.0)
            return (step(jax.random.split(k_s, num_envs), s, a, params)[1], key), None

        return jax.lax.scan(body, carry, None, length=agent_steps)[0]

    compile_s, dt, _ = _time_scan(run, (state, jax.random.PRNGKey(seed + 1)), repeats)
    return {
        "sim_steps_per_s": num_envs * agent_steps * env.num_sim_substeps / dt,
        "agent_steps_per_s": num_envs * agent_steps / dt,
        "num_envs": num_envs,
        "scenario": scenario,
        "controller": controller,
        "auto_reset": "batched" if batched_reset else "per-env",
        "compile_s": compile_s,
        "device": _device(),
    }


def bench_train(
    num_envs: int,
    config_file: str | None = None,
    updates: int = 2,
    num_steps: int | None = None,
    scenario: str | None = None,
    num_seeds: int = 1,
    devices: int | None = None,
    config: Any = None,
    repeats: int = 3,
    untaught: bool = True,
) -> dict:
    """Full PPO iterations (rollout + GAE + epochs of minibatch updates) of the training program.

    The config is ``config_file`` (default configs/default.yaml) with ``num_envs`` (and optionally
    ``num_steps`` / ``scenario``) replaced. ``compile_s`` is the XLA compilation of one update (the program
    train.py calls; ``init_s`` covers building the initial runner state); after a warm-up call,
    ``repeats`` calls of ``updates`` updates are timed and the median is reported. ``num_seeds`` seeds run
    vmapped and the env batch is sharded over ``devices`` devices (default all) exactly as in train.py;
    ``agent_steps_per_s`` counts all seeds.
    ``config`` (a `TrainConfig`) replaces ``config_file``. Where the config anneals distillation to 0 (the
    default's), the untaught update (`quadjax.training.ppo.Trainer.update_untaught`) is timed as well and
    ``agent_steps_per_s`` is the whole run's (``teaching_updates`` taught updates, the rest untaught), beside
    ``taught_agent_steps_per_s`` and ``untaught_agent_steps_per_s`` (``untaught=False``: the taught update only).
    """
    from pathlib import Path

    from quadjax.training import scaling, task
    from quadjax.training.config import TrainConfig, default_config_path, load_yaml

    if config is None:  # a `TrainConfig` given directly (e.g. scripts/profile_training.py's variants) wins
        path = Path(config_file) if config_file else default_config_path()
        config = load_yaml(path) if path else TrainConfig()
    changes: dict = {"num_envs": num_envs}
    if num_steps is not None:
        changes["num_steps"] = num_steps
    if scenario is not None:
        changes["scenario"] = scenario
    steps = changes.get("num_steps", config.num_steps)
    changes["total_steps"] = max(config.total_steps, num_envs * steps)
    config = config.replace(**changes)
    trainer = task.make_task_trainer(config)
    scaled = scaling.ScaledTrainer(trainer, num_seeds, scaling.make_mesh(devices))
    t0 = time.perf_counter()
    runner = jax.block_until_ready(scaled.init())
    init_s = time.perf_counter() - t0
    def timed(teach: bool, runner):
        """(compile [s], median s per update over ``repeats`` calls of ``updates`` updates after a warm-up call,
        runner)."""
        t0 = time.perf_counter()
        step = scaled.compile_updates(runner, 1, teach)
        compile_s = time.perf_counter() - t0

        def several(r):
            for _ in range(updates):
                r, _ = step(r)
            return r

        _, per_call, runner = _time_scan(several, runner, repeats)
        return compile_s, per_call / updates, runner

    compile_s, per_update, runner = timed(True, runner)
    agent_steps = config.batch_size * num_seeds  # per update, all seeds
    result = {"agent_steps_per_s": agent_steps / per_update}
    taught, total = trainer.teaching_updates, trainer.num_updates
    # distillation annealed to 0: the second part of the run is untaught
    if untaught and taught is not None and 0 < taught < total:
        _, untaught_update, _ = timed(False, runner)
        run_s = taught * per_update + (total - taught) * untaught_update
        result = {
            "agent_steps_per_s": total * agent_steps / run_s,
            "taught_agent_steps_per_s": agent_steps / per_update,
            "untaught_agent_steps_per_s": agent_steps / untaught_update,
            "teaching_updates": taught,
            "num_updates": total,
        }
    result.update({
        "sim_steps_per_s": result["agent_steps_per_s"] * getattr(trainer.env, "num_sim_substeps", 1),
        "num_envs": num_envs,
        "num_steps": config.num_steps,
        "scenario": config.scenario,
        "compile_s": compile_s,
        "init_s": init_s,
        "num_seeds": num_seeds,
        "devices": scaled.num_devices,
        "timing": f"median of {repeats} calls of {updates} update(s), after a warm-up call per program",
        "device": qdev.describe(scaled.mesh),
    })
    return result


def bench_all() -> dict:
    """The three headline figures with their defaults: simulator steps/s (`bench_sim`, expert, 512 envs),
    environment agent steps/s (`bench_env`, random actions, auto-reset, 512 envs) and training agent
    steps/s (`bench_train`, default config, 64 envs), plus each measurement's details."""
    sim, env, train = bench_sim(512), bench_env(512), bench_train(64)
    return {
        "sim_steps_per_s": sim["sim_steps_per_s"],
        "agent_steps_per_s": env["agent_steps_per_s"],
        "train_agent_steps_per_s": train["agent_steps_per_s"],
        "device": train["device"],
        "sim": sim,
        "env": env,
        "train": train,
    }
