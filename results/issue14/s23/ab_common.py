"""Issue 14, session 23: what the in-process A/Bs of this folder share -- the default config's trainer, and
programs called alternately, each on its own runner, with medians and minima of the call times."""
from __future__ import annotations

import statistics
import sys
import time

import jax

from quadjax import ppo, scaling
from quadjax.config import default_config_path, load_yaml

config = load_yaml(default_config_path())
teach = (sys.argv[1] if len(sys.argv) > 1 else "taught") == "taught"
calls = int(sys.argv[2]) if len(sys.argv) > 2 else 8
trainer = ppo.make_trainer(config)
scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
update = trainer.update if teach else trainer.update_untaught


def compile_update(**jit_kwargs):
    """(the compiled update of ``teach``, a fresh runner); prints the compile time and the program's while loops."""
    runner = jax.block_until_ready(scaled.init())
    t0 = time.perf_counter()
    f = jax.jit(lambda r, p: update(r, p), **jit_kwargs).lower(runner, scaled.env_params).compile()
    print("compile s", round(time.perf_counter() - t0, 1), "whiles", f.as_text().count(" while("))
    return f, runner


def alternate(progs: dict, compare: bool = True) -> None:
    """Warm each program up, call them in turn ``calls`` times, print whether their runners ended bitwise
    equal (``compare``) and each one's median / min seconds per update."""
    state = {k: jax.block_until_ready(f(r, scaled.env_params)[0]) for k, (f, r) in progs.items()}
    times = {k: [] for k in progs}
    for _ in range(calls):
        for k, (f, _r) in progs.items():
            t0 = time.perf_counter()
            state[k] = jax.block_until_ready(f(state[k], scaled.env_params)[0])
            times[k].append(time.perf_counter() - t0)
    a, b = (jax.tree.leaves(state[k]) for k in list(progs)[:2])
    if compare:
        print("bitwise equal after", calls + 1, "updates:",
              all(bool((x == y).all()) for x, y in zip(a, b, strict=True)))
    for k, v in times.items():
        med = statistics.median(v)
        print(k, "median s", round(med, 4), "min", round(min(v), 4), "agent steps/s", round(config.batch_size / med))
