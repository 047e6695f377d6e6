"""The training losses as pure functions of arrays, each tested against a NumPy reference: generalized
advantage estimation (Schulman et al. 2016), the PPO clipped surrogate with value loss and entropy bonus
(thesis eq 2.39, as Stable-Baselines3 computes it) and the behaviour-cloning term of distillation.
"""

from __future__ import annotations

import math
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from quadjax.training.config import TrainConfig


# GAE and the PPO loss (pure functions of arrays, tested against NumPy references)
# ---------------------------------------------------------------------------------------------------------
def compute_gae(
    rewards: jax.Array,
    values: jax.Array,
    next_values: jax.Array,
    terminated: jax.Array,
    done: jax.Array,
    gamma: float,
    gae_lambda: float,
) -> tuple[jax.Array, jax.Array]:
    """Generalized advantage estimates and value targets, time-major ``(T, ...)`` arrays.

    ``next_values[t]`` is the value of the observation that *followed action t in the same episode*: V(o_{t+1})
    normally, V(final observation) when the episode ended at t. ``terminated[t]``: the episode ended in a
    terminal state (no bootstrap); ``done[t]`` = terminated or truncated (the advantage recursion stops)::

        delta_t = r_t + gamma (1 - terminated_t) next_values_t - values_t
        A_t     = delta_t + gamma lambda (1 - done_t) A_{t+1}
    """
    not_term = 1.0 - terminated.astype(values.dtype)
    not_done = 1.0 - done.astype(values.dtype)
    deltas = rewards + gamma * not_term * next_values - values

    def backward(adv_next, xs):
        delta, nd = xs
        adv = delta + gamma * gae_lambda * nd * adv_next
        return adv, adv

    _, advantages = jax.lax.scan(backward, jnp.zeros_like(values[0]), (deltas, not_done), reverse=True)
    return advantages, advantages + values


def masked_mean(x: jax.Array, mask: jax.Array) -> jax.Array:
    """Mean of ``x`` over the samples where ``mask`` (same shape, 0/1) is 1; 0 when there is none."""
    return jnp.sum(jnp.where(mask > 0, x, 0.0)) / jnp.maximum(jnp.sum(mask), 1.0)


def masked_var(x: jax.Array, mask: jax.Array) -> jax.Array:
    """Population variance of ``x`` over the samples where ``mask`` is 1."""
    return masked_mean(jnp.square(x - masked_mean(x, mask)), mask)


class LossTerms(NamedTuple):
    total: jax.Array
    policy: jax.Array
    value: jax.Array
    entropy: jax.Array
    approx_kl: jax.Array
    clip_fraction: jax.Array


def ppo_loss_terms(
    log_prob: jax.Array,
    old_log_prob: jax.Array,
    advantages: jax.Array,
    value: jax.Array,
    old_value: jax.Array,
    returns: jax.Array,
    entropy: jax.Array,
    *,
    clip_eps: float,
    vf_coef: float,
    ent_coef: float,
    clip_value_loss: bool = False,
    value_clip_eps: float = 0.2,
    normalize_advantages: bool = True,
    mask: jax.Array | None = None,
) -> LossTerms:
    """The PPO objective of a minibatch, as Stable-Baselines3 computes it.

    policy  = -mean(min(rho A, clip(rho, 1 - eps, 1 + eps) A)), rho = exp(log_prob - old_log_prob) (eq 2.39)
    value   = mean((V - R)^2), or mean(max((V - R)^2, (V_old + clip(V - V_old, +-eps_v) - R)^2)) if clipped
    total   = policy + vf_coef value - ent_coef mean(entropy)
    A is normalised to zero mean and unit (sample, ddof=0) standard deviation first if asked.
    ``mask`` (0/1 per sample; static None: every sample) restricts every mean, and the normalisation's mean and
    standard deviation, to the samples where it is 1: the others contribute nothing, not even to the gradient.
    """
    mean = jnp.mean if mask is None else partial(masked_mean, mask=mask)
    if normalize_advantages:
        if mask is None:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        else:
            advantages = (advantages - mean(advantages)) / (jnp.sqrt(masked_var(advantages, mask)) + 1e-8)
    log_ratio = log_prob - old_log_prob
    ratio = jnp.exp(log_ratio)
    surrogate = jnp.minimum(ratio * advantages, jnp.clip(ratio, 1.0 - clip_eps, 1.0 + clip_eps) * advantages)
    policy_loss = -mean(surrogate)
    value_error = jnp.square(value - returns)
    if clip_value_loss:
        clipped = old_value + jnp.clip(value - old_value, -value_clip_eps, value_clip_eps)
        value_error = jnp.maximum(value_error, jnp.square(clipped - returns))
    value_loss = mean(value_error)
    mean_entropy = mean(entropy)
    total = policy_loss + vf_coef * value_loss - ent_coef * mean_entropy
    return LossTerms(
        total=total,
        policy=policy_loss,
        value=value_loss,
        entropy=mean_entropy,
        approx_kl=mean((ratio - 1.0) - log_ratio),  # the low-variance estimator k3
        clip_fraction=mean((jnp.abs(ratio - 1.0) > clip_eps).astype(jnp.float32)),
    )


