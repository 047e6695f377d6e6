"""The spherical waypoint action (quadjax.env.actions.spherical, thesis 5.2) and its progress reward, against a NumPy
transcription of the waypoint and against physical invariants: a zero radius hovers, a waypoint behind turns the
quadcopter back, and the progress term adds exactly progress_per_m x the arc length gained."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import quadjax.env as qenv
from quadjax.env.actions import spherical
from quadjax.env.spaces import action_space
from quadjax.sim import path as qpath
from quadjax.training.config import from_dict
from quadjax.training.ppo import make_network

OPTIONS = {"action": "spherical", "reward": {"progress_per_m": 1.0}}


@pytest.fixture(scope="module")
def sph():
    env = qenv.make("beginner", **OPTIONS)
    step = jax.jit(env.step_env)
    return env, env.default_params, step


def _fly(step, state, params, action, n):
    for _ in range(n):
        _, state, reward, term, _, _ = step(jax.random.PRNGKey(1), state, jnp.asarray(action, jnp.float32), params)
        assert not bool(term)
    return state, reward


def test_waypoint_matches_a_numpy_transcription():
    rng = np.random.default_rng(3)
    wp = np.cumsum(rng.normal(size=(5, 3)) * [6.0, 6.0, 2.0] + [8.0, 0.0, 0.0], axis=0)
    path = qpath.path_from_waypoints(jnp.asarray(wp, jnp.float32))
    for _ in range(8):
        u = float(rng.uniform(1.0, float(path.length) - 1.0))
        pos = rng.normal(size=3).astype(np.float32) * 2.0
        a = rng.uniform(-1.0, 1.0, size=3).astype(np.float32)
        got = np.asarray(spherical.waypoint(path, jnp.float32(u), jnp.asarray(pos), jnp.asarray(a), 5.0))
        d1 = np.asarray(qpath.evaluate(path, jnp.float32(u))[1], np.float64)
        t = d1 / np.linalg.norm(d1)
        h = np.cross([0.0, 0.0, 1.0], t)
        h /= np.linalg.norm(h)
        v = np.cross(t, h)
        az, el, r = np.pi * a[0], np.pi / 2 * a[1], 5.0 * (a[2] + 1.0) / 2.0
        want = pos + r * (np.cos(el) * np.cos(az) * t + np.cos(el) * np.sin(az) * h + np.sin(el) * v)
        np.testing.assert_allclose(got, want, atol=1e-4)


def test_toward_inverts_the_waypoint_and_caps_the_radius():
    """`action_toward` is `waypoint` inverted: its action's waypoint is the target (within the radius), and a
    target farther away gives the full radius along the direction to it."""
    rng = np.random.default_rng(7)
    wp = np.cumsum(rng.normal(size=(5, 3)) * [6.0, 6.0, 2.0] + [8.0, 0.0, 0.0], axis=0)
    path = qpath.path_from_waypoints(jnp.asarray(wp, jnp.float32))
    for i in range(12):
        u = jnp.float32(rng.uniform(1.0, float(path.length) - 1.0))
        pos = jnp.asarray(rng.normal(size=3) * 2.0, jnp.float32)
        d = rng.normal(size=3)
        d *= (rng.uniform(0.5, 4.9) if i % 2 else rng.uniform(8.0, 30.0)) / np.linalg.norm(d)
        a = spherical.action_toward(path, u, pos, pos + jnp.asarray(d, jnp.float32), 5.0)
        assert np.all(np.abs(np.asarray(a)) <= 1.0)
        w = np.asarray(spherical.waypoint(path, u, pos, a, 5.0)) - np.asarray(pos)
        want = d if i % 2 else 5.0 * d / np.linalg.norm(d)
        np.testing.assert_allclose(w, want, atol=2e-3)
    held = spherical.action_toward(path, jnp.float32(3.0), jnp.ones(3), jnp.ones(3), 5.0)
    np.testing.assert_allclose(np.asarray(held), [0.0, 0.0, -1.0])  # at the target: radius 0, hold


def test_the_planner_labels_the_spherical_action_toward_its_plan(sph):
    """The planner in the spherical action (`evaluate.py --policy planner --action spherical`, the distillation
    teacher of configs/spherical_dagger.yaml): its action's waypoint is the lookahead point displaced by the
    plan's offset, the same offset the offset action commands."""
    from quadjax.agents import planner

    env = qenv.make("intermediate", **OPTIONS)
    params = env.default_params
    _, state = env.reset(jax.random.PRNGKey(4), params)
    u = float(state.world.path.length) / 2.0 - 12.0  # 12 m before the sphere on the path: a detour is planned
    plan = planner.TEACHERS["local"]

    @jax.jit  # one program (op by op, the plans compile ~130 small ones)
    def plan_and_waypoint(state, u):
        p0 = qpath.evaluate(state.world.path, u)[0]
        state = state.replace(quad=state.quad.at[0:3].set(p0), u_path=u)
        offset, _ = planner.plan_offset(*planner._plan_args(state, params, plan))
        action = planner.planner_action(state, params, plan)
        target = qpath.evaluate(state.world.path, u + params.lookahead_m)[0] + offset
        return p0, offset, action, target, spherical.waypoint(state.world.path, u, p0, action, params.waypoint_radius_m)

    p0, offset, action, target, w = plan_and_waypoint(state, jnp.float32(u))
    assert float(jnp.linalg.norm(offset)) > 0.5
    assert action.shape == (3,)
    np.testing.assert_allclose(np.asarray(w - p0), np.asarray(
        (target - p0) * jnp.minimum(1.0, params.waypoint_radius_m / jnp.linalg.norm(target - p0))), atol=2e-3)


