"""The XLA:CPU option quadjax sets before JAX starts its backend (docs/performance.md).

jaxlib 0.10's CPU compiler hands some operations to the YNNPACK library by default, reductions among them.
quadjax's programs are full of reductions over tiny axes of a vmapped batch (3-vector dot products and norms
in the controller and the path projection, sums over 32 waypoints, minima over 16-128 sphere slots), and
there the library calls are several times slower than XLA's own loop fusions: a profile of the path
projection at 512 envs put half its time in one YNNPACK fusion. Even the
networks' matrix products (2,048 x 44 @ 44 x 128 and smaller) run faster as XLA's own dots here. So quadjax
turns the YNNPACK fusions off (``--xla_cpu_experimental_ynn_fusion_type=``, an empty list): the simulator,
the environment and training run about 1.7x faster on the development machine (docs/performance.md).

XLA reads ``XLA_FLAGS`` once, when JAX creates its first backend, so `configure` runs when ``quadjax`` is
imported (before any computation). It leaves ``XLA_FLAGS`` alone when

* the variable already names the option (yours wins), or
* ``QUADJAX_XLA_DEFAULTS=0`` is set (JAX's own defaults), or
* a backend is already up (something computed before ``import quadjax``): then it warns, since the option
  can no longer take effect in this process.

The flag concerns only the CPU backend; GPU and TPU programs do not read it.
"""

from __future__ import annotations

import os
import warnings

FLAG = "--xla_cpu_experimental_ynn_fusion_type"
#: No YNNPACK fusions (JAX's default hands it dots and reductions).
VALUE = ""
#: Set to "0" to keep JAX's defaults.
OPT_OUT = "QUADJAX_XLA_DEFAULTS"


def _backend_started() -> bool:
    try:
        from jax._src import xla_bridge
    except ImportError:  # pragma: no cover -- a JAX without the module: assume not started
        return False
    started = getattr(xla_bridge, "backends_are_initialized", None)
    return bool(started()) if started is not None else False


def configure(environ: dict | None = None, backend_started: bool | None = None) -> bool:
    """Add ``FLAG=VALUE`` to ``XLA_FLAGS`` (of ``environ``, default ``os.environ``) unless one of the cases of
    the module docstring applies. Returns whether quadjax's value is in effect for this process's
    compilations. ``backend_started`` (default: asked of JAX) is for tests."""
    env = os.environ if environ is None else environ
    flags = env.get("XLA_FLAGS", "")
    if FLAG in flags:
        return f"{FLAG}={VALUE}" in flags.split()
    if env.get(OPT_OUT, "1") == "0":
        return False
    if _backend_started() if backend_started is None else backend_started:
        warnings.warn(
            f"quadjax was imported after JAX started its backend, so XLA_FLAGS={FLAG}={VALUE} cannot take effect: "
            "the simulator runs about 1.7x slower on CPU. Import quadjax before computing anything, or set the "
            f"flag yourself (or {OPT_OUT}=0 to silence this).", stacklevel=3)
        return False
    env["XLA_FLAGS"] = f"{flags} {FLAG}={VALUE}".strip()
    return True