def distillation_loss(mean: jax.Array, label: jax.Array, mask: jax.Array) -> jax.Array:
    """Behaviour-cloning term: mean over labelled samples of |mu(o) - a_teacher|^2 (0 if none is labelled).

    The student's Gaussian mean is regressed on the teacher's action at the states the *student* visited
    (DAgger's on-policy labelling, Ross et al. 2011), which is what lets a LiDAR-only policy learn from a
    planner that sees the whole world (Lee et al. 2020, Loquercio et al. 2021)."""
    total, count = distillation_sums(mean, label, mask)
    return total / jnp.maximum(count, 1.0)


def distillation_sums(mean: jax.Array, label: jax.Array, mask: jax.Array,
                      hard_weight: float = 0.0) -> tuple[jax.Array, jax.Array]:
    """``(sum of w * mask * |mu(o) - a_teacher|^2, sum of w * mask)``: `distillation_loss` before the division, so
    that labels from several sources (this update's rollout, the aggregated buffer) are averaged together.

    ``hard_weight`` beta > 0 weights each labelled sample by w_i = 1 + beta e_i / e_mean (e_i its squared error,
    e_mean the mean over the labelled samples, both without gradient): hard-example mining, so that the few
    states where the student is far from the teacher (the onset of a detour) are not averaged away by the many
    it already imitates. beta = 0 (the default) is the plain mean, w = 1.

    ``label`` of shape (..., K, action_dim), one more axis than ``mean``: K candidate labels per sample, all
    acceptable (the quadrant teacher's plans, `quadjax.agents.planner.plan_corner_actions`), and the error is the
    nearest one's, e_i = min_k |mu(o_i) - a_ik|^2 -- the multiple-choice (winner-takes-all) loss of
    Guzman-Rivera et al. 2012. Where the teacher's acceptable detours are several (the corners round a shell)
    the student is pulled to the one it already leans to, not to their mean (straight into the shell)."""
    if label.ndim == mean.ndim + 1:  # static: candidates
        err = jnp.min(jnp.sum(jnp.square(mean[..., None, :] - label), axis=-1), axis=-1)
    else:
        err = jnp.sum(jnp.square(mean - label), axis=-1)
    if hard_weight > 0.0:  # static: the default compiles none of it
        e = jax.lax.stop_gradient(err)
        e_mean = jnp.sum(mask * e) / jnp.maximum(jnp.sum(mask), 1.0)
        mask = mask * (1.0 + hard_weight * e / (e_mean + 1e-8))
    return jnp.sum(mask * err), jnp.sum(mask)


def _anneal_span(config: TrainConfig) -> float:
    return max(config.bc_anneal_fraction * config.num_updates, 1.0)


def distillation_weight(config: TrainConfig, update: jax.Array) -> jax.Array:
    """bc_coef annealed linearly to bc_coef_final over the first bc_anneal_fraction of the updates."""
    span = jnp.float32(_anneal_span(config))
    frac = jnp.clip(update.astype(jnp.float32) / span, 0.0, 1.0)
    return jnp.asarray(config.bc_coef + (config.bc_coef_final - config.bc_coef) * frac, jnp.float32)


def teaching_updates(config: TrainConfig) -> int | None:
    """How many updates, from the first, need the teacher: every one (None) while the distillation weight
    stays above 0 (``bc_coef_final`` > 0), none without distillation, else the updates before the anneal
    reaches 0.

    From update ``ceil(span)`` on (span = ``bc_anneal_fraction * num_updates``) the weight of
    `distillation_weight` is exactly 0 (the clipped fraction is exactly 1 and bc_coef - bc_coef * 1 = 0 in any
    rounding), so the teacher's labels, the distillation term and the label ring change nothing the run
    computes: the trainer drops them there (`quadjax.training.ppo.Trainer.update_untaught`)."""
    if config.bc_coef <= 0.0 and config.bc_coef_final <= 0.0:
        return 0
    if config.bc_coef_final != 0.0:
        return None
    return math.ceil(float(np.float32(_anneal_span(config))))
