"""Environment options: the fields of `quadjax.env.EnvParams` a caller or a training config may set by name.

`quadjax.env.make(scenario, **options)` and a training config's ``env_overrides`` (YAML) both go through here:

- every name is checked against `EnvParams` (its scalar fields; ``quad``, ``gains``, ``dob`` and ``reward``,
  mappings of the nested dataclasses' fields; ``perturb``, `quadjax.worlds.perturb` ranges; ``max_obstacles`` and
  ``start_noise_m``, which act on the scenarios), and an unknown name is an error that lists the allowed ones
  (`quadjax.runtime.fields.check_names`);
- every value is coerced to the Python type of the field's default (`quadjax.runtime.fields.coerce`: int <->
  float, NumPy scalars -> Python numbers, lists -> tuples), so that params differing only in values share one
  compiled program (``lookahead_m=3`` must not retrace the step that ``lookahead_m=5.0`` compiled), and a value
  of the wrong kind (a string for a number, a number for a flag) is an error naming the field;
- `EnvConfig` is the typed, frozen and hashable form a `quadjax.training.config.TrainConfig` holds: one optional field
  per option, generated from `EnvParams`'s fields (one home for the list of names), ``None`` where the env's
  default applies.

Ranges are checked where the values are used (`EnvParams.validate` and the nested dataclasses' ``validate``), so
that one message names the field and its allowed range however the value arrived.
"""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Mapping
from typing import Any

from quadjax.env import reward as qreward
from quadjax.env.core import EnvParams
from quadjax.runtime import fields
from quadjax.sim.params import ControllerGains, DobGains, QuadParams

#: Options that are mappings of a nested dataclass's fields.
NESTED: dict[str, type] = {"quad": QuadParams, "gains": ControllerGains, "reward": qreward.RewardParams,
                           "dob": DobGains}
#: Options that are not `EnvParams` scalars: the perturbation ranges and two that act on the scenarios.
SPECIAL = ("perturb", "max_obstacles", "start_noise_m")
#: `EnvParams` scalar fields that may be set by name (every field but the scenarios and the nested ones).
SCALARS: tuple[str, ...] = tuple(
    f.name for f in dataclasses.fields(EnvParams)
    if f.name not in ("scenarios", "scenario_weights", *NESTED, "perturb")
)
NAMES: tuple[str, ...] = (*SCALARS, *NESTED, *SPECIAL)
_DEFAULTS = fields.defaults(EnvParams)
_SPECIAL_DEFAULTS: dict[str, Any] = {"max_obstacles": 0, "start_noise_m": 0.0}  # their kinds (int, float)


def _default(name: str) -> Any:
    """The default whose kind a value of option ``name`` takes."""
    return _SPECIAL_DEFAULTS[name] if name in _SPECIAL_DEFAULTS else _DEFAULTS[name]


def _nested(name: str, value: Any) -> dict[str, Any]:
    cls = NESTED[name]
    if isinstance(value, cls):
        return {f.name: getattr(value, f.name) for f in dataclasses.fields(cls)}
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} = {value!r}: expected a mapping of {cls.__name__} fields to values")
    defaults = fields.defaults(cls)
    fields.check_names(value, defaults, f"{name} option")
    return {key: fields.coerce(f"{name}.{key}", v, defaults[key]) for key, v in value.items()}


def normalize(options: Mapping[str, Any]) -> dict[str, Any]:
    """The options checked by name and kind and coerced (module docstring); nested ones as plain dicts of their
    fields, ``perturb`` as given (`quadjax.worlds.perturb.from_dict` checks it)."""
    fields.check_names(options, NAMES, "environment option")
    out: dict[str, Any] = {}
    for name, value in options.items():
        if name in NESTED:
            out[name] = _nested(name, value or {})
        elif name == "perturb":
            out[name] = value
        else:
            out[name] = fields.coerce(name, value, _default(name))
    return out


def _freeze(value: Any) -> Any:
    """Hashable: mappings become read-only `FrozenMapping`, lists tuples."""
    if isinstance(value, Mapping):
        return FrozenMapping({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    return value


def _thaw(value: Any) -> Any:
    """Plain YAML-able data: `FrozenMapping` -> dict, tuples -> lists."""
    if isinstance(value, Mapping):
        return {k: _thaw(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_thaw(v) for v in value]
    return value


class FrozenMapping(Mapping):
    """A read-only, hashable mapping (the nested options of `EnvConfig`)."""

    def __init__(self, data: Mapping[str, Any]):
        self._data = types.MappingProxyType(dict(data))

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        return hash(tuple(sorted(self._data.items())))

    def __repr__(self) -> str:
        return repr(dict(self._data))


class _EnvConfigMethods:
    """Methods of `EnvConfig` (a generated dataclass: one optional field per name of `NAMES`)."""

    @classmethod
    def from_mapping(cls, options: Mapping[str, Any] | None) -> EnvConfig:
        """Checked and coerced (`normalize`); ValueError naming the option otherwise."""
        values = normalize(options or {})
        return cls(**{k: _freeze(v) for k, v in values.items()})

    def overrides(self) -> dict[str, Any]:
        """The options that are set, as `quadjax.env.make` takes them (nested ones as dicts)."""
        return {f.name: _thaw_nested(getattr(self, f.name)) for f in dataclasses.fields(self)
                if getattr(self, f.name) is not None}

    def to_dict(self) -> dict[str, Any]:
        """The options that are set as plain YAML-able data (a training config's ``env_overrides``)."""
        return {k: _thaw(v) for k, v in self.overrides().items()}

    def __repr__(self) -> str:
        return "EnvConfig(" + ", ".join(f"{k}={v!r}" for k, v in self.overrides().items()) + ")"

    def get(self, name: str, default: Any = None) -> Any:
        """The option's value, or ``default`` where it is not set (ValueError for a name that is no option)."""
        fields.check_name(name, NAMES, "an environment option")
        value = getattr(self, name)
        return default if value is None else value


def _thaw_nested(value: Any) -> Any:
    return dict(value) if isinstance(value, FrozenMapping) else value


def _option_type(name: str) -> Any:
    if name in NESTED or name == "perturb":
        return Mapping[str, Any] | None
    return type(_default(name)) | None


#: The typed environment options of a training config: ``EnvConfig(action="spherical", reward={...})`` or
#: ``EnvConfig.from_mapping({...})`` (checked and coerced); frozen and hashable; ``None`` = the env's default.
EnvConfig = dataclasses.make_dataclass(
    "EnvConfig",
    [(name, _option_type(name), dataclasses.field(default=None)) for name in NAMES],
    bases=(_EnvConfigMethods,),
    frozen=True,
    repr=False,
)
EnvConfig.__module__ = __name__
EnvConfig.__doc__ = ("Typed environment options (one optional field per name of `quadjax.env.options.NAMES`, "
                     "None: the env's default); build with `EnvConfig.from_mapping` to check and coerce them.")
