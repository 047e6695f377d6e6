"""Benchmarks: ``python -m quadjax.bench {sim,env,train,all,swarm} [--num-envs N] [--json]``.

Prints simulator, environment or full-training throughput (steps per second, compile seconds, device);
``sim`` and ``env`` take ``--controller KIND`` (`quadjax.sim.controller.CONTROLLERS`; default the thesis's).
``all`` runs the three with their defaults and prints simulator steps/s, agent steps/s and training steps/s in
one object. ``swarm`` measures agent steps/s against the agents per world at a fixed number of agents per batch
(``--agents-per-batch``) and the LiDAR's cost against the number of other vehicles (`quadjax.bench.swarm`). The
measurements live in `quadjax.bench.measure`.

Every result also carries the machine: ``cpu`` (model and widest vector ISA), ``cpus`` and the 1-minute load
average before and after the measurement (``load_before`` / ``load_after``; None where the OS has none). On the
shared 2-vCPU development machine the same program reads up to 2x apart between a quiet and a loaded hour
(docs/performance.md), so a figure taken with the load average well above the benchmark's own ~1 is not
comparable with one taken on a quiet machine, nor one taken on another CPU model.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path


def cpu_description() -> str | None:
    """``"<model name>, family F model M, <widest vector ISA>"`` from /proc/cpuinfo (Linux), else None.

    Two machines of one kind can carry different CPUs (an AVX2-only AMD EPYC beside CPUs with AVX-512), and
    the vector ISA moves both the throughput and float32 rounding of XLA:CPU's code."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return None
    fields: dict[str, str] = {}
    for line in text.splitlines():
        if not line.strip():
            break  # the first processor's block
        name, _, value = line.partition(":")
        fields[name.strip()] = value.strip()
    flags = set(fields.get("flags", "").split())
    isa = next((f for f in ("avx512f", "avx2", "avx", "sse4_2") if f in flags), "baseline")
    family, model = fields.get("cpu family", "?"), fields.get("model", "?")
    return f"{fields.get('model name', '?')}, family {family} model {model}, {isa}"


def load_average() -> float | None:
    """The 1-minute load average (runnable processes, all users), or None where the OS does not report one."""
    try:
        return round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):
        return None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m quadjax.bench", description=__doc__)
    sub = p.add_subparsers(dest="what", required=True)
    for name, help_ in (
        ("sim", "simulator: RK4 + controller + path projection + LiDAR at the agent rate"),
        ("env", "environment with random actions and auto-reset"),
        ("train", "full PPO iterations (rollout + update)"),
        ("all", "sim, env and train with their default sizes, one JSON object"),
        ("swarm", "swarm: agent steps/s vs agents per world, LiDAR cost vs other vehicles"),
    ):
        s = sub.add_parser(name, help=help_)
        if name == "swarm":
            s.add_argument("--agents-per-batch", type=int, default=256)
            s.add_argument("--agent-steps", type=int, default=20, help="agent steps per timed call")
            s.add_argument("--controller", default="dob", help="controller kind (EnvParams.controller)")
        elif name != "all":
            s.add_argument("--num-envs", type=int, default=512 if name != "train" else 64)
        s.add_argument("--json", action="store_true", help="print one JSON object")
        if name in ("sim", "env"):
            s.add_argument("--scenario", default="expert")
            s.add_argument("--agent-steps", type=int, default=100, help="agent steps per timed call")
            s.add_argument("--controller", default="thesis",
                           help="controller kind (EnvParams.controller: 'thesis' or 'dob')")
        if name == "env":
            s.add_argument("--per-env-reset", action="store_true", help="time vmap(step) instead of batch_step")
        if name == "train":
            s.add_argument("--config", default=None, help="YAML config (default: configs/default.yaml)")
            s.add_argument("--num-steps", type=int, default=None, help="rollout steps per env (default: config's)")
            s.add_argument("--scenario", default=None, help="scenario (default: config's)")
            s.add_argument("--updates", type=int, default=2, help="timed PPO updates per repeat (after one warm-up)")
            s.add_argument("--repeats", type=int, default=3, help="timed repeats; the median is reported")
            s.add_argument("--num-seeds", type=int, default=1, help="seeds vmapped in one program")
            s.add_argument("--devices", type=int, default=None, help="devices the env batch is sharded over (all)")
    args = p.parse_args(argv)
    if getattr(args, "agents_per_batch", 1) < 1 or getattr(args, "agent_steps", 1) < 1:
        p.error("--agents-per-batch and --agent-steps: must be >= 1")
    if getattr(args, "num_envs", 1) < 1:
        p.error(f"--num-envs {args.num_envs}: must be >= 1")
    if getattr(args, "num_seeds", 1) < 1:
        p.error(f"--num-seeds {args.num_seeds}: must be >= 1")
    if getattr(args, "devices", None) is not None and args.devices < 1:
        p.error(f"--devices {args.devices}: must be >= 1")

    if getattr(args, "controller", "thesis") != "thesis":
        from quadjax.sim.controller import CONTROLLERS

        if args.controller not in CONTROLLERS:
            p.error(f"--controller {args.controller}: allowed {', '.join(CONTROLLERS)}")

    from quadjax.bench import measure as benchmark

    load_before = load_average()
    if args.what == "sim":
        res = benchmark.bench_sim(args.num_envs, args.scenario, args.agent_steps, controller=args.controller)
    elif args.what == "env":
        res = benchmark.bench_env(args.num_envs, args.scenario, args.agent_steps, batched_reset=not args.per_env_reset,
                                  controller=args.controller)
    elif args.what == "swarm":
        from quadjax.bench.swarm import bench_swarm

        res = bench_swarm(args.agents_per_batch, args.agent_steps, controller=args.controller)
    elif args.what == "train":
        res = benchmark.bench_train(args.num_envs, args.config, args.updates, args.num_steps, args.scenario,
                                    num_seeds=args.num_seeds, devices=args.devices, repeats=args.repeats)
    else:
        res = benchmark.bench_all()
    res.update(cpu=cpu_description(), cpus=os.cpu_count(), load_before=load_before, load_after=load_average())
    if args.json:
        print(json.dumps(res))
    elif args.what == "swarm":
        print("agents per world | worlds | agent steps/s | compile s")
        for r in res.pop("agents"):
            print(f"{r['num_agents']:>16} | {r['worlds']:>6} | {r['agent_steps_per_s']:>13,.0f} | {r['compile_s']:.1f}")
        print(f"single-agent env ({res['single_agent']['envs']} envs): "
              f"{res.pop('single_agent')['agent_steps_per_s']:,.0f} agent steps/s")
        print("other vehicles | sphere slots | scans/s")
        for r in res.pop("lidar"):
            print(f"{r['other_vehicles']:>14} | {r['sphere_slots']:>12} | {r['scans_per_s']:,.0f}")
        for k, v in res.items():
            print(f"{k:>20}: {v}")
    else:
        for k, v in res.items():
            print(f"{k:>20}: {v:,.1f}" if isinstance(v, float) else f"{k:>20}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
