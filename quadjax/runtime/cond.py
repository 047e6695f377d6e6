"""A `jax.lax.cond` that stays a branch when it is vmapped (the seeds of `quadjax.training.scaling`).

Under `jax.vmap` with a batched predicate, `jax.lax.cond` becomes a `select`: both branches run for every batch
element, every time. The environment's auto-reset (`quadjax.env.QuadEnv.batch_step`: generate new worlds only
when some environment finished) and the trainer's bootstrap value of final observations are such conds; with
the seeds of one training program vmapped (`train.py --num-seeds K`), a plain cond would run the world
generation of 64 environments at every agent step, and three vmapped seeds would step their environments 8-10x
slower per agent step than one seed alone (measured on the development machine).

`any_cond(pred, true_fn, false_fn, *operands)` is ``lax.cond(pred, true_fn, false_fn, *operands)`` for one
element; vmapped with a batched predicate it runs ``true_fn`` (vmapped, for the whole batch) when the predicate
holds for *any* element, and every element takes its own branch's result -- the same numbers as the cond
element by element, at the cost of the true branch for the elements that would not have taken it. Nested vmaps
apply the rule at each level. The branches must be pure functions of their operands (pass every traced value
they need as an operand: a value they close over would not be batched by the rule). Derivatives are the plain
cond's (a `jax.custom_jvp` around the batching rule): `jax.grad`, `jax.jvp` and `jax.vmap` of either work;
reverse mode *through* a vmapped any_cond (`jax.grad` of `jax.vmap`) does not -- JAX's `custom_vmap` has no
transpose -- and nothing in quadjax differentiates through an environment's auto-reset.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp


def where_tree(cond: jax.Array, a: Any, b: Any) -> Any:
    """``a`` where ``cond``, else ``b``, leaf by leaf of two pytrees of one structure (``cond`` broadcasts)."""
    return jax.tree.map(lambda x, y: jnp.where(cond, x, y), a, b)


def any_cond(pred: jax.Array, true_fn: Callable[..., Any], false_fn: Callable[..., Any], *operands: Any) -> Any:
    """``jax.lax.cond(pred, true_fn, false_fn, *operands)``, a branch (not a select) under `jax.vmap` too: see the
    module docstring."""

    @jax.custom_jvp
    def differentiable(p, *ops):  # derivatives: the plain cond's (custom_vmap has no reverse-mode rule)
        return branch(p, *ops)

    @differentiable.defjvp
    def _jvp(primals, tangents):
        p, ops, dops = primals[0], primals[1:], tangents[1:]
        return jax.jvp(lambda *o: jax.lax.cond(p, true_fn, false_fn, *o), ops, dops)

    @jax.custom_batching.custom_vmap
    def branch(p, *ops):
        return jax.lax.cond(p, true_fn, false_fn, *ops)

    @branch.def_vmap
    def _rule(axis_size, in_batched, p, *ops):
        p_batched, ops_batched = in_batched[0], tuple(in_batched[1:])
        axes = jax.tree.map(lambda b: 0 if b else None, ops_batched)
        true_v = jax.vmap(true_fn, in_axes=axes, axis_size=axis_size)
        false_v = jax.vmap(false_fn, in_axes=axes, axis_size=axis_size)
        if not p_batched:  # one predicate for the whole batch: an ordinary cond of the vmapped branches
            out = any_cond(p, true_v, false_v, *ops)
        else:
            def mixed(q, *o):  # some elements take the true branch: each its own branch's result
                return jax.vmap(where_tree)(q, true_v(*o), false_v(*o))

            out = any_cond(jnp.any(p), mixed, lambda q, *o: false_v(*o), p, *ops)
        return out, jax.tree.map(lambda _: True, out)

    return differentiable(pred, *operands)
