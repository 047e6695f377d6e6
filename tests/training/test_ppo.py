"""PPO pieces (quadjax.training.ppo): GAE, loss terms, observation normalisation, and the training program on tiny
fake environments with the `quadjax.env` contract (fast to compile; the real environment is in test_train)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from flax import struct
from train_support import assert_same_numbers

from quadjax.env.spaces import ACTION_SPACE, OBSERVATION_SPACE
from quadjax.training import losses, normalization, ppo
from quadjax.training.config import ConfigError, TrainConfig


# ---------------------------------------------------------------------------------------------------------
# GAE
# ---------------------------------------------------------------------------------------------------------
def numpy_gae(rewards, values, next_obs_values, final_values, terminated, truncated, gamma, lam):
    """Reference GAE, one environment and one step at a time, written from the definitions.

    At step t the return continues from the observation after action t in the same episode: o_{t+1}, or the
    final observation when the episode ended (truncated), or nothing (terminated).
    """
    T, N = rewards.shape
    adv = np.zeros((T, N))
    for n in range(N):
        running = 0.0
        for t in reversed(range(T)):
            if terminated[t, n]:
                bootstrap = 0.0
            elif truncated[t, n]:
                bootstrap = final_values[t, n]
            else:
                bootstrap = next_obs_values[t, n]
            delta = rewards[t, n] + gamma * bootstrap - values[t, n]
            episode_goes_on = not (terminated[t, n] or truncated[t, n])
            running = delta + gamma * lam * (running if episode_goes_on else 0.0)
            adv[t, n] = running
    return adv, adv + values


def test_gae_matches_numpy_reference_with_terminations_and_truncations():
    rng = np.random.default_rng(0)
    T, N, gamma, lam = 40, 5, 0.97, 0.9
    rewards = rng.normal(size=(T, N)).astype(np.float32)
    values = rng.normal(size=(T, N)).astype(np.float32)
    last_value = rng.normal(size=(N,)).astype(np.float32)
    final_values = rng.normal(size=(T, N)).astype(np.float32) * 5
    terminated = rng.random((T, N)) < 0.08
    truncated = (rng.random((T, N)) < 0.08) & ~terminated
    terminated[3, 0] = truncated[3, 0] = True  # both at once: termination wins (no bootstrap)
    truncated[T - 1, 1], terminated[T - 1, 1] = True, False  # truncation on the last step of the rollout
    assert terminated.sum() > 3 and truncated.sum() > 3
    next_obs_values = np.concatenate([values[1:], last_value[None]], axis=0)

    ref_adv, ref_ret = numpy_gae(rewards, values, next_obs_values, final_values, terminated, truncated, gamma, lam)
    done = terminated | truncated
    next_values = np.where(done, final_values, next_obs_values)  # what the trainer builds
    adv, ret = losses.compute_gae(
        jnp.asarray(rewards), jnp.asarray(values), jnp.asarray(next_values), jnp.asarray(terminated),
        jnp.asarray(done), gamma, lam,
    )
    np.testing.assert_allclose(np.asarray(adv), ref_adv, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(np.asarray(ret), ref_ret, rtol=1e-5, atol=1e-5)


def test_gae_bootstraps_truncation_but_not_termination():
    gamma = 0.9
    r = jnp.asarray([[1.0, 1.0]])
    v = jnp.asarray([[0.5, 0.5]])
    next_v = jnp.asarray([[10.0, 10.0]])  # V(final obs)
    terminated = jnp.asarray([[True, False]])
    done = jnp.asarray([[True, True]])  # env 0 terminated, env 1 truncated
    adv, _ = losses.compute_gae(r, v, next_v, terminated, done, gamma, 0.95)
    np.testing.assert_allclose(np.asarray(adv[0]), [1.0 - 0.5, 1.0 + 0.9 * 10.0 - 0.5], rtol=1e-6)


def test_gae_lambda_one_gives_discounted_returns():
    T = 6
    r = jnp.arange(1.0, T + 1)[:, None]
    v = jnp.zeros((T, 1))
    no = jnp.zeros((T, 1), bool)
    _, ret = losses.compute_gae(r, v, jnp.zeros((T, 1)), no, no, 0.5, 1.0)
    expected = [sum(0.5**k * (t + k + 1) for k in range(T - t)) for t in range(T)]
    np.testing.assert_allclose(np.asarray(ret[:, 0]), expected, rtol=1e-6)


# ---------------------------------------------------------------------------------------------------------
# loss
# ---------------------------------------------------------------------------------------------------------
def test_loss_terms_against_hand_computed_values():
    # ratios e^{log 1.5}, e^{log 0.5}, 1.1, 0.9 with advantages +1, -2, +3, -1 (not normalised)
    ratio = np.array([1.5, 0.5, 1.1, 0.9])
    old = np.zeros(4)
    new = np.log(ratio)
    adv = np.array([1.0, -2.0, 3.0, -1.0])
    # min(rA, clip(r)A): 1.5*1 vs 1.2*1 -> 1.2 ; 0.5*-2=-1 vs 0.8*-2=-1.6 -> -1.6 ; 3.3 ; -0.9
    policy = -np.mean([1.2, -1.6, 3.3, -0.9])
    value, old_value, returns = np.array([1.0, 2.0, 0.0, 5.0]), np.array([0.0, 2.5, 0.5, 4.0]), np.ones(4)
    value_loss = np.mean((value - returns) ** 2)  # (0, 1, 1, 16) -> 4.5
    assert value_loss == 4.5
    entropy = np.array([2.0, 2.0, 2.0, 2.0])
    t = losses.ppo_loss_terms(
        jnp.asarray(new), jnp.asarray(old), jnp.asarray(adv), jnp.asarray(value), jnp.asarray(old_value),
        jnp.asarray(returns), jnp.asarray(entropy),
        clip_eps=0.2, vf_coef=0.5, ent_coef=0.01, normalize_advantages=False,
    )
    np.testing.assert_allclose(float(t.policy), policy, rtol=1e-6)
    np.testing.assert_allclose(float(t.value), value_loss, rtol=1e-6)
    np.testing.assert_allclose(float(t.entropy), 2.0, rtol=1e-6)
    np.testing.assert_allclose(float(t.total), policy + 0.5 * 4.5 - 0.01 * 2.0, rtol=1e-6)
    np.testing.assert_allclose(float(t.clip_fraction), 0.5)  # 1.5 and 0.5 are outside [0.8, 1.2]
    np.testing.assert_allclose(float(t.approx_kl), np.mean(ratio - 1 - np.log(ratio)), rtol=1e-5)

    # value clipping (eps 0.2): clipped predictions 0.2, 2.3, 0.2, 4.2 -> errors 0.64, 1.69, 0.64, 10.24
    clipped = losses.ppo_loss_terms(
        jnp.asarray(new), jnp.asarray(old), jnp.asarray(adv), jnp.asarray(value), jnp.asarray(old_value),
        jnp.asarray(returns), jnp.asarray(entropy),
        clip_eps=0.2, vf_coef=0.5, ent_coef=0.01, clip_value_loss=True, value_clip_eps=0.2,
        normalize_advantages=False,
    )
    np.testing.assert_allclose(float(clipped.value), np.mean([0.64, 1.69, 1.0, 16.0]), rtol=1e-5)

    # advantage normalisation: zero mean, unit (population) std before the surrogate
    normed = losses.ppo_loss_terms(
        jnp.asarray(new), jnp.asarray(old), jnp.asarray(adv), jnp.asarray(value), jnp.asarray(old_value),
        jnp.asarray(returns), jnp.asarray(entropy), clip_eps=0.2, vf_coef=0.5, ent_coef=0.01,
    )
    a = (adv - adv.mean()) / (adv.std() + 1e-8)
    expected = -np.mean(np.minimum(ratio * a, np.clip(ratio, 0.8, 1.2) * a))
    np.testing.assert_allclose(float(normed.policy), expected, rtol=1e-5)


def test_gaussian_log_prob_and_entropy():
    mean, log_std = jnp.asarray([[0.2, -0.1]]), jnp.asarray([0.3, -0.5])
    pi = ppo.distribution(mean, log_std)
    a = jnp.asarray([[1.5, -2.0]])  # outside [-1, 1]: the log-prob is of the unclipped sample
    std = np.exp([0.3, -0.5])
    ref = np.sum(-0.5 * ((np.array([1.5, -2.0]) - [0.2, -0.1]) / std) ** 2 - np.log(std) - 0.5 * np.log(2 * np.pi))
    np.testing.assert_allclose(float(pi.log_prob(a)[0]), ref, rtol=1e-5)
    np.testing.assert_allclose(float(pi.entropy()[0]), np.sum(0.5 + 0.5 * np.log(2 * np.pi) + np.log(std)), rtol=1e-5)


# ---------------------------------------------------------------------------------------------------------
# observation normalisation
# ---------------------------------------------------------------------------------------------------------
def test_running_statistics_merge_batches_exactly():
    rng = np.random.default_rng(1)
    batches = [rng.normal(3.0, 2.0, size=(n, 12)).astype(np.float32) for n in (7, 1, 30, 5)]
    norm = normalization.obs_norm_init({"nav": (12,)})
    for b in batches:
        norm = normalization.obs_norm_update(norm, {"nav": jnp.asarray(b)})
    everything = np.concatenate(batches)
    np.testing.assert_allclose(np.asarray(norm.mean["nav"]), everything.mean(0), rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(np.asarray(norm.var["nav"]), everything.var(0), rtol=1e-3)
    np.testing.assert_allclose(float(norm.count), len(everything) + 1e-4, rtol=1e-6)


def test_normalize_obs_modes_and_clip():
    norm = normalization.ObsNorm(
        mean={"lidar": jnp.full((15, 15), 0.5), "nav": jnp.ones(12)},
        var={"lidar": jnp.full((15, 15), 0.25), "nav": jnp.full(12, 4.0)},
        count=jnp.asarray(10.0),
    )
    obs = {"lidar": jnp.ones((3, 15, 15)), "nav": jnp.full((3, 12), 100.0)}
    nav_only = normalization.normalize_obs(norm, obs, "nav", 10.0)
    np.testing.assert_array_equal(np.asarray(nav_only["lidar"]), 1.0)
    np.testing.assert_allclose(np.asarray(nav_only["nav"]), 10.0)  # (100 - 1) / 2 clipped to 10
    every = normalization.normalize_obs(norm, obs, "all", 10.0)
    np.testing.assert_allclose(np.asarray(every["lidar"]), 1.0, rtol=1e-6)  # (1 - 0.5) / 0.5
    none = normalization.normalize_obs(norm, obs, "none", 10.0)
    np.testing.assert_array_equal(np.asarray(none["nav"]), 100.0)


# ---------------------------------------------------------------------------------------------------------
# fake environments with the quadjax.env contract
# ---------------------------------------------------------------------------------------------------------
@struct.dataclass
class FakeParams:
    episode_length: int = 8


@struct.dataclass
class FakeState:
    target: jax.Array  # (2,)
    t: jax.Array
    ret: jax.Array


class TargetEnv:
    """Reach a random target action: reward 1 - |clip(a) - target|_1, the target is in the observation.

    Episodes are cut off (truncated) after ``episode_length`` steps; an action within 0.05 of the target
    ends the episode as a success (terminated). Same API, spaces and info keys as `quadjax.env.QuadEnv`.
    """

    num_sim_substeps = 10
    observation_space = OBSERVATION_SPACE  # what `_obs` returns: a (15, 15) scan and 12 navigation values
    action_space = ACTION_SPACE

    def __init__(self, episode_length: int = 8):
        self.default_params = FakeParams(episode_length)

    def _obs(self, state):
        nav = jnp.zeros(12).at[:2].set(state.target)
        return {"lidar": jnp.zeros((15, 15)), "nav": nav}

    def reset(self, key, params):
        state = FakeState(jax.random.uniform(key, (2,), minval=-0.8, maxval=0.8), jnp.zeros((), jnp.int32),
                          jnp.zeros(()))
        return self._obs(state), state

    def step(self, key, state, action, params):
        err = jnp.sum(jnp.abs(jnp.clip(action, -1, 1) - state.target))
        reward = 1.0 - err
        t = state.t + 1
        success = err < 0.05
        terminated = success
        truncated = ~terminated & (t >= params.episode_length)
        done = terminated | truncated
        ret = state.ret + reward
        stepped = FakeState(state.target, t, ret)
        final_obs = self._obs(stepped)
        obs_reset, state_reset = self.reset(key, params)
        state = jax.tree.map(lambda a, b: jnp.where(done, a, b), state_reset, stepped)
        obs = jax.tree.map(lambda a, b: jnp.where(done, a, b), obs_reset, final_obs)
        info = {
            "success": success, "collision": jnp.zeros((), bool), "timeout": truncated, "done": done,
            "progression": jnp.float32(1.0), "ape_m": jnp.sqrt(err), "episode_return": ret,
            "episode_length": t, "final_obs": final_obs,
        }
        return obs, state, reward, terminated, truncated, info


class ConstantRewardEnv(TargetEnv):
    """Reward 1 per step, episodes only ever truncated: V = 1 / (1 - gamma) if truncation bootstraps.

    An action outside [-1, 1] would cost -100: the trainer must clip what it sends to the environment.
    """

    def step(self, key, state, action, params):
        obs, state, _, _, _, info = super().step(key, state, action, params)
        truncated = info["episode_length"] >= params.episode_length
        info = {**info, "success": jnp.zeros((), bool), "timeout": truncated, "done": truncated}
        reward = jnp.where(jnp.all(jnp.abs(action) <= 1.0), 1.0, -100.0)
        return obs, state, reward, jnp.zeros((), bool), truncated, info


TINY = dict(num_envs=8, num_steps=16, num_epochs=2, num_minibatches=2, conv_features=(1,),
            actor_hidden=(32, 32), critic_hidden=(32, 32), encoder_features=8, checkpoint_every=0)
LEARN = TrainConfig(**TINY, total_steps=8 * 16 * 80, learning_rate=3e-3, ent_coef=0.0)


@pytest.fixture(scope="module")
def target_run():
    """One compiled 80-update run on the target task, shared by several tests."""
    trainer = ppo.make_trainer(LEARN, env=TargetEnv())
    runner, metrics = jax.jit(trainer.train)(ppo.seed_key(0))
    return trainer, runner, {k: np.asarray(v) for k, v in metrics.items()}


def test_fake_env_learning_reaches_the_target(target_run):
    """The policy mean must move to a state-dependent target (not just shrink its std)."""
    _, runner, metrics = target_run
    reward = metrics["reward_mean"]
    # the first rollout is the untrained policy's: clipped N(0, 1) actions, expected reward about -0.35
    assert reward[0] < 0.0, reward[0]
    assert reward[-5:].mean() > reward[0] + 0.5, reward[-5:]
    targets = jax.random.uniform(jax.random.PRNGKey(9), (64, 2), minval=-0.8, maxval=0.8)
    obs = {"lidar": jnp.zeros((64, 15, 15)), "nav": jnp.zeros((64, 12)).at[:, :2].set(targets)}
    policy_apply = ppo.make_policy_apply(LEARN)
    action = policy_apply(runner.train_state.params, runner.obs_norm, obs, deterministic=True)
    # the untrained mean action is ~0, an error of E|target| = 0.4 per coordinate
    assert float(jnp.mean(jnp.abs(action - targets))) < 0.2
    stochastic = policy_apply(runner.train_state.params, runner.obs_norm, obs, jax.random.PRNGKey(0), False)
    assert stochastic.shape == (64, 2) and not np.allclose(np.asarray(stochastic), np.asarray(action))


def test_metrics_shapes_finiteness_and_counters(target_run):
    trainer, runner, m = target_run
    n = trainer.num_updates
    assert n == 80 and int(runner.update) == n
    for k, v in m.items():
        assert v.shape == (n,), k
    for k in ("loss_total", "loss_value", "loss_policy", "loss_entropy", "loss_approx_kl", "grad_norm",
              "reward_mean", "explained_variance", "episodes", "episode_return", "success_rate"):
        assert np.all(np.isfinite(m[k])), k
    np.testing.assert_array_equal(m["update"], np.arange(1, n + 1))
    np.testing.assert_allclose(m["learning_rate"], LEARN.learning_rate, rtol=1e-6)  # constant schedule
    assert np.all(m["episodes"] >= 8)  # 8 envs x 16 steps, episodes of at most 8 steps
    assert int(runner.train_state.step) == n * LEARN.num_epochs * LEARN.num_minibatches


def test_chunked_updates_are_bit_identical_to_one_train_call(target_run):
    trainer, _, whole = target_run
    runner = jax.jit(trainer.init)(ppo.seed_key(0))
    chunks = []
    for _ in range(3):
        runner, metrics = trainer.run_updates(runner, 1)
        chunks.append(metrics)
    for k in whole:
        joined = np.concatenate([np.asarray(c[k]) for c in chunks])
        assert_same_numbers(joined, whole[k][:3], err_msg=k)


def test_value_bootstraps_through_truncations_and_vmaps_over_seeds():
    """Constant reward 1, truncation after 24 steps, gamma 0.9: with bootstrapping V = 10 everywhere;
    treating truncation as termination would give (1 - 0.9^(24 - t)) / 0.1, about 6.5 on average.

    Also: ``train`` is a pure function of the key (vmapped over two seeds); the rollout of 16 steps has no
    finished episode in the first update (NaN episode metrics); actions are clipped before the env (an
    unclipped one would cost -100, and log_std_init = 1 makes them common); the linear LR schedule."""
    config = TrainConfig(**TINY, total_steps=8 * 16 * 60, learning_rate=3e-3, gamma=0.9, obs_norm="none",
                         log_std_init=1.0, lr_schedule="linear")
    train = ppo.make_train(config, env=ConstantRewardEnv(episode_length=24))
    _, metrics = jax.jit(jax.vmap(train))(jnp.stack([ppo.seed_key(1), ppo.seed_key(2)]))
    m = {k: np.asarray(v) for k, v in metrics.items()}
    assert m["value_mean"].shape == (2, 60)
    assert np.all((8.5 < m["value_mean"][:, -1]) & (m["value_mean"][:, -1] < 11.0)), m["value_mean"][:, -1]
    assert not np.array_equal(m["loss_total"][0], m["loss_total"][1])  # different seeds, different runs
    np.testing.assert_array_equal(m["reward_mean"], 1.0)  # never an unclipped action
    assert np.all(m["episodes"][:, 0] == 0) and np.all(np.isnan(m["episode_return"][:, 0]))
    assert np.all(m["episodes"][:, 1] == 8) and np.all(m["timeout_rate"][:, 1] == 1.0)
    grad_steps = config.num_epochs * config.num_minibatches
    expected_lr = 3e-3 * (1 - np.arange(60) * grad_steps / (60 * grad_steps))
    np.testing.assert_allclose(m["learning_rate"][0], expected_lr, rtol=1e-5, atol=1e-9)


# ---------------------------------------------------------------------------------------------------------
# distillation from a teacher (the planner in production; a fake one here)
# ---------------------------------------------------------------------------------------------------------
def test_distillation_loss_and_weight_against_numpy():
    rng = np.random.default_rng(3)
    mean, label = rng.normal(size=(10, 2)), rng.normal(size=(10, 2))
    mask = (rng.random(10) < 0.5).astype(np.float32)
    mask[0] = 1.0
    ref = np.sum(mask * np.sum((mean - label) ** 2, -1)) / mask.sum()
    got = losses.distillation_loss(jnp.asarray(mean), jnp.asarray(label), jnp.asarray(mask))
    np.testing.assert_allclose(float(got), ref, rtol=1e-5)
    assert float(losses.distillation_loss(jnp.asarray(mean), jnp.asarray(label), jnp.zeros(10))) == 0.0
    # hard-example weights: w_i = 1 + beta e_i / mean(e) over the labelled samples, a weighted mean of the errors
    e = np.sum((mean - label) ** 2, -1)
    w = mask * (1.0 + 3.0 * e / (np.sum(mask * e) / mask.sum()))
    total, count = losses.distillation_sums(jnp.asarray(mean), jnp.asarray(label), jnp.asarray(mask), 3.0)
    np.testing.assert_allclose([float(total), float(count)], [np.sum(w * e), w.sum()], rtol=1e-5)
    plain = losses.distillation_sums(jnp.asarray(mean), jnp.asarray(label), jnp.asarray(mask))
    np.testing.assert_allclose([float(x) for x in plain], [np.sum(mask * e), mask.sum()], rtol=1e-5)
    # the weights carry no gradient: d(total)/d(mean) is w_i * 2 (mu_i - a_i), the hard sample's larger
    grad = jax.grad(lambda m: losses.distillation_sums(m, jnp.asarray(label), jnp.asarray(mask), 3.0)[0])(
        jnp.asarray(mean))
    np.testing.assert_allclose(np.asarray(grad), 2.0 * w[:, None] * (mean - label), rtol=1e-4, atol=1e-6)
    config = TrainConfig(**TINY, total_steps=8 * 16 * 10, bc_coef=2.0, bc_coef_final=0.5, bc_anneal_fraction=0.5)
    weights = [float(losses.distillation_weight(config, jnp.asarray(u))) for u in (0, 2, 5, 9)]
    np.testing.assert_allclose(weights, [2.0, 2.0 - 1.5 * 2 / 5, 0.5, 0.5], rtol=1e-6)


def test_multiple_choice_distillation_takes_the_nearest_candidate_against_numpy():
    """Labels with a candidate axis (sample, K, action): the error is the nearest candidate's, min_k |mu - a_k|^2
    (with hard-example weights on that error), its gradient pulls toward that candidate only, and one candidate
    is the plain loss."""
    rng = np.random.default_rng(4)
    mean, cands = rng.normal(size=(12, 2)), rng.normal(size=(12, 4, 2))
    mask = (rng.random(12) < 0.6).astype(np.float32)
    mask[0] = 1.0
    errs = np.sum((mean[:, None] - cands) ** 2, -1)
    nearest = np.argmin(errs, -1)
    e = errs[np.arange(12), nearest]
    total, count = losses.distillation_sums(jnp.asarray(mean), jnp.asarray(cands), jnp.asarray(mask))
    np.testing.assert_allclose([float(total), float(count)], [np.sum(mask * e), mask.sum()], rtol=1e-5)
    w = mask * (1.0 + 2.0 * e / (np.sum(mask * e) / mask.sum()))
    hard = losses.distillation_sums(jnp.asarray(mean), jnp.asarray(cands), jnp.asarray(mask), 2.0)
    np.testing.assert_allclose([float(x) for x in hard], [np.sum(w * e), w.sum()], rtol=1e-5)
    grad = jax.grad(lambda m: losses.distillation_sums(m, jnp.asarray(cands), jnp.asarray(mask))[0])(jnp.asarray(mean))
    np.testing.assert_allclose(np.asarray(grad), 2.0 * mask[:, None] * (mean - cands[np.arange(12), nearest]),
                               rtol=1e-4, atol=1e-6)
    one = losses.distillation_sums(jnp.asarray(mean), jnp.asarray(cands[:, :1]), jnp.asarray(mask))
    ref = losses.distillation_sums(jnp.asarray(mean), jnp.asarray(cands[:, 0]), jnp.asarray(mask))
    assert [float(x) for x in one] == [float(x) for x in ref]


def test_multiple_choice_distillation_learns_one_mode_where_the_mean_of_two_is_wrong():
    """A teacher with two acceptable actions per state, +target and -target (a symmetric detour): regressed on
    either one at random (plain MSE), the student learns their mean, 0 -- neither; with both as candidates
    (the multiple-choice loss) it learns one of them, |mu| ~ |target|. Candidate labels go through the aggregated
    buffer with their axis."""
    base = dict(**TINY, total_steps=8 * 16 * 60, learning_rate=3e-3, ent_coef=0.0, bc_coef=5.0, bc_coef_final=5.0,
                bc_labels=64, bc_buffer=256, bc_buffer_batch=32)
    config = TrainConfig(**base)

    def both(states, params):
        return jnp.stack([states.target, -states.target], axis=1)

    def either(states, params):  # one of the two, by a coin that the student cannot see
        coin = jnp.sign(jnp.sin(1e4 * jnp.sum(states.target, -1)))[:, None]
        return coin * states.target

    targets = jax.random.uniform(jax.random.PRNGKey(5), (64, 2), minval=0.3, maxval=0.8)
    targets = targets * jnp.sign(jax.random.normal(jax.random.PRNGKey(6), (64, 2)))
    obs = {"lidar": jnp.zeros((64, 15, 15)), "nav": jnp.zeros((64, 12)).at[:, :2].set(targets)}
    reach = {}
    for name, teacher in (("both", both), ("either", either)):
        trainer = ppo.make_trainer(config, env=ConstantRewardEnv(episode_length=8), teacher=teacher)
        runner, metrics = jax.jit(trainer.train)(ppo.seed_key(0))
        assert np.all(np.isfinite(np.asarray(metrics["loss_bc"])))
        action = ppo.make_policy_apply(config)(runner.train_state.params, runner.obs_norm, obs)
        reach[name] = float(jnp.mean(jnp.linalg.norm(action, axis=-1) / jnp.linalg.norm(targets, axis=-1)))
        if name == "both":
            assert runner.bc_buffer.label.shape == (256, 2, 2)
            stored = np.asarray(runner.bc_buffer.label)
            np.testing.assert_allclose(stored[:, 1], -stored[:, 0])
    assert reach["both"] > 0.8 and reach["either"] < 0.5, reach


def test_a_distilling_config_without_a_teacher_is_a_config_error_before_tracing():
    """The trainer knows no teacher of its own (the planner's is `quadjax.training.task.make_teacher`): a config
    that distils needs one passed; one that does not ignores it. An env without its declared spaces is refused."""
    for kw in (dict(bc_coef=1.0), dict(bc_coef=0.0, bc_coef_final=0.5)):
        config = TrainConfig(**TINY, total_steps=8 * 16 * 2, bc_labels=64, **kw)
        with pytest.raises(ConfigError, match="bc_coef") as err:
            ppo.make_trainer(config, ConstantRewardEnv(episode_length=8))
        assert "\n" not in str(err.value)
    plain = TrainConfig(**TINY, total_steps=8 * 16 * 2)
    assert ppo.make_trainer(plain, ConstantRewardEnv(episode_length=8)).teaching_updates == 0

    class NoSpaces:
        default_params = FakeParams()
        reset = step = None

    with pytest.raises(TypeError, match="lacks observation_space, action_space"):
        ppo.make_trainer(plain, NoSpaces())


def test_a_teacher_of_the_wrong_action_dimension_is_a_config_error():
    """Labels (n, 3) against a 2-D actor would broadcast silently in the loss: caught while tracing init."""
    for buffer in (0, 128):  # the rollout's labels, and (with a buffer) init's label shape
        config = TrainConfig(**TINY, total_steps=8 * 16 * 2, bc_coef=1.0, bc_labels=64, bc_buffer=buffer)
        trainer = ppo.make_trainer(config, env=ConstantRewardEnv(episode_length=8),
                                   teacher=lambda states, params: jnp.zeros((states.target.shape[0], 3)))
        with pytest.raises(ConfigError, match="bc_coef: the teacher labels 3-D actions, the actor has 2"):
            jax.eval_shape(trainer.train, ppo.seed_key(0))


def test_distillation_teaches_a_mapping_the_reward_does_not():
    """The reward (ConstantRewardEnv) ignores the action, so only the behaviour-cloning term can move the
    policy mean; the teacher's state-dependent action -target must be learned from the labelled samples."""
    config = TrainConfig(**TINY, total_steps=8 * 16 * 60, learning_rate=3e-3, ent_coef=0.0, bc_coef=5.0,
                         bc_coef_final=5.0, bc_labels=64)

    def teacher(states, params):
        return -states.target

    trainer = ppo.make_trainer(config, env=ConstantRewardEnv(episode_length=8), teacher=teacher)
    runner, metrics = jax.jit(trainer.train)(ppo.seed_key(0))
    bc = np.asarray(metrics["loss_bc"])
    assert np.all(np.isfinite(bc)) and bc[-5:].mean() < 0.2 * bc[:3].mean(), bc
    targets = jax.random.uniform(jax.random.PRNGKey(5), (64, 2), minval=-0.8, maxval=0.8)
    obs = {"lidar": jnp.zeros((64, 15, 15)), "nav": jnp.zeros((64, 12)).at[:, :2].set(targets)}
    action = ppo.make_policy_apply(config)(runner.train_state.params, runner.obs_norm, obs)
    assert float(jnp.mean(jnp.abs(action + targets))) < 0.15
    np.testing.assert_allclose(np.asarray(metrics["bc_weight"]), 5.0)


def test_aggregated_label_buffer_keeps_earlier_labels_paired_with_their_observations():
    """``bc_buffer`` (DAgger's aggregated dataset): after U updates the ring holds the last ``bc_buffer``
    labelled samples of the rollouts, each label the teacher's action for *its own* raw observation (here
    -target, which the observation carries in nav[:2]), the oldest overwritten first; distillation still
    learns the mapping; a run without the buffer is unchanged (no extra key use)."""
    base = dict(**TINY, total_steps=8 * 16 * 40, learning_rate=3e-3, ent_coef=0.0, bc_coef=5.0, bc_coef_final=5.0,
                bc_labels=16)
    config = TrainConfig(**base, bc_buffer=48, bc_buffer_batch=32)  # 16 labels per update: 3 updates fit

    def teacher(states, params):
        return -states.target

    trainer = ppo.make_trainer(config, env=ConstantRewardEnv(episode_length=8), teacher=teacher)
    # 40 updates one compiled update at a time (bit-identical to `train`, test_chunked_updates_...), so that the
    # 41st below reuses the program instead of compiling the update a second time
    runner = jax.jit(trainer.init)(ppo.seed_key(0))
    chunks = []
    for _ in range(40):
        runner, m = trainer.run_updates(runner, 1)
        chunks.append(m)
    metrics = {k: np.concatenate([np.asarray(c[k]) for c in chunks]) for k in chunks[0]}
    buffer = runner.bc_buffer
    assert int(buffer.count) == 40 * 16
    np.testing.assert_allclose(np.asarray(buffer.label), -np.asarray(buffer.obs["nav"][:, :2]), atol=1e-6)
    assert len(np.unique(np.asarray(buffer.label), axis=0)) > 20  # many episodes (targets), not one sample repeated
    np.testing.assert_array_equal(np.asarray(metrics["bc_buffer_fill"])[:4], [16, 32, 48, 48])
    bc = np.asarray(metrics["loss_bc"])
    assert np.all(np.isfinite(bc)) and bc[-5:].mean() < 0.2 * bc[:3].mean(), bc
    # the ring's slots: update u wrote slots (16 u .. 16 u + 15) mod 48; the last update (u = 39) wrote 0..15
    one_more, _ = trainer.run_updates(runner, 1)
    changed = np.any(np.asarray(one_more.bc_buffer.label) != np.asarray(buffer.label), axis=-1)
    assert not changed[:16].any() and changed[16:32].all() and not changed[32:].any()
    # without the buffer: bit-identical to the same config before the buffer existed (the regression test
    # checks the shipped numbers; here the runner simply has no buffer)
    plain = ppo.make_trainer(TrainConfig(**base), env=ConstantRewardEnv(episode_length=8), teacher=teacher)
    assert jax.eval_shape(plain.init, ppo.seed_key(0)).bc_buffer is None
    with pytest.raises(ConfigError, match="bc_buffer"):
        TrainConfig(**base, bc_buffer=8).validate()


def test_untaught_updates_after_the_anneal_reach_the_numbers_of_the_taught_ones():
    """Distillation annealed to 0 over the first half: from update ceil(span) on the weight is exactly 0, and
    `Trainer.train` runs the rest without the teacher's labels, distillation term and label ring
    (`Trainer.update_untaught`). The run must be the one of the taught update throughout, to float32
    rounding: parameters, optimiser state, env state and every metric but the (no longer computed)
    distillation loss; the ring stops filling; train.py's chunks never straddle the switch."""
    from quadjax.training.run import next_chunk_of

    config = TrainConfig(**TINY, total_steps=8 * 16 * 12, learning_rate=3e-3, ent_coef=0.0, bc_coef=5.0,
                         bc_coef_final=0.0, bc_anneal_fraction=0.4, bc_labels=16, bc_buffer=64, bc_buffer_batch=32)
    trainer = ppo.make_trainer(config, env=ConstantRewardEnv(episode_length=8), teacher=lambda s, p: -s.target)
    assert trainer.teaching_updates == 5  # span 4.8: the weight is 5 * (1 - 4 / 4.8) > 0 at update 4, 0 from 5
    assert float(losses.distillation_weight(config, jnp.asarray(5))) == 0.0
    assert float(losses.distillation_weight(config, jnp.asarray(4))) > 0.0
    for kw, expect in ((dict(bc_coef_final=0.5), None), (dict(bc_coef=0.0), 0), (dict(bc_anneal_fraction=1.0), 12)):
        assert ppo.make_trainer(config.replace(**kw), env=ConstantRewardEnv(episode_length=8),
                                teacher=lambda s, p: -s.target).teaching_updates == expect, kw

    def taught_throughout(key):
        return jax.lax.scan(lambda r, _: trainer.update(r, trainer.env_params), trainer.init(key), None, length=12)

    ref_runner, ref = jax.jit(taught_throughout)(ppo.seed_key(3))
    runner, got = jax.jit(trainer.train)(ppo.seed_key(3))
    ref, got = ({k: np.asarray(v) for k, v in m.items()} for m in (ref, got))
    assert set(ref) == set(got)
    for k in ref:
        if k == "loss_bc":
            np.testing.assert_allclose(got[k][:5], ref[k][:5], rtol=1e-6)
            assert np.all(np.isnan(got[k][5:])) and np.all(np.isfinite(ref[k]))
        else:
            np.testing.assert_allclose(got[k], ref[k], rtol=1e-5, atol=1e-7, err_msg=k)
    np.testing.assert_array_equal(got["bc_weight"][5:], 0.0)
    np.testing.assert_array_equal(got["bc_buffer_fill"], [16, 32, 48, 64, 64] + [64] * 7)
    for a, b in zip(jax.tree.leaves((runner.train_state, runner.env_state, runner.obs_norm)),
                    jax.tree.leaves((ref_runner.train_state, ref_runner.env_state, ref_runner.obs_norm)), strict=True):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-5, atol=1e-7)
    assert int(runner.bc_buffer.count) == 5 * 16 and int(ref_runner.bc_buffer.count) == 12 * 16
    # train.py's calls: chunks of 3 from 0 -> 3 taught, 2 taught (to the switch), then 3, 3, 1 untaught
    done, calls = 0, []
    while done < 12:
        n, teach = next_chunk_of(done, 3, 12, trainer.teaching_updates)
        calls.append((n, teach))
        done += n
    assert calls == [(3, True), (2, True), (3, False), (3, False), (1, False)]
    assert next_chunk_of(11, 3, 12, None) == (1, True)  # a weight that never reaches 0: always taught
