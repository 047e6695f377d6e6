"""Benchmarks: ``python -m quadjax.bench {sim,env,train} --num-envs N [--json]``.

Prints simulator, environment or full-training throughput (steps per second, compile seconds, device).
"""

from __future__ import annotations

import argparse
import json
import sys


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m quadjax.bench", description=__doc__)
    sub = p.add_subparsers(dest="what", required=True)
    for name, help_ in (
        ("sim", "simulator: RK4 + controller + path projection + LiDAR at the agent rate"),
        ("env", "environment with random actions and auto-reset"),
        ("train", "full PPO iterations (rollout + update)"),
    ):
        s = sub.add_parser(name, help=help_)
        s.add_argument("--num-envs", type=int, default=512 if name != "train" else 64)
        s.add_argument("--json", action="store_true", help="print one JSON object")
        if name in ("sim", "env"):
            s.add_argument("--scenario", default="expert")
            s.add_argument("--agent-steps", type=int, default=100, help="agent steps per timed call")
        if name == "env":
            s.add_argument("--per-env-reset", action="store_true", help="time vmap(step) instead of batch_step")
        if name == "train":
            s.add_argument("--config", default=None, help="YAML config (default: configs/default.yaml)")
            s.add_argument("--num-steps", type=int, default=None, help="rollout steps per env (default: config's)")
            s.add_argument("--scenario", default=None, help="scenario (default: config's)")
            s.add_argument("--updates", type=int, default=2, help="timed PPO updates (after one warm-up update)")
            s.add_argument("--num-seeds", type=int, default=1, help="seeds vmapped in one program")
            s.add_argument("--devices", type=int, default=None, help="devices the env batch is sharded over (all)")
    args = p.parse_args(argv)
    if args.num_envs < 1:
        p.error(f"--num-envs {args.num_envs}: must be >= 1")

    from quadjax import benchmark

    if args.what == "sim":
        res = benchmark.bench_sim(args.num_envs, args.scenario, args.agent_steps)
    elif args.what == "env":
        res = benchmark.bench_env(args.num_envs, args.scenario, args.agent_steps, batched_reset=not args.per_env_reset)
    else:
        res = bench_train(args.num_envs, args.config, args.updates, args.num_steps, args.scenario,
                          num_seeds=args.num_seeds, devices=args.devices)
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:>20}: {v:,.1f}" if isinstance(v, float) else f"{k:>20}: {v}")
    return 0


def bench_train(
    num_envs: int,
    config_file: str | None = None,
    updates: int = 2,
    num_steps: int | None = None,
    scenario: str | None = None,
    num_seeds: int = 1,
    devices: int | None = None,
) -> dict:
    """Full PPO iterations (rollout + GAE + epochs of minibatch updates) of the training program.

    The config is ``config_file`` (default configs/default.yaml) with ``num_envs`` (and optionally
    ``num_steps`` / ``scenario``) replaced. ``compile_s`` is the XLA compilation of one update (the program
    train.py calls; ``init_s`` covers building the initial runner state); after one warm-up update,
    ``updates`` updates are timed. ``num_seeds`` seeds run vmapped and the env batch is sharded over
    ``devices`` devices (default all) exactly as in train.py; ``agent_steps_per_s`` counts all seeds.
    """
    import time
    from pathlib import Path

    import jax

    from quadjax import ppo, scaling
    from quadjax.config import TrainConfig, default_config_path, load_yaml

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
    trainer = ppo.make_trainer(config)
    scaled = scaling.ScaledTrainer(trainer, num_seeds, scaling.make_mesh(devices))
    t0 = time.perf_counter()
    runner = jax.block_until_ready(scaled.init())
    init_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    step = scaled.compile_updates(runner, 1)
    compile_s = time.perf_counter() - t0
    runner, _ = jax.block_until_ready(step(runner))  # warm-up
    t0 = time.perf_counter()
    for _ in range(updates):
        runner, metrics = step(runner)
    jax.block_until_ready(metrics)
    dt = time.perf_counter() - t0
    agent_steps = updates * config.batch_size * num_seeds
    d = scaled.mesh.devices.flat[0]
    return {
        "agent_steps_per_s": agent_steps / dt,
        "sim_steps_per_s": agent_steps * getattr(trainer.env, "num_sim_substeps", 1) / dt,
        "num_envs": num_envs,
        "num_steps": config.num_steps,
        "scenario": config.scenario,
        "compile_s": compile_s,
        "init_s": init_s,
        "num_seeds": num_seeds,
        "devices": scaled.num_devices,
        "device": f"{scaled.num_devices} x {d.platform}:{getattr(d, 'device_kind', '')}".rstrip(":"),
    }


if __name__ == "__main__":
    sys.exit(main())
