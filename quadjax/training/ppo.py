"""Proximal Policy Optimization as one compiled JAX program (thesis 2.5.3, Algorithm 1, Table 3.3).

PureJaxRL-style: `make_train(config, env)` returns ``train(key)``, a pure function of a PRNG key that runs the
whole training (``jax.vmap(train)(keys)`` trains several seeds at once). Like Brax's ``train(environment, ...)``,
the algorithm receives the environment (and, for distillation, the teacher) as arguments and knows nothing of
the quadcopter's worlds or planner: `quadjax.training.task` builds those from a config. The reader meets the
loop in the order it runs, inside `Trainer.update`:

1. rollout: ``num_steps`` agent steps of ``num_envs`` environments (a `lax.scan`); actions are sampled from
   a diagonal Gaussian with a state-independent log-std, clipped to [-1, 1] only when sent to the
   environment (the log-prob is of the unclipped sample, as Stable-Baselines3);
2. GAE (eq of Schulman et al. 2016, a reverse `lax.scan`) with termination and truncation kept apart: a
   time-limit truncation bootstraps from V(final observation), a termination does not (PureJaxRL issue 20);
3. ``num_epochs`` epochs over ``num_minibatches`` shuffled minibatches of the clipped-surrogate loss
   (eq 2.39) + value loss + entropy bonus, with advantage normalisation and global-norm gradient clipping.

Observation normalisation (running mean/variance, merged per environment step with Chan et al.'s parallel
update) lives in the `RunnerState` -- not in the environment state (PureJaxRL issue 21) -- and therefore in
the checkpoint. The runner state also carries the PRNG key, so training can be run in chunks
(`Trainer.run_updates`) with checkpoints and resumption, bit-identical to one uninterrupted ``train(key)``.
Per-update metrics come back as arrays from the scan; nothing calls back to the host inside the loop.

Its parts live in their own modules, Brax-style: the losses (GAE, PPO surrogate, distillation) in
`quadjax.training.losses`, observation normalisation in `quadjax.training.normalization`, the
network in `quadjax.agents.networks`;
the training *run* around this program (run directory, checkpoints, resume, callbacks) is
`quadjax.training.run.train`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import Any, NamedTuple

import distrax
import jax
import jax.numpy as jnp
import optax
from flax import struct
from flax.training.train_state import TrainState

from quadjax import registry
from quadjax.agents.networks import ActorCritic, example_obs
from quadjax.runtime.cond import any_cond
from quadjax.training.config import ConfigError, TrainConfig
from quadjax.training.losses import (
    compute_gae,
    distillation_sums,
    distillation_weight,
    masked_mean,
    masked_var,
    ppo_loss_terms,
    teaching_updates,
)
from quadjax.training.normalization import ObsNorm, normalize_obs, obs_norm_init, obs_norm_update

Obs = dict[str, jax.Array]
Metrics = dict[str, jax.Array]

# States per teacher call when labelling a rollout (`make_trainer`'s label_rollout): the default config's 512
# labels per update in 32 calls of 16 (measured on CPU: 56 ms per update, against 70 ms for 256 calls of 2 inside
# the rollout, and 120 ms for one call of 512, where the planner's sphere loop runs as often as the most crowded
# state needs).
TEACHER_CHUNK = 16
#: Per-episode quantities reported as means over the episodes that ended during an update (NaN if none).
EPISODE_RATE_KEYS = ("success", "collision", "agent_collision", "timeout", "diverged", "below_min_reward")
EPISODE_MEAN_KEYS = ("episode_return", "episode_length", "ape_m", "progression")


# ---------------------------------------------------------------------------------------------------------
# network and policy
# ---------------------------------------------------------------------------------------------------------
def make_network(config: TrainConfig, action_dim: int | None = None) -> ActorCritic:
    """The actor-critic of thesis 3.3.3 with the widths/layers of ``config`` (``action_dim`` default: the ``dim``
    of the config's action kind ``env_overrides.action`` in `quadjax.registry.ACTIONS`, which is what the env's
    ``action_space`` declares)."""
    if action_dim is None:
        action_dim = registry.resolve(registry.ACTIONS, config.env_overrides.get("action", "offset"), "action").dim
    return ActorCritic(
        conv_features=config.conv_features,
        kernel_size=config.conv_kernel,
        stride=config.conv_stride,
        wrap_elevation=config.wrap_elevation,
        encoder_features=config.encoder_features,
        share_encoder=config.share_encoder,
        actor_hidden=config.actor_hidden,
        critic_hidden=config.critic_hidden,
        activation=config.activation,
        action_dim=action_dim,
        log_std_init=config.log_std_init,
        encoder=config.encoder,
        critic_spheres=int(config.env_overrides.get("critic_spheres", 0) or 0),
        encoder_options=tuple(
            (k, tuple(v) if isinstance(v, list) else v) for k, v in sorted(config.encoder_options.items())
        ),
    )


def distribution(mean: jax.Array, log_std: jax.Array) -> distrax.MultivariateNormalDiag:
    """Diagonal Gaussian policy with state-independent standard deviation exp(log_std)."""
    return distrax.MultivariateNormalDiag(mean, jnp.broadcast_to(jnp.exp(log_std), mean.shape))


def make_policy_apply(config: TrainConfig) -> Callable[..., jax.Array]:
    """``policy_apply(params, obs_norm, obs, key=None, deterministic=True) -> action in [-1, 1]``.

    Pure and jittable; ``obs`` may carry any leading batch shape. Deterministic actions are the Gaussian's
    mean; stochastic ones need ``key``. This is what evaluation uses with `quadjax.training.checkpoint.load_policy`.
    """
    network = make_network(config)

    def policy_apply(params, obs_norm: ObsNorm, obs: Obs, key: jax.Array | None = None,
                     deterministic: bool = True) -> jax.Array:
        mean, log_std, _ = network.apply(params, normalize_obs(obs_norm, obs, config.obs_norm, config.obs_clip))
        if deterministic:
            action = mean
        else:
            if key is None:
                raise ValueError("policy_apply: a key is needed for stochastic actions")
            action = distribution(mean, log_std).sample(seed=key)
        return jnp.clip(action, -1.0, 1.0)

    return policy_apply


# ---------------------------------------------------------------------------------------------------------
# training program
# ---------------------------------------------------------------------------------------------------------
class Transition(NamedTuple):
    obs: Obs  # normalised, as the policy saw it
    action: jax.Array  # unclipped Gaussian sample
    log_prob: jax.Array
    value: jax.Array
    reward: jax.Array
    terminated: jax.Array
    done: jax.Array
    final_value: jax.Array  # V(final observation); used only where done
    mask: jax.Array | None = None  # 1 where the step is a transition (`make_trainer`: env.sample_mask); None: all


class Batch(NamedTuple):
    obs: Obs
    action: jax.Array
    log_prob: jax.Array
    value: jax.Array
    advantage: jax.Array
    target: jax.Array
    label: jax.Array | None  # teacher action (distillation); None without a teacher
    label_mask: jax.Array | None  # 1 where the sample carries a teacher label; None without a teacher
    mask: jax.Array | None = None  # 1 where the sample is a transition; None: every sample is


@struct.dataclass
class LabelBuffer:
    """DAgger's aggregated dataset (Ross et al. 2011), bounded: a ring of the last ``size`` teacher-labelled
    samples of earlier rollouts. Teacher labels depend on the state only, not on the policy that visited it,
    so they stay valid after the policy has moved on. Observations are stored raw and normalised with the
    current statistics when used."""

    obs: Obs  # raw observations (size, ...)
    label: jax.Array  # teacher actions (size, action_dim), or candidates (size, K, action_dim)
    count: jax.Array  # int32: samples written so far (the ring is full once count >= size)


@struct.dataclass
class RunnerState:
    """Everything training needs to continue: the checkpoint is exactly this."""

    train_state: TrainState
    env_state: Any
    obs: Obs  # latest raw observation of every environment
    obs_norm: ObsNorm
    key: jax.Array  # raw uint32 PRNG key
    update: jax.Array  # int32, PPO updates done
    bc_buffer: LabelBuffer | None = None  # only with ``config.bc_buffer`` > 0


class Trainer(NamedTuple):
    """The pieces of the training program for one config (see `make_trainer`).

    ``init(key, env_params=None)``, ``update(runner, env_params)`` and ``train(key, env_params=None)`` are
    pure functions; a run that anneals distillation to 0 (`quadjax.training.losses.teaching_updates`) runs ``update``
    for its first ``teaching_updates`` updates and ``update_untaught`` (no teacher labels, distillation term or
    label ring: the same numbers once the weight is 0) for the rest; ``run_updates(runner, n,
    env_params=None)`` is their jitted chunk (the ahead-of-time compiled, sharded form that train.py runs is
    `quadjax.training.scaling.ScaledTrainer.compile_updates`, its one home).
    Environment parameters are *arguments* of the compiled program, not constants baked into it, so one
    compiled program serves every scenario with the same array shapes (``env_params=None``: the default).
    """

    config: TrainConfig
    env: Any
    env_params: Any
    network: ActorCritic
    init: Callable[..., RunnerState]
    update: Callable[[RunnerState, Any], tuple[RunnerState, Metrics]]
    run_updates: Callable[..., tuple[RunnerState, Metrics]]
    train: Callable[..., tuple[RunnerState, Metrics]]
    num_updates: int
    update_untaught: Callable[[RunnerState, Any], tuple[RunnerState, Metrics]]  # `update` without the teacher
    teaching_updates: int | None  # updates 0 .. teaching_updates - 1 run `update`, the rest `update_untaught`
    # (None: every update runs `update`)
    cache_key: str | None = None  # what names the program beside its argument shapes, for the disk cache of
    # `quadjax.training.scaling.ScaledTrainer`; None (the env or teacher are the caller's): compiled afresh.
    # `quadjax.training.task.make_task_trainer` sets it to the config, which determines env and teacher there.


#: What `make_trainer` reads of an environment (the `quadjax.env` contract, gymnax-style). Optional beyond these:
#: ``batch_reset(keys, params)`` / ``batch_step(keys, states, actions, params)`` (the batch at once; default: `vmap`
#: of reset / step) and ``sample_mask(states) -> (num_envs,) bool``, which envs' next step is a transition (an env
#: that has it, e.g. `quadjax.swarm.batched.BatchedSwarm`, trains with the other steps left out of the loss and
#: the statistics; without it every step is one).
ENV_CONTRACT = ("default_params", "reset", "step", "observation_space", "action_space")


def distils(config: TrainConfig) -> bool:
    """Whether training with ``config`` distils a teacher: ``bc_coef`` or ``bc_coef_final`` > 0 (the
    distillation term of `quadjax.training.losses.distillation_weight`)."""
    return config.bc_coef > 0.0 or config.bc_coef_final > 0.0


def make_trainer(
    config: TrainConfig, env: Any, env_params: Any = None, teacher: Callable[..., jax.Array] | None = None,
    init_policy: tuple[Any, ObsNorm] | None = None,
) -> Trainer:
    """Build (but do not compile) the training program of ``config`` on ``env``.

    Any environment with the `quadjax.env` contract works (`ENV_CONTRACT`: ``default_params``, ``reset``,
    ``step`` and the declared ``observation_space`` / ``action_space``, which shape the network; tests use
    tiny fake ones); ``env_params`` defaults to ``env.default_params``. When the config distils (`distils`),
    ``teacher(env_states, env_params) -> actions`` labels about ``bc_labels`` samples of every rollout
    (ceil(bc_labels / num_steps) random envs per step), at the states the policy visited, for the distillation
    loss; without distillation it is not used. Raises `ConfigError` on an invalid config, and on a distilling
    config without a teacher, before anything is traced. `quadjax.training.task.make_task_trainer` passes the
    quadcopter env and the planner teacher of a config.

    ``init_policy`` ``(params, obs_norm)`` (a trained policy's, of this config's network: the caller checks,
    `quadjax.training.checkpoint.init_policy_of`) starts the run from those weights and observation statistics
    instead of a fresh network (the optimiser starts afresh).

    An env with ``sample_mask`` (`ENV_CONTRACT`) is trained masked: a step from a state where it is False is
    no transition (e.g. an agent of a swarm that has ended while its world still flies). Such steps carry no
    weight in the loss (surrogate, value, entropy, the advantage normalisation's mean and std), in the
    observation statistics or in the reward / value metrics; the env must set ``terminated`` or ``truncated``
    on an env's last transition before them, so that GAE stops there. Without ``sample_mask`` none of this is
    traced: the program is exactly the unmasked one.
    """
    config.validate()
    missing = [name for name in ENV_CONTRACT if not hasattr(env, name)]
    if missing:
        raise TypeError(f"make_trainer: the environment {type(env).__name__} lacks {', '.join(missing)}")
    distill_run = distils(config)
    if distill_run and teacher is None:
        raise ConfigError(f"bc_coef = {config.bc_coef}, bc_coef_final = {config.bc_coef_final}: distillation needs "
                          "a teacher (make_trainer(..., teacher=...), e.g. quadjax.training.task.make_teacher)")
    default_env_params = env.default_params if env_params is None else env_params
    obs_space = env.observation_space
    network = make_network(config, action_dim=env.action_space.shape[0])
    num_envs, num_steps = config.num_envs, config.num_steps
    batch_size, num_minibatches = config.batch_size, config.num_minibatches
    num_updates = config.num_updates
    taught_updates = teaching_updates(config)  # None: every update is taught
    labels_per_step = config.bc_envs_per_step
    buffer_run = distill_run and config.bc_buffer > 0
    sample_mask = getattr(env, "sample_mask", None)  # static: None compiles the unmasked program

    if config.lr_schedule == "linear":
        schedule = optax.linear_schedule(
            config.learning_rate, 0.0, num_updates * config.num_epochs * num_minibatches
        )
    else:
        schedule = optax.constant_schedule(config.learning_rate)
    tx = optax.chain(
        optax.clip_by_global_norm(config.max_grad_norm),
        optax.adam(schedule, eps=config.adam_eps),
    )

    batch_reset = getattr(env, "batch_reset", None) or jax.vmap(env.reset, in_axes=(0, None))
    batch_step = getattr(env, "batch_step", None) or jax.vmap(env.step, in_axes=(0, 0, 0, None))

    def norm(obs_norm: ObsNorm, obs: Obs) -> Obs:
        return normalize_obs(obs_norm, obs, config.obs_norm, config.obs_clip)

    def check_labels(shape: tuple[int, ...]) -> tuple[int, ...]:
        """The teacher's label shape (trace time): its last axis must be the actor's action dimension (a
        mismatch would broadcast silently in the distillation loss)."""
        if shape[-1] != network.action_dim:
            raise ConfigError(f"bc_coef: the teacher labels {shape[-1]}-D actions, the actor has {network.action_dim}"
                              " (an action kind whose `toward` does not match its `dim`); set bc_coef = 0")
        return shape

    # -----------------------------------------------------------------------------------------------------
    def init(key: jax.Array, env_params: Any = None) -> RunnerState:
        env_params = default_env_params if env_params is None else env_params
        key, k_net, k_env = jax.random.split(key, 3)
        if init_policy is None:
            params = network.init(k_net, example_obs((1,), obs_space))
        else:  # a trained policy's weights and observation statistics (the key split stays the same)
            params = jax.tree.map(jnp.asarray, init_policy[0])
        train_state = TrainState.create(apply_fn=network.apply, params=params, tx=tx)
        obs, env_state = batch_reset(jax.random.split(k_env, num_envs), env_params)
        if init_policy is None:
            obs_norm = obs_norm_update(obs_norm_init({k: v.shape[1:] for k, v in obs.items()}), obs)
        else:
            obs_norm = jax.tree.map(jnp.asarray, init_policy[1])
        buffer = None
        if buffer_run:
            size = config.bc_buffer
            # the teacher's label shape: (action_dim,), or (K, action_dim) for a teacher of candidate labels
            label_shape = check_labels(jax.eval_shape(teacher, jax.tree.map(lambda x: x[:1], env_state),
                                                      env_params).shape[1:])
            buffer = LabelBuffer(
                obs={k: jnp.zeros((size, *v.shape[1:]), v.dtype) for k, v in obs.items()},
                label=jnp.zeros((size, *label_shape), jnp.float32),
                count=jnp.zeros((), jnp.int32),
            )
        return RunnerState(train_state, env_state, obs, obs_norm, key, jnp.zeros((), jnp.int32), buffer)

    def label_rollout(pick: jax.Array, states: Any, env_params: Any) -> tuple[jax.Array, jax.Array, jax.Array]:
        """The teacher's labels of the states picked at every rollout step (``pick`` (steps, labels_per_step),
        ``states`` those envs' states, stacked the same way): (labels (steps, num_envs, ...) with zeros where no
        env was picked, the mask (steps, num_envs) of the picked envs, the picked labels (steps, labels_per_step,
        ...)).

        The labels depend on the states only, so they are computed after the rollout, ``TEACHER_CHUNK``
        states per call (a `jax.lax.map` of vmapped chunks) instead of ``labels_per_step`` per rollout step:
        the plan's sequential loops then run ~8x fewer times, on wider arrays. Each state's label is the same
        number either way (the teacher is a per-state function under vmap)."""
        steps = pick.shape[0]
        total = steps * labels_per_step
        chunk = math.gcd(total, TEACHER_CHUNK)
        flat = jax.tree.map(lambda x: x.reshape((total // chunk, chunk, *x.shape[2:])), states)
        taught = jax.lax.map(lambda s: teacher(s, env_params), flat)
        taught = taught.reshape((steps, labels_per_step, *taught.shape[2:]))
        check_labels(taught.shape[2:])
        rows = jnp.arange(steps)[:, None]
        labels = jnp.zeros((steps, num_envs, *taught.shape[2:]), jnp.float32).at[rows, pick].set(taught)
        return labels, jnp.zeros((steps, num_envs), jnp.float32).at[rows, pick].set(1.0), taught

    # -----------------------------------------------------------------------------------------------------
    def update(runner: RunnerState, env_params: Any, teach: bool = True) -> tuple[RunnerState, Metrics]:
        """One PPO iteration: rollout, GAE, epochs of minibatch updates.

        ``teach=False`` (static; `Trainer.update_untaught`) leaves out the teacher's work in a run that distils:
        the rollout asks for no labels, the loss has no distillation term, the label ring stays as it is. Once
        the distillation weight is exactly 0 (from update `Trainer.teaching_updates` on) that is what the
        taught update computes, for less work; the keys are used alike (the labelled envs are drawn from a
        key folded off the step's)."""
        distill = distill_run and teach
        use_buffer = buffer_run and teach
        train_state = runner.train_state
        key, k_rollout, k_epochs = jax.random.split(runner.key, 3)

        # 1. rollout -------------------------------------------------------------------------------------
        def env_step(carry, step_key):
            env_state, obs, obs_norm = carry
            if distill:  # teacher labels for a few random envs, at the states their observations came from
                # envs near an obstacle (high LiDAR closeness) are labelled more often: most of the path is
                # free and the teacher's label there is simply 0
                near = jnp.max(obs["lidar"].reshape(num_envs, -1), axis=-1) if "lidar" in obs else 0.0
                weight = config.bc_label_floor + near
                pick = jax.random.choice(jax.random.fold_in(step_key, 1), num_envs, (labels_per_step,), replace=False,
                                         p=weight / jnp.sum(weight))
                # the picked states; the teacher labels them all after the rollout (`label_rollout`)
                picked = (pick, jax.tree.map(lambda x: x[pick], env_state),
                          jax.tree.map(lambda x: x[pick], obs) if use_buffer else None)  # raw obs, for the buffer
            k_action, k_env = jax.random.split(step_key)
            mask = None if sample_mask is None else sample_mask(env_state).astype(jnp.float32)
            policy_obs = norm(obs_norm, obs)
            mean, log_std, value = network.apply(train_state.params, policy_obs)
            pi = distribution(mean, log_std)
            action = pi.sample(seed=k_action)
            log_prob = pi.log_prob(action)
            obs, env_state, reward, terminated, truncated, info = batch_step(
                jax.random.split(k_env, num_envs), env_state, jnp.clip(action, -1.0, 1.0), env_params
            )
            done = terminated | truncated
            # the statistics take the observations that will be acted on (all of them without a mask)
            obs_norm = obs_norm_update(obs_norm, obs, None if sample_mask is None else sample_mask(env_state))
            final_value = any_cond(  # V(final obs) bootstraps truncations; episodes end rarely (`quadjax.runtime.cond`)
                jnp.any(done),
                lambda o, p, n, v: network.apply(p, norm(n, o))[2],
                lambda o, p, n, v: jnp.zeros_like(v),
                info["final_obs"], train_state.params, obs_norm, value,
            )
            transition = Transition(
                policy_obs, action, log_prob, value, reward * config.reward_scale, terminated, done, final_value, mask
            )
            stats = episode_sums(info, done, reward)
            return (env_state, obs, obs_norm), (transition, stats, picked if distill else None)

        (env_state, obs, obs_norm), (traj, stats, picked) = jax.lax.scan(
            env_step, (runner.env_state, runner.obs, runner.obs_norm), jax.random.split(k_rollout, num_steps)
        )
        labels, label_mask, fresh = None, None, None  # None: nothing to shuffle
        if distill:
            pick, states, fresh_obs = picked
            labels, label_mask, fresh_labels = label_rollout(pick, states, env_params)
            fresh = None if fresh_obs is None else (fresh_obs, fresh_labels)

        # 2. advantages ----------------------------------------------------------------------------------
        _, _, last_value = network.apply(train_state.params, norm(obs_norm, obs))
        following = jnp.concatenate([traj.value[1:], last_value[None]], axis=0)
        next_values = jnp.where(traj.done, traj.final_value, following)
        advantages, targets = compute_gae(
            traj.reward, traj.value, next_values, traj.terminated, traj.done, config.gamma, config.gae_lambda
        )

        bc_weight = distillation_weight(config, runner.update) if distill else None

        # 3. epochs of minibatch updates -----------------------------------------------------------------
        def loss_fn(params, mb: Batch, replay):
            mean, log_std, value = network.apply(params, mb.obs)
            pi = distribution(mean, log_std)
            terms = ppo_loss_terms(
                pi.log_prob(mb.action), mb.log_prob, mb.advantage, value, mb.value, mb.target, pi.entropy(),
                clip_eps=config.clip_eps, vf_coef=config.vf_coef, ent_coef=config.ent_coef,
                clip_value_loss=config.clip_value_loss, value_clip_eps=config.value_clip_eps,
                normalize_advantages=config.normalize_advantages, mask=mb.mask,
            )
            if not distill:
                return terms.total, (terms, None)
            total, count = distillation_sums(mean, mb.label, mb.label_mask, config.bc_hard_weight)
            if replay is not None:  # samples of the aggregated buffer (DAgger), averaged with this update's
                replay_obs, replay_label, replay_valid = replay
                replay_mean, _, _ = network.apply(params, replay_obs)
                more_total, more_count = distillation_sums(replay_mean, replay_label, replay_valid,
                                                           config.bc_hard_weight)
                total, count = total + more_total, count + more_count
            bc = total / jnp.maximum(count, 1.0)
            return terms.total + bc_weight * bc, (terms, bc)

        def replay_batch(key: jax.Array):
            """``bc_buffer_batch`` samples drawn uniformly from the filled part of the buffer (weight 0 while
            it is empty), normalised with the current statistics."""
            buffer = runner.bc_buffer
            filled = jnp.minimum(buffer.count, config.bc_buffer)
            idx = jax.random.randint(key, (config.bc_buffer_batch,), 0, jnp.maximum(filled, 1))
            valid = jnp.broadcast_to((filled > 0).astype(jnp.float32), (config.bc_buffer_batch,))
            return norm(obs_norm, jax.tree.map(lambda x: x[idx], buffer.obs)), buffer.label[idx], valid

        def minibatch_step(train_state: TrainState, xs):
            mb, replay_key = xs
            replay = replay_batch(replay_key) if use_buffer else None  # replay_key unused untaught
            grads, (terms, bc) = jax.grad(loss_fn, has_aux=True)(train_state.params, mb, replay)
            grad_norm = optax.tree.norm(grads)
            return train_state.apply_gradients(grads=grads), (terms, grad_norm, bc)

        flat = Batch(traj.obs, traj.action, traj.log_prob, traj.value, advantages, targets, labels, label_mask,
                     traj.mask)
        flat = jax.tree.map(lambda x: x.reshape((batch_size, *x.shape[2:])), flat)

        def epoch(train_state: TrainState, epoch_key):
            if buffer_run:  # the same split with or without the teacher's work
                epoch_key, k_replay = jax.random.split(epoch_key)
                replay_keys = jax.random.split(k_replay, num_minibatches)
            else:  # exactly the key use of a run without the buffer
                replay_keys = None
            order = jax.random.permutation(epoch_key, batch_size)
            shuffled = jax.tree.map(
                lambda x: jnp.take(x, order, axis=0).reshape((num_minibatches, -1, *x.shape[1:])), flat
            )
            return jax.lax.scan(minibatch_step, train_state, (shuffled, replay_keys))

        learning_rate = schedule(train_state.step)
        train_state, (terms, grad_norm, bc_loss) = jax.lax.scan(
            epoch, train_state, jax.random.split(k_epochs, config.num_epochs)
        )

        # metrics -----------------------------------------------------------------------------------------
        metrics = episode_metrics(jax.tree.map(jnp.sum, stats))
        metrics.update({f"loss_{k}": jnp.mean(v) for k, v in terms._asdict().items()})
        if distill:
            metrics.update(loss_bc=jnp.mean(bc_loss), bc_weight=bc_weight)
        elif distill_run:  # untaught: the weight is 0 and the distillation loss is not computed
            metrics.update(loss_bc=jnp.float32(jnp.nan), bc_weight=jnp.float32(0.0))
        if sample_mask is None:
            mean, var = jnp.mean, jnp.var
        else:  # over the transitions only
            mean, var = partial(masked_mean, mask=traj.mask), partial(masked_var, mask=traj.mask)
            metrics.update(sample_fraction=jnp.mean(traj.mask))
        residual_var = var(targets - traj.value)
        metrics.update(
            reward_mean=mean(traj.reward),
            value_mean=mean(traj.value),
            explained_variance=1.0 - residual_var / jnp.maximum(var(targets), 1e-8),
            grad_norm=jnp.mean(grad_norm),
            learning_rate=jnp.asarray(learning_rate, jnp.float32),
            action_std=jnp.mean(jnp.exp(train_state.params["params"]["log_std"])),
            update=runner.update + 1,
        )
        buffer = runner.bc_buffer
        if use_buffer:  # this update's labelled samples join the ring (after the epochs: they were in the batch)
            new_obs, new_labels = jax.tree.map(lambda x: x.reshape((-1, *x.shape[2:])), fresh)
            slots = (buffer.count + jnp.arange(new_labels.shape[0])) % config.bc_buffer
            buffer = LabelBuffer(
                obs=jax.tree.map(lambda b, x: b.at[slots].set(x), buffer.obs, new_obs),
                label=buffer.label.at[slots].set(new_labels),
                count=buffer.count + new_labels.shape[0],
            )
        if buffer_run:
            metrics.update(bc_buffer_fill=jnp.minimum(buffer.count, config.bc_buffer).astype(jnp.float32))
        runner = RunnerState(train_state, env_state, obs, obs_norm, key, runner.update + 1, buffer)
        return runner, metrics

    # -----------------------------------------------------------------------------------------------------
    update_untaught = partial(update, teach=False)

    @partial(jax.jit, static_argnums=(2, 3))
    def _run_updates(runner: RunnerState, env_params: Any, n: int, teach: bool) -> tuple[RunnerState, Metrics]:
        return jax.lax.scan(lambda r, _: update(r, env_params, teach), runner, None, length=n)

    def run_updates(runner: RunnerState, n: int, env_params: Any = None) -> tuple[RunnerState, Metrics]:
        """``n`` updates in one compiled call (two where they straddle `teaching_updates`); metrics are stacked
        arrays of shape (n,)."""
        env_params = default_env_params if env_params is None else env_params
        # only a run that switches mid-way needs to know where this chunk starts (a host round trip)
        done = int(jax.device_get(runner.update).reshape(-1)[0]) if taught_updates else 0
        metrics = []
        for m, teach in update_phases(done, n, taught_updates):
            runner, part = _run_updates(runner, env_params, m, teach)
            metrics.append(part)
        return runner, _concat(metrics)

    def train(key: jax.Array, env_params: Any = None) -> tuple[RunnerState, Metrics]:
        """The whole run, pure in ``key`` (jit/vmap it); metrics have shape (num_updates,). The updates after
        `teaching_updates` are untaught (the same numbers, less work)."""
        env_params = default_env_params if env_params is None else env_params
        runner = init(key, env_params)
        metrics = []
        for m, teach in update_phases(0, num_updates, taught_updates):
            runner, part = jax.lax.scan(lambda r, _, t=teach: update(r, env_params, t), runner, None, length=m)
            metrics.append(part)
        return runner, _concat(metrics)

    return Trainer(config, env, default_env_params, network, init, update, run_updates, train, num_updates,
                   update_untaught, taught_updates)


def update_phases(done: int, n: int, teaching_updates: int | None) -> list[tuple[int, bool]]:
    """The ``n`` updates after ``done`` as runs of (count, taught): updates before ``teaching_updates``
    (`quadjax.training.losses.teaching_updates`; None: all) need the teacher, the rest run `Trainer.update_untaught`."""
    taught = n if teaching_updates is None else min(n, max(teaching_updates - done, 0))
    return [(m, t) for m, t in ((taught, True), (n - taught, False)) if m > 0]


def _concat(metrics: list[Metrics]) -> Metrics:
    return metrics[0] if len(metrics) == 1 else jax.tree.map(lambda *xs: jnp.concatenate(xs), *metrics)


def make_train(config: TrainConfig, env: Any, env_params: Any = None, teacher: Callable[..., jax.Array] | None = None
               ) -> Callable[..., tuple[RunnerState, Metrics]]:
    """PureJaxRL's entry point: ``train = jax.jit(make_train(config, env)); runner, metrics = train(key)``
    (`make_trainer`'s ``train``)."""
    return make_trainer(config, env, env_params, teacher).train


def seed_key(seed: int) -> jax.Array:
    """The raw uint32 PRNG key for a config seed (raw keys serialise into checkpoints as plain arrays)."""
    return jax.random.PRNGKey(seed)


# ---------------------------------------------------------------------------------------------------------
# episode statistics (sums inside the scan, means on the way out)
# ---------------------------------------------------------------------------------------------------------
def episode_sums(info: dict[str, jax.Array], done: jax.Array, reward: jax.Array) -> dict[str, jax.Array]:
    """Per-step sums over environments of the quantities of episodes that ended at this step."""
    d = done.astype(jnp.float32)
    sums = {"episodes": jnp.sum(d)}
    for k in EPISODE_RATE_KEYS + EPISODE_MEAN_KEYS:
        if k in info:
            sums[k] = jnp.sum(d * info[k].astype(jnp.float32))
    return sums


def episode_metrics(sums: dict[str, jax.Array]) -> dict[str, jax.Array]:
    """Means over finished episodes (NaN where no episode ended); rates are named ``<key>_rate``."""
    n = sums["episodes"]
    out = {"episodes": n}
    for k, v in sums.items():
        if k == "episodes":
            continue
        name = f"{k}_rate" if k in EPISODE_RATE_KEYS else k
        out[name] = jnp.where(n > 0, v / jnp.maximum(n, 1.0), jnp.nan)
    return out
