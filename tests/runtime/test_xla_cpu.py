"""quadjax's XLA:CPU option (`quadjax.runtime.xla_cpu`): set at import, yours wins, an opt-out, a warning when too late,
and in effect in this test process (its compiled reductions are XLA's, not YNNPACK's)."""

from __future__ import annotations

import os

import jax
import jax.numpy as jnp
import pytest

import quadjax
from quadjax.runtime import xla_cpu

SET = f"{xla_cpu.FLAG}={xla_cpu.VALUE}"


def test_configure_adds_the_flag_to_what_is_there():
    env = {"XLA_FLAGS": "--xla_dump_to=/tmp/x"}
    assert xla_cpu.configure(env, backend_started=False)
    assert env["XLA_FLAGS"].split() == ["--xla_dump_to=/tmp/x", SET]
    env = {}
    assert xla_cpu.configure(env, backend_started=False)
    assert env["XLA_FLAGS"] == SET
    assert xla_cpu.configure(env, backend_started=False)  # idempotent
    assert env["XLA_FLAGS"] == SET


def test_a_users_own_value_and_the_opt_out_are_left_alone():
    env = {"XLA_FLAGS": f"{xla_cpu.FLAG}=individual_dot"}
    assert not xla_cpu.configure(env, backend_started=False)
    assert env["XLA_FLAGS"] == f"{xla_cpu.FLAG}=individual_dot"
    env = {xla_cpu.OPT_OUT: "0"}
    assert not xla_cpu.configure(env, backend_started=False)
    assert "XLA_FLAGS" not in env


def test_too_late_warns_and_changes_nothing():
    env: dict = {}
    with pytest.warns(UserWarning, match="cannot take effect"):
        assert not xla_cpu.configure(env, backend_started=True)
    assert "XLA_FLAGS" not in env


_USER_CHOICE = os.environ.get(xla_cpu.OPT_OUT) == "0" or (
    xla_cpu.FLAG in os.environ.get("XLA_FLAGS", "") and SET not in os.environ.get("XLA_FLAGS", "").split())


@pytest.mark.skipif(jax.default_backend() != "cpu", reason="an XLA:CPU option")
@pytest.mark.skipif(_USER_CHOICE, reason="XLA_FLAGS or QUADJAX_XLA_DEFAULTS=0 chose otherwise")
def test_the_option_is_in_effect_in_this_process():
    """conftest imports quadjax before anything computes, as train.py does: the reductions of a vmapped step
    compile to XLA's own fusions, where JAX's defaults give YNNPACK calls."""
    assert quadjax.XLA_CPU_CONFIGURED
    text = jax.jit(jax.vmap(lambda x: jnp.sum(x * x))).lower(jnp.ones((64, 32))).compile().as_text()
    assert "ynn" not in text.lower()
