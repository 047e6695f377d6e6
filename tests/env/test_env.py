"""The RL environment `quadjax.env` (thesis 3.3-3.5, ERRATA "Action, observation", "Reward", "Termination").

Jumanji-style: jitted smoke episodes with chex finite checks, `chex.assert_max_traces(n=1)` on the step shared
by every scenario (all built with obstacle capacity 128, see `env_support`), and constructed worlds for the
termination logic.
"""

from __future__ import annotations

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from env_support import (
    BANG_BANG,
    CAPACITY,
    ENV,
    NUM_ENVS,
    PARAMS,
    ROLLOUT_STEPS,
    UNIFORM,
    ZERO_ACTION,
    custom_params,
    key,
    params_for,
    reset,
    rollout,
    rollout_actions,
    rollout_keys,
    step,
)

from quadjax import env as qenv
from quadjax.env import reward as qreward
from quadjax.env import spaces as qspaces
from quadjax.sim import path as qpath
from quadjax.worlds import scenarios as qscen

ZERO = jnp.zeros(2, jnp.float32)
INFO_KEYS = ("success", "collision", "progression", "path_error", "final_obs", "timeout", "diverged")


def _check_obs(obs, batch: tuple[int, ...] = ()) -> None:
    assert set(obs) == {"lidar", "nav"}
    chex.assert_shape(obs["lidar"], batch + (15, 15))
    chex.assert_shape(obs["nav"], batch + (12,))
    chex.assert_type([obs["lidar"], obs["nav"]], [jnp.float32, jnp.float32])
    chex.assert_tree_all_finite(obs)
    lidar = np.asarray(obs["lidar"])
    assert lidar.min() >= 0.0 and lidar.max() <= 1.0


def _run_until_done(params, seed: int, max_steps: int, action=ZERO):
    """Step one env (zero action by default) until its episode ends; returns the pre-final state and results."""
    obs, state = reset(key(seed), params)
    k = key(seed + 1000)
    for i in range(max_steps):
        k, ks = jax.random.split(k)
        prev = state
        obs, state, reward, terminated, truncated, info = step(ks, state, action, params)
        if bool(terminated) or bool(truncated):
            return prev, obs, state, reward, terminated, truncated, info, i + 1
    raise AssertionError(f"episode did not end within {max_steps} agent steps")


# --------------------------------------------------------------------------------------------------------
# Contract: shapes, dtypes, bounds; one compiled step for every scenario
# --------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("scenario", qscen.SCENARIOS)
def test_reset_and_step_shapes_dtypes_bounds(scenario):
    params = PARAMS[scenario]
    obs, state = reset(key(0), params)
    _check_obs(obs)
    assert int(state.sim_step) == 0 and int(state.agent_step) == 0
    action = jnp.asarray([0.3, -0.7], jnp.float32)
    obs, state, reward, terminated, truncated, info = step(key(1), state, action, params)
    _check_obs(obs)
    chex.assert_shape([reward, terminated, truncated], [(), (), ()])
    chex.assert_type([reward, terminated, truncated], [jnp.float32, bool, bool])
    assert np.isfinite(float(reward))
    for k in INFO_KEYS:
        assert k in info, k
    _check_obs(info["final_obs"])
    for k in ("success", "collision", "timeout", "diverged"):
        assert info[k].dtype == jnp.bool_, k
    assert 0.0 <= float(info["progression"]) <= 1.0
    assert float(info["path_error"]) >= 0.0
    assert not bool(terminated) and not bool(truncated)  # nothing ends in the first 0.1 s
    assert int(state.sim_step) == 10 and int(state.agent_step) == 1


