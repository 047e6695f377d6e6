"""`quadjax.runtime.cond.any_cond`: a cond that stays a branch under vmap, with the numbers of the cond element by
element."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quadjax.runtime import cond as qcond


def _expensive(x, y):  # the branch that must not run for every element: a marker primitive (cumsum)
    return jnp.cumsum(x) * y, y + 1.0


def _cheap(x, y):
    return x, y


def _fn(p, x, y):
    return qcond.any_cond(p, _expensive, _cheap, x, y)


def _reference(p, x, y):
    return jax.lax.cond(p, _expensive, _cheap, x, y)


def test_unbatched_is_lax_cond():
    x, y = jnp.arange(4.0), jnp.float32(2.0)
    for p in (True, False):
        for a, b in zip(jax.jit(_fn)(p, x, y), _reference(p, x, y), strict=True):
            np.testing.assert_array_equal(a, b)


def test_vmapped_with_a_batched_predicate_is_a_branch_with_each_elements_result():
    """vmap over a batched predicate: the same numbers as the cond element by element (an unbatched operand
    included), and the program still branches -- `lax.cond` alone turns into a select of both branches."""
    p = jnp.array([False, True, False])
    x = jnp.arange(12.0).reshape(3, 4)
    y = jnp.float32(3.0)  # unbatched
    got = jax.jit(jax.vmap(_fn, in_axes=(0, 0, None)))(p, x, y)
    for i in range(3):
        want = _reference(bool(p[i]), x[i], y)
        for a, b in zip(got, want, strict=True):
            np.testing.assert_array_equal(a[i], b)
    none = jax.vmap(_fn, in_axes=(0, 0, None))(jnp.zeros(3, bool), x, y)
    np.testing.assert_array_equal(none[0], x)
    np.testing.assert_array_equal(none[1], jnp.full(3, 3.0))
    ours = str(jax.make_jaxpr(jax.vmap(_fn, in_axes=(0, 0, None)))(p, x, y))
    plain = str(jax.make_jaxpr(jax.vmap(_reference, in_axes=(0, 0, None)))(p, x, y))
    assert "cond[" in ours and "cond[" not in plain  # lax.cond vmapped runs the cumsum for every element
    assert "cumsum" in plain


def test_nested_vmaps_and_an_unbatched_predicate():
    p = jnp.array([[True, False], [False, False]])
    x = jnp.arange(16.0).reshape(2, 2, 4)
    y = jnp.arange(2.0)
    got = jax.jit(jax.vmap(jax.vmap(_fn, in_axes=(0, 0, None)), in_axes=(0, 0, 0)))(p, x, y)
    for i in range(2):
        for j in range(2):
            want = _reference(bool(p[i, j]), x[i, j], y[i])
            for a, b in zip(got, want, strict=True):
                np.testing.assert_array_equal(a[i, j], b)
    assert "cond[" in str(jax.make_jaxpr(jax.vmap(jax.vmap(_fn, in_axes=(0, 0, None))))(p, x, y))
    # the predicate shared by the batch: one cond of the vmapped branches
    shared = jax.vmap(_fn, in_axes=(None, 0, None))(jnp.asarray(True), x[0], y[0])
    np.testing.assert_array_equal(shared[0], jax.vmap(jnp.cumsum)(x[0]) * y[0])


def _seed_rollouts(concrete: bool = True):
    """Two seeds x 2 envs of `QuadEnv.batch_step` on beginner (8 random-action steps), seed 0's episodes 2 agent steps
    older so that its time limit comes first: (rollout of one seed, states (2, ...), step keys (2, 2)); with
    ``concrete`` False the states are shapes only (`jax.eval_shape`: nothing compiles)."""
    from quadjax import env as qenv

    env = qenv.make("beginner", max_sim_steps=60)
    params = env.default_params
    seeds, n, steps = 2, 2, 8

    def rollout(state, key):
        def body(s, k):
            a = jax.random.uniform(k, (n, env.action_space.shape[0]), minval=-1.0, maxval=1.0)
            obs, s, reward, terminated, truncated, _ = env.batch_step(jax.random.split(k, n), s, a, params)
            return s, (obs["nav"], reward, terminated | truncated)

        return jax.lax.scan(body, state, jax.random.split(key, steps))

    keys = jax.random.split(jax.random.PRNGKey(3), seeds * n).reshape(seeds, n, 2)
    reset = jax.vmap(env.batch_reset, in_axes=(0, None))
    step_keys = jax.random.split(jax.random.PRNGKey(4), seeds)
    if not concrete:
        return rollout, jax.eval_shape(reset, keys, params)[1], step_keys
    states = reset(keys, params)[1]
    return rollout, states.replace(sim_step=states.sim_step.at[0].add(20)), step_keys


def test_seeds_vmapped_keep_the_environments_reset_a_branch():
    """`QuadEnv.batch_step` vmapped over seeds (as `train.py --num-seeds` runs it) has as many conds as one seed's
    step: the auto-reset stays a branch instead of generating worlds at every step (traced only)."""
    rollout, states, step_keys = _seed_rollouts(concrete=False)
    one_seed = jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape[1:], x.dtype), states)
    one = jax.make_jaxpr(rollout)(one_seed, step_keys[0])
    both = jax.make_jaxpr(jax.vmap(rollout))(states, step_keys)
    assert str(both).count("cond[") == str(one).count("cond[") >= 1


@pytest.mark.slow
def test_seeds_vmapped_give_each_seeds_numbers_where_one_resets_and_the_other_does_not():
    """The numbers of each seed run alone, through steps where one seed's environments finish and the other's do
    not (two compilations: ~60 s; the default suite's multi-seed training test covers the trainer)."""
    rollout, states, step_keys = _seed_rollouts()
    _, (nav, reward, done) = jax.jit(jax.vmap(rollout))(states, step_keys)
    per_step = np.asarray(done).any(axis=2)  # (seeds, steps): some env of that seed finished
    assert (per_step[0] != per_step[1]).any(), "no step where one seed resets and the other does not"
    alone = jax.jit(rollout)
    for i in range(2):
        _, (nav_i, reward_i, done_i) = alone(jax.tree.map(lambda x, i=i: x[i], states), step_keys[i])
        np.testing.assert_array_equal(done[i], done_i)
        np.testing.assert_allclose(nav[i], nav_i, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(reward[i], reward_i, rtol=1e-5, atol=1e-6)


def test_derivatives_are_the_plain_conds():
    """`jax.grad` and `jax.jvp` of any_cond, and `jax.vmap` of its gradient, equal those of `lax.cond`."""
    x = jnp.arange(4.0)

    def loss(fn, p):
        return lambda x: jnp.sum(fn(p, x, jnp.float32(2.0))[0])

    for p in (True, False):
        np.testing.assert_allclose(jax.grad(loss(_fn, p))(x), jax.grad(loss(_reference, p))(x))
        np.testing.assert_allclose(jax.jvp(loss(_fn, p), (x,), (jnp.ones(4),))[1],
                                   jax.jvp(loss(_reference, p), (x,), (jnp.ones(4),))[1])
    xs, ps = jnp.arange(8.0).reshape(2, 4), jnp.array([True, False])
    got = jax.vmap(lambda p, x: jax.grad(loss(_fn, p))(x))(ps, xs)
    want = jax.vmap(lambda p, x: jax.grad(loss(_reference, p))(x))(ps, xs)
    np.testing.assert_allclose(got, want)
