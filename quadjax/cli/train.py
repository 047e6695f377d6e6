"""Train the PPO collision-avoidance agent (thesis 3.3-3.4) as one compiled JAX program, in chunks.

    python train.py                                  # configs/default.yaml (~30 min on a 2-core CPU)
    python train.py --num-envs 64 --total-steps 2e6 --scenario expert --out runs/expert
    python train.py --config configs/thesis.yaml     # the thesis's settings and budget
    python train.py --resume runs/expert             # continue from the last checkpoint
    python train.py --logger tensorboard             # also TensorBoard event files (tensorboard --logdir runs/)

The command line of `quadjax.training.run.train` (run directory layout, resume, callbacks: see there). Ctrl-C
finishes the running chunk, saves a checkpoint and exits with status 130; a second Ctrl-C aborts at once.
"""

from __future__ import annotations

import sys

from quadjax.runtime import devices as qdev
from quadjax.training import checkpoint as ckpt
from quadjax.training.config import ConfigError, parse_train_args
from quadjax.training.run import Callbacks, train


def main(argv: list[str] | None = None) -> int:
    args = parse_train_args(argv)
    try:
        qdev.initialize_distributed(args.coordinator, args.num_processes, args.process_id)  # before any JAX use
        qdev.enable_compilation_cache()
        tb = None
        if args.logger == "tensorboard":
            from quadjax.training.tensorboard import TensorBoardLogger

            tb = TensorBoardLogger(args.run_dir)
        try:
            return train(args.config, args.run_dir, args.resume, num_seeds=args.num_seeds, devices=args.devices,
                         callbacks=Callbacks(on_metrics=tb.on_metrics) if tb else None)
        finally:
            if tb is not None:
                tb.close()
    except (ConfigError, ckpt.CheckpointError, ImportError) as err:
        print(f"train.py: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\naborted; the last checkpoint (if any) is intact", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