def test_step_compiles_once_for_all_scenarios_and_custom_worlds():
    """Scenarios differ only in data: one trace (chex.assert_max_traces(n=1) wraps `step`) serves them all."""
    custom = custom_params([[0, 0, 0], [10, 0, 0], [20, 0, 0]], [[5, 3, 0]], [1.0], start_noise_m=1.0)
    mixture_free = [PARAMS[s] for s in qscen.SCENARIOS] + [custom, params_for("beginner", max_sim_steps=35)]
    for i, params in enumerate(mixture_free):
        obs, state = reset(key(i), params)
        out = step(key(100 + i), state, ZERO, params)
        chex.assert_tree_all_finite(out[0])
    assert step._cache_size() == 1


def _step_program(params) -> str:
    """The traced program (jaxpr) of one `step_env` under ``params``, from abstract values (nothing compiled)."""
    k = jax.ShapeDtypeStruct((2,), jnp.uint32)
    _, state = jax.eval_shape(ENV.reset_env, k, params)
    return str(jax.make_jaxpr(ENV.step_env)(k, state, ZERO, params))


def test_the_perfect_world_step_traces_no_perturbation():
    """Without perturbations (``EnvParams.perturb`` None) the hooks are resolved at trace time: the step holds no
    random operation (the dynamics are deterministic), while an all-off `Perturbations` traces its gust and LiDAR
    noise draws."""
    assert "random_" not in _step_program(PARAMS["expert"])
    assert "random_" in _step_program(params_for("expert", perturb={}))


def test_reset_start_state_follows_errata():
    """Start at the first waypoint (+ noise), at rest, attitude (0, 0, chi(0)) (ERRATA "Scenarios")."""
    for name in ("beginner", "helix"):
        _, state = reset(key(5), PARAMS[name])
        quad = np.asarray(state.quad)
        d1 = qpath.evaluate(state.world.path, jnp.zeros(()))[1]
        np.testing.assert_allclose(quad[3:5], 0.0)
        assert quad[5] == pytest.approx(float(jnp.arctan2(d1[1], d1[0])), abs=1e-6)
        np.testing.assert_array_equal(quad[6:], 0.0)
        np.testing.assert_array_equal(quad[0:3], np.asarray(state.world.start_position))
        if name == "beginner":
            np.testing.assert_array_equal(quad[0:3], 0.0)
            assert float(state.u_path) == pytest.approx(0.0, abs=1e-4)
        else:
            assert np.abs(quad[0:3] - [110.0, 0.0, -26.0]).max() <= 5.0
            assert 0.0 <= float(state.u_path) < 15.0  # the closest point is near the path's start


def test_default_capacities_and_names():
    env = qenv.make("dead_end")
    assert env.default_params.scenarios.obstacle_capacity == qscen.LARGE_OBSTACLE_CAPACITY
    assert qenv.make("expert").default_params.scenarios.obstacle_capacity == qscen.OBSTACLE_CAPACITY
    assert env.scenario_names == ("dead_end",)
    assert env.action_shape == (2,)
    assert env.observation_shapes == {"lidar": (15, 15), "nav": (12,)}
    assert ENV.default_params.scenarios.obstacle_capacity == CAPACITY


def test_declared_spaces_and_step_info_are_what_the_env_emits():
    """The contract of `quadjax.env.spaces` (thesis: 15 x 15 closeness in [0, 1], 12 navigation values, a in
    [-1, 1]^2) holds for real observations, and `StepInfo` names exactly the keys a step reports."""
    space = ENV.observation_space
    assert {k: (b.shape, b.low, b.high, b.dtype) for k, b in space.items()} == {
        "lidar": ((15, 15), 0.0, 1.0, "float32"), "nav": ((12,), -np.inf, np.inf, "float32")}
    assert (ENV.action_space.shape, ENV.action_space.low, ENV.action_space.high) == ((2,), -1.0, 1.0)
    obs, state = reset(key(3), ENV.default_params)
    obs2, _, _, _, _, info = step(key(4), state, jnp.array([0.7, -0.3]), ENV.default_params)
    for o in (obs, obs2):
        assert set(o) == set(space)
        for k, box in space.items():
            assert box.contains(o[k]) and o[k].dtype == jnp.dtype(box.dtype), k
    assert not space["lidar"].contains(np.full((15, 15), 1.5)) and not space["lidar"].contains(np.zeros((15, 14)))
    assert set(info) == set(qenv.INFO_KEYS) | {"final_obs"}
    zeros = qspaces.zeros_obs(batch_shape=(3,))
    assert {k: v.shape for k, v in zeros.items()} == {"lidar": (3, 15, 15), "nav": (3, 12)}
    assert sum(n for _, n in qspaces.NAV_FIELDS) == qspaces.NAV_DIM == 12


