"""In-process A/B of session 20's path evaluation (issue 14): the training update and the 64-env simulator
compiled twice in one process -- once with session 19's `quadjax.path.evaluate` / `_newton` (its
path.py read from git, commit cb66280, patched in before tracing; the traced-program cache is off, since it keys
on source files), once with the current ones -- and timed alternately, so that the machine's drifting load
treats both alike.

    python results/issue14/s20/ab_inprocess.py [ROUNDS]

Each round times one taught update, one untaught update (default config, 64 envs) and 20 agent steps of the
64-env simulator (expert, offset action) for each side; medians over rounds are printed as JSON.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
import types
from pathlib import Path

os.environ["QUADJAX_PROGRAM_CACHE"] = "0"  # the traced-program cache keys on source files: both sides would share one

import jax  # noqa: E402

import quadjax.env as qenv  # noqa: E402
from quadjax import path as qpath  # noqa: E402
from quadjax import ppo, scaling  # noqa: E402
from quadjax.config import default_config_path, load_yaml  # noqa: E402


def session19_path():
    """quadjax/path.py as committed at session 19's end (cb66280), loaded as a module of its own."""
    repo = Path(__file__).resolve().parents[3]
    source = subprocess.run(["git", "show", "cb66280:quadjax/path.py"], cwd=repo, capture_output=True, text=True,
                            check=True).stdout
    module = types.ModuleType("quadjax_path_s19")
    exec(compile(source, "quadjax/path.py@cb66280", "exec"), module.__dict__)  # noqa: S102
    return module


_S19 = session19_path()


CURRENT = {"evaluate": qpath.evaluate, "_newton": qpath._newton}
S19 = {"evaluate": _S19.evaluate, "_newton": _S19._newton}


def use(funcs):
    for name, fn in funcs.items():
        setattr(qpath, name, fn)


def build(funcs):
    """Compile the taught and untaught update and the 64-env simulator with ``funcs`` patched in."""
    use(funcs)
    config = load_yaml(default_config_path()).replace(num_envs=64)
    trainer = ppo.make_trainer(config)
    scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
    runner = jax.block_until_ready(scaled.init())
    taught = scaled.compile_updates(runner, 1, True)
    untaught = scaled.compile_updates(runner, 1, False)
    env = qenv.make("expert")
    params = env.default_params
    _, state = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(0), 64), params)
    step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
    keys = jax.random.split(jax.random.PRNGKey(1), 64)
    actions = env.action_space.zeros((64,))
    sim = jax.jit(lambda s: jax.lax.scan(lambda s, _: (step(keys, s, actions, params)[1], None), s, None,
                                         length=20)[0]).lower(state).compile()
    use(CURRENT)
    # warm-up
    runner, _ = taught(runner)
    runner, _ = untaught(runner)
    jax.block_until_ready(sim(state))
    return {"taught": taught, "untaught": untaught, "sim": sim, "runner": runner, "state": state,
            "batch": config.batch_size}


def timed(fn, arg):
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn(arg))
    return time.perf_counter() - t0, out


def main() -> None:
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    sides = {"s19": build(S19), "current": build(CURRENT)}
    times = {s: {"taught": [], "untaught": [], "sim": []} for s in sides}
    for _ in range(rounds):
        for name, side in sides.items():
            for kind in ("taught", "untaught"):
                dt, (side["runner"], _) = timed(side[kind], side["runner"])
                times[name][kind].append(dt)
            dt, _ = timed(side["sim"], side["state"])
            times[name]["sim"].append(dt)
    out = {}
    for name in sides:
        med = {k: statistics.median(v) for k, v in times[name].items()}
        b = sides[name]["batch"]
        out[name] = {"taught_agent_steps_per_s": b / med["taught"], "untaught_agent_steps_per_s": b / med["untaught"],
                     "sim_64_steps_per_s": 20 * 64 * 10 / med["sim"],
                     "rounds": {k: [round(x, 4) for x in v] for k, v in times[name].items()}}
    out["speedup"] = {k: out["current"][k] / out["s19"][k] for k in
                      ("taught_agent_steps_per_s", "untaught_agent_steps_per_s", "sim_64_steps_per_s")}
    out["device"] = jax.devices()[0].device_kind + f" x {jax.device_count()}"
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
