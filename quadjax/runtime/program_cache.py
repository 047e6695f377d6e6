"""Traced programs kept on disk, so that a rerun skips Python tracing (docs/performance.md).

JAX's persistent compilation cache skips XLA's compilation on a rerun, but not the tracing and lowering that
come before it: for the default training update that is ~6.5 s of Python of a ~15 s start-up. `compile_cached`
exports the traced program once (`jax.export`, StableHLO) next to the compilation cache and, on a rerun with
the same key, deserialises it instead of tracing (milliseconds), then compiles it through the compilation
cache as before. A run that writes the file and a run that reads it execute the same StableHLO, so they
compute the same numbers.

The key covers everything the trace could depend on: the source of quadjax and of every other module loaded
from outside the installed libraries (a user's own scenarios or action kinds), the versions of the libraries
that trace (jax, jaxlib, flax, optax, chex, distrax, numpy), ``XLA_FLAGS``, JAX's numerics options, the
platform, and the arguments' tree (static fields included), shapes, dtypes and shardings, plus the caller's
``key`` (the config). Only single-device programs are kept (the export of sharded programs is left out);
``QUADJAX_PROGRAM_CACHE=0`` turns it off, and so does running without a compilation cache.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import re
import sys
import sysconfig
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jax
from jax import export

SUBDIR = "quadjax_programs"
_LIBRARIES = ("jax", "jaxlib", "flax", "optax", "chex", "distrax", "numpy")
_ADDRESS = re.compile(r" at 0x[0-9a-fA-F]+")


def cache_dir() -> Path | None:
    """Where traced programs are kept (``SUBDIR`` in JAX's compilation cache directory), or None when off."""
    if os.environ.get("QUADJAX_PROGRAM_CACHE", "1") == "0":
        return None
    base = jax.config.jax_compilation_cache_dir
    return Path(base) / SUBDIR if base else None


def _installed_roots() -> tuple[str, ...]:
    paths = sysconfig.get_paths()
    return tuple(str(Path(paths[k]).resolve()) for k in ("stdlib", "platstdlib", "purelib", "platlib") if k in paths)


def source_fingerprint() -> str:
    """sha256 of the source files that tracing can run: quadjax's own (wherever it is installed) and every
    loaded module's outside the standard library and site-packages, with the versions of the tracing
    libraries."""
    quadjax_dir = Path(__file__).resolve().parents[1]
    roots = _installed_roots()
    files = set(quadjax_dir.rglob("*.py"))
    for module in list(sys.modules.values()):
        f = getattr(module, "__file__", None)
        if f and f.endswith(".py"):
            p = Path(f).resolve()
            if not str(p).startswith(roots):
                files.add(p)
    h = hashlib.sha256()
    for p in sorted(files):
        try:
            h.update(str(p).encode() + b"\0" + p.read_bytes() + b"\0")
        except OSError:
            h.update(str(p).encode() + b"\0missing\0")
    for lib in _LIBRARIES:
        try:
            h.update(f"{lib}={importlib.metadata.version(lib)}\0".encode())
        except importlib.metadata.PackageNotFoundError:
            h.update(f"{lib}=none\0".encode())
    return h.hexdigest()


def _signature(leaves: list[Any]) -> str:
    parts = []
    for x in leaves:
        sharding = getattr(x, "sharding", None)
        parts.append(f"{jax.typeof(x)}@{sharding}")
    return ";".join(parts)


def program_key(name: str, key: str, args: tuple) -> str:
    """The file name (without suffix) of ``name``'s program for ``args`` and the caller's ``key``."""
    leaves, tree = jax.tree.flatten(args)
    device = jax.devices()[0]
    h = hashlib.sha256()
    for part in (
        source_fingerprint(), name, key, _ADDRESS.sub("", str(tree)), _signature(leaves),
        os.environ.get("XLA_FLAGS", ""), str(jax.config.jax_enable_x64), str(jax.config.jax_default_matmul_precision),
        f"{device.platform}:{getattr(device, 'device_kind', '')}",
    ):
        h.update(part.encode() + b"\0")
    return f"{name}-{h.hexdigest()[:32]}"


def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def compile_cached(fn: Callable, args: tuple, name: str, key: str = "") -> Callable:
    """``jax.jit(fn).lower(*args).compile()`` for ``fn(state, *rest) -> (state', aux)`` whose ``state'`` has the
    tree of ``state`` (``args[0]``) and whose ``aux`` is made of dicts, lists and tuples of arrays; the traced
    program is kept on disk under (`program_key`) and read back on a rerun instead of tracing ``fn``. Returns
    a callable with ``fn``'s signature. Falls back to ``jax.jit`` (nothing kept) when `cache_dir` is None or
    the arguments live on more than one device."""
    leaves, tree = jax.tree.flatten(args)
    devices = {d for x in leaves for d in getattr(getattr(x, "sharding", None), "device_set", ())}
    where = cache_dir()
    if where is None or len(devices) > 1 or jax.device_count() > 1 and not devices:
        return jax.jit(fn).lower(*args).compile()
    state_tree = jax.tree.structure(args[0])

    def flat(*xs):
        state, aux = fn(*jax.tree.unflatten(tree, xs))
        if jax.tree.structure(state) != state_tree:
            raise TypeError(f"compile_cached({name!r}): the returned state's tree differs from the argument's")
        return jax.tree.leaves(state), aux

    path = where / f"{program_key(name, key, args)}.jaxexport"
    exported = None
    if path.exists():
        try:
            exported = export.deserialize(bytearray(path.read_bytes()))
        except Exception as e:  # a truncated or foreign file: trace again and replace it
            warnings.warn(f"{path}: could not be read ({e}); tracing the program again", stacklevel=2)
    if exported is None:
        exported = export.export(jax.jit(flat))(*leaves)
        _atomic_write(path, exported.serialize())
    compiled = jax.jit(exported.call).lower(*leaves).compile()

    def call(*call_args):
        xs, call_tree = jax.tree.flatten(call_args)
        if call_tree != tree:  # what a compiled jax.jit program checks too
            raise TypeError(f"compile_cached({name!r}): called with arguments of another tree than compiled for")
        state_leaves, aux = compiled(*xs)
        return jax.tree.unflatten(state_tree, state_leaves), aux

    return call