# --------------------------------------------------------------------------------------------------------
# Long random rollouts stay finite (one compiled rollout for all scenarios)
# --------------------------------------------------------------------------------------------------------
def _check_rollout(obs0, traj) -> None:
    _check_obs(obs0, (NUM_ENVS,))
    _check_obs(traj["obs"], (ROLLOUT_STEPS, NUM_ENVS))
    _check_obs(traj["final_obs"], (ROLLOUT_STEPS, NUM_ENVS))
    chex.assert_tree_all_finite([traj["reward"], traj["position"]])
    chex.assert_shape(traj["reward"], (ROLLOUT_STEPS, NUM_ENVS))
    chex.assert_type([traj["reward"], traj["terminated"], traj["truncated"]], [jnp.float32, bool, bool])
    term, trunc = np.asarray(traj["terminated"]), np.asarray(traj["truncated"])
    assert not np.any(term & trunc), "an episode cannot be both terminated and truncated"
    # Per-agent-step reward is a mean of per-sim-step rewards: bounded by r_pf <= 1 and r_c = -1000 (/10).
    reward = np.asarray(traj["reward"])
    assert reward.max() <= 1.0 and reward.min() >= -100.0 - 20.0


@pytest.mark.parametrize("scenario", qscen.SCENARIOS)
def test_random_rollout_finite(scenario):
    obs0, traj = rollout(key(7), PARAMS[scenario], UNIFORM)
    _check_rollout(obs0, traj)


@pytest.mark.parametrize("scenario", qscen.SCENARIOS)
def test_bang_bang_rollout_finite(scenario):
    """Extreme actions (+-1 on both axes, switching at random) never produce NaN."""
    obs0, traj = rollout(key(8), PARAMS[scenario], BANG_BANG)
    _check_rollout(obs0, traj)


@pytest.mark.parametrize("scenario", ["train", "dead_end", "helix"])
def test_rollout_with_many_auto_resets_finite(scenario):
    """Short time limit: every env auto-resets ~4 times within the rollout (the helix's time limit is 3.5 t_max)."""
    params = params_for(scenario, max_sim_steps=290 if scenario != "helix" else 83)
    obs0, traj = rollout(key(9), params, UNIFORM)
    _check_rollout(obs0, traj)
    done = np.asarray(traj["terminated"] | traj["truncated"])
    assert done.sum(axis=0).min() >= ROLLOUT_STEPS // 29 - 1


def test_same_key_same_trajectory_different_key_different():
    params = PARAMS["expert"]
    a = rollout(key(11), params, UNIFORM)
    b = rollout(key(11), params, UNIFORM)
    chex.assert_trees_all_equal(a, b)  # bit-identical
    c = rollout(key(12), params, UNIFORM)
    assert not np.allclose(np.asarray(a[1]["position"]), np.asarray(c[1]["position"]))
    assert not np.allclose(np.asarray(a[1]["waypoints"][0]), np.asarray(c[1]["waypoints"][0]))


# --------------------------------------------------------------------------------------------------------
# Auto-reset
# --------------------------------------------------------------------------------------------------------
def _pairwise_distinct(x: np.ndarray) -> bool:
    flat = x.reshape(x.shape[0], -1)
    d = np.abs(flat[:, None, :] - flat[None, :, :]).max(-1)
    return bool(np.all(d[~np.eye(len(flat), dtype=bool)] > 1e-3))


