"""Training one shared policy on the swarm: the batch of agents (quadjax.swarm.batched), the masked PPO pieces against
NumPy, init_policy, and one update of the real program on a tiny swarm."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quadjax.swarm.batched import make_batched, world_counts
from quadjax.training import checkpoint, losses, normalization, ppo, task
from quadjax.training.config import ConfigError, load_yaml

SHIPPED = checkpoint.PACKAGED_POLICY_DIR / "spherical_wind"  # configs/swarm.yaml's init_policy


# ---------------------------------------------------------------------------------------------------------
# the batch of agents
# ---------------------------------------------------------------------------------------------------------
def test_world_counts_split_by_weight_with_one_world_each():
    assert world_counts({"swap": 2, "crossing": 1, "swap-spheres": 1}, 16) == {"swap": 8, "crossing": 4,
                                                                              "swap-spheres": 4}
    assert world_counts({"swap": 100, "crossing": 1}, 2) == {"swap": 1, "crossing": 1}
    assert sum(world_counts({"a": 1, "b": 1, "c": 1}, 7).values()) == 7
    with pytest.raises(ValueError, match="num_worlds = 1"):
        world_counts({"swap": 1, "crossing": 1}, 1)


@pytest.fixture(scope="module")
def batch():
    """2 worlds (a swap, a crossing) of 2 agents, 20 s time limit; compiled reset and step."""
    env = make_batched({"swap": 1, "crossing": 1}, num_agents=2, num_worlds=2, time_limit_s=20.0)
    return env, jax.jit(env.batch_reset), jax.jit(env.batch_step)


def test_batch_shapes_and_agent_order(batch):
    env, reset, step = batch
    assert env.num_envs == 4 and env.counts == {"swap": 1, "crossing": 1}
    assert env.default_params.waypoints.shape[:2] == (2, 2)  # one SwarmParams per world
    keys = jax.random.split(jax.random.PRNGKey(0), 4)
    obs, state = reset(keys, env.default_params)
    assert obs["lidar"].shape == (4, 15, 15) and obs["nav"].shape == (4, 12)
    assert state.active.shape == (2, 2)
    # agent w * N + i is agent i of world w: its observation is the world's row
    single = env.swarm.reset_env(keys[2], jax.tree.map(lambda x: x[1], env.default_params))[0]
    # (attitude and lookahead vector: a straight path's n and b are defined only up to sign, which rounding picks)
    fields = np.r_[0:3, 9:12]
    np.testing.assert_allclose(np.asarray(obs["nav"][2:])[:, fields], np.asarray(single["nav"])[:, fields], atol=1e-5)
    np.testing.assert_allclose(np.abs(obs["nav"][2:]), np.abs(single["nav"]), atol=1e-5)
    actions = jnp.zeros((4, *env.action_space.shape))
    obs, state, reward, terminated, truncated, info = step(keys, state, actions, env.default_params)
    assert reward.shape == terminated.shape == truncated.shape == (4,)
    assert obs["lidar"].shape == info["final_obs"]["lidar"].shape == (4, 15, 15)
    for k in ("success", "collision", "agent_collision", "episode_return", "min_distance_m", "all_done"):
        assert info[k].shape == (4,), k
    assert np.asarray(env.sample_mask(state)).all()


def test_an_ended_agent_ends_once_then_sits_out_unmasked_nothing(batch):
    """Agent 0 of world 0 reaches the time limit in the first step; the second step is no transition of its: no
    flag again, reward 0, observation frozen, masked; agent 1 and world 1 fly on. Then world 0's last agent ends
    and the world resets: every agent is a transition again."""
    env, reset, step = batch
    params = env.default_params
    keys = jax.random.split(jax.random.PRNGKey(1), 4)
    obs, state = reset(keys, params)
    limit = int(params.env.max_sim_steps[0])
    agents = state.agents.replace(sim_step=state.agents.sim_step.at[0, 0].set(limit - 5))
    state = state.replace(agents=agents)
    actions = jnp.zeros((4, *env.action_space.shape))
    assert np.asarray(env.sample_mask(state)).tolist() == [True] * 4
    obs1, state, reward, terminated, truncated, info = step(keys, state, actions, params)
    assert np.asarray(truncated).tolist() == [True, False, False, False]
    assert not np.asarray(terminated).any()
    assert np.asarray(env.sample_mask(state)).tolist() == [False, True, True, True]
    obs2, state, reward, terminated, truncated, info = step(keys, state, actions, params)
    assert not np.asarray(truncated | terminated).any()  # the end is flagged once
    assert float(reward[0]) == 0.0 and float(reward[1]) != 0.0
    np.testing.assert_array_equal(np.asarray(obs2["nav"][0]), np.asarray(obs1["nav"][0]))
    assert np.asarray(env.sample_mask(state)).tolist() == [False, True, True, True]
    # world 0's last agent ends: its flag, then the world resets (the final observation kept in info)
    agents = state.agents.replace(sim_step=state.agents.sim_step.at[0, 1].set(limit - 5))
    obs3, state, reward, terminated, truncated, info = step(keys, state.replace(agents=agents), actions, params)
    assert np.asarray(truncated).tolist() == [False, True, False, False]
    assert bool(info["all_done"][0]) and not bool(info["all_done"][2])
    assert np.asarray(env.sample_mask(state)).all()
    assert not np.allclose(np.asarray(obs3["nav"][1]), np.asarray(info["final_obs"]["nav"][1]))


def numpy_gae(rewards, values, next_values, terminated, done, gamma, lam):
    adv, running = np.zeros(len(rewards)), 0.0
    for t in reversed(range(len(rewards))):
        delta = rewards[t] + gamma * (0.0 if terminated[t] else next_values[t]) - values[t]
        running = delta + gamma * lam * (0.0 if done[t] else running)
        adv[t] = running
    return adv


def test_masked_steps_leave_every_transitions_advantage_and_loss_as_without_them():
    """One agent's rollout by hand: episode A (steps 0-2, terminated at 2), three masked steps while its world
    still flies (3-5: garbage rewards and values), episode B (6-9, cut off by the rollout). GAE over the whole
    sequence, as the trainer computes it, gives each transition the advantage of its own episode alone; the
    masked loss and statistics equal the unmasked ones over the transitions."""
    rng = np.random.default_rng(0)
    gamma, lam, T = 0.97, 0.9, 10
    mask = np.array([1, 1, 1, 0, 0, 0, 1, 1, 1, 1], bool)
    terminated = np.zeros(T, bool)
    terminated[2] = True  # the end is flagged once, in its step
    rewards = rng.normal(size=T).astype(np.float32)
    values = rng.normal(size=T).astype(np.float32)
    rewards[~mask], values[~mask] = 1e3, -1e3  # what a sitting-out agent carries does not matter
    last_value = np.float32(0.7)
    following = np.concatenate([values[1:], [last_value]])
    adv, _ = losses.compute_gae(jnp.asarray(rewards)[:, None], jnp.asarray(values)[:, None],
                                jnp.asarray(following)[:, None], jnp.asarray(terminated)[:, None],
                                jnp.asarray(terminated)[:, None], gamma, lam)
    adv = np.asarray(adv[:, 0])
    episode_a = numpy_gae(rewards[:3], values[:3], values[1:4], terminated[:3], terminated[:3], gamma, lam)
    episode_b = numpy_gae(rewards[6:], values[6:], np.append(values[7:], last_value), terminated[6:],
                          terminated[6:], gamma, lam)
    np.testing.assert_allclose(adv[mask], np.concatenate([episode_a, episode_b]), rtol=1e-5, atol=1e-5)

    # the loss over the batch with the mask equals the loss over the transitions alone
    n = T
    log_prob, old = rng.normal(size=n) * 0.1, rng.normal(size=n) * 0.1
    value, ret, entropy = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    kw = dict(clip_eps=0.2, vf_coef=0.5, ent_coef=0.01, clip_value_loss=True, normalize_advantages=True)
    args = [jnp.asarray(x, jnp.float32) for x in (log_prob, old, adv, value, value * 0.5, ret, entropy)]
    masked = losses.ppo_loss_terms(*args, mask=jnp.asarray(mask, jnp.float32), **kw)
    subset = losses.ppo_loss_terms(*[a[mask] for a in args], **kw)
    for a, b in zip(masked, subset, strict=True):
        np.testing.assert_allclose(float(a), float(b), rtol=1e-5, atol=1e-6)

    # observation statistics take the included samples only
    x = rng.normal(size=(n, 12)).astype(np.float32)
    x[~mask] = 1e4
    start = normalization.obs_norm_init({"nav": (12,)})
    with_mask = normalization.obs_norm_update(start, {"nav": jnp.asarray(x)}, jnp.asarray(mask))
    only = normalization.obs_norm_update(start, {"nav": jnp.asarray(x[mask])})
    np.testing.assert_allclose(np.asarray(with_mask.mean["nav"]), np.asarray(only.mean["nav"]), rtol=1e-5)
    np.testing.assert_allclose(np.asarray(with_mask.var["nav"]), np.asarray(only.var["nav"]), rtol=1e-4)
    none = normalization.obs_norm_update(start, {"nav": jnp.asarray(x)}, jnp.zeros(n, bool))
    np.testing.assert_array_equal(np.asarray(none.mean["nav"]), np.asarray(start.mean["nav"]))


# ---------------------------------------------------------------------------------------------------------
# the config, init_policy and the training program
# ---------------------------------------------------------------------------------------------------------
def tiny_config(**changes):
    """configs/swarm.yaml at a tiny size: 2 worlds (swap, crossing) of 2 agents, 8 steps, one update."""
    config = load_yaml("configs/swarm.yaml")
    return config.replace(**{"scenario": {"swap": 1, "crossing": 1}, "swarm": {"num_agents": 2, "time_limit_s": 20.0},
                             "num_envs": 4, "num_steps": 8, "num_minibatches": 2, "total_steps": 32,
                             "eval_every": 0, **changes})


@pytest.mark.parametrize("changes, match", [
    (dict(num_envs=6, swarm={"num_agents": 4}), "num_envs = 6: must be a multiple of swarm.num_agents = 4"),
    (dict(scenario="train"), "'train' is not a swarm scenario"),
    (dict(swarm={"num_agents": 0}), "num_agents must be an integer"),
    (dict(swarm={"num_agents": 2, "radius": 3}), "radius"),
    (dict(num_envs=2, swarm={"num_agents": 2}, num_minibatches=1), "needs >= 2"),
    (dict(bc_coef=1.0), "bc_coef = 1.0: must be 0"),
])
def test_swarm_config_errors_name_the_field(changes, match):
    with pytest.raises(ConfigError, match=match):
        tiny_config(**changes)


@pytest.mark.parametrize("changes, match", [
    (dict(share_encoder=True), "init_policy = 'spherical_wind': its network differs in share_encoder"),
    (dict(actor_hidden=[64, 64]), "init_policy = 'spherical_wind': its network differs in actor_hidden"),
    (dict(env_overrides={"action": "offset"}), "init_policy = 'spherical_wind': the policy flies action 'spherical'"),
    (dict(init_policy="no-such-policy"), "init_policy = 'no-such-policy': no such policy file"),
])
def test_init_policy_of_another_network_is_a_config_error(changes, match):
    config = tiny_config(**changes)
    with pytest.raises(ConfigError, match=match):
        checkpoint.init_policy_of(config, task.make_env(config).observation_space)


@pytest.fixture(scope="module")
def swarm_run():
    """The trainer of the tiny config (from the shipped policy), its initial runner and one update."""
    trainer = task.make_task_trainer(tiny_config())
    runner = jax.jit(trainer.init)(ppo.seed_key(0))
    updated, metrics = jax.jit(trainer.update)(runner, trainer.env_params)
    return trainer, runner, updated, jax.device_get(metrics)


def test_init_policy_starts_from_the_shipped_weights(swarm_run):
    trainer, runner, _, _ = swarm_run
    shipped = checkpoint.load_policy(SHIPPED)
    jax.tree.map(np.testing.assert_array_equal, jax.device_get(runner.train_state.params), shipped.params)
    obs = jax.tree.map(lambda x: x[:3], runner.obs)
    ours = ppo.make_policy_apply(trainer.config)(runner.train_state.params, runner.obs_norm, obs)
    theirs = shipped.deterministic_policy_fn()(obs, None)
    np.testing.assert_array_equal(np.asarray(ours), np.asarray(theirs))


def test_one_update_on_the_swarm_gives_finite_losses(swarm_run):
    trainer, runner, updated, metrics = swarm_run
    assert trainer.env.num_envs == 4 and int(updated.update) == 1
    for k in ("loss_total", "loss_policy", "loss_value", "grad_norm", "explained_variance", "reward_mean"):
        assert np.isfinite(metrics[k]), k
    assert 0.0 < float(metrics["sample_fraction"]) <= 1.0
    changed = jax.tree.map(lambda a, b: bool(np.any(np.asarray(a) != np.asarray(b))),
                           updated.train_state.params, runner.train_state.params)
    assert any(jax.tree.leaves(changed))


def test_a_swarm_policy_exports_for_a_flight_computer(swarm_run, tmp_path):
    """The exporter reads a swarm run's policy (one agent's env params; the bubble the others appear as in its
    meta), and the ONNX graph acts as the JAX policy on the swarm's own observations."""
    ort = pytest.importorskip("onnxruntime")
    from quadjax.export import writer

    trainer, _, updated, _ = swarm_run
    policy = tmp_path / "swarm_policy.msgpack"
    checkpoint.save_policy(policy, trainer.config, updated.train_state.params, updated.obs_norm)
    arrays, meta = writer.actor_weights(policy)
    assert meta["action"] == "spherical" and meta["swarm"] == {"num_agents": 2, "agent_bubble_m": 2.0,
                                                               "agent_radius_m": 0.5}
    assert writer.main([str(policy), "--format", "onnx", "--out", str(tmp_path / "swarm.onnx")]) == 0
    obs = jax.device_get(updated.obs)
    want = ppo.make_policy_apply(trainer.config)(updated.train_state.params, updated.obs_norm, updated.obs)
    session = ort.InferenceSession(str(tmp_path / "swarm.onnx"))
    action = session.run(["action"], {"lidar": np.asarray(obs["lidar"]), "nav": np.asarray(obs["nav"])})[0]
    np.testing.assert_allclose(action, np.asarray(want), atol=1e-5)


def test_the_swarm_config_is_the_recipe_of_the_shipped_swarm_policy():
    """`python train.py --config configs/swarm.yaml` trains what `--policy swarm` ships (the same config), and
    the exporter takes it by its name."""
    from quadjax.policies import PACKAGED_POLICIES

    shipped = checkpoint.load_policy(PACKAGED_POLICIES["swarm"])
    assert load_yaml("configs/swarm.yaml") == shipped.config and shipped.config.swarm == {"num_agents": 8}
    assert load_yaml(PACKAGED_POLICIES["swarm"] / "config.yaml") == shipped.config
    from quadjax.export import writer  # and it exports by its name

    assert writer.actor_weights("swarm")[1]["swarm"] == {"num_agents": 8, "agent_bubble_m": 2.0, "agent_radius_m": 0.5}
