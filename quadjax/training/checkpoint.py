"""Checkpoints: atomic msgpack files holding the config, the policy and the whole runner state.

A checkpoint (``RUN_DIR/checkpoint.msgpack``) is everything `quadjax.training.ppo.RunnerState` holds -- network and
optimiser state, environment states, latest observations, observation-normalisation statistics, PRNG key
and update counter -- so a resumed run continues bit-identically. It also holds the resolved config (as
YAML) and a copy of the policy (parameters + observation statistics), which is all `load_policy` reads. A
policy file (``RUN_DIR/policy.msgpack``, `save_policy`) holds only the latter and loads the same way.

Writes are atomic: the bytes go to a temporary file in the same directory, are flushed and fsynced, and
``os.replace`` moves them over the old file, so a kill at any moment leaves the previous good checkpoint.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import yaml
from flax import serialization

from quadjax.training.config import TrainConfig, from_dict, to_dict
from quadjax.training.normalization import ObsNorm
from quadjax.training.ppo import RunnerState, make_policy_apply

FORMAT = "quadjax-ppo"
VERSION = 1
CHECKPOINT_FILE = "checkpoint.msgpack"
POLICY_FILE = "policy.msgpack"


class CheckpointError(ValueError):
    """Unreadable, foreign or mismatching checkpoint."""


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see either the old or the new file, never a torn one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    try:  # make the rename itself durable (POSIX); harmless where unsupported
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass


def _host(tree: Any) -> Any:
    return jax.tree.map(np.asarray, jax.device_get(tree))


def _policy_payload(config: TrainConfig, params: Any, obs_norm: ObsNorm, meta: dict[str, Any]) -> dict:
    return {
        "format": FORMAT,
        "version": VERSION,
        "config": yaml.safe_dump(to_dict(config), sort_keys=False),
        "meta": meta,
        "policy": {
            "params": serialization.to_state_dict(_host(params)),
            "obs_norm": serialization.to_state_dict(_host(obs_norm)),
        },
    }


def save_checkpoint(path: str | Path, config: TrainConfig, runner: RunnerState, **meta: Any) -> None:
    """Atomically write the full runner state, config and policy; ``meta`` (JSON-able scalars) is kept."""
    update = int(jax.device_get(runner.update))
    meta = {"update": update, "agent_steps": update * config.batch_size, **meta}
    payload = _policy_payload(config, runner.train_state.params, runner.obs_norm, meta)
    payload["runner"] = serialization.to_state_dict(_host(runner))
    atomic_write_bytes(path, serialization.msgpack_serialize(payload))


def save_policy(path: str | Path, config: TrainConfig, params: Any, obs_norm: ObsNorm, **meta: Any) -> None:
    """Atomically write a policy-only file (no optimiser or environment state)."""
    atomic_write_bytes(path, serialization.msgpack_serialize(_policy_payload(config, params, obs_norm, meta)))


def _resolve(path: str | Path) -> Path:
    path = Path(path)
    if path.is_dir():
        for name in (CHECKPOINT_FILE, POLICY_FILE):
            if (path / name).exists():
                return path / name
        raise CheckpointError(f"{path}: no {CHECKPOINT_FILE} or {POLICY_FILE} in this directory")
    return path


def read(path: str | Path) -> dict[str, Any]:
    """The raw payload (nested dicts of NumPy arrays); checks the format marker."""
    path = _resolve(path)
    try:
        payload = serialization.msgpack_restore(path.read_bytes())
    except OSError as err:
        raise CheckpointError(f"cannot read checkpoint {path}: {err.strerror}") from None
    except Exception as err:  # msgpack raises assorted exception types on corrupt data
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(err).__name__}: {err})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a quadjax PPO checkpoint")
    if payload.get("version") != VERSION:
        raise CheckpointError(f"{path}: checkpoint version {payload.get('version')}, expected {VERSION}")
    return payload


def config_of(payload: dict[str, Any]) -> TrainConfig:
    return from_dict(yaml.safe_load(payload["config"]), where="checkpoint config")


def restore_runner(path: str | Path, template: RunnerState) -> tuple[TrainConfig, RunnerState, dict]:
    """Restore the runner state of a checkpoint into the structure of ``template``.

    ``template`` may be abstract (``jax.eval_shape(trainer.init, key)``); every leaf's shape and dtype must
    match, otherwise `CheckpointError` names the first mismatching entry.
    """
    payload = read(path)
    if "runner" not in payload:
        raise CheckpointError(f"{path}: a policy file, not a training checkpoint (nothing to resume)")
    restored = serialization.from_state_dict(template, payload["runner"])
    want = jax.tree_util.tree_flatten_with_path(template)[0]
    got = jax.tree.leaves(restored)
    if len(want) != len(got):
        raise CheckpointError(f"{path}: runner state has {len(got)} arrays, expected {len(want)}")
    for (where, w), g in zip(want, got, strict=True):
        g = np.asarray(g)
        if tuple(g.shape) != tuple(w.shape) or g.dtype != w.dtype:
            raise CheckpointError(
                f"{path}: {jax.tree_util.keystr(where)} has shape {g.shape} {g.dtype}, "
                f"expected {tuple(w.shape)} {w.dtype} (was the config changed?)"
            )
    restored = jax.tree.map(jnp.asarray, restored)
    return config_of(payload), restored, payload.get("meta", {})


class LoadedPolicy(NamedTuple):
    """A trained policy: unpacks as ``config, params, obs_norm``."""

    config: TrainConfig
    params: Any  # {"params": {...}} for `quadjax.training.ppo.make_network(config).apply`
    obs_norm: ObsNorm

    def policy_fn(self, deterministic: bool = True):
        """``policy(obs_batch, key) -> actions in [-1, 1]`` (the `quadjax.evaluation.episodes.PolicyFn` contract)."""
        apply = make_policy_apply(self.config)
        params, obs_norm = self.params, self.obs_norm

        def policy(obs, key):
            return apply(params, obs_norm, obs, key, deterministic=deterministic)

        return policy

    def deterministic_policy_fn(self):
        """The Gaussian's mean, clipped to [-1, 1] (how the thesis evaluates the agent)."""
        return self.policy_fn(deterministic=True)


def load_policy(path: str | Path) -> LoadedPolicy:
    """``(config, params, obs_norm)`` from a checkpoint, a policy file or a run directory.

    Use with ``quadjax.training.ppo.make_policy_apply(config)(params, obs_norm, obs, deterministic=True)``.
    """
    payload = read(path)
    policy = payload["policy"]
    params = jax.tree.map(jnp.asarray, policy["params"])
    o = policy["obs_norm"]
    obs_norm = ObsNorm(
        mean={k: jnp.asarray(v) for k, v in o["mean"].items()},
        var={k: jnp.asarray(v) for k, v in o["var"].items()},
        count=jnp.asarray(o["count"]),
    )
    return LoadedPolicy(config_of(payload), params, obs_norm)