def test_auto_reset_gives_fresh_worlds_per_env_and_per_episode():
    """With a 10-sim-step limit every episode ends after one agent step: each step starts new worlds."""
    params = params_for("beginner", max_sim_steps=10)
    _, traj = rollout(key(20), params, UNIFORM)
    assert np.all(np.asarray(traj["truncated"])) and not np.any(np.asarray(traj["terminated"]))
    wp = np.asarray(traj["waypoints"])[:4]  # (steps, envs, 32, 3): the worlds of 4 successive episodes
    for t in range(wp.shape[0]):
        assert _pairwise_distinct(wp[t]), "envs must get different worlds"
    for t in range(1, wp.shape[0]):
        assert np.all(np.abs(wp[t] - wp[t - 1]).reshape(NUM_ENVS, -1).max(-1) > 1e-3), "world repeated"
    # The returned obs is the new episode's first; the finished episode's last one is in final_obs.
    nav, final_nav = np.asarray(traj["obs"]["nav"]), np.asarray(traj["final_obs"]["nav"])
    assert np.all(np.abs(final_nav - nav).max(-1) > 1e-3)
    assert np.all(np.asarray(traj["sim_step"]) == 0) and np.all(np.asarray(traj["agent_step"]) == 0)
    assert np.all(np.asarray(traj["episode_return"]) == 0.0)


def test_auto_reset_fixed_world_draws_new_start():
    params = params_for("horizontal", max_sim_steps=10)
    _, traj = rollout(key(30), params, UNIFORM)
    starts = np.asarray(traj["start_position"])[:3]
    for s in starts:
        assert _pairwise_distinct(s) and np.abs(s).max() <= 5.0
    assert np.all(np.abs(starts[0] - starts[1]).max(-1) > 1e-3)
    assert np.all(np.abs(starts[1] - starts[2]).max(-1) > 1e-3)


def test_final_obs_is_obs_when_nothing_ends():
    _, traj = rollout(key(31), PARAMS["expert"], UNIFORM)
    done = np.asarray(traj["terminated"] | traj["truncated"])
    same = np.all(np.asarray(traj["obs"]["nav"]) == np.asarray(traj["final_obs"]["nav"]), axis=-1)
    np.testing.assert_array_equal(same, ~done)


def test_single_env_step_auto_resets_and_keeps_final_obs():
    params = params_for("beginner", max_sim_steps=10)
    obs0, state = reset(key(40), params)
    obs1, state1, _, terminated, truncated, info = step(key(41), state, ZERO, params)
    assert bool(truncated) and not bool(terminated)
    assert not np.allclose(np.asarray(state1.world.path.waypoints), np.asarray(state.world.path.waypoints))
    assert not np.allclose(np.asarray(info["final_obs"]["nav"]), np.asarray(obs1["nav"]))
    assert int(state1.sim_step) == 0
    # Not a reset step: final_obs is the returned obs.
    params_long = PARAMS["beginner"]
    _, state = reset(key(42), params_long)
    obs, _, _, terminated, truncated, info = step(key(43), state, ZERO, params_long)
    assert not bool(terminated | truncated)
    chex.assert_trees_all_equal(info["final_obs"], obs)


