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

from quadjax.agents.networks import example_obs
from quadjax.errors import ConfigError
from quadjax.training.config import TrainConfig, from_dict, to_dict
from quadjax.training.normalization import ObsNorm
from quadjax.training.ppo import RunnerState, make_network, make_policy_apply

FORMAT = "quadjax-ppo"
VERSION = 1
CHECKPOINT_FILE = "checkpoint.msgpack"
POLICY_FILE = "policy.msgpack"
#: Where the package's shipped policies are (one directory each; `TrainConfig.init_policy` may name one).
PACKAGED_POLICY_DIR = Path(__file__).resolve().parents[1] / "policies"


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


# ---------------------------------------------------------------------------------------------------------
# starting a run from a trained policy (TrainConfig.init_policy)
# ---------------------------------------------------------------------------------------------------------
def resolve_policy_path(spec: str) -> Path:
    """``spec`` as a path: an existing file or directory, else a policy shipped in the package (its directory
    in `PACKAGED_POLICY_DIR`, e.g. ``"default"``); `ConfigError` naming ``init_policy`` otherwise."""
    path = Path(spec)
    if path.exists():
        return path
    shipped = PACKAGED_POLICY_DIR / spec
    if spec and "/" not in spec and (shipped / POLICY_FILE).exists():
        return shipped
    names = sorted(d.name for d in PACKAGED_POLICY_DIR.iterdir() if (d / POLICY_FILE).exists())
    raise ConfigError(f"init_policy = {spec!r}: no such policy file, checkpoint or run directory, nor a shipped "
                      f"policy ({', '.join(names)})")


def init_policy_of(config: TrainConfig, observation_space: dict[str, Any]) -> tuple[Any, ObsNorm] | None:
    """``(params, obs_norm)`` of ``config.init_policy`` for `quadjax.training.ppo.make_trainer`'s ``init_policy``
    on an env of ``observation_space`` (None when ``init_policy`` is empty). `ConfigError` in one line naming
    ``init_policy`` when the policy cannot be read, flies another action kind, or its network is not this config's
    (another architecture, or arrays of other shapes)."""
    if not config.init_policy:
        return None
    path = resolve_policy_path(config.init_policy)
    where = f"init_policy = {config.init_policy!r}"
    try:
        loaded = load_policy(path)
    except CheckpointError as err:
        raise ConfigError(f"{where}: {err}") from None
    ours, theirs = config.env_overrides.get("action", "offset"), loaded.config.env_overrides.get("action", "offset")
    if ours != theirs:
        raise ConfigError(f"{where}: the policy flies action {theirs!r}, env_overrides.action is {ours!r}")
    mine, its = make_network(config), make_network(loaded.config)
    differ = [f for f in ("encoder", "encoder_options", "conv_features", "kernel_size", "stride", "wrap_elevation",
                          "encoder_features", "share_encoder", "actor_hidden", "critic_hidden", "activation",
                          "critic_spheres") if getattr(mine, f) != getattr(its, f)]
    if differ:
        f = differ[0]
        raise ConfigError(f"{where}: its network differs in {f} ({getattr(its, f)!r} there, {getattr(mine, f)!r} "
                          "here); set the network fields to the policy's")
    want = jax.eval_shape(lambda: mine.init(jax.random.PRNGKey(0), example_obs((1,), observation_space)))
    want_leaves, want_tree = jax.tree_util.tree_flatten_with_path(want)
    got_leaves, got_tree = jax.tree.flatten(loaded.params)
    if want_tree != got_tree:
        raise ConfigError(f"{where}: its parameters are not laid out as this config's network")
    for (at, w), g in zip(want_leaves, got_leaves, strict=True):
        if tuple(np.shape(g)) != tuple(w.shape):
            raise ConfigError(f"{where}: {jax.tree_util.keystr(at)} has shape {tuple(np.shape(g))}, this config's "
                              f"network {tuple(w.shape)} (another observation or action?)")
    return loaded.params, loaded.obs_norm
