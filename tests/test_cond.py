"""`quadjax.cond.any_cond`: a cond that stays a branch under vmap, with the numbers of the cond element by element."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from quadjax import cond as qcond


def _primitives(jaxpr) -> str:
    """A jaxpr's text (sub-jaxprs included), to look for primitives by name."""
    return str(jaxpr)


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
    ours = _primitives(jax.make_jaxpr(jax.vmap(_fn, in_axes=(0, 0, None)))(p, x, y))
    plain = _primitives(jax.make_jaxpr(jax.vmap(_reference, in_axes=(0, 0, None)))(p, x, y))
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
    assert "cond[" in _primitives(jax.make_jaxpr(jax.vmap(jax.vmap(_fn, in_axes=(0, 0, None))))(p, x, y))
    # the predicate shared by the batch: one cond of the vmapped branches
    shared = jax.vmap(_fn, in_axes=(None, 0, None))(jnp.asarray(True), x[0], y[0])
    np.testing.assert_array_equal(shared[0], jax.vmap(jnp.cumsum)(x[0]) * y[0])


def test_seeds_vmapped_keep_the_environments_reset_a_branch_with_the_same_numbers():
    """`QuadEnv.batch_step` vmapped over seeds (as `train.py --num-seeds` runs it): as many conds as one seed's
    step (the auto-reset stays a branch instead of generating worlds at every step), and the numbers of each
    seed run alone, through steps where one seed's environments finish and the other's do not."""
    from quadjax import env as qenv

    env = qenv.make("beginner", max_sim_steps=60)
    params = env.default_params
    seeds, n, steps = 2, 2, 8
    keys = jax.random.split(jax.random.PRNGKey(3), seeds * n).reshape(seeds, n, 2)
    _, states = jax.vmap(env.batch_reset, in_axes=(0, None))(keys, params)
    # seed 0's episodes 2 agent steps older: its time limit comes first
    states = states.replace(sim_step=states.sim_step.at[0].add(20))

    def rollout(state, key):
        def body(s, k):
            a = jax.random.uniform(k, (n, env.action_space.shape[0]), minval=-1.0, maxval=1.0)
            obs, s, reward, terminated, truncated, _ = env.batch_step(jax.random.split(k, n), s, a, params)
            return s, (obs["nav"], reward, terminated | truncated)

        return jax.lax.scan(body, state, jax.random.split(key, steps))

    step_keys = jax.random.split(jax.random.PRNGKey(4), seeds)
    one = jax.make_jaxpr(rollout)(jax.tree.map(lambda x: x[0], states), step_keys[0])
    both = jax.make_jaxpr(jax.vmap(rollout))(states, step_keys)
    assert str(both).count("cond[") == str(one).count("cond[") >= 1
    _, (nav, reward, done) = jax.jit(jax.vmap(rollout))(states, step_keys)
    per_step = np.asarray(done).any(axis=2)  # (seeds, steps): some env of that seed finished
    assert (per_step[0] != per_step[1]).any(), "no step where one seed resets and the other does not"
    alone = jax.jit(rollout)
    for i in range(seeds):
        _, (nav_i, reward_i, done_i) = alone(jax.tree.map(lambda x, i=i: x[i], states), step_keys[i])
        np.testing.assert_array_equal(done[i], done_i)
        np.testing.assert_allclose(nav[i], nav_i, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(reward[i], reward_i, rtol=1e-5, atol=1e-6)