def _assert_trees_match(a, b) -> None:
    """Integers and booleans exactly; floats to 1e-5 (two separately compiled XLA programs may fuse
    differently and differ in the last bit, e.g. 1 ulp in the action offset)."""
    chex.assert_trees_all_equal_structs(a, b)
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
        x, y = np.asarray(x), np.asarray(y)
        if np.issubdtype(x.dtype, np.floating):
            np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-5)
        else:
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("mode, replay_steps", [(ZERO_ACTION, 3), (UNIFORM, 3)], ids=["zero-3-steps", "random-3-steps"])
def test_batch_step_equals_per_env_step_including_resets(mode, replay_steps):
    """`batch_step` (world generation behind one `lax.cond` for the batch) = `vmap(step)` (per-env reset):
    replay the rollout's first steps env by env with the single-env `step` and the same keys.

    Two separately compiled programs agree to float rounding, not bit for bit (XLA may fuse and vectorise
    them differently); the alternative path is C2 at the quadcopter, so no reference switches on the last bit.
    """
    params = PARAMS["expert"]
    # Odd envs start 5 sim steps before the time limit: they end and reset in step 0, the others do not;
    # steps 1 and 2 have no reset at all (the cond's other branch).
    start = np.where(np.arange(NUM_ENVS) % 2 == 1, params.max_sim_steps - 5, 0)
    obs0, traj = rollout(key(50), params, mode, start)
    done = np.asarray(traj["terminated"] | traj["truncated"])[:3]
    np.testing.assert_array_equal(done[0], start > 0)
    assert not done[1:].any()
    reset_keys, step_keys = rollout_keys(key(50))
    steps = [rollout_actions(step_keys[t], mode) for t in range(replay_steps)]
    for i in range(NUM_ENVS):
        obs, state = reset(reset_keys[i], params)
        _assert_trees_match(obs, jax.tree.map(lambda x, i=i: x[i], obs0))
        state = state.replace(sim_step=jnp.asarray(start[i], jnp.int32))
        for t, (actions, env_keys) in enumerate(steps):
            obs, state, reward, terminated, truncated, info = step(env_keys[i], state, actions[i], params)
            got = {
                "obs": obs,
                "final_obs": info["final_obs"],
                "reward": reward,
                "terminated": terminated,
                "truncated": truncated,
                "position": state.quad[0:3],
                "waypoints": state.world.path.waypoints,
                "start_position": state.world.start_position,
                "sim_step": state.sim_step,
                "episode_return": state.episode_return,
            }
            want = jax.tree.map(lambda x, t=t, i=i: x[t, i], {k: traj[k] for k in got})
            _assert_trees_match(got, want)


def test_mixture_draws_from_weights():
    params = params_for({"beginner": 0.0, "expert": 1.0})
    for i in range(4):
        _, state = reset(key(60 + i), params)
        assert int(state.scenario_index) == 1 and int(state.world.mask.sum()) >= 1
    params = params_for({"beginner": 1.0, "expert": 1.0})
    seen = set()
    for i in range(12):
        _, state = reset(key(70 + i), params)
        index, active = int(state.scenario_index), int(state.world.mask.sum())
        assert (active == 0) if index == 0 else (active >= 1)
        seen.add(index)
    assert seen == {0, 1}


# --------------------------------------------------------------------------------------------------------
# Termination on constructed worlds
# --------------------------------------------------------------------------------------------------------
def test_sphere_on_straight_path_collides():
    center = np.array([10.0, 0.0, 0.0])
    params = custom_params([[0, 0, 0], [20, 0, 0], [40, 0, 0]], [center], [3.0])
    prev, _, _, reward, terminated, truncated, info, _ = _run_until_done(params, 0, 300)
    assert bool(terminated) and not bool(truncated)
    assert bool(info["collision"]) and not bool(info["success"]) and not bool(info["diverged"])
    # The quad was just outside the safety radius one agent step (< 0.15 m of flight) before.
    clearance = np.linalg.norm(np.asarray(prev.quad[0:3]) - center) - 3.0
    assert 1.0 < clearance < 1.2
    # The collision penalty r_c = -1000 enters the mean over the agent step's 10 simulation steps; the other
    # n <= 10 alive sub-steps add lambda r_pf + (1 - lambda) r_ca with the scan the action was taken on.
    per_step = 0.5 * 1.0 + 0.5 * float(qreward.collision_avoidance(prev.lidar, qreward.RewardParams()))
    assert per_step < -1.0  # the sphere is close ahead: r_ca is large
    assert -100.0 + per_step - 0.5 < float(reward) < -100.0 + 0.1 * per_step + 0.5
    final_lidar = np.asarray(info["final_obs"]["lidar"])
    assert final_lidar.max() > 0.9  # the sphere fills the forward rays at ~1 m
    assert 0.1 < float(info["progression"]) < 0.25


