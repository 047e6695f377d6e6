"""Per-fusion profile of the simulator step: XLA:CPU's own timing of every fusion (thunk) of the
compiled step, read from a `jax.profiler` trace (its perfetto JSON).

    python scripts/trace_fusions.py SCENARIO NUM_ENVS AGENT_STEPS [ACTION] [--where] [--lines] [--count]

SCENARIO is a named scenario or "mixture" (the default config's training mixture); ACTION an action kind
("offset", "spherical"; default: the scenario's). Prints the traced total, the time per fusion kind (the name
without its number) and the 45 most expensive fusions with their call counts; ``--where`` adds the JAX
operation each of the top fusions came from (the compiled HLO's metadata), ``--lines`` the time per source line
(file:line of the operation each fusion's metadata names; the fusion's root, so a fusion's whole time goes to
one line), ``--count`` the number of thunks that run once per simulation step (those called AGENT_STEPS x
sub-steps times) and their share of the traced time: at 64 environments that count, not arithmetic, sets the
simulator's speed (docs/performance.md).
"""

from __future__ import annotations

import collections
import glob
import gzip
import json
import re
import shutil
import sys
import tempfile

import jax

import quadjax.env as qenv
from quadjax.training.config import default_config_path, load_yaml


def _default_mixture():
    """The default config's training mixture (configs/default.yaml), as `scripts/profile_training.py` reads it."""
    scenario = load_yaml(default_config_path()).scenario
    return scenario if isinstance(scenario, str) else dict(scenario)


def _stack_frames(text: str) -> dict[int, str]:
    """stack_frame_id -> "file:line function" of the innermost frame in quadjax's own code, from the
    FileNames / FunctionNames / FileLocations / StackFrames tables of a compiled module's text."""

    def table(name: str) -> list[str]:
        block = re.search(name + r"\n(.*?)\n\n", text, re.S)
        return block.group(1).splitlines() if block else []

    files = {int(r.split(" ", 1)[0]): r.split(" ", 1)[1].strip('"') for r in table("FileNames")}
    funcs = {int(r.split(" ", 1)[0]): r.split(" ", 1)[1].strip('"') for r in table("FunctionNames")}
    locs = {}
    for r in table("FileLocations"):
        f = dict(re.findall(r"(\w+)=(\d+)", r))
        locs[int(r.split(" ", 1)[0])] = (files.get(int(f["file_name_id"]), "?"), int(f["line"]),
                                         funcs.get(int(f["function_name_id"]), "?"))
    frames = {}
    for r in table("StackFrames"):
        f = dict(re.findall(r"(\w+)=(\d+)", r))
        frames[int(r.split(" ", 1)[0])] = (int(f["file_location_id"]), int(f["parent_frame_id"]))
    out = {}
    for fid in frames:
        chain, cur = [], fid
        while cur in frames and cur not in chain:
            chain.append(cur)
            cur = frames[cur][1]
        named = [locs[frames[c][0]] for c in chain if frames[c][0] in locs]
        ours = [x for x in named if "quadjax/" in x[0]] or named or [("?", 0, "?")]
        file, line, func = ours[0]
        out[fid] = f"{file.split('quadjax/')[-1]}:{line} {func}"
    return out


def traced_thunks(fn) -> tuple[collections.Counter, collections.Counter]:
    """(total traced us, calls) per event name of one call of ``fn()`` (blocked on) under `jax.profiler.trace`:
    XLA:CPU records every thunk it runs (fusions, gathers, loops) by its HLO name."""
    out = tempfile.mkdtemp()
    with jax.profiler.trace(out, create_perfetto_trace=True):
        jax.block_until_ready(fn())
    trace = json.load(gzip.open(glob.glob(f"{out}/**/*.trace.json.gz", recursive=True)[0]))
    shutil.rmtree(out, ignore_errors=True)
    total, calls = collections.Counter(), collections.Counter()
    for e in trace["traceEvents"]:
        if e.get("ph") == "X":
            total[e["name"]] += e.get("dur", 0)
            calls[e["name"]] += 1
    return total, calls


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    scenario, n, steps = args[0], int(args[1]), int(args[2])
    extra = {"action": args[3]} if len(args) > 3 else {}
    env = qenv.make(_default_mixture() if scenario == "mixture" else scenario, **extra)
    params = env.default_params
    _, state = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(0), n), params)
    step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
    keys = jax.random.split(jax.random.PRNGKey(1), n)
    actions = env.action_space.zeros((n,))

    @jax.jit
    def run(s):
        return jax.lax.scan(lambda s, _: (step(keys, s, actions, params)[1], None), s, None, length=steps)[0]

    jax.block_until_ready(run(state))  # compile + warm-up
    total, calls = traced_thunks(lambda: run(state))
    print("traced total ms", total["ThunkExecutor::Execute (wait for completion)"] / 1e3)
    if "--count" in sys.argv[1:]:
        per_sub = steps * env.num_sim_substeps
        sub = [k for k in calls if calls[k] == per_sub and not k.startswith("end:") and "Execute" not in k]
        print(f"thunks per simulation step {len(sub)} ({sum(total[k] for k in sub) / 1e3:.1f} ms traced)")
    kinds = collections.Counter()
    for name, us in total.items():
        if "fusion" in name or name.startswith(("gather", "dot", "reduce", "custom", "sort", "scatter")):
            kinds[name.split(".")[0]] += us
    for kind, us in kinds.most_common(15):
        print(f"  kind {us / 1e3:8.1f} ms {kind}")
    for name, us in total.most_common(45):
        print(f"{us / 1e3:9.2f} ms {calls[name]:6d} {name[:90]}")
    text = run.lower(state).compile().as_text() if {"--where", "--lines"} & set(sys.argv[1:]) else ""
    if "--lines" in sys.argv[1:]:
        where = _stack_frames(text)
        by_line = collections.Counter()
        for name, us in total.items():
            m = re.search(r"^\s*(ROOT )?%" + re.escape(name) + r" = .*stack_frame_id=(\d+)", text, re.M)
            if m:
                by_line[where.get(int(m.group(2)), "?")] += us
        for where, us in by_line.most_common(40):
            print(f"  line {us / 1e3:8.2f} ms {where}")
    if "--where" in sys.argv[1:]:
        for name, us in total.most_common(60):
            m = re.search(r"^\s*(ROOT )?%" + re.escape(name) + r" = .*$", text, re.M)
            if m:
                src = re.findall(r'op_name="([^"]*)"', m.group(0))
                print(f"{us / 1e3:8.2f} ms {name:36s} {src[0][-110:] if src else m.group(0).strip()[:140]}")


if __name__ == "__main__":
    main()
