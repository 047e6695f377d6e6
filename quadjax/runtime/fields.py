"""Named values checked and coerced on the host, before anything is traced: the one set of rules that the training
config (`quadjax.training.config`), the environment options (`quadjax.env.options`), the perturbation ranges
(`quadjax.worlds.perturb`) and the parameter dataclasses' ``validate`` methods (`quadjax.sim.params`) share.

- `coerce`: a value as the kind of a field's default -- int <-> float, NumPy scalars and arrays -> Python numbers
  and tuples, lists -> tuples, a flag only from a boolean -- or a one-line `ValueError`
  ``"<where> = <value>: expected <kind>"``. ``text=True`` also reads numbers, flags and lists written as text
  (what PyYAML and the command line leave as strings: ``"1e-5"``, ``"yes"``, ``"256,128"``).
- `check_names` / `check_name`: an unknown name is an error that lists the allowed ones.
- `check_range`, `check_length`, `in_range`, `interval`: the allowed range of a concrete number (tracers and
  arrays are not checked: validation happens at construction time, never inside traced code).
- `Problems`: collects every problem of an object's fields, ``"<field> = <value>: <message>"``, and raises them
  together as one `ConfigError`.

Only the standard library, NumPy and `quadjax.errors`: this module sits at the bottom of the import graph.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from quadjax.errors import ConfigError

_BAD = object()  # marks a value that is not of the wanted kind
_WORDS = {"true": True, "yes": True, "on": True, "1": True, "false": False, "no": False, "off": False, "0": False}


# ---------------------------------------------------------------------------------------------------------
# coercion to the kind of a default
# ---------------------------------------------------------------------------------------------------------
def defaults(cls: type) -> dict[str, Any]:
    """A dataclass's field names -> their plain defaults (fields without one, or with a factory, left out)."""
    return {f.name: f.default for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING}


def plain(value: Any) -> Any:
    """NumPy scalars as Python scalars, NumPy arrays and lists as tuples; anything else as it is."""
    if isinstance(value, np.ndarray):
        value = value.tolist()  # a 0-d array gives its scalar
    elif isinstance(value, np.generic):
        value = value.item()
    return tuple(value) if isinstance(value, list) else value


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _element_default(default: tuple) -> Any:
    """What the entries of a tuple default are coerced to: integers where every default entry is one."""
    return 0 if default and all(type(d) is int for d in default) else 0.0


def expected(default: Any) -> str | None:
    """The kind of ``default`` in words, as an error message says it; None for a kind that is not checked."""
    if isinstance(default, bool):
        return "true or false"
    if isinstance(default, int):
        return "an integer"
    if isinstance(default, float):
        return "a number"
    if isinstance(default, str):
        return "a string"
    if isinstance(default, tuple):
        return "a list of integers" if isinstance(_element_default(default), int) else "a list of numbers"
    return None


def _text_number(value: str) -> Any:
    try:
        return float(value.replace("_", ""))
    except ValueError:
        return value


def _as(value: Any, default: Any, text: bool) -> Any:
    """``value`` (plain) as the kind of ``default``, or `_BAD`."""
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
        if text and isinstance(value, str) and value.lower() in _WORDS:
            return _WORDS[value.lower()]
        return _BAD
    if isinstance(default, (int, float)):
        if text and isinstance(value, str):
            value = _text_number(value)
        if not _is_number(value):
            return _BAD
        if isinstance(default, float):
            return float(value)
        if isinstance(value, float):
            return int(value) if value.is_integer() else _BAD
        return value
    if isinstance(default, str):
        return value if isinstance(value, str) else _BAD
    if isinstance(default, tuple):
        if text and isinstance(value, str):
            value = tuple(v for v in value.replace("[", "").replace("]", "").split(",") if v.strip())
        elif text and _is_number(value):
            value = (value,)
        if not isinstance(value, tuple):
            return _BAD
        element = _element_default(default)
        out = tuple(_as(plain(v), element, text) for v in value)
        return _BAD if any(v is _BAD for v in out) else out
    return value


def coerce(where: str, value: Any, default: Any, *, text: bool = False) -> Any:
    """``value`` as the kind of ``default`` (module docstring), so that values differing only in type share one
    compiled program; `ValueError` ``"<where> = <value>: expected <kind>"`` for a value of another kind. A default
    of another kind (not a flag, number, string or tuple) takes the value as it is (`plain`)."""
    value = plain(value)
    out = _as(value, default, text)
    if out is _BAD:
        raise ValueError(f"{where} = {value!r}: expected {expected(default)}")
    return out


# ---------------------------------------------------------------------------------------------------------
# names
# ---------------------------------------------------------------------------------------------------------
def check_names(names: Iterable[str], allowed: Iterable[str], what: str, *, detail: str = "",
                sort: bool = True) -> None:
    """`ValueError` ``"unknown <what>(s) [<names>]<detail>; allowed: <allowed>"`` if any of ``names`` is not
    allowed; the allowed names are listed sorted, or in their own order with ``sort=False``."""
    allowed = tuple(allowed)
    unknown = sorted(set(names) - set(allowed))
    if unknown:
        listed = sorted(allowed) if sort else allowed
        raise ValueError(f"unknown {what}(s) {unknown}{detail}; allowed: {', '.join(listed)}")


