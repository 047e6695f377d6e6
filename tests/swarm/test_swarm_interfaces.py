"""The two interfaces on the array API: PettingZoo's own API test, and the JaxMARL-style dicts."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import quadjax.swarm as qswarm


def test_pettingzoo_parallel_api():
    pytest.importorskip("pettingzoo")
    from pettingzoo.test import parallel_api_test

    parallel_api_test(qswarm.parallel_env("swap", num_agents=4))


def test_pettingzoo_agents_leave_when_done():
    pytest.importorskip("pettingzoo")
    env = qswarm.parallel_env("swap", num_agents=2, radius_m=4.0, time_limit_s=1.0)
    obs, infos = env.reset(seed=1)
    assert set(obs) == {"agent_0", "agent_1"} and obs["agent_0"]["lidar"].dtype == np.float32
    assert env.observation_space("agent_0").contains(obs["agent_0"])
    steps = 0
    while env.agents:
        obs, rew, term, trunc, info = env.step({a: env.action_space(a).sample() for a in env.agents})
        steps += 1
    assert steps <= 11 and all(term[a] or trunc[a] for a in term)
    assert env.state().shape == (2, 12)


def test_dict_api_matches_the_array_api():
    marl = qswarm.multi_agent_env("crossing", num_agents=2)
    obs, state = marl.reset(jax.random.PRNGKey(0))
    assert marl.agents == ["agent_0", "agent_1"]
    assert obs["agent_1"]["nav"].shape == (12,)
    actions = {"agent_0": jnp.array([0.2, 0.0]), "agent_1": jnp.array([0.0, -0.1])}
    obs, state2, rewards, dones, infos = jax.jit(marl.step)(jax.random.PRNGKey(1), state, actions)
    o, s, r, *_ = marl.env.step(jax.random.PRNGKey(1), state, jnp.array([[0.2, 0.0], [0.0, -0.1]]), marl.params)
    np.testing.assert_array_equal(np.asarray(rewards["agent_1"]), np.asarray(r[1]))
    np.testing.assert_array_equal(np.asarray(obs["agent_0"]["lidar"]), np.asarray(o["lidar"][0]))
    assert set(dones) == {"agent_0", "agent_1", "__all__"} and not bool(dones["__all__"])
