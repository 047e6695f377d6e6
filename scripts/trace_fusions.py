"""Per-fusion profile of the simulator step (issue 14): XLA:CPU's own timing of every fusion (thunk) of the
compiled step, read from a `jax.profiler` trace (its perfetto JSON).

    python scripts/trace_fusions.py SCENARIO NUM_ENVS AGENT_STEPS [ACTION] [--where]

SCENARIO is a named scenario or "mixture" (the default config's training mixture); ACTION an action kind
("offset", "spherical"; default: the scenario's). Prints the traced total, the time per fusion kind (the name
without its number) and the 45 most expensive fusions with their call counts; ``--where`` adds the JAX
operation each of the top fusions came from (the compiled HLO's metadata).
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
from quadjax.config import default_config_path, load_yaml


def _default_mixture():
    """The default config's training mixture (configs/default.yaml), as `scripts/profile_training.py` reads it."""
    scenario = load_yaml(default_config_path()).scenario
    return scenario if isinstance(scenario, str) else dict(scenario)


def main() -> None:
    args = [a for a in sys.argv[1:] if a != "--where"]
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
    out = tempfile.mkdtemp()
    with jax.profiler.trace(out, create_perfetto_trace=True):
        jax.block_until_ready(run(state))
    trace = json.load(gzip.open(glob.glob(f"{out}/**/*.trace.json.gz", recursive=True)[0]))
    shutil.rmtree(out, ignore_errors=True)
    total, calls = collections.Counter(), collections.Counter()
    for e in trace["traceEvents"]:
        if e.get("ph") == "X":
            total[e["name"]] += e.get("dur", 0)
            calls[e["name"]] += 1
    print("traced total ms", total["ThunkExecutor::Execute (wait for completion)"] / 1e3)
    kinds = collections.Counter()
    for name, us in total.items():
        if "fusion" in name or name.startswith(("gather", "dot", "reduce", "custom", "sort", "scatter")):
            kinds[name.split(".")[0]] += us
    for kind, us in kinds.most_common(15):
        print(f"  kind {us / 1e3:8.1f} ms {kind}")
    for name, us in total.most_common(45):
        print(f"{us / 1e3:9.2f} ms {calls[name]:6d} {name[:90]}")
    if "--where" in sys.argv[1:]:
        text = run.lower(state).compile().as_text()
        for name, us in total.most_common(60):
            m = re.search(r"^\s*(ROOT )?%" + re.escape(name) + r" = .*$", text, re.M)
            if m:
                src = re.findall(r'op_name="([^"]*)"', m.group(0))
                print(f"{us / 1e3:8.2f} ms {name:36s} {src[0][-110:] if src else m.group(0).strip()[:140]}")


if __name__ == "__main__":
    main()
