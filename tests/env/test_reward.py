"""Reward (thesis 3.3.4, eq 3.31-3.36) with ERRATA's constants, against the spec's vectors, an independent
float64 NumPy transcription of the ERRATA formulas, and hand-computed agent steps of the environment."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import load_vectors
from env_support import ENV, PARAMS, custom_params, key, reset, step

from quadjax.env import reward as qreward
from quadjax.sim import lidar as qlidar

DEFAULT = qreward.RewardParams()

# --------------------------------------------------------------------------------------------------------
# NumPy transcription of ERRATA "Reward" (float64)
# --------------------------------------------------------------------------------------------------------
ELEVATION_DEG = np.linspace(-90.0, 90.0, 15)
AZIMUTH_DEG = -180.0 + 24.0 * np.arange(15)


def np_beta() -> np.ndarray:
    """beta = (1 - |elevation|/90)(1 - |azimuth|/180) + 0.05, rows = elevations, columns = azimuths."""
    el = np.abs(ELEVATION_DEG)[:, None]
    az = np.abs(AZIMUTH_DEG)[None, :]
    return (1.0 - el / 90.0) * (1.0 - az / 180.0) + 0.05


def np_r_ca(closeness: np.ndarray, gamma_c=12.5, gamma_ca=20.0, eps_c=0.05) -> float:
    """col = -gamma_ca sum((beta / (gamma_c max(1 - c, eps_c)^2))^2) / sum(beta); r_ca = -2 ln(1 - col)."""
    beta = np_beta()
    col = -gamma_ca * np.sum((beta / (gamma_c * np.maximum(1.0 - closeness, eps_c) ** 2)) ** 2) / np.sum(beta)
    return float(-2.0 * np.log(1.0 - col))


def np_r_pf(d: float, d_pf=0.1) -> float:
    """r_pf = min(-ln d, -ln d_pf) / (-ln d_pf)."""
    return float(min(-np.log(d), -np.log(d_pf)) / -np.log(d_pf)) if d > 0 else 1.0


def np_step_reward(d: float, closeness: np.ndarray, collided: bool, lam=0.5, r_collision=-1000.0) -> float:
    return lam * np_r_pf(d) + (1.0 - lam) * np_r_ca(closeness) + (r_collision if collided else 0.0)


R_CA_CLEAR = np_r_ca(np.zeros((15, 15)))  # nothing in range

r_ca_jit = jax.jit(qreward.collision_avoidance)
r_pf_jit = jax.jit(qreward.path_following)
step_reward_jit = jax.jit(qreward.step_reward)


# --------------------------------------------------------------------------------------------------------
# Terms
# --------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def vectors() -> dict:
    return load_vectors("reward.json")


def test_vector_grid_is_the_lidar_grid(vectors):
    el, az = qlidar.ray_angles_deg()
    np.testing.assert_allclose(vectors["elevation_deg"], el, atol=1e-9)
    np.testing.assert_allclose(vectors["azimuth_deg"], az, atol=1e-9)
    np.testing.assert_allclose(el, ELEVATION_DEG)
    np.testing.assert_allclose(az, AZIMUTH_DEG)


def test_collision_avoidance_matches_vectors(vectors):
    for i, case in enumerate(vectors["collision_avoidance"]):
        c = np.asarray(case["closeness"])
        # The vectors list closeness rounded to 6 decimals; r_ca was computed before rounding.
        np.testing.assert_allclose(np_r_ca(c), case["r_ca"], rtol=1e-5, err_msg=f"numpy case {i}")
        got = float(r_ca_jit(jnp.asarray(c, jnp.float32), DEFAULT))
        np.testing.assert_allclose(got, case["r_ca"], rtol=2e-5, err_msg=f"quadjax case {i}")


def test_path_following_matches_vectors(vectors):
    for case in vectors["path_following"]:
        d = case["distance_m"]
        np.testing.assert_allclose(np_r_pf(d), case["r_pf"], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(float(r_pf_jit(jnp.float32(d), DEFAULT)), case["r_pf"], rtol=1e-5, atol=1e-6)


def test_no_obstacle_in_range_hand_computed():
    """With c = 0 everywhere: r_ca = -2 ln(1 + 20 sum((beta/12.5)^2) / sum(beta)), about -0.1146."""
    beta = np_beta()
    expected = -2.0 * np.log(1.0 + 20.0 * np.sum((beta / 12.5) ** 2) / np.sum(beta))
    assert expected == pytest.approx(-0.11456876084806562, rel=1e-12)
    assert R_CA_CLEAR == pytest.approx(expected, rel=1e-12)
    assert float(r_ca_jit(jnp.zeros((15, 15)), DEFAULT)) == pytest.approx(expected, rel=1e-6)
    # Sector weights: 0.05 at the poles, largest just beside straight ahead (azimuth +-12 deg).
    assert beta.min() == pytest.approx(0.05) and beta.max() == pytest.approx(1.0 - 12.0 / 180.0 + 0.05)
    np.testing.assert_allclose(np.asarray(qreward.sector_weights(DEFAULT)), beta, rtol=1e-6)


@pytest.mark.parametrize(
    "d, expected",
    [(0.0, 1.0), (1e-30, 1.0), (0.05, 1.0), (0.1, 1.0), (0.2, np.log(5) / np.log(10)), (1.0, 0.0),
     (2.0, -np.log10(2.0)), (10.0, -1.0), (100.0, -2.0)],
)
def test_path_following_hand_computed(d, expected):
    assert np_r_pf(d) == pytest.approx(expected, abs=1e-12)
    got = float(r_pf_jit(jnp.float32(d), DEFAULT))
    assert np.isfinite(got) and got == pytest.approx(expected, abs=2e-6)


def test_collision_avoidance_matches_numpy_on_random_grids():
    rng = np.random.default_rng(0)
    grids = [rng.uniform(0, 1, (15, 15)), np.ones((15, 15)), np.full((15, 15), 0.95)]
    for density in (0.05, 0.2, 0.5):
        grids.append(np.where(rng.uniform(size=(15, 15)) < density, rng.uniform(0, 1, (15, 15)), 0.0))
    for c in grids:
        c = c.astype(np.float32)
        assert float(r_ca_jit(jnp.asarray(c), DEFAULT)) == pytest.approx(np_r_ca(c.astype(np.float64)), rel=2e-5)


def test_collision_avoidance_prefers_obstacles_behind_and_far():
    front, back = np.zeros((15, 15)), np.zeros((15, 15))
    front[6:9, 6:9] = 0.8  # around azimuth 0, elevation 0
    back[6:9, 0:2] = 0.8  # azimuth -180, -156
    r_front, r_back = float(r_ca_jit(jnp.asarray(front), DEFAULT)), float(r_ca_jit(jnp.asarray(back), DEFAULT))
    assert r_front < r_back < R_CA_CLEAR + 1e-6
    near = front * 1.2  # closer (0.96: past the eps_c floor 0.95)
    assert float(r_ca_jit(jnp.asarray(near), DEFAULT)) < r_front
    # eps_c floors (1 - c): closeness 0.95 and 1.0 give the same penalty.
    assert float(r_ca_jit(jnp.full((15, 15), 0.95), DEFAULT)) == pytest.approx(
        float(r_ca_jit(jnp.ones((15, 15)), DEFAULT)), rel=1e-6
    )


@pytest.mark.parametrize("lam", [0.0, 0.25, 0.5, 1.0])
@pytest.mark.parametrize("collided", [False, True])
def test_step_reward_combination(lam, collided):
    rng = np.random.default_rng(1)
    c = np.where(rng.uniform(size=(15, 15)) < 0.2, rng.uniform(0, 1, (15, 15)), 0.0).astype(np.float32)
    params = qreward.RewardParams.create(weight_lambda=lam)
    r_ca = r_ca_jit(jnp.asarray(c), params)
    got = float(step_reward_jit(jnp.float32(0.7), r_ca, jnp.asarray(collided), params))
    want = np_step_reward(0.7, c.astype(np.float64), collided, lam=lam)
    assert got == pytest.approx(want, rel=2e-5, abs=2e-5)


def test_reward_params_validation():
    with pytest.raises(ValueError, match="weight_lambda"):
        qreward.RewardParams.create(weight_lambda=1.5)
    with pytest.raises(ValueError, match="d_pf_m"):
        qreward.RewardParams.create(d_pf_m=0.0)
    with pytest.raises(ValueError, match="r_collision"):
        qreward.RewardParams.create(r_collision=10.0)
    assert (DEFAULT.weight_lambda, DEFAULT.d_pf_m, DEFAULT.eps_c, DEFAULT.eps_ca) == (0.5, 0.1, 0.05, 0.05)
    assert (DEFAULT.gamma_c, DEFAULT.gamma_ca, DEFAULT.gamma_v_deg, DEFAULT.gamma_h_deg) == (12.5, 20.0, 180.0, 360.0)
    assert (DEFAULT.r_collision, DEFAULT.r_min) == (-1000.0, -20000.0)
    assert PARAMS["beginner"].max_sim_steps == 60_000


# --------------------------------------------------------------------------------------------------------
# The agent-step reward in the environment: mean of 10 per-sim-step rewards (ERRATA)
# --------------------------------------------------------------------------------------------------------
STRAIGHT = [[0.0, 0.0, 0.0], [20.0, 0.0, 0.0], [40.0, 0.0, 0.0]]
ZERO = jnp.zeros(2, jnp.float32)


def _at(state, position, u: float, lidar=None):
    """The state moved to ``position`` at rest (closest point u on the straight path), with a chosen scan."""
    quad = state.quad.at[0:3].set(jnp.asarray(position, jnp.float32)).at[3:].set(0.0)
    lidar = jnp.zeros((15, 15), jnp.float32) if lidar is None else jnp.asarray(lidar, jnp.float32)
    u = jnp.asarray(u, jnp.float32)
    return state.replace(quad=quad, u_path=u, u_follow=u, lidar=lidar)


def test_on_path_reward_is_the_mean_of_sim_step_rewards():
    """On the path at rest (d < 0.1 m for 0.1 s): 10 sim steps of 0.5 * 1 + 0.5 * r_ca, mean = that value."""
    params = PARAMS["beginner"]
    _, state = reset(key(0), params)
    _, _, reward, terminated, _, _ = step(key(1), state, ZERO, params)
    assert not bool(terminated)
    assert float(reward) == pytest.approx(0.5 * 1.0 + 0.5 * R_CA_CLEAR, abs=1e-5)  # 0.44272, not 10x that


def test_off_path_reward_uses_distance_to_the_original_path():
    params = custom_params(STRAIGHT)
    _, state = reset(key(2), params)
    state = _at(state, [0.0, 4.0, 0.0], 0.0)
    _, new_state, reward, *_ = step(key(3), state, ZERO, params)
    moved = float(jnp.linalg.norm(new_state.quad[0:3] - jnp.asarray([0.0, 4.0, 0.0])))
    assert moved < 0.03  # at rest: the distance stays ~4 m for the whole agent step
    want = np_step_reward(4.0, np.zeros((15, 15)), False)  # 0.5 (-0.602) + 0.5 (-0.115) = -0.358
    assert float(reward) == pytest.approx(want, abs=3e-3)


def test_collision_avoidance_uses_the_scan_the_action_was_taken_on(vectors):
    params = custom_params(STRAIGHT)
    _, state = reset(key(4), params)
    for case in vectors["collision_avoidance"][3:6]:
        s = _at(state, [0.0, 0.0, 0.0], 0.0, lidar=case["closeness"])
        _, _, reward, terminated, *_ = step(key(5), s, ZERO, params)
        assert not bool(terminated)
        assert float(reward) == pytest.approx(0.5 * 1.0 + 0.5 * case["r_ca"], rel=1e-4)


def test_collision_penalty_is_applied_once_and_ends_the_step():
    """Collision on the first sim step: only that step counts, r = (0.5 r_pf + 0.5 r_ca - 1000) / 10."""
    params = custom_params(STRAIGHT, [[10.0, 0.0, 0.0]], [3.0])
    _, state = reset(key(6), params)
    state = _at(state, [6.5, 0.0, 0.0], 6.5)  # clearance 0.5 m <= safety radius 1 m
    _, new_state, reward, terminated, truncated, info = step(key(7), state, ZERO, params)
    assert bool(terminated) and not bool(truncated) and bool(info["collision"])
    assert int(info["sim_steps"]) == 1
    want = np_step_reward(0.0, np.zeros((15, 15)), True) / 10.0  # -99.9557
    assert float(reward) == pytest.approx(want, abs=1e-4)
    assert float(info["episode_return"]) == pytest.approx(want, abs=1e-4)


def test_reward_overrides_reach_the_environment():
    params = custom_params(STRAIGHT, [[10.0, 0.0, 0.0]], [3.0], reward={"weight_lambda": 0.25, "r_collision": -500.0})
    _, state = reset(key(8), params)
    _, _, reward, *_ = step(key(9), _at(state, [0.0, 0.0, 0.0], 0.0), ZERO, params)
    assert float(reward) == pytest.approx(0.25 * 1.0 + 0.75 * R_CA_CLEAR, abs=1e-5)
    _, _, reward, terminated, *_ = step(key(9), _at(state, [6.5, 0.0, 0.0], 6.5), ZERO, params)
    assert bool(terminated)
    assert float(reward) == pytest.approx((0.25 + 0.75 * R_CA_CLEAR - 500.0) / 10.0, abs=1e-4)



# --------------------------------------------------------------------------------------------------------
# The needless-offset term (not in the thesis; off by default)
# --------------------------------------------------------------------------------------------------------
def np_clearance(u: float, centers, radii, safety: float, lookahead: float, samples: int = 6) -> float:
    """Brute force on the 40 m straight path along x: min over x in u + [0, lookahead] (clipped to the path's end)
    of |q - c| - r - safety."""
    xs = np.minimum(np.linspace(u, u + lookahead, samples), 40.0)
    q = np.stack([xs, np.zeros_like(xs), np.zeros_like(xs)], 1)
    c, r = np.asarray(centers, float), np.asarray(radii, float)
    return float((np.linalg.norm(q[:, None] - c[None], axis=-1) - r[None] - safety).min())


def test_path_clearance_matches_a_brute_force_on_a_straight_path():
    params = custom_params(STRAIGHT, [[20.0, 3.0, 0.0], [40.0, -1.0, 2.0]], [2.0, 4.0])
    world = reset(key(10), params)[1].world
    for u in (0.0, 5.0, 12.0, 30.0):
        got = float(qreward.path_clearance(world.path, jnp.float32(u), world.centers, world.radii, world.mask,
                                           1.0, 15.0))
        assert got == pytest.approx(np_clearance(u, [[20.0, 3.0, 0.0], [40.0, -1.0, 2.0]], [2.0, 4.0], 1.0, 15.0),
                                    abs=1e-3)


@pytest.mark.parametrize("error, clearance, want", [
    (0.5, 10.0, 0.0),  # within off_path_free_m: free
    (4.0, 10.0, -0.2 * 3.0),  # clear path: charged linearly beyond 1 m
    (4.0, 0.2, 0.0),  # a sphere within clear_margin_lo_m of the safety radius: free
    (4.0, 1.25, -0.2 * 3.0 * 0.5),  # halfway between the margins
])
def test_needless_offset_penalty_hand_computed(error, clearance, want):
    params = qreward.RewardParams(off_path_per_m=0.2)
    got = float(qreward.needless_offset_penalty(jnp.float32(error), jnp.float32(clearance), params))
    assert got == pytest.approx(want, abs=1e-6)


@pytest.mark.parametrize("error, want", [(2.0, -0.5 * 1.7), (4.3, -0.5 * 4.0), (20.0, -0.5 * 4.0)])
def test_needless_offset_penalty_is_capped(error, want):
    """off_path_cap_m = 4: the charged distance beyond the 0.3 m free band stops growing at 4 m."""
    params = qreward.RewardParams(off_path_per_m=0.5, off_path_free_m=0.3, off_path_cap_m=4.0)
    got = float(qreward.needless_offset_penalty(jnp.float32(error), jnp.float32(10.0), params))
    assert got == pytest.approx(want, abs=1e-5)
    with pytest.raises(ValueError, match="off_path_cap_m"):
        qreward.RewardParams.create(off_path_per_m=0.5, off_path_cap_m=0.0)


def test_needless_offset_charges_distance_only_where_the_path_is_clear():
    """4 m off a straight path at rest for one agent step: the agent-step reward drops by off_path_per_m * 3 m where
    the path is clear and not at all where a sphere sits on the path ahead."""
    step_charged = jax.jit(ENV.step)  # off_path_per_m is static: its own program
    on = {"off_path_per_m": 0.2}
    clear = custom_params(STRAIGHT, reward=on)
    blocked = custom_params(STRAIGHT, [[10.0, 0.0, 0.0]], [3.0], reward=on)
    want = np_step_reward(4.0, np.zeros((15, 15)), False)
    for params, extra in ((clear, -0.2 * 3.0), (blocked, 0.0)):
        _, state = reset(key(11), params)
        state = _at(state, [0.0, 4.0, 0.0], 0.0)
        _, _, reward, *_ = step_charged(key(12), state, ZERO, params)
        r_ca = qreward.collision_avoidance(state.lidar, params.reward)
        base = want + 0.5 * (float(r_ca) - np_r_ca(np.zeros((15, 15))))
        assert float(reward) == pytest.approx(base + extra, abs=5e-3)


def np_way_back_clearance(position, u: float, centers, radii, safety: float, lookahead: float,
                          samples: int = 6) -> float:
    """The straight path's clearance (`np_clearance`) and that of the points p + i (q0 - p) / (samples - 1),
    i = 0..samples - 2, of the segment from the quadcopter p to its closest path point q0 = (u, 0, 0)."""
    p, q0 = np.asarray(position, float), np.array([u, 0.0, 0.0])
    q = p[None] + np.linspace(0.0, 1.0, samples)[:-1, None] * (q0 - p)[None]
    c, r = np.asarray(centers, float), np.asarray(radii, float)
    way_back = float((np.linalg.norm(q[:, None] - c[None], axis=-1) - r[None] - safety).min())
    return min(way_back, np_clearance(u, centers, radii, safety, lookahead, samples))


@pytest.mark.parametrize("position, u", [([10.0, 8.0, 0.0], 10.0), ([3.0, -6.0, 4.0], 3.0), ([30.0, 2.0, 0.0], 30.0)])
def test_way_back_clearance_matches_a_numpy_transcription(position, u):
    centers, radii = [[10.0, 5.0, 0.0], [20.0, 3.0, 0.0], [3.0, -4.0, 3.0]], [1.0, 2.0, 0.5]
    params = custom_params(STRAIGHT, centers, radii)
    world = reset(key(10), params)[1].world
    got = float(qreward.path_clearance(world.path, jnp.float32(u), world.centers, world.radii, world.mask, 1.0, 15.0,
                                       jnp.asarray(position, jnp.float32)))
    assert got == pytest.approx(np_way_back_clearance(position, u, centers, radii, 1.0, 15.0), abs=1e-3)


def test_needless_offset_with_the_way_back_is_free_behind_a_sphere():
    """8 m off a straight path with a sphere between the quadcopter and the path (the path itself clear): charged
    off_path_per_m * 7 m per simulation step without clear_way_back, nothing with it."""
    step_charged = jax.jit(ENV.step)
    want = np_step_reward(8.0, np.zeros((15, 15)), False)
    for way_back, extra in ((False, -0.2 * 7.0), (True, 0.0)):
        params = custom_params(STRAIGHT, [[0.0, 5.0, 0.0]], [1.0],
                               reward={"off_path_per_m": 0.2, "clear_way_back": way_back})
        _, state = reset(key(11), params)
        state = _at(state, [0.0, 8.0, 0.0], 0.0)
        _, _, reward, *_ = step_charged(key(12), state, ZERO, params)
        assert float(reward) == pytest.approx(want + extra, abs=5e-3)


def test_needless_offset_is_off_by_default_and_its_margins_are_checked():
    assert qreward.RewardParams().off_path_per_m == 0.0
    with pytest.raises(ValueError, match="clear_margin_hi_m"):
        qreward.RewardParams.create(off_path_per_m=0.1, clear_margin_lo_m=2.0, clear_margin_hi_m=1.0)
