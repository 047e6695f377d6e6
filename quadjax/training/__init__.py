"""Training: PPO with distillation (`quadjax.training.ppo`, its losses and observation normalisation; it takes the
environment and the teacher as arguments), the wiring of a config to the quadcopter task (`quadjax.training.task`:
the env and the planner teacher), the typed config (`quadjax.training.config`), checkpoints, multi-seed /
multi-device scaling and the run that ties them to a run directory (`quadjax.training.run`)::

    from quadjax.training import train
    from quadjax.training.config import TrainConfig

    train(TrainConfig(total_steps=100_000), "runs/mine")

``train`` and ``Callbacks`` load on first use, so that importing the config does not import the trainer.
"""

from __future__ import annotations

from typing import Any

__all__ = ["Callbacks", "train"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from quadjax.training import run

        return getattr(run, name)
    raise AttributeError(f"module 'quadjax.training' has no attribute {name!r}")
