"""Scaling the training program out: several seeds, several devices, several hosts (JAX's own runtime).

* seeds: ``K`` independent runs are ``jax.vmap`` of `quadjax.training.ppo.Trainer.update` over a leading seed axis
  of the runner state (PureJaxRL style) -- one compiled program, seeds ``config.seed + i``;
* devices: the environment batch (``num_envs``, the axis of ``env_state`` and ``obs``) is sharded over a
  1-D `jax.sharding.Mesh` with axis `AXIS`; parameters, optimiser state and observation statistics are
  replicated. The program is an ordinary sharded ``jax.jit`` over the *global* batch, so the gradient mean
  over the minibatch is automatically a mean across devices (XLA inserts the all-reduce); results equal the
  single-device run up to floating-point reduction order;
* hosts: `initialize_distributed` starts ``jax.distributed``; ``jax.devices()`` is then every device of
  every process and the same mesh spans them. Each process runs the same program (SPMD); `to_host`
  gathers arrays that other processes hold shards of.

Nothing here assumes a platform: the same code runs on CPU, one GPU or several.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from quadjax.runtime import program_cache
from quadjax.runtime.devices import AXIS, check_divisible, initialize_distributed, make_mesh, put, to_host
from quadjax.runtime.devices import put_replicated as qdev_put_replicated
from quadjax.training import ppo
from quadjax.training.config import ConfigError

__all__ = ["AXIS", "ScaledTrainer", "check_divisible", "initialize_distributed", "make_mesh", "put", "to_host"]


class ScaledTrainer:
    """`quadjax.training.ppo.Trainer` run for ``num_seeds`` seeds (vmapped when > 1) on a device mesh.

    ``init()`` builds the (sharded) runner state; ``compile_updates(runner, n, teach=True)`` compiles ``n``
    updates (``teach=False``: `Trainer.update_untaught`, for the updates after `Trainer.teaching_updates`) as
    one program ``fn(runner, env_params=None) -> (runner, metrics)`` (default: the trainer's environment
    parameters); metrics then have shape ``(num_seeds, n)`` (``(n,)`` for one seed). With one seed the runner
    state is exactly `Trainer`'s (checkpoints interchange). On one device the traced program is kept on disk
    (`quadjax.runtime.program_cache`) under the trainer's ``cache_key``, which
    `quadjax.training.task.make_task_trainer` sets (there the config determines env and teacher); a trainer
    without one (the caller's own env or teacher) is compiled afresh.
    """

    def __init__(self, trainer: ppo.Trainer, num_seeds: int = 1, mesh: Mesh | None = None):
        if num_seeds < 1:
            raise ConfigError(f"--num-seeds {num_seeds}: must be >= 1")
        self.trainer, self.num_seeds = trainer, num_seeds
        self.mesh = make_mesh(1) if mesh is None else mesh
        self.num_devices = self.mesh.devices.size
        check_divisible(trainer.config.num_envs, self.num_devices)
        self.batched = num_seeds > 1
        self.seeds = [trainer.config.seed + i for i in range(num_seeds)]
        self.replicated = NamedSharding(self.mesh, PartitionSpec())
        self.env_params = self.put_replicated(trainer.env_params)
        # traced once: its output shapes lay out the runner state and `init` compiles the same trace
        self._init_traced = jax.jit(self._init_fn()).trace(self._keys(), self.trainer.env_params)
        self.sharding = self._runner_sharding()

    def _keys(self) -> jax.Array:
        keys = [ppo.seed_key(s) for s in self.seeds]
        return jnp.stack(keys) if self.batched else keys[0]

    def put_replicated(self, tree: Any) -> Any:
        return qdev_put_replicated(tree, self.mesh)

    def _init_fn(self) -> Callable:
        init = self.trainer.init
        return jax.vmap(init, in_axes=(0, None)) if self.batched else init

    def _runner_sharding(self) -> ppo.RunnerState:
        shapes = self._init_traced.out_info
        lead = 1 if self.batched else 0
        num_envs = self.trainer.config.num_envs

        def env_axis(leaf):
            if leaf.ndim > lead and leaf.shape[lead] == num_envs:
                return NamedSharding(self.mesh, PartitionSpec(*([None] * lead), AXIS))
            return self.replicated

        rep = lambda tree: jax.tree.map(lambda _: self.replicated, tree)  # noqa: E731
        return ppo.RunnerState(
            train_state=rep(shapes.train_state),
            env_state=jax.tree.map(env_axis, shapes.env_state),
            obs=jax.tree.map(env_axis, shapes.obs),
            obs_norm=rep(shapes.obs_norm),
            key=self.replicated,
            update=self.replicated,
            bc_buffer=rep(shapes.bc_buffer),
        )

    def init(self) -> ppo.RunnerState:
        """The initial runner state of every seed (`Trainer.init` vmapped over the seeds' keys, one compiled
        program), laid out on the mesh. Each seed starts as its single run does (the network initialiser runs
        seed by seed under vmap, see `quadjax.agents.networks.orthogonal`)."""
        runner = self._init_traced.lower().compile()(self._keys(), self.trainer.env_params)
        return self.put_runner(to_host(runner))

    def put_runner(self, runner: ppo.RunnerState) -> ppo.RunnerState:
        """Place a host runner state (e.g. restored from checkpoints) on the mesh."""
        return jax.tree.map(put, runner, self.sharding)

    def compile_updates(self, runner: ppo.RunnerState, n: int, teach: bool = True) -> Callable:
        update = self.trainer.update if teach else self.trainer.update_untaught

        def run(r, env_params):
            return jax.lax.scan(lambda c, _: update(c, env_params), r, None, length=n)

        if self.batched:
            run = jax.vmap(run, in_axes=(0, None))
        key = self.trainer.cache_key  # None: the env or teacher are not the config's, nothing names the program
        if key is not None and self.num_devices == 1 and jax.process_count() == 1:  # a rerun reads it back
            name = f"update{n}" + ("" if teach else "-untaught") + (f"-seeds{self.num_seeds}" if self.batched else "")
            compiled = program_cache.compile_cached(run, (runner, self.env_params), name, key)
        else:
            compiled = (
                jax.jit(run, in_shardings=(self.sharding, self.replicated),
                        out_shardings=(self.sharding, self.replicated))
                .lower(runner, self.env_params)
                .compile()
            )
        default = self.env_params

        def fn(r: ppo.RunnerState, env_params: Any = None):
            # other environment parameters of the same shapes (another world) are data of the same program
            return compiled(r, default if env_params is None else self.put_replicated(env_params))

        return fn

    def seed_slice(self, tree: Any, i: int) -> Any:
        """Seed ``i`` of a (host) tree with a leading seed axis (the tree itself for one seed)."""
        return jax.tree.map(lambda x: x[i], tree) if self.batched else tree

    def stack(self, trees: list[Any]) -> Any:
        return jax.tree.map(lambda *xs: np.stack(xs), *trees) if self.batched else trees[0]
