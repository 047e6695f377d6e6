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
            s.add_argument("--updates", type=int, default=2, help="timed PPO updates")
    args = p.parse_args(argv)
    if args.num_envs < 1:
        p.error(f"--num-envs {args.num_envs}: must be >= 1")

    from quadjax import benchmark

    if args.what == "sim":
        res = benchmark.bench_sim(args.num_envs, args.scenario, args.agent_steps)
    elif args.what == "env":
        res = benchmark.bench_env(args.num_envs, args.scenario, args.agent_steps, batched_reset=not args.per_env_reset)
    else:
        res = benchmark.bench_train(args.num_envs, config_file=args.config, updates=args.updates)
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:>20}: {v:,.1f}" if isinstance(v, float) else f"{k:>20}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