def test_short_straight_path_without_obstacles_succeeds():
    params = custom_params([[0, 0, 0], [5, 0, 0], [10, 0, 0]])
    prev, _, _, reward, terminated, truncated, info, n = _run_until_done(params, 1, 400)
    assert bool(terminated) and not bool(truncated)
    assert bool(info["success"]) and not bool(info["collision"])
    assert float(info["progression"]) > 0.9
    assert float(info["ape_m"]) < 0.1
    assert np.isfinite(float(reward)) and float(reward) > 0.0
    end_distance = np.linalg.norm(np.asarray(prev.quad[0:3]) - np.array([10.0, 0.0, 0.0]))
    assert end_distance < 1.6  # success within 1 m of the end (or 0.5 m of progress) one step later
    assert 50 < n < 300


def test_zero_action_flies_past_an_off_path_sphere():
    """A sphere 6 m beside the path (clearance 3 m > 1 m safety radius) is seen by the LiDAR but not hit."""
    params = custom_params([[0, 0, 0], [15, 0, 0], [30, 0, 0]], [[15.0, 6.0, 0.0]], [3.0])
    obs, state = reset(key(2), params)
    k = key(3)
    max_closeness = 0.0
    for _ in range(600):
        k, ks = jax.random.split(k)
        obs, state, reward, terminated, truncated, info = step(ks, state, ZERO, params)
        max_closeness = max(max_closeness, float(info["final_obs"]["lidar"].max()))
        if bool(terminated | truncated):
            break
    assert bool(terminated) and bool(info["success"]) and not bool(info["collision"])
    assert max_closeness > 0.8  # closest approach ~3 m from the surface: closeness ~ 1 - 3/25


def test_truncation_at_t_max():
    params = params_for("beginner", max_sim_steps=35)
    obs, state = reset(key(70), params)
    for i in range(4):
        obs, state, reward, terminated, truncated, info = step(key(71 + i), state, ZERO, params)
        if i < 3:
            assert not bool(truncated | terminated)
            assert int(state.sim_step) == 10 * (i + 1)
    assert bool(truncated) and not bool(terminated)
    assert bool(info["timeout"]) and not bool(info["success"])
    assert int(info["sim_steps"]) == 35 and int(info["episode_length"]) == 4
    assert int(state.sim_step) == 0  # auto-reset
    assert np.isfinite(float(reward))


def test_return_below_r_min_terminates():
    params = PARAMS["beginner"]
    _, state = reset(key(80), params)
    state = state.replace(episode_return=jnp.asarray(-20_010.0, jnp.float32))
    _, _, _, terminated, truncated, info = step(key(81), state, ZERO, params)
    assert bool(terminated) and not bool(truncated) and bool(info["below_min_reward"])


@pytest.mark.parametrize(
    "perturb",
    [
        pytest.param(lambda q: q.at[9:12].set(2.0e3), id="huge-rates"),
        pytest.param(lambda q: q.at[4].set(jnp.deg2rad(89.5)), id="pitch-near-90deg"),
        pytest.param(lambda q: q.at[6].set(jnp.nan), id="nan-velocity"),
        pytest.param(lambda q: q.at[0].set(jnp.inf), id="inf-position"),
        pytest.param(lambda q: q.at[6:9].set(5.0e3), id="huge-speed"),
    ],
)
def test_diverged_simulation_ends_episode_without_nan(perturb):
    params = PARAMS["expert"]
    _, state = reset(key(90), params)
    state = state.replace(quad=perturb(state.quad))
    obs, new_state, reward, terminated, truncated, info = step(key(91), state, ZERO, params)
    assert bool(terminated) and not bool(truncated)
    assert bool(info["diverged"]) and not bool(info["success"])
    chex.assert_tree_all_finite([obs, info["final_obs"], reward, new_state.quad, info["path_error"]])
    assert float(reward) < -99.0  # ends as a failure, with the crash penalty
    assert int(new_state.sim_step) == 0  # the next episode started