def check_name(name: str, allowed: Iterable[str], what: str) -> None:
    """`ValueError` ``"'<name>' is not <what>; allowed: <allowed, sorted>"`` if ``name`` is not allowed."""
    allowed = tuple(allowed)
    if name not in allowed:
        raise ValueError(f"{name!r} is not {what}; allowed: {', '.join(sorted(allowed))}")


# ---------------------------------------------------------------------------------------------------------
# ranges
# ---------------------------------------------------------------------------------------------------------
def is_concrete_number(value: Any) -> bool:
    """A Python or NumPy number (a 0-d array included), not a boolean, a tracer or an array."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if isinstance(value, np.generic):
        value = value.item()
    return _is_number(value)


def in_range(value: float, low: float | None = None, high: float | None = None, low_inclusive: bool = True,
             high_inclusive: bool = True) -> bool:
    """Whether the number ``value`` is finite and lies in the interval (a None bound: unbounded)."""
    v = float(value)
    ok = math.isfinite(v)
    if low is not None:
        ok &= v >= low if low_inclusive else v > low
    if high is not None:
        ok &= v <= high if high_inclusive else v < high
    return ok


def _bound(x: float) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def interval(low: float | None = None, high: float | None = None, low_inclusive: bool = True,
             high_inclusive: bool = True) -> str:
    """The interval in words: ``[0, 1]``, ``(0, inf]``, ``[0, 10000)``."""
    lo = "-inf" if low is None else _bound(low)
    hi = "inf" if high is None else _bound(high)
    return f"{'[' if low_inclusive else '('}{lo}, {hi}{']' if high_inclusive else ')'}"


def check_range(
    owner: str,
    name: str,
    value: Any,
    low: float | None = None,
    high: float | None = None,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
) -> None:
    """Raise `ValueError` naming ``owner.name`` if a concrete number (or an entry of a tuple or list) lies outside
    the interval or is not finite. Non-concrete values (tracers, arrays) are not checked."""
    values = value if isinstance(value, (tuple, list)) else (value,)
    for v in values:
        if is_concrete_number(v) and not in_range(float(np.asarray(v)), low, high, low_inclusive, high_inclusive):
            raise ValueError(f"{owner}.{name} = {value!r} is out of range: allowed "
                             f"{interval(low, high, low_inclusive, high_inclusive)}")


def check_length(owner: str, name: str, value: Any, length: int) -> None:
    """Raise `ValueError` naming ``owner.name`` if a tuple or list does not have ``length`` entries."""
    if isinstance(value, (tuple, list)) and len(value) != length:
        raise ValueError(f"{owner}.{name} must have {length} entries, got {len(value)}")


# ---------------------------------------------------------------------------------------------------------
# every problem of an object, at once
# ---------------------------------------------------------------------------------------------------------
class Problems:
    """The problems found in ``owner``'s fields, each ``"<field> = <value>: <message>"``; `raise_any` raises them
    together (duplicates once) as one `ConfigError`."""

    def __init__(self, owner: Any):
        self.owner = owner
        self.found: list[str] = []

    def need(self, ok: bool, name: str, message: str) -> None:
        """A problem with field ``name`` unless ``ok``."""
        if not ok:
            self.found.append(f"{name} = {getattr(self.owner, name)!r}: {message}")

    def within(self, name: str, low: float | None = None, high: float | None = None, *, low_inclusive: bool = True,
               high_inclusive: bool = True, note: str = "") -> None:
        """Field ``name`` must be a finite number in the interval: ``"must be in [low, high]"`` (plus ``note``)."""
        text = f"must be in {interval(low, high, low_inclusive, high_inclusive)}" + (f" {note}" if note else "")
        self.need(in_range(getattr(self.owner, name), low, high, low_inclusive, high_inclusive), name, text)

    def at_least(self, name: str, low: float, *, strict: bool = False, note: str = "") -> None:
        """Field ``name`` must be ``>= low`` (``> low`` with ``strict``): ``"must be >= low"`` (plus ``note``).
        Not a finiteness check (`finite`): infinity passes, NaN does not."""
        value = getattr(self.owner, name)
        text = f"must be {'>' if strict else '>='} {_bound(low)}" + (f" {note}" if note else "")
        self.need(value > low if strict else value >= low, name, text)

    def one_of(self, name: str, allowed: Iterable[str]) -> None:
        """Field ``name`` must be one of ``allowed``: ``"must be one of (...)"``."""
        allowed = tuple(allowed)
        self.need(getattr(self.owner, name) in allowed, name, f"must be one of {allowed}")

    def names(self, name: str, given: Iterable[str], allowed: Iterable[str], what: str, *, detail: str = "",
              sort: bool = True) -> None:
        """The names ``given`` in field ``name`` must be allowed (`check_names`)."""
        try:
            check_names(given, allowed, what, detail=detail, sort=sort)
        except ValueError as err:
            self.need(False, name, str(err))

    def finite(self, *names: str) -> None:
        """Each of the fields ``names`` must be finite: ``"must be finite"``."""
        for name in names:
            self.need(math.isfinite(getattr(self.owner, name)), name, "must be finite")

    def raise_any(self, heading: str) -> None:
        """`ConfigError` ``"<heading>:"`` and one indented line per problem, if there is any."""
        if self.found:
            raise ConfigError(f"{heading}:\n  " + "\n  ".join(dict.fromkeys(self.found)))