def test_reference_is_the_nearest_segment_point_and_slows_to_the_waypoint():
    seg = spherical.Segment(start=jnp.zeros(3), end=jnp.array([4.0, 0.0, 0.0]))
    point, e, scale = spherical.reference(seg, jnp.array([1.0, 2.0, 0.0]), 2.0)
    np.testing.assert_allclose(np.asarray(point), [1.0, 0.0, 0.0])
    np.testing.assert_allclose(np.asarray(e), [1.0, 0.0, 0.0])
    assert float(scale) == 1.0
    assert float(spherical.reference(seg, jnp.array([3.0, 0.0, 0.0]), 2.0)[2]) == pytest.approx(0.5)
    point, e, scale = spherical.reference(seg, jnp.array([9.0, 0.0, 0.0]), 2.0)  # past the end: hold w
    np.testing.assert_allclose(np.asarray(point), [4.0, 0.0, 0.0])
    assert float(scale) == 0.0
    point, e, scale = spherical.reference(spherical.hold(jnp.ones(3)), jnp.zeros(3), 2.0)
    np.testing.assert_allclose(np.asarray(point), [1.0, 1.0, 1.0])
    np.testing.assert_allclose(np.asarray(e), 0.0)


def test_zero_radius_hovers_and_a_waypoint_behind_turns_back(sph):
    env, params, step = sph
    _, state = env.reset(jax.random.PRNGKey(0), params)
    state, _ = _fly(step, state, params, [0.0, 0.0, 1.0], 30)  # 3 s ahead at full radius
    u_fwd = float(state.u_path)
    assert u_fwd > 2.0
    state, _ = _fly(step, state, params, [0.0, 0.0, -1.0], 30)  # r = 0: brake and hold
    held = np.asarray(state.quad[0:3])
    state, _ = _fly(step, state, params, [0.0, 0.0, -1.0], 50)  # 5 s more of hovering
    assert np.linalg.norm(np.asarray(state.quad[0:3]) - held) < 0.1
    assert np.linalg.norm(np.asarray(state.quad[6:9])) < 0.05
    u_hold = float(state.u_path)
    state, _ = _fly(step, state, params, [1.0, 0.0, 1.0], 20)  # azimuth pi: back along the path
    assert float(state.u_path) < u_hold - 1.0


def test_progress_reward_adds_progress_per_m_times_the_arc_length_gained(sph):
    env, params, step = sph
    off = params.replace(reward=params.reward.replace(progress_per_m=0.0))
    _, s0 = env.reset(jax.random.PRNGKey(2), params)
    a = jnp.array([0.1, 0.0, 0.6], jnp.float32)
    s0, _ = _fly(step, s0, params, a, 15)  # under way
    _, s1, r_on, *_ = step(jax.random.PRNGKey(1), s0, a, params)
    _, _, r_off, *_ = step(jax.random.PRNGKey(1), s0, a, off)
    gained = float(s1.u_path - s0.u_path)  # the per-step terms telescope; the agent gets their sum / 10
    assert gained > 0.05
    assert float(r_on - r_off) == pytest.approx(gained / params.sim_substeps, abs=1e-5)


def test_spherical_contract_network_and_config():
    assert action_space("spherical").shape == (3,)
    assert qenv.make("beginner", action="spherical").action_space.shape == (3,)
    assert qenv.make("beginner").action_space.shape == (2,)  # the thesis's action unchanged
    config = from_dict({"env_overrides": OPTIONS})
    net = make_network(config)
    obs = jax.tree.map(lambda b: b.zeros((4,)), qenv.make("beginner", **OPTIONS).observation_space)
    mean, log_std, value = net.apply(net.init(jax.random.PRNGKey(0), obs), obs)
    assert mean.shape == (4, 3) and value.shape == (4,)
    assert qenv.observation_options(config.env_overrides) == {"action": "spherical"}  # travels to evaluation
    looked = from_dict({"env_overrides": {**OPTIONS, "lookahead_m": 3, "max_sim_steps": 3000}}).env_overrides
    assert qenv.observation_options(looked) == {"action": "spherical", "lookahead_m": 3.0}  # not max_sim_steps
    assert from_dict({"env_overrides": OPTIONS, "bc_coef": 1.0}).bc_coef == 1.0  # the planner labels it (toward)
    with pytest.raises(ValueError, match="EnvParams.action"):
        qenv.make("beginner", action="polar")
    with pytest.raises(ValueError, match="RewardParams.progress_per_m"):
        qenv.make("beginner", reward={"progress_per_m": -1.0})


