"""`quadjax.runtime.program_cache`: a traced program kept on disk is read back instead of traced, computes the same
numbers as the program traced afresh, and is keyed by everything its trace depends on."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from flax import struct

from quadjax.runtime import program_cache


@struct.dataclass
class State:
    x: jax.Array
    count: jax.Array
    scale: float = struct.field(pytree_node=False, default=2.0)


def step(state: State, bias: jax.Array):
    x = jnp.tanh(state.x * state.scale + bias)
    return state.replace(x=x, count=state.count + 1), {"mean": jnp.mean(x), "parts": [x[0], x[-1]]}


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADJAX_PROGRAM_CACHE", "1")
    old = jax.config.jax_compilation_cache_dir
    jax.config.update("jax_compilation_cache_dir", str(tmp_path))
    yield tmp_path / program_cache.SUBDIR
    jax.config.update("jax_compilation_cache_dir", old)


def _args(scale: float = 2.0):
    return State(jnp.linspace(-1.0, 1.0, 7), jnp.zeros((), jnp.int32), scale), jnp.float32(0.25)


def test_kept_program_is_read_back_instead_of_traced_and_gives_the_same_numbers(cache, monkeypatch):
    traces = []

    def counted(state, bias):
        traces.append(1)
        return step(state, bias)

    args = _args()
    first = program_cache.compile_cached(counted, args, "toy", "k")
    assert len(traces) == 1 and len(list(cache.glob("toy-*.jaxexport"))) == 1
    again = program_cache.compile_cached(counted, args, "toy", "k")
    assert len(traces) == 1  # read back, not traced
    reference = jax.jit(step)(*args)
    for got in (first(*args), again(*args)):
        assert isinstance(got[0], State) and got[0].scale == 2.0
        for a, b in zip(jax.tree.leaves(got), jax.tree.leaves(reference), strict=True):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def test_key_changes_with_static_fields_shapes_key_and_xla_flags(cache, monkeypatch):
    base = program_cache.program_key("toy", "k", _args())
    assert program_cache.program_key("toy", "k", _args()) == base
    assert program_cache.program_key("toy", "k", _args(scale=3.0)) != base  # a static field
    state, bias = _args()
    assert program_cache.program_key("toy", "k", (state.replace(x=jnp.zeros(8)), bias)) != base  # a shape
    assert program_cache.program_key("toy", "other", _args()) != base
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_some_option=1")
    assert program_cache.program_key("toy", "k", _args()) != base


def test_unreadable_file_is_traced_again_and_replaced(cache):
    args = _args()
    program_cache.compile_cached(step, args, "toy", "k")
    (path,) = cache.glob("toy-*.jaxexport")
    path.write_bytes(b"not a program")
    with pytest.warns(UserWarning, match="could not be read"):
        fn = program_cache.compile_cached(step, args, "toy", "k")
    np.testing.assert_array_equal(np.asarray(fn(*args)[0].x), np.asarray(jax.jit(step)(*args)[0].x))
    assert path.read_bytes() != b"not a program"


def test_off_without_a_compilation_cache_or_when_disabled(cache, monkeypatch):
    monkeypatch.setenv("QUADJAX_PROGRAM_CACHE", "0")
    assert program_cache.cache_dir() is None
    program_cache.compile_cached(step, _args(), "toy", "k")
    assert not cache.exists()
    monkeypatch.setenv("QUADJAX_PROGRAM_CACHE", "1")
    jax.config.update("jax_compilation_cache_dir", None)
    assert program_cache.cache_dir() is None


def test_called_with_another_tree_raises(cache):
    fn = program_cache.compile_cached(step, _args(), "toy", "k")
    with pytest.raises(TypeError, match="another tree"):
        fn(*_args(scale=3.0))
