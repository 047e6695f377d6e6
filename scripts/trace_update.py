"""Thunks of one training update (default config, NUM_STEPS rollout steps) by how often they run: once per
simulation step, agent step, minibatch, epoch or update (docs/performance.md):

    QUADJAX_PROGRAM_CACHE=0 python scripts/trace_update.py NUM_STEPS taught|untaught [--class "agent step"]

NUM_STEPS must differ from epochs x minibatches (32), or those two classes merge. Traced times include the
profiler's own cost per thunk, and a while loop's time includes its body's thunks (the sub-step loop is one
thunk of the agent step's class).
"""

from __future__ import annotations

import sys
import time

import jax
from trace_fusions import traced_thunks  # scripts/, beside this file

from quadjax.training import scaling, task
from quadjax.training.config import default_config_path, load_yaml


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    steps = int(args[0]) if args else 48
    teach = (args[1] if len(args) > 1 else "taught") == "taught"
    config = load_yaml(default_config_path())
    config = config.replace(num_steps=steps, total_steps=max(config.total_steps, config.num_envs * steps))
    trainer = task.make_task_trainer(config)
    scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
    runner = jax.block_until_ready(scaled.init())
    step = scaled.compile_updates(runner, 1, teach)
    runner, _ = step(runner)
    jax.block_until_ready(runner)
    t0 = time.perf_counter()
    runner, _ = step(runner)
    jax.block_until_ready(runner)
    print("untraced update s", time.perf_counter() - t0)
    total, calls = traced_thunks(lambda: step(runner)[0])
    print("traced total ms", total["ThunkExecutor::Execute (wait for completion)"] / 1e3)
    sub = getattr(trainer.env, "num_sim_substeps", 10)
    classes = {"sim step": steps * sub, "agent step": steps, "minibatch": config.num_epochs * config.num_minibatches,
               "epoch": config.num_epochs, "update": 1}

    def thunks(pred):
        return sorted((k for k in calls if pred(calls[k]) and "Execute" not in k and not k.startswith(("end:", "$"))),
                      key=lambda k: -total[k])

    for label, c in classes.items():
        ks = thunks(lambda n, c=c: n == c)
        print(f"{label:10s} x{c:5d}: {len(ks):4d} thunks, {sum(total[k] for k in ks) / 1e3:8.1f} ms traced")
    other = thunks(lambda n: n not in classes.values())
    print("other", len(other), "thunks,", f"{sum(total[k] for k in other) / 1e3:.1f} ms traced")
    if "--class" in sys.argv:
        for k in thunks(lambda n: n == classes[sys.argv[sys.argv.index("--class") + 1]])[:45]:
            print(f"{total[k] / 1e3:9.2f} ms {calls[k]:6d} {k[:90]}")


if __name__ == "__main__":
    main()