def test_a_spherical_run_directory_loads_and_flies_as_an_evaluation_policy(tmp_path, sph):
    """What evaluate.py --policy RUN_DIR does with a spherical run: the policy file's config rebuilds a 3-output
    actor, and the action options travel with it (`load_policy_fn`'s env options), so its env is spherical."""
    from quadjax.policies import load_policy_fn
    from quadjax.training import checkpoint as ckpt
    from quadjax.training.normalization import obs_norm_init

    env, params, step = sph
    config = from_dict({"env_overrides": OPTIONS, "log_std_init": -1.0})
    network = make_network(config)
    obs, state = env.reset(jax.random.PRNGKey(5), params)
    batch = jax.tree.map(lambda x: x[None], obs)
    run = tmp_path / "spherical_run"
    run.mkdir()
    ckpt.save_policy(run / ckpt.POLICY_FILE, config, network.init(jax.random.PRNGKey(3), batch), obs_norm_init(),
                     update=1, agent_steps=1)
    _, policy = load_policy_fn(str(run))
    assert policy.env_options == {"action": "spherical"}
    for _ in range(5):
        action = policy(jax.tree.map(lambda x: x[None], obs), jax.random.PRNGKey(0))[0]
        assert action.shape == (3,)
        obs, state, *_ = step(jax.random.PRNGKey(1), state, action, params)
    assert np.all(np.isfinite(np.asarray(state.quad)))


class Nudge(spherical.SphericalAction):
    """README's third-party action: a waypoint 40 % of waypoint_radius_m away, up to 90 degrees left or right."""

    dim = 1

    @staticmethod
    def apply(ref, path, u_path, u_follow, position, action, params):
        steer = jnp.array([0.5 * action[0], 0.0, -0.2])
        return spherical.apply_action(path, u_path, position, steer, params.waypoint_radius_m)


def test_a_third_party_action_needs_one_module_and_one_registry_line(monkeypatch):
    from quadjax import registry

    monkeypatch.setitem(registry.ACTIONS, "nudge", "test_spherical:Nudge")
    env = qenv.make("beginner", action="nudge")
    params = env.default_params
    assert env.action_space.shape == (1,)
    assert make_network(from_dict({"env_overrides": {"action": "nudge"}})).action_dim == 1
    _, state = env.reset(jax.random.PRNGKey(0), params)
    start = np.asarray(state.quad[0:3])
    step = jax.jit(env.step_env)
    for _ in range(20):  # full left: 2 m to the left of the path, held
        _, state, *_ = step(jax.random.PRNGKey(0), state, jnp.array([1.0]), params)
    h, _ = qpath.lateral_frame(qpath.evaluate(state.world.path, state.u_path)[1])
    assert float((np.asarray(state.quad[0:3]) - start) @ np.asarray(h)) > 0.5


def test_progress_counts_as_success_only_near_the_path(sph):
    """ERRATA's progress criterion (closest point within end_tolerance_m of the path's end) plus quadjax's bound
    ``end_offset_max_m``: the spherical action can fly anywhere, and a quadcopter 30 m beside the path past its
    end has not followed it (a 3-update smoke policy "succeeded" so with an APE of 70 m)."""
    env, params, step = sph
    _, state = env.reset(jax.random.PRNGKey(6), params)
    path = state.world.path
    end, tangent, _ = qpath.evaluate(path, path.length)
    tangent = tangent / jnp.linalg.norm(tangent)
    side = jnp.cross(tangent, jnp.array([0.0, 0.0, 1.0]))
    side = side / jnp.linalg.norm(side)
    outcome = {}
    for off in (5.0, 30.0):  # beside the end, 2 m past its normal plane: the closest point is the end
        pos = end + 2.0 * tangent + off * side
        s = state.replace(quad=state.quad.at[0:3].set(pos).at[6:12].set(0.0), u_path=path.length - 0.2,
                          offset=spherical.hold(pos))
        _, _, _, term, _, info = step(jax.random.PRNGKey(1), s, jnp.array([0.0, 0.0, -1.0]), params)
        outcome[off] = (bool(info["success"]), bool(term))
    assert outcome == {5.0: (True, True), 30.0: (False, False)}, outcome


def test_the_packaged_students_load_by_name():
    """`evaluate.py --policy spherical` (quadjax/policies/spherical) and `--policy offset`
    (quadjax/policies/offset): the env options of each travel with it; their fixed episodes are in
    test_regression."""
    from quadjax.policies import NAMED_POLICIES, load_policy_fn

    name, policy = load_policy_fn("spherical")
    assert name == "shipped spherical" and "spherical" in NAMED_POLICIES and "offset" in NAMED_POLICIES
    assert policy.env_options == {"action": "spherical"}
    assert load_policy_fn("offset")[1].env_options == {}  # the thesis's offset action
    assert load_policy_fn("default")[0] == "shipped default"  # the name `python -m quadjax.export default` takes
    assert load_policy_fn("default")[1].env_options == {"action": "spherical", "controller": "dob"}
