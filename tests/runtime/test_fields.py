"""quadjax.runtime.fields: coercion to a default's kind, unknown names, ranges and collected problems."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadjax.errors import ConfigError
from quadjax.runtime import fields


def test_values_take_the_kind_of_the_default():
    assert fields.coerce("x", 3, 5.0) == 3.0 and type(fields.coerce("x", 3, 5.0)) is float
    assert type(fields.coerce("x", 3000.0, 1)) is int and fields.coerce("x", np.int64(2), 1) == 2
    assert type(fields.coerce("x", np.float32(0.5), 1.0)) is float
    assert fields.coerce("x", [1, 2, 3], (0.0, 0.0, 0.0)) == (1.0, 2.0, 3.0)
    assert fields.coerce("x", np.array([1.0, 2.0]), (0.0, 0.0)) == (1.0, 2.0)
    assert fields.coerce("x", [256, 128.0], (128, 64)) == (256, 128)  # an integer tuple, any length
    assert fields.coerce("x", True, False) is True and fields.coerce("x", "a", "b") == "a"


@pytest.mark.parametrize("value, default, message", [
    ("far", 5.0, "x = 'far': expected a number"),
    (True, 5.0, "x = True: expected a number"),
    (2.5, 1, "x = 2.5: expected an integer"),
    (1, True, "x = 1: expected true or false"),
    ("yes", True, "x = 'yes': expected true or false"),  # words only with text=True
    (3, "a", "x = 3: expected a string"),
    ([1, "a"], (0.0, 0.0), "x = (1, 'a'): expected a list of numbers"),
    ([1.5], (1, 2), "x = (1.5,): expected a list of integers"),
])
def test_a_value_of_another_kind_is_a_one_line_error_naming_the_field(value, default, message):
    with pytest.raises(ValueError) as err:
        fields.coerce("x", value, default)
    assert str(err.value) == message


def test_text_reads_numbers_flags_and_lists():
    assert fields.coerce("x", "1e-5", 1.0, text=True) == 1e-5 and fields.coerce("x", "1_000", 1, text=True) == 1000
    assert fields.coerce("x", "yes", False, text=True) is True and fields.coerce("x", "off", True, text=True) is False
    assert fields.coerce("x", "256,128", (1,), text=True) == (256, 128)
    assert fields.coerce("x", "[256, 128]", (1,), text=True) == (256, 128)
    assert fields.coerce("x", 64, (1,), text=True) == (64,)
    with pytest.raises(ValueError, match="x = '2.5': expected an integer"):
        fields.coerce("x", "2.5", 1, text=True)


def test_unknown_names_list_the_allowed_ones():
    fields.check_names(["a"], ["a", "b"], "option")
    with pytest.raises(ValueError) as err:
        fields.check_names(["z", "c"], ["b", "a"], "reward option")
    assert str(err.value) == "unknown reward option(s) ['c', 'z']; allowed: a, b"
    with pytest.raises(ValueError) as err:
        fields.check_names(["z"], ["b", "a"], "option", detail=" for encoder 'e'", sort=False)
    assert str(err.value) == "unknown option(s) ['z'] for encoder 'e'; allowed: b, a"
    with pytest.raises(ValueError) as err:
        fields.check_name("z", ["b", "a"], "an environment option")
    assert str(err.value) == "'z' is not an environment option; allowed: a, b"


def test_ranges():
    fields.check_range("O", "x", 0.5, 0.0, 1.0)
    fields.check_range("O", "x", object(), 0.0, 1.0)  # not a concrete number: not checked
    with pytest.raises(ValueError) as err:
        fields.check_range("O", "x", (0.0, 2.0), 0.0, 1e6, low_inclusive=False)
    assert str(err.value) == "O.x = (0.0, 2.0) is out of range: allowed (0, 1e+06]"
    with pytest.raises(ValueError, match=r"O.x = \(0.5, nan\) is out of range: allowed \[0, inf\]"):
        fields.check_range("O", "x", (0.5, math.nan), 0.0)
    with pytest.raises(ValueError, match=r"O.x = np.float32\(2.0\) is out of range: allowed \[0, 1\]"):
        fields.check_range("O", "x", np.float32(2.0), 0.0, 1.0)
    with pytest.raises(ValueError, match="O.x must have 3 entries, got 2"):
        fields.check_length("O", "x", (1.0, 2.0), 3)
    assert fields.interval(0, 10_000, high_inclusive=False) == "[0, 10000)"
    assert fields.interval(1, 1_000_000) == "[1, 1000000]" and fields.interval(0.0, None, False) == "(0, inf]"


def test_problems_are_collected_and_raised_together():
    class Config:
        a, b, c, d = 0, 1.5, math.inf, "x"

    p = fields.Problems(Config())
    p.at_least("a", 1)
    p.within("b", 0.0, 1.0)
    p.within("b", 0.0, 1.0)  # the same problem once
    p.at_least("c", 0.0, strict=True)  # infinity passes ...
    p.finite("c")  # ... the finiteness check
    p.one_of("d", ("y", "z"))
    p.names("d", ["q"], ["r"], "option")
    with pytest.raises(ConfigError) as err:
        p.raise_any("invalid")
    assert str(err.value) == ("invalid:\n  a = 0: must be >= 1\n  b = 1.5: must be in [0, 1]\n  c = inf: must be finite"
                              "\n  d = 'x': must be one of ('y', 'z')\n  d = 'x': unknown option(s) ['q']; allowed: r")
    fields.Problems(Config()).raise_any("nothing found")
