"""The device mesh and JAX's distributed runtime, shared by training and evaluation.

One idea: a batch axis (training's environments, evaluation's episodes) is split over a 1-D
`jax.sharding.Mesh` with axis `AXIS`; everything else is replicated. Several hosts join through
``jax.distributed`` (`initialize_distributed`); then ``jax.devices()`` lists every process's devices and the
same mesh spans them, each process running the same program (SPMD). Nothing here assumes a platform.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from quadjax.errors import ConfigError

#: Name of the mesh axis the environment batch is split over.
AXIS = "envs"


def initialize_distributed(coordinator: str | None, num_processes: int | None, process_id: int | None) -> None:
    """``jax.distributed.initialize`` (call before any other JAX use). On CPU the cross-process collectives
    are gloo's. With no ``coordinator`` nothing happens (single process)."""
    if coordinator is None:
        if num_processes not in (None, 1) or process_id not in (None, 0):
            raise ConfigError("--num-processes/--process-id need --coordinator HOST:PORT")
        return
    if num_processes is None or process_id is None:
        raise ConfigError("--coordinator needs --num-processes and --process-id")
    if not 0 <= process_id < num_processes:
        raise ConfigError(f"--process-id {process_id}: must be in [0, --num-processes {num_processes})")
    try:
        jax.config.update("jax_cpu_collectives_implementation", "gloo")
    except Exception:  # noqa: BLE001 -- an older/newer JAX without the option: its default
        pass
    jax.distributed.initialize(coordinator_address=coordinator, num_processes=num_processes,
                               process_id=process_id)


def make_mesh(num_devices: int | None = None) -> Mesh:
    """A 1-D mesh over the first ``num_devices`` of ``jax.devices()`` (default: all, of every process)."""
    devices = jax.devices()
    n = len(devices) if num_devices is None else num_devices
    if not 1 <= n <= len(devices):
        raise ConfigError(f"--devices {n}: must be in [1, {len(devices)}] (devices available: {len(devices)})")
    if jax.process_count() > 1 and n != len(devices):
        raise ConfigError(f"--devices {n}: a multi-process run uses all {len(devices)} devices")
    return Mesh(np.asarray(devices[:n]), (AXIS,))


def check_divisible(num_envs: int, num_devices: int) -> None:
    if num_envs % num_devices:
        raise ConfigError(
            f"num_envs {num_envs} must divide evenly over {num_devices} devices "
            f"(choose num_envs a multiple of {num_devices}, or --devices a divisor of {num_envs})"
        )


def put(x: Any, sharding: NamedSharding) -> jax.Array:
    """A host value (the same on every process) laid out as ``sharding``; each process supplies its shards."""
    x = np.asarray(x)
    return jax.make_array_from_callback(x.shape, sharding, lambda index: x[index])


def to_host(tree: Any) -> Any:
    """NumPy copy of a tree of (possibly sharded, possibly multi-process) arrays, on every process."""
    if jax.process_count() > 1:
        from jax.experimental import multihost_utils

        def gather(x):
            if isinstance(x, jax.Array) and x.is_fully_replicated:
                return np.asarray(x.addressable_data(0))
            return np.asarray(multihost_utils.process_allgather(x, tiled=True))

        return jax.tree.map(gather, tree)
    return jax.tree.map(np.asarray, jax.device_get(tree))


def process_flags(flag: bool) -> np.ndarray:
    """``flag`` of every process, indexed by process (a tiny all-gather when there are several processes)."""
    if jax.process_count() == 1:
        return np.asarray([flag])
    from jax.experimental import multihost_utils

    return np.asarray(multihost_utils.process_allgather(np.asarray([flag], np.int32))).reshape(-1).astype(bool)


def replicated(mesh: Mesh) -> NamedSharding:
    return NamedSharding(mesh, PartitionSpec())


def batch_sharded(mesh: Mesh, lead: int = 0) -> NamedSharding:
    """Axis ``lead`` split over the mesh, the others replicated."""
    return NamedSharding(mesh, PartitionSpec(*([None] * lead), AXIS))


def put_replicated(tree: Any, mesh: Mesh) -> Any:
    """Every leaf of a host tree copied to every device of the mesh."""
    sharding = replicated(mesh)
    return jax.tree.map(lambda x: put(x, sharding), tree)


def describe(mesh: Mesh) -> str:
    """``"2 x cpu"``, ``"8 x gpu:NVIDIA H100 80GB HBM3"``: the devices a program ran on."""
    d = mesh.devices.flat[0]
    kind = getattr(d, "device_kind", "")
    return f"{mesh.devices.size} x {d.platform}" + (f":{kind}" if kind and kind != d.platform else "")


def default_cache_dir() -> Path:
    """Where the command-line programs keep JAX's compilation cache: ``.jax_cache`` in the checkout quadjax runs
    from (an editable install), else ``~/.cache/quadjax/jax``."""
    checkout = Path(__file__).resolve().parents[2]
    if (checkout / "pyproject.toml").exists():
        return checkout / ".jax_cache"
    return Path.home() / ".cache" / "quadjax" / "jax"


def enable_compilation_cache(default_dir: str | Path | None = None) -> None:
    """JAX's persistent compilation cache in ``$QUADJAX_JAX_CACHE`` (else ``default_dir``; an empty variable
    turns it off), unless a cache is already set: reruns of a script skip XLA compilation."""
    cache = os.environ.get("QUADJAX_JAX_CACHE", str(default_dir or default_cache_dir()))
    if cache and not jax.config.jax_compilation_cache_dir:
        jax.config.update("jax_compilation_cache_dir", cache)
