"""Where train.py's start-up goes on a warm compilation cache (issue 14): the default config's phases timed
one by one in this process. Run it twice (the first fills the cache).

    python results/issue14/s18/startup_phases.py
"""

from __future__ import annotations

import time
from pathlib import Path

t0 = time.perf_counter()
import jax  # noqa: E402

import quadjax  # noqa: E402,F401
from quadjax import config as qconfig  # noqa: E402
from quadjax import devices as qdev  # noqa: E402
from quadjax import ppo, scaling  # noqa: E402

t_import = time.perf_counter() - t0


def lap(name, t):
    now = time.perf_counter()
    print(f"{name:40s} {now - t:6.2f} s", flush=True)
    return now


def main() -> None:
    print(f"{'imports':40s} {t_import:6.2f} s")
    t = time.perf_counter()
    qdev.enable_compilation_cache(Path(__file__).resolve().parents[3] / ".jax_cache")
    config = qconfig.load_yaml(qconfig.default_config_path())
    trainer = ppo.make_trainer(config)
    t = lap("config + make_trainer", t)
    scaled = scaling.ScaledTrainer(trainer, 1, qdev.make_mesh(None))
    t = lap("ScaledTrainer (traces init for shapes)", t)
    runner = scaled.init()
    jax.block_until_ready(runner)
    t = lap("init: lower + compile + run", t)

    def run(r, env_params):
        return jax.lax.scan(lambda c, _: trainer.update(c, env_params), r, None, length=1)

    traced = jax.jit(run).trace(runner, scaled.env_params)
    t = lap("update: trace", t)
    lowered = traced.lower()
    t = lap("update: lower", t)
    lowered.compile()
    t = lap("update: compile (cache)", t)


if __name__ == "__main__":
    main()
