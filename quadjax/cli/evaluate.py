"""Evaluate a policy on the thesis's test suites (thesis 3.5, Tables 4.1-4.3).

    python evaluate.py --suite controller            # Table 4.1: the path-following controller alone
    python evaluate.py --suite unseen                # Table 4.3 with the policy shipped in the package
    python evaluate.py --suite all --policy runs/X --episodes 100 --json results.json --plots figs/
    python evaluate.py --suite robustness --json r.json --plots figs/   # success vs perturbation level
    python evaluate.py --suite robustness --policy controller --controller dob --only beginner/wind=8
    python evaluate.py --suite swarm --episodes 50 --json swarm.json --plots figs/   # every agent of a swarm

Every row's episodes run batched (vmap) in one compiled program, split over the local devices (``--devices``)
and, under ``jax.distributed`` (``--coordinator``), over every process's devices, as train.py splits its
environments. Per-episode outcomes do not depend on the device count.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import jax

from quadjax.evaluation import robustness
from quadjax.evaluation import swarm as swarm_eval
from quadjax.evaluation.episodes import make_episode_runner, summarize, zero_policy
from quadjax.policies import THESIS_RESULTS, load_policy_fn
from quadjax.worlds import families as novel
from quadjax.worlds import scenarios as qscen

SUITES = {
    "controller": ("beginner", "beginner_off_path"),
    "standard": qscen.STANDARD_SUITE,
    "unseen": qscen.UNSEEN_SUITE,
    "novel": novel.FAMILIES,  # generalisation worlds (quadjax.worlds.families), never drawn in training
}
SUITES["all"] = SUITES["standard"] + SUITES["unseen"]
SUITES["full"] = SUITES["all"] + SUITES["novel"]
SUITES["custom"] = ()  # only the worlds given with --scenario-file
# success against the level of each perturbation (quadjax.evaluation.robustness), on the intermediate and expert worlds
ROBUSTNESS_ROWS = {name: (kind, level, world) for name, kind, level, world in robustness.rows()}
SUITES["robustness"] = tuple(ROBUSTNESS_ROWS)
# many quadcopters in one world, each flying the policy on its own LiDAR (quadjax.evaluation.swarm); the controller
# alone and the reactive baseline are evaluated beside the policy
SUITES["swarm"] = tuple(swarm_eval.ROWS)
CONTROLLER_ROW_NAMES = {"beginner": "beginner-on-path", "beginner_off_path": "beginner-off-path"}


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.0f} %"


def _m(x: float | None) -> str:
    return "–" if x is None else f"{x:.3f} m"


def markdown_table(rows: list[dict], controller: bool) -> str:
    if controller:
        head = (
            "| scenario | episodes | success | progression | APE "
            "| thesis success | thesis progression | thesis APE |"
        )
        sep = "|---|---|---|---|---|---|---|---|"
    else:
        head = (
            "| scenario | episodes | success | collision | timeout | progression | APE "
            "| thesis success | thesis collision | thesis progression | thesis APE |"
        )
        sep = "|---|---|---|---|---|---|---|---|---|---|---|"
    lines = [head, sep]
    for r in rows:
        t = THESIS_RESULTS.get(r["scenario"], {})
        if controller:
            lines.append(
                f"| {r['scenario']} | {r['episodes']} | {_pct(r['success_rate'])} | {_pct(r['progression'])} "
                f"| {_m(r['ape_m'])} | {_pct(t.get('success'))} | {_pct(t.get('progression'))} | {_m(t.get('ape_m'))} |"
            )
        else:
            lines.append(
                f"| {r['scenario']} | {r['episodes']} | {_pct(r['success_rate'])} | {_pct(r['collision_rate'])} "
                f"| {_pct(r['timeout_rate'])} | {_pct(r['progression'])} | {_m(r['ape_m'])} "
                f"| {_pct(t.get('success'))} | {_pct(t.get('collision'))} | {_pct(t.get('progression'))} "
                f"| {_m(t.get('ape_m'))} |"
            )
    return "\n".join(lines)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--suite", choices=sorted(SUITES), default="all")
    p.add_argument(
        "--policy",
        default=None,
        help="RUN_DIR, checkpoint file, 'zero'/'controller' (the controller alone), 'reactive' (LiDAR heuristic), "
        "'planner' (privileged upper bound), the shipped 'spherical_wind' (the earlier default, the start of "
        "the default's fine-tune), 'spherical' (trained in still air), 'offset' (the thesis's waypoint-offset "
        "action) or 'swarm' (fine-tuned on swarms); default: the shipped default policy ('default'), with "
        "--suite swarm the shipped 'swarm'",
    )
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--novel-worlds", type=int, default=100,
                   help="worlds generated per family of --suite novel (episodes draw from them uniformly)")
    p.add_argument("--seed", type=int, default=12345, help="evaluation seed (training never uses seeds >= 10000)")
    p.add_argument("--scenario-file", action="append", default=[], help="custom world (JSON/YAML); repeatable")
    p.add_argument("--only", action="append", default=[], metavar="ROW",
                   help="evaluate only this row of --suite (repeatable); each row keeps its seed within the suite, "
                        "so its numbers equal the full suite's")
    p.add_argument("--action", default=None,
                   help="action kind of the env the planner policies fly (quadjax.registry.ACTIONS, e.g. "
                        "'spherical'); a learned policy brings its own")
    p.add_argument("--controller", default=None,
                   help="controller kind the policy's waypoints are flown with (EnvParams.controller: 'thesis', the "
                        "thesis's, or 'dob', the disturbance-observer one); default: the policy's own (a learned "
                        "policy's env options), else 'thesis'")
    p.add_argument("--json", dest="json_file", default=None, help="write the results as JSON")
    p.add_argument("--plots", default=None, help="directory for figures")
    p.add_argument("--devices", type=int, default=None,
                   help="devices the episodes are split over (default: all; episodes are padded to a multiple)")
    p.add_argument("--coordinator", default=None, help="HOST:PORT of process 0 (multi-host, jax.distributed)")
    p.add_argument("--num-processes", type=int, default=None)
    p.add_argument("--process-id", type=int, default=None)
    args = p.parse_args(argv)
    if args.devices is not None and args.devices < 1:
        p.error(f"--devices {args.devices}: must be >= 1")
    if not 1 <= args.novel_worlds <= 10_000:
        p.error(f"--novel-worlds {args.novel_worlds}: allowed 1..10000")
    if args.episodes < 1 or args.episodes > 100_000:
        p.error(f"--episodes {args.episodes}: allowed 1..100000")
    for f in args.scenario_file:
        if not Path(f).is_file():
            p.error(f"--scenario-file {f}: no such file")
    if args.suite == "custom" and not args.scenario_file:
        p.error("--suite custom needs at least one --scenario-file")
    from quadjax.registry import ACTIONS

    if args.action is not None and args.action not in ACTIONS:
        p.error(f"--action {args.action}: allowed {', '.join(ACTIONS)}")
    if args.action is not None and not (args.policy or "").startswith("planner"):
        p.error(f"--action {args.action}: only for --policy planner* (a learned policy flies the action it was "
                "trained with)")
    from quadjax.sim.controller import CONTROLLERS

    if args.controller is not None and args.controller not in CONTROLLERS:
        p.error(f"--controller {args.controller}: allowed {', '.join(CONTROLLERS)}")
    bad = [r for r in args.only if r not in SUITES[args.suite]]
    if bad:
        p.error(f"--only {bad[0]}: not a row of --suite {args.suite} (rows: {', '.join(SUITES[args.suite])})")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from quadjax.runtime import devices as qdev
    from quadjax.training.config import ConfigError

    try:
        qdev.initialize_distributed(args.coordinator, args.num_processes, args.process_id)  # before any JAX use
        qdev.enable_compilation_cache()
        mesh = qdev.make_mesh(args.devices)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    writer = jax.process_index() == 0  # in a multi-process run only process 0 prints tables and writes files

    def progress(message: str) -> None:
        if writer:
            print(message, file=sys.stderr, flush=True)

    import quadjax.env as qenv

    if args.suite == "swarm" and args.policy is None:
        args.policy = "swarm"  # the shipped swarm policy; `--policy default` is the single-agent one
    controller = args.suite == "controller"
    if controller and args.policy not in (None, "zero", "controller"):
        print("note: --suite controller evaluates the controller alone; --policy is ignored", file=sys.stderr)
    try:
        policy_name, policy = ("controller", zero_policy) if controller else load_policy_fn(args.policy)
    except (FileNotFoundError, ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2

    env_options = dict(getattr(policy, "env_options", {}))  # e.g. the LiDAR history the policy was trained with
    if args.action is not None:  # a planner policy in another action kind (parse_args checked the policy)
        env_options = {**env_options, "action": args.action}
    if args.controller is not None:  # the flag wins over the policy's own controller kind
        env_options = {**env_options, "controller": args.controller}
    if args.suite == "swarm":
        return _swarm_suite(args, policy_name, policy, env_options, progress, writer)
    controller_kind = env_options.get("controller", "thesis")
    worlds: list[tuple[str, object]] = [(name, name) for name in SUITES[args.suite]]
    for f in args.scenario_file:  # validated before anything compiles
        try:
            worlds.append((Path(f).stem, qscen.load_world_file(f)))
        except ValueError as exc:
            print(f"error: --scenario-file {exc}", file=sys.stderr)
            return 2

    rows = []
    last = None  # (row name, env) of the last row evaluated
    runners: dict[int, object] = {}
    t_all = time.time()
    for i, (row_name, scenario) in enumerate(worlds):
        if args.only and row_name not in args.only and i < len(SUITES[args.suite]):
            continue
        if row_name in novel.FAMILIES:  # a seeded family of generated worlds; the evaluation seed picks them
            env = qenv.make(novel.family_specs(row_name, args.seed + i, args.novel_worlds), **env_options)
        elif row_name in ROBUSTNESS_ROWS:  # a world with one perturbation at one level (same program for all)
            kind, level, world = ROBUSTNESS_ROWS[row_name]
            env = qenv.make(world, perturb=robustness.row_perturbation(kind, level), **env_options)
        else:
            env = qenv.make(scenario, **env_options)
        last = (row_name, env)  # the flight animation shows the last row evaluated, in its own env
        cap = env.default_params.scenarios.obstacle_capacity
        if cap not in runners:  # one compiled program per obstacle capacity
            runners[cap] = make_episode_runner(env, policy, args.episodes, mesh=mesh)
        t0 = time.time()
        progress(f"[{i + 1}/{len(worlds)}] {row_name}: {args.episodes} episodes ...")
        outcomes = qdev.to_host(runners[cap](jax.random.PRNGKey(args.seed + i), env.default_params))
        name = CONTROLLER_ROW_NAMES.get(row_name, row_name) if controller else row_name
        row = summarize(outcomes, name)
        row["wall_s"] = round(time.time() - t0, 2)
        rows.append(row)
        progress(
            f"    success {row['success_rate']:.0%}  collision {row['collision_rate']:.0%}  "
            f"progression {row['progression']:.0%}  APE {row['ape_m']:.3f} m  ({row['wall_s']} s)"
        )
        if args.plots and writer and args.suite != "robustness":
            from quadjax.evaluation.plotting import scenario_figures

            scenario_figures(env, policy, Path(args.plots), row_name, seed=args.seed + i)

    if not writer:
        return 0
    where = qdev.describe(mesh) + (f" over {jax.process_count()} processes" if jax.process_count() > 1 else "")
    print(f"\npolicy: {policy_name}   controller: {controller_kind}   episodes per row: {args.episodes}   "
          f"seed: {args.seed}\n")
    print(markdown_table(rows, controller))
    print(f"\nwall time {time.time() - t_all:.1f} s on {where}")
    if args.json_file:
        out = {"policy": policy_name, "controller": controller_kind, "suite": args.suite, "seed": args.seed,
               "devices": where, "rows": rows}
        Path(args.json_file).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json_file).write_text(json.dumps(out, indent=2))
    if args.plots and args.suite == "robustness":
        Path(args.plots).mkdir(parents=True, exist_ok=True)
        figure = Path(args.plots) / "robustness.png"
        robustness.plot({policy_name: rows}, figure, title=f"robustness: {policy_name}")
        print(f"figure: {figure} (several policies in one: python scripts/plot_robustness.py A.json B.json ...)")
    elif args.plots and not controller and last is not None:
        from quadjax.evaluation.plotting import flight_animation

        name, env = last  # not worlds[-1]: with --only, or a generated family as the last row, that is another world
        gif = flight_animation(env, policy, Path(args.plots), seed=args.seed, name=name)
        print(f"figures in {args.plots} (flight animation: {gif.name})")
    return 0


def _swarm_suite(args: argparse.Namespace, policy_name: str, policy, env_options: dict, progress, writer: bool) -> int:
    """``--suite swarm``: the policy, the controller alone and the reactive baseline on every row (or ``--only``);
    the controller kind is ``--controller``, else the policy's own, else the swarm's default ("dob")."""
    from quadjax.agents.reactive import reactive_policy

    swarm = swarm_eval
    if getattr(policy, "privileged", False):
        print(f"error: --policy {args.policy}: a privileged policy reads the world; the swarm's agents see only "
              "their LiDAR", file=sys.stderr)
        return 2
    if args.devices not in (None, 1) or jax.process_count() > 1:
        print("note: --suite swarm runs on one device", file=sys.stderr)
    kind = args.controller or env_options.get("controller", "dob")
    policies = [("controller (zero action)", zero_policy, {"controller": kind}),
                ("reactive (LiDAR potential field)", reactive_policy, {"controller": kind})]
    if args.policy not in ("zero", "controller", "reactive"):
        policies.append((policy_name, policy, {**env_options, "controller": kind}))
    rows = [r for r in SUITES["swarm"] if not args.only or r in args.only]
    t0 = time.time()
    results = swarm.run_suite(policies, rows, args.episodes, args.seed, progress)
    if not writer:
        return 0
    print(f"\nswarm suite   controller: {kind}   episodes per row: {args.episodes}   seed: {args.seed}\n")
    print(swarm.markdown_table(results))
    print(f"\nwall time {time.time() - t0:.1f} s on {jax.devices()[0].platform}")
    if args.json_file:
        out = {"policy": policy_name, "controller": kind, "suite": "swarm", "seed": args.seed,
               "episodes": args.episodes, "rows": results}
        Path(args.json_file).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json_file).write_text(json.dumps(out, indent=2))
    if args.plots:
        order = list(SUITES["swarm"])
        for row in rows:
            if row in ("swap-8", "crossing-8") or args.only:
                traces = swarm.row_traces(policies, row, args.seed + order.index(row))
                figure = swarm.plot_traces(traces, Path(args.plots) / f"swarm_{row}.png",
                                           title=f"{row}: top-down traces")
                name, trace = list(traces.items())[-1]  # the evaluated policy's flight (listed last), animated
                gif = swarm.animate_traces(trace, Path(args.plots) / f"swarm_{row}.gif", title=f"{row}: {name}")
                print(f"figures: {figure}, {gif}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
