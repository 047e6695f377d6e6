"""Plug-in points: the parts a config or an env option selects by name.

A new LiDAR encoder is a Flax ``nn.Module`` that maps closeness images ``(..., rows, cols)`` to features
``(..., F)`` (its dataclass fields are its options), registered by one call before the config is built::

    import quadjax
    from my_package.my_encoder import MyEncoder

    quadjax.register_encoder("mine", MyEncoder)          # or "my_package.my_encoder:MyEncoder"

and then ``encoder: mine`` / ``encoder_options: {width: 64}`` in a training config (or ``--encoder mine``). A new
action kind (``EnvParams.action``) is registered the same way with `register_action`; it provides ``dim``,
``init``, ``apply`` and ``follow`` as `quadjax.env.actions.offset.OffsetAction` does. A policy trained with a
plug-in needs the same registration in the process that loads it.

The built-in entries are ``"module:attribute"`` strings, imported only when selected, so that a config can
validate names without importing JAX.
"""

from __future__ import annotations

import dataclasses
import importlib
import re
from typing import Any

#: LiDAR encoders (`quadjax.agents.networks.ActorCritic`): name -> "module:class" or the class.
ENCODERS: dict[str, Any] = {
    "cnn": "quadjax.agents.networks:LidarEncoder",  # the thesis's circular-padded conv + Dense (thesis 3.3.3)
    "pointnet": "quadjax.agents.pointnet:PointNetEncoder",  # body-frame point cloud, shared MLP, max-pool (thesis 5.2)
}

#: Action kinds (`quadjax.env.core.QuadEnv`, ``EnvParams.action``): name -> "module:class" or the class.
ACTIONS: dict[str, Any] = {
    "offset": "quadjax.env.actions.offset:OffsetAction",  # the waypoint's sideways offset 5 m ahead (thesis 3.3.1)
    "spherical": "quadjax.env.actions.spherical:SphericalAction",  # a 3-D waypoint around the quadcopter (thesis 5.2)
    "pursuit": "quadjax.env.actions.pursuit:PursuitAction",  # the same, aimed from the line of sight to the path
}

_NAME = re.compile(r"[a-z][a-z0-9_]*\Z")
_ACTION_INTERFACE = ("dim", "init", "apply", "follow")


def _register(table: dict[str, Any], name: str, target: Any, what: str, replace: bool) -> None:
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"{what} name {name!r}: must be lower-case letters, digits and '_', starting with a letter")
    if name in table and not replace:
        raise ValueError(f"{what} {name!r} is already registered (pass replace=True to replace it)")
    if isinstance(target, str) and (target.count(":") != 1 or not all(target.split(":"))):
        raise ValueError(f"{what} {name!r}: {target!r} must be a class or a 'module:attribute' string")
    table[name] = target


def register_encoder(name: str, encoder: Any, *, replace: bool = False) -> None:
    """Make ``encoder`` (a Flax module class, or ``"module:Class"``) selectable as ``encoder: name``."""
    _register(ENCODERS, name, encoder, "encoder", replace)


def register_action(name: str, action: Any, *, replace: bool = False) -> None:
    """Make ``action`` (a class with ``dim``, ``init``, ``apply`` and ``follow``, or ``"module:Class"``)
    selectable as the env option ``action=name``."""
    if not isinstance(action, str):
        missing = [a for a in _ACTION_INTERFACE if not hasattr(action, a)]
        if missing:
            raise ValueError(f"action {name!r}: {action!r} lacks {', '.join(missing)}")
    _register(ACTIONS, name, action, "action", replace)


def resolve(table: dict[str, Any], name: str, what: str = "encoder") -> Any:
    """The object registered as ``name`` in ``table`` (ValueError naming the known names if absent)."""
    if name not in table:
        raise ValueError(f"{what} = {name!r}: must be one of {', '.join(table)}")
    target = table[name]
    if not isinstance(target, str):
        return target
    module, attr = target.split(":")
    return getattr(importlib.import_module(module), attr)


def option_names(cls: Any) -> tuple[str, ...]:
    """The options a registered Flax module accepts: its dataclass fields except Flax's own."""
    return tuple(f.name for f in dataclasses.fields(cls) if f.name not in ("parent", "name") and f.init)
