"""Issue 14, session 23: the JAX source line and op of named thunks of the default config's training update.

    python results/issue14/s23/hlo_names.py taught|untaught NAME [NAME ...]

Compiles one update (256 rollout steps, as scripts/trace_update.py 256 does) and prints, for each named
instruction of the optimised HLO (a thunk name of the trace, e.g. ``while.2676``), its HLO line and metadata.
"""
from __future__ import annotations

import re
import sys

import jax

from quadjax import ppo, scaling
from quadjax.config import default_config_path, load_yaml


def main() -> None:
    teach = sys.argv[1] == "taught"
    names = sys.argv[2:]
    config = load_yaml(default_config_path())
    trainer = ppo.make_trainer(config)
    scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
    runner = jax.block_until_ready(scaled.init())
    update = trainer.update if teach else trainer.update_untaught

    def run(r, env_params):  # what ScaledTrainer.compile_updates(runner, 1, teach) compiles
        return jax.lax.scan(lambda c, _: update(c, env_params), r, None, length=1)

    text = jax.jit(run).lower(runner, scaled.env_params).compile().as_text()
    for name in names:
        for line in text.splitlines():
            if re.search(rf"\s%?{re.escape(name)} = ", line):
                meta = re.search(r"metadata=\{(.*?)\}", line)
                print(name, "::", line.strip()[:300])
                print("   ", meta.group(1)[:400] if meta else "(no metadata)")


if __name__ == "__main__":
    main()
