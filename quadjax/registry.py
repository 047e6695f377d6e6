"""Plug-in points: the parts a config selects by name.

A new LiDAR encoder is one module with a Flax ``nn.Module`` that maps closeness images ``(..., rows, cols)``
to features ``(..., F)`` (its dataclass fields are its options), plus one line here::

    ENCODERS = {..., "mine": "my_package.my_encoder:MyEncoder"}

and then ``encoder: mine`` / ``encoder_options: {width: 64}`` in a training config (or ``--encoder mine``).
Entries are ``"module:attribute"`` strings, imported only when selected, so the config can validate names
without importing JAX.
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import Any

#: LiDAR encoders (`quadjax.networks.ActorCritic`): name -> "module:class".
ENCODERS: dict[str, str] = {
    "cnn": "quadjax.networks:LidarEncoder",  # the thesis's circular-padded conv + Dense (thesis 3.3.3)
    "pointnet": "quadjax.pointnet:PointNetEncoder",  # body-frame point cloud, shared MLP, max-pool (thesis 5.2)
}


#: Action kinds (`quadjax.env.QuadEnv`, ``EnvParams.action``): name -> "module:class" with ``dim``, ``init``,
#: ``apply`` and ``follow`` (the interface of `quadjax.action.OffsetAction`).
ACTIONS: dict[str, str] = {
    "offset": "quadjax.action:OffsetAction",  # the waypoint's sideways offset 5 m ahead (thesis 3.3.1)
    "spherical": "quadjax.spherical:SphericalAction",  # a 3-D waypoint around the quadcopter (thesis 5.2)
}


def resolve(table: dict[str, str], name: str, what: str = "encoder") -> Any:
    """The object registered as ``name`` in ``table`` (ValueError naming the known names if absent)."""
    if name not in table:
        raise ValueError(f"{what} = {name!r}: must be one of {', '.join(table)}")
    module, attr = table[name].split(":")
    return getattr(importlib.import_module(module), attr)


def option_names(cls: Any) -> tuple[str, ...]:
    """The options a registered Flax module accepts: its dataclass fields except Flax's own."""
    return tuple(f.name for f in dataclasses.fields(cls) if f.name not in ("parent", "name") and f.init)
