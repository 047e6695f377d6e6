"""The swarm's array API against independent references: a NumPy ray caster for how agents see each other, the
single-agent env for one agent alone, the collision rule, the scenarios' geometry, the options' errors."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from lidar_reference import AZIMUTH_DEG, ELEVATION_DEG, np_rotation  # the LiDAR's NumPy geometry

import quadjax.env as qenv
import quadjax.swarm as qswarm
from quadjax.sim import path as qpath
from quadjax.swarm import scenarios as qscen
from quadjax.worlds.scenarios import World, fixed_spec


def np_scan(position, euler, centers, radii, range_m=25.0):
    """Closeness image (15, 15) of spheres, by intersecting every ray with every sphere in float64."""
    rot = np_rotation(*euler)
    image = np.zeros((15, 15))
    for i, el in enumerate(np.deg2rad(ELEVATION_DEG)):
        for j, az in enumerate(np.deg2rad(AZIMUTH_DEG)):
            d = rot @ np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
            best = np.inf
            for c, r in zip(centers, radii, strict=True):
                oc = np.asarray(c, np.float64) - position
                b = oc @ d
                disc = b * b - (oc @ oc - r * r)
                if oc @ oc <= r * r:
                    best = 0.0
                elif disc >= 0 and b - np.sqrt(disc) >= 0:
                    best = min(best, b - np.sqrt(disc))
            image[i, j] = np.clip(1 - best / range_m, 0, 1) if np.isfinite(best) else 0.0
    return image


def straight_world(start, goal, n_static=1):
    """A World along the straight line start -> goal, with no static sphere (one masked slot)."""
    start, goal = np.asarray(start, np.float32), np.asarray(goal, np.float32)
    path = qpath.path_from_waypoints(np.stack([start, (start + goal) / 2, goal]))
    return World(path=path, centers=jnp.zeros((n_static, 3)), radii=jnp.ones((n_static,)),
                 mask=jnp.zeros((n_static,), bool), start_position=jnp.asarray(start),
                 time_limit_scale=jnp.ones(()))


def stack_worlds(worlds):
    return jax.tree.map(lambda *xs: jnp.stack(xs), *worlds)


@pytest.fixture(scope="module")
def pair():
    """Two agents in a hand-built world: agent 0 at the origin heading +x, agent 1 8 m away along the ray of
    azimuth 36 deg, elevation 0 (then another agent far away, out of range)."""
    env = qswarm.make("swap", num_agents=3, agent_bubble_m=1.5)
    p1 = 8.0 * np.array([np.cos(np.deg2rad(36.0)), np.sin(np.deg2rad(36.0)), 0.0])
    worlds = stack_worlds([straight_world([0, 0, 0], [40, 0, 0]), straight_world(p1, p1 + [0, 40, 0]),
                           straight_world([0, 60, 0], [40, 60, 0])])
    obs, state = jax.jit(env.reset_in)(worlds, env.default_params)
    return env, obs, state, p1


def test_other_agent_in_scan_matches_numpy(pair):
    env, obs, state, p1 = pair
    quad = np.asarray(state.agents.quad)
    assert np.allclose(quad[0, 3:6], 0.0) and np.allclose(quad[0, 0:3], 0.0)
    # the ray that points at agent 1 (row 7: elevation 0; column of azimuth +36 deg) reads its bubble's surface
    col = int(np.argmin(np.abs(AZIMUTH_DEG - 36.0)))
    assert obs["lidar"][0, 7, col] == pytest.approx(1.0 - (8.0 - 1.5) / 25.0, abs=1e-5)
    # the whole image equals the NumPy ray caster's with agent 1 (and agent 2, 60 m away: out of range) as spheres
    others = quad[[1, 2], 0:3]
    ref = np_scan(quad[0, 0:3].astype(np.float64), quad[0, 3:6], others, [1.5, 1.5])
    np.testing.assert_allclose(np.asarray(obs["lidar"][0]), ref, atol=2e-5)
    # and agent 1 sees agent 0 from its own pose
    ref1 = np_scan(quad[1, 0:3].astype(np.float64), quad[1, 3:6], quad[[0, 2], 0:3], [1.5, 1.5])
    np.testing.assert_allclose(np.asarray(obs["lidar"][1]), ref1, atol=2e-5)


def test_agent_never_sees_itself():
    env = qswarm.make("swap", num_agents=1)
    obs, _ = env.reset(jax.random.PRNGKey(0))
    assert float(jnp.max(obs["lidar"])) == 0.0  # alone and no spheres: nothing in range


def test_observation_has_single_agent_keys_and_shapes(pair):
    env, obs, _, _ = pair
    single = qenv.make("beginner").observation_space
    assert set(obs) == set(single)
    for k, box in single.items():
        assert obs[k].shape == (3, *box.shape) and obs[k].dtype == jnp.float32


@pytest.fixture(scope="module")
def alone():
    """One agent of swap-spheres (a sphere on its path), no start noise or rotation, and the single-agent env."""
    env = qswarm.make("swap-spheres", num_agents=1, start_noise_m=0.0, formation_yaw_rad=0.0)
    return env, env.default_params


def test_one_agent_steps_as_the_single_agent_env(alone):
    env, params = alone
    single = qenv.QuadEnv(params.env)
    _, state = env.reset(jax.random.PRNGKey(3), params)
    agent0 = jax.tree.map(lambda x: x[0], state.agents)
    actions = jnp.tile(jnp.array([[0.4, -0.3]]), (25, 1))  # a detour past the sphere at the centre

    @jax.jit
    def both(state, agent0):
        def body(c, a):
            s, e = c
            o1, s, r1, t1, u1, _ = env.step_env(jax.random.PRNGKey(0), s, a[None], params)
            o2, e, r2, t2, u2, _ = single.step_env(jax.random.PRNGKey(0), e, a, params.env)
            return (s, e), (o1, o2, r1[0], r2, t1[0], t2, u1[0], u2, s.agents.quad[0], e.quad)

        return jax.lax.scan(body, (state, agent0), actions)[1]

    o1, o2, r1, r2, t1, t2, u1, u2, q1, q2 = jax.device_get(both(state, agent0))
    # the same numbers up to float32 rounding: the two programs fuse the same operations differently, and the
    # differences (1e-7 relative after a step) grow slowly through the closed loop
    np.testing.assert_allclose(q1[0], q2[0], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(q1, q2, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(r1, r2, rtol=1e-4, atol=1e-4)
    np.testing.assert_array_equal(t1, t2)
    np.testing.assert_array_equal(u1, u2)
    for k in o2:
        np.testing.assert_allclose(o1[k][:, 0], o2[k], rtol=1e-3, atol=1e-3)
    assert np.abs(q1[-1, 1]).max() > 1.0  # it did fly the detour


def test_one_agent_resets_as_the_single_agent_env(alone):
    env, params = alone
    obs, state = env.reset(jax.random.PRNGKey(0), params)
    wp = np.asarray(state.agents.world.path.waypoints[0, :3])  # as the swarm drew them (formation turned by 0)
    spec = fixed_spec(wp, np.asarray(params.centers), np.asarray(params.radii), 0.0)
    single = qenv.QuadEnv(qenv.make_params(spec, controller="dob", max_sim_steps=params.env.max_sim_steps))
    obs2, state2 = single.reset(jax.random.PRNGKey(0), single.default_params)
    for k in obs2:
        np.testing.assert_array_equal(np.asarray(obs[k][0]), np.asarray(obs2[k]))
    np.testing.assert_array_equal(np.asarray(state.agents.quad[0]), np.asarray(state2.quad))


def test_agent_collision_ends_both_and_only_them():
    """Agents 0 and 1 fly head-on along x; agent 2 flies far away. Both of the pair end as agent collisions (at a
    centre distance <= agent_radius_m + safety_radius_m), with the collision reward; agent 2 flies on."""
    env = qswarm.make("swap", num_agents=3)
    params = env.default_params
    worlds = stack_worlds([straight_world([-4, 0, 0], [30, 0, 0]), straight_world([4, 0, 0], [-30, 0, 0]),
                           straight_world([0, 50, 0], [30, 50, 0])])
    obs, state = env.reset_in(worlds, params)
    step = jax.jit(env.step_env)
    zero = jnp.zeros((3, 2))
    ended_at, rewards = None, []
    for t in range(80):
        obs, state, r, term, trunc, info = step(jax.random.PRNGKey(t), state, zero, params)
        rewards.append(np.asarray(r))
        if bool(term[0]):
            ended_at = t
            break
    assert ended_at is not None
    assert bool(info["agent_collision"][0]) and bool(info["agent_collision"][1])
    assert not bool(info["agent_collision"][2]) and bool(state.active[2]) and not bool(term[2])
    assert not bool(state.active[0]) and not bool(state.active[1])
    sep = float(params.agent_radius_m + params.env.safety_radius_m)
    assert sep == pytest.approx(1.5)
    assert float(info["min_distance_m"]) <= sep
    assert rewards[-1][0] < -50.0 and rewards[-1][1] < -50.0  # r_collision / 10 in the step's reward
    # ended agents are frozen, get no reward and leave the others' scans
    q = np.asarray(state.agents.quad[:2])
    obs, state, r, *_ = step(jax.random.PRNGKey(99), state, zero, params)
    np.testing.assert_array_equal(np.asarray(state.agents.quad[:2]), q)
    assert np.all(np.asarray(r[:2]) == 0.0)


def test_episode_ends_when_every_agent_has_and_step_resets():
    env = qswarm.make("swap", num_agents=2, radius_m=6.0, time_limit_s=2.0)
    params = env.default_params
    obs, state = env.reset(jax.random.PRNGKey(0), params)
    step = jax.jit(env.step)
    zero = jnp.zeros((2, 2))
    for t in range(25):
        obs, state, r, term, trunc, info = step(jax.random.PRNGKey(t), state, zero, params)
        if bool(info["all_done"]):
            break
    assert bool(info["all_done"]) and bool(jnp.all(term | trunc))
    assert bool(jnp.all(state.active)) and int(state.agents.sim_step[0]) == 0  # a new episode
    assert info["final_obs"]["lidar"].shape == (2, 15, 15)


def test_vmap_over_worlds():
    env = qswarm.make("crossing", num_agents=2)
    params = env.default_params
    obs, state = jax.vmap(env.reset_env, in_axes=(0, None))(jax.random.split(jax.random.PRNGKey(0), 3), params)
    assert obs["nav"].shape == (3, 2, 12)
    assert not np.allclose(np.asarray(state.agents.quad[0, :, :3]), np.asarray(state.agents.quad[1, :, :3]))


def test_swap_goals_are_antipodal_and_paths_cross_the_centre():
    g = qscen.swap(8, 15.0)
    start, mid, goal = g.waypoints[:, 0], g.waypoints[:, 1], g.waypoints[:, 2]
    np.testing.assert_allclose(np.linalg.norm(start, axis=1), 15.0)
    np.testing.assert_allclose(goal, -start, atol=1e-12)
    np.testing.assert_allclose(mid, 0.0)
    # agent i's goal is agent i + N/2's start
    np.testing.assert_allclose(goal, np.roll(start, -4, axis=0), atol=1e-9)
    assert qscen.start_spacing(g) == pytest.approx(2 * 15.0 * np.sin(np.pi / 8))


def test_crossing_streams_are_at_right_angles():
    g = qscen.crossing(7, 20.0, 4.0)
    d = g.waypoints[:, 2] - g.waypoints[:, 0]
    assert sum(np.allclose(v, [40, 0, 0]) for v in d) == 4
    assert sum(np.allclose(v, [0, 40, 0]) for v in d) == 3
    np.testing.assert_allclose(g.waypoints[:4, 0, 1], [-6, -2, 2, 6])


def test_swap_spheres_has_a_sphere_on_every_path():
    g = qscen.swap_spheres(8, 20.0, 3.0)
    assert g.radii[0] == 3.0 and np.allclose(g.centers[0], 0.0) and len(g.radii) == 5


def test_formation_rotates_paths_not_spheres():
    env = qswarm.make("swap-spheres", num_agents=4)
    _, s1 = env.reset(jax.random.PRNGKey(1))
    _, s2 = env.reset(jax.random.PRNGKey(2))
    np.testing.assert_array_equal(np.asarray(s1.agents.world.centers), np.asarray(s2.agents.world.centers))
    r1 = np.linalg.norm(np.asarray(s1.agents.world.path.waypoints[:, 0]), axis=-1)
    np.testing.assert_allclose(r1, 20.0, rtol=1e-5)
    assert not np.allclose(np.asarray(s1.agents.world.path.waypoints[:, 0]),
                           np.asarray(s2.agents.world.path.waypoints[:, 0]))


@pytest.mark.parametrize("kwargs, field", [
    ({"num_agents": 0}, "num_agents"),
    ({"num_agents": 2.5}, "num_agents"),
    ({"agent_bubble_m": -1.0}, "agent_bubble_m"),
    ({"radius_m": 0.0}, "radius_m"),
    ({"num_agents": 64, "radius_m": 5.0}, "radius_m"),
    ({"controller": "pid"}, "controller"),
    ({"lidar_memory": 4}, "lidar_memory"),
    ({"bogus": 1}, "bogus"),
])
def test_bad_options_name_the_field(kwargs, field):
    kwargs = {"num_agents": 4, **kwargs}
    with pytest.raises(ValueError, match=field):
        qswarm.make_params("swap", **kwargs)


def test_unknown_scenario():
    with pytest.raises(ValueError, match="swap, crossing, swap-spheres"):
        qswarm.make_params("circle", 4)