def test_non_finite_action_is_ignored():
    params = PARAMS["expert"]
    _, state = reset(key(92), params)
    out_bad = step(key(93), state, jnp.asarray([jnp.nan, jnp.inf], jnp.float32), params)
    out_zero = step(key(93), state, ZERO, params)
    chex.assert_tree_all_finite(out_bad[0])
    chex.assert_trees_all_equal(out_bad[:5], out_zero[:5])


def test_actions_are_clipped_to_unit_box():
    params = PARAMS["beginner"]
    _, state = reset(key(94), params)
    big = step(key(95), state, jnp.asarray([7.0, -3.0], jnp.float32), params)
    unit = step(key(95), state, jnp.asarray([1.0, -1.0], jnp.float32), params)
    chex.assert_trees_all_equal(big[:5], unit[:5])


# --------------------------------------------------------------------------------------------------------
# Validation of overrides (before anything is compiled)
# --------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"lookahead": 5.0}, "lookahead"),
        ({"lookahead_m": -1.0}, "lookahead_m"),
        ({"reward": {"weight_lambda": 2.0}}, "weight_lambda"),
        ({"reward": {"lambda": 0.5}}, "lambda"),
        ({"quad": {"mass_kg": -0.5}}, "mass_kg"),
        ({"gains": {"speed_des_mps": 100.0}}, "speed_des_mps"),
        ({"max_sim_steps": 0}, "max_sim_steps"),
        ({"lidar_range_m": float("nan")}, "lidar_range_m"),
        ({"max_obstacles": 3}, "max_obstacles"),
        ({"start_noise_m": -1.0}, "start_noise_m"),
    ],
)
def test_invalid_overrides_raise_naming_the_field(overrides, field):
    with pytest.raises(ValueError, match=field):
        qenv.make("beginner", **overrides)


def test_invalid_scenarios_raise():
    with pytest.raises(ValueError, match="unknown scenario 'nope'"):
        qenv.make("nope")
    with pytest.raises(ValueError, match="weights"):
        qenv.make({"beginner": 0.0, "expert": 0.0})
    with pytest.raises(ValueError, match="max_obstacles"):
        qenv.make("dead_end", max_obstacles=16)


def test_overrides_reach_params():
    params = qenv.make_params("expert", lookahead_m=3.0, reward={"weight_lambda": 0.25}, start_noise_m=2.0)
    assert params.lookahead_m == 3.0
    assert params.reward.weight_lambda == 0.25
    assert float(params.scenarios.start_noise_m[0]) == 2.0


def test_overrides_of_another_number_type_share_the_compiled_step():
    """``lookahead_m=3`` (int), numpy scalars or ``max_sim_steps=35.0`` are coerced to the field's type, so
    params that differ only in values never retrace a jitted function."""
    reference = jax.tree.map(lambda x: jnp.asarray(x).dtype, PARAMS["beginner"])
    for overrides in (
        {"lookahead_m": 3, "reward": {"weight_lambda": 1}, "quad": {"inertia_kgm2": [1, 1, 2]}},
        {"lookahead_m": np.float32(4.0), "max_sim_steps": 35.0, "gains": {"speed_des_mps": np.int64(2)}},
    ):
        params = params_for("beginner", **overrides)
        assert jax.tree.structure(params) == jax.tree.structure(PARAMS["beginner"])
        dtypes = jax.tree.map(lambda x: jnp.asarray(x).dtype, params)
        assert dtypes == reference
        assert all(not isinstance(x, np.generic) for x in jax.tree.leaves(params))
    assert params.max_sim_steps == 35 and isinstance(params.max_sim_steps, int)
    _, state = reset(key(96), params)
    step(key(97), state, ZERO, params)  # chex.assert_max_traces(n=1) on `step` fails on a retrace
