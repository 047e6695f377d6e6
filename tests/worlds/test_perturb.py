"""Robustness perturbations (quadjax.worlds.perturb): each against an independent expectation.

LiDAR noise statistics over many scans, the OU gust's stationary spread and correlation, a constant wind's
terminal velocity against the drag balance, a scaled model against Newton's second law, moving spheres'
positions after n steps and a collision with a moving sphere at the step a brute-force check predicts; bad
ranges give one-line errors. One jitted rollout serves every env-level test (perturbations are values).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import quadjax.env as qenv
from quadjax.sim import dynamics
from quadjax.sim.params import QuadParams
from quadjax.worlds import perturb
from quadjax.worlds import scenarios as qscen

WORLD = qscen.fixed_spec([[0, 0, 0], [40, 0.1, 0], [80, 0, 0]], [[14.0, 0.0, 0.0]], [3.0], obstacle_capacity=16,
                         name="one sphere on the path")
ENV = qenv.make(WORLD, perturb={})
N_ENVS, N_STEPS = 8, 40


@jax.jit
def _jit_rollout(params, key, velocity, set_velocity):
    obs, state = jax.vmap(ENV.reset_env, in_axes=(0, None))(jax.random.split(key, N_ENVS), params)
    p = state.perturb  # optionally the spheres' velocities set by the test instead of drawn
    state = state.replace(perturb=p.replace(velocity=jnp.where(set_velocity, velocity, p.velocity)))
    step = jax.vmap(ENV.step_env, in_axes=(0, 0, 0, None))

    def body(carry, k):
        state, done = carry
        obs, new, _, term, trunc, info = step(jax.random.split(k, N_ENVS), state, jnp.zeros((N_ENVS, 2)), params)
        new = jax.tree.map(lambda a, b: jnp.where(done.reshape((-1,) + (1,) * (a.ndim - 1)), a, b), state, new)
        out = (new.quad[:, 0:3], new.world.centers[:, 0], obs["lidar"], info["collision"] & ~done, new.sim_step)
        return (new, done | term | trunc), out

    (_, _), out = jax.lax.scan(body, (state, jnp.zeros(N_ENVS, bool)), jax.random.split(key, N_STEPS))
    return state, out


def _rollout(params, key, velocity=None):
    """Zero action for N_STEPS agent steps (no auto-reset): the initial state and, per step, positions,
    sphere centres, scans, new collisions and simulation steps. ``velocity`` (N_ENVS, 1, 3) replaces the
    spheres' drawn velocities."""
    set_velocity = velocity is not None
    velocity = jnp.zeros((N_ENVS, 1, 3)) if velocity is None else jnp.asarray(velocity, jnp.float32)
    return _jit_rollout(params, key, velocity, set_velocity)


def _params(**ranges):
    return ENV.default_params.replace(perturb=perturb.Perturbations.create(**ranges))


def test_lidar_noise_dropout_and_false_returns_have_the_requested_statistics():
    state = perturb.PerturbState(
        lidar_noise_m=jnp.float32(0.3), lidar_noise_frac=jnp.float32(0.02), lidar_dropout=jnp.float32(0.1),
        lidar_false_return=jnp.float32(0.05), wind=jnp.zeros(3), gust=jnp.zeros(3), gust_mps=jnp.float32(0.0),
        quad=QuadParams(), base_centers=jnp.zeros((1, 3)), velocity=jnp.zeros((1, 3)), sway=jnp.zeros((1, 3)),
    )
    true = jnp.full((15, 15), 10.0).at[:, :5].set(jnp.inf)  # 150 rays hit at 10 m, 75 see nothing
    keys = jax.random.split(jax.random.PRNGKey(0), 4000)
    d = np.asarray(jax.vmap(lambda k: perturb.corrupt_distances(k, true, state, 25.0))(keys))
    hits, misses = d[:, :, 5:].ravel(), d[:, :, :5].ravel()
    # a ray is dropped (inf) with p = 0.1, then independently gets a false return (uniform in (0, 25), kept
    # where nearer) with p = 0.05: a hit ray stays empty with p = 0.1 * 0.95; a miss returns a fake with 0.05;
    # the rest of the hits are N(10, 0.3 + 0.02 * 10 = 0.5)
    assert np.mean(np.isinf(hits)) == pytest.approx(0.1 * 0.95, abs=0.004)
    assert np.mean(np.isfinite(misses)) == pytest.approx(0.05, abs=0.004)
    fake = misses[np.isfinite(misses)]
    assert 0.0 <= fake.min() and fake.max() <= 25.0 and np.mean(fake) == pytest.approx(12.5, abs=0.6)
    noise_only = state.replace(lidar_dropout=jnp.float32(0.0), lidar_false_return=jnp.float32(0.0))
    d = np.asarray(jax.vmap(lambda k: perturb.corrupt_distances(k, true, noise_only, 25.0))(keys[:1000]))
    returned = d[:, :, 5:].ravel()
    assert np.mean(returned) == pytest.approx(10.0, abs=0.005) and np.std(returned) == pytest.approx(0.5, rel=0.01)
    assert np.all(np.isinf(d[:, :, :5]))  # noise never creates a hit


def test_gust_is_an_ornstein_uhlenbeck_process_with_its_stationary_spread_and_correlation():
    sigma, tau, dt = 1.5, 2.0, 0.01

    def run(key):
        def body(g, k):
            g = perturb.gust_step(k, g, jnp.float32(sigma), dt, tau)
            return g, g
        g0 = sigma * jax.random.normal(key, (3,))
        return jax.lax.scan(body, g0, jax.random.split(key, 3000))[1]

    g = np.asarray(jax.jit(jax.vmap(run))(jax.random.split(jax.random.PRNGKey(1), 200)))  # (200, 3000, 3)
    assert np.std(g) == pytest.approx(sigma, rel=0.03)
    lag = 100  # 1 s: correlation exp(-1 / 2)
    corr = np.mean(g[:, lag:] * g[:, :-lag]) / np.var(g)
    assert corr == pytest.approx(np.exp(-lag * dt / tau), abs=0.03)


def test_constant_wind_terminal_velocity_is_the_wind_by_the_drag_balance():
    """Hover thrust, level attitude, wind (2, -1, 0): the linear drag D (v - w) is the only horizontal force,
    so the velocity relaxes to the wind with time constant m / D (1.34 s) and stays there."""
    quad = QuadParams()
    hover = jnp.full(4, quad.mass_kg * quad.gravity_mps2 / 4)
    wind = jnp.asarray([2.0, -1.0, 0.0])

    def body(s, _):
        s = dynamics.rk4_step(s, hover, quad, quad.dt_s, wind)
        return s, s[6:9]

    _, v = jax.lax.scan(body, jnp.zeros(12), None, length=3000)
    v = np.asarray(v)
    np.testing.assert_allclose(v[-1], [2.0, -1.0, 0.0], atol=1e-4)
    tc = quad.mass_kg / quad.linear_drag[0]
    np.testing.assert_allclose(v[int(round(tc / quad.dt_s)) - 1, 0], 2.0 * (1 - np.exp(-1.0)), rtol=0.01)
    still = np.asarray(dynamics.derivative(jnp.zeros(12), hover, quad, None))
    np.testing.assert_array_equal(still, np.asarray(dynamics.derivative(jnp.zeros(12), hover, quad)))


def test_vertical_wind_is_drawn_in_its_signed_range_on_its_own_stream():
    """``wind_vertical_mps`` (off by default) sets the mean wind's z component; the horizontal draw is unchanged."""
    quad, centers = QuadParams(), jnp.zeros((4, 3))
    path = qscen.generate_world(jax.random.PRNGKey(0), qscen.named_spec("beginner")).path
    keys = jax.random.split(jax.random.PRNGKey(1), 256)

    def winds(**ranges):
        p = perturb.Perturbations.create(wind_mps=(1.0, 3.0), **ranges)
        return np.asarray(jax.vmap(lambda k: perturb.sample(k, p, quad, centers, path, jnp.float32(0.0)).wind)(keys))

    off, up = winds(), winds(wind_vertical_mps=(-2.0, 3.0))
    assert np.all(off[:, 2] == 0.0)
    np.testing.assert_array_equal(off[:, 0:2], up[:, 0:2])
    assert up[:, 2].min() >= -2.0 and up[:, 2].max() <= 3.0 and up[:, 2].std() > 1.0
    assert perturb.Perturbations().wind_vertical_mps == (0.0, 0.0)


def test_model_mismatch_scales_the_true_model_and_newton_holds():
    quad = QuadParams()
    true = perturb.scaled_quad(quad, jnp.float32(2.0), jnp.float32(1.5), jnp.float32(0.5), jnp.float32(0.8))
    assert float(true.mass_kg) == pytest.approx(1.0) and float(true.thrust_max_n) == pytest.approx(4.8)
    np.testing.assert_allclose(np.asarray(true.inertia_kgm2), 1.5 * np.asarray(quad.inertia_kgm2), rtol=1e-6)
    np.testing.assert_allclose(np.asarray(true.linear_drag), 0.5 * np.asarray(quad.linear_drag), rtol=1e-6)
    hover = jnp.full(4, quad.mass_kg * quad.gravity_mps2 / 4)  # what the nominal model hovers with
    acc = np.asarray(dynamics.derivative(jnp.zeros(12), hover, true))[8]
    assert acc == pytest.approx(-quad.gravity_mps2 / 2, rel=1e-5)  # (m g - 2 m g) / (2 m)


def test_moving_spheres_are_where_their_motion_puts_them_and_collisions_use_the_current_position():
    params = _params(sphere_sway_m=(1.0, 1.0), sphere_sway_period_s=4.0)
    # four spheres come at the quadcopter (from ahead, at an angle), four pass by or move away
    velocity = np.asarray([[-3, 0, 0], [-3, 0.5, 0], [-2.5, 0, 1], [-3, -0.5, -0.5],
                           [0, 3, 0], [3, 0, 0], [0, 0, -3], [1, 2, 2]], np.float32)[:, None]
    state0, (pos, centers, lidar, collided, sim_steps) = _rollout(params, jax.random.PRNGKey(3), velocity)
    p = state0.perturb
    t = np.asarray(sim_steps, np.float64) * 0.01  # (N_STEPS, N_ENVS) the time each recorded state is at
    base, v, s = (np.asarray(x[:, 0], np.float64) for x in (p.base_centers, p.velocity, p.sway))
    expect = base[None] + v[None] * t[..., None] + s[None] * np.sin(2 * np.pi * t / 4.0)[..., None]
    np.testing.assert_allclose(np.asarray(centers), expect, atol=2e-4)
    np.testing.assert_allclose(np.linalg.norm(s, axis=-1), 1.0, rtol=1e-5)  # drawn: |sway| = 1 m
    # collision: at the recorded step the quadcopter is within r + 1 m of where the sphere is then, and it was
    # not at the end of the step before (brute force over the recorded positions)
    gap = np.linalg.norm(np.asarray(pos) - expect, axis=-1) - 3.0
    collided = np.asarray(collided)
    assert collided[:, :4].any(axis=0).all() and not collided[:, 4:].any()
    for e in range(N_ENVS):
        hits = np.flatnonzero(collided[:, e])
        first_close = np.flatnonzero(gap[:, e] <= 1.0 + 1e-3)
        if hits.size:
            assert hits[0] == first_close[0]
        else:
            assert first_close.size == 0


def test_a_static_sphere_stays_and_is_not_reached_in_time_while_moving_ones_are_hit():
    static = _params()
    _, (pos_s, centers_s, _, hit_s, _) = _rollout(static, jax.random.PRNGKey(4))
    np.testing.assert_array_equal(np.asarray(centers_s), np.broadcast_to([14.0, 0.0, 0.0], centers_s.shape))
    assert not np.asarray(hit_s).any()  # 40 agent steps: the quadcopter is still short of the sphere
    moving = static.replace(perturb=static.perturb.replace(sphere_speed_mps=(3.0, 3.0)))
    state0, out = _rollout(moving, jax.random.PRNGKey(4))
    np.testing.assert_allclose(np.linalg.norm(np.asarray(state0.perturb.velocity), axis=-1), 3.0, rtol=1e-5)
    hit = np.asarray(out[3]).any(axis=0)
    assert 0 < hit.sum() < N_ENVS  # a random direction brings some spheres into the quadcopter, not all


def test_crossing_spheres_cross_the_path_where_the_world_put_them_when_the_quadcopter_arrives():
    params = _params(sphere_cross_mps=(2.0, 2.0), sphere_cross_eta_mps=2.5)
    state0, (_, centers, _, _, sim_steps) = _rollout(params, jax.random.PRNGKey(7))
    p = state0.perturb
    base, v = np.asarray(p.base_centers[:, 0], np.float64), np.asarray(p.velocity[:, 0], np.float64)
    # independent expectation: through three equally spaced waypoints the path is the parabola
    # y = 0.1 (1 - ((x - 40) / 40)^2), nearly straight; the sphere sits on it at x = 14 m, and a quadcopter at the
    # progress of 2.5 m/s (sphere_cross_eta_mps) from its start reaches x = 14 m after (14 - u0) / 2.5 s
    np.testing.assert_allclose(np.linalg.norm(v, axis=-1), 2.0, rtol=1e-5)
    tangent = np.array([1.0, 0.2 * (40.0 - 14.0) / 1600.0, 0.0])
    np.testing.assert_allclose(v @ (tangent / np.linalg.norm(tangent)), 0.0, atol=2e-4)  # across the path
    t_arrive = (14.0 - np.asarray(state0.u_path, np.float64)) / 2.5
    np.testing.assert_allclose(base + v * t_arrive[:, None], np.broadcast_to([14.0, 0.0, 0.0], base.shape),
                               atol=0.05)
    np.testing.assert_allclose(np.linalg.norm(base[:, 1:], axis=-1), 2.0 * t_arrive, rtol=1e-2)  # starts aside
    assert len({tuple(np.round(d, 3)) for d in v}) == N_ENVS  # a random direction per episode
    t = np.asarray(sim_steps, np.float64) * 0.01
    np.testing.assert_allclose(np.asarray(centers), base[None] + v[None] * t[..., None], atol=2e-4)
    # nothing of it when the range is off: the drawn spheres stay where the world put them
    state_off, _ = _rollout(_params(), jax.random.PRNGKey(7))
    np.testing.assert_allclose(np.asarray(state0.world.centers[:, 0]), base, atol=1e-6)  # the reset shows them aside
    np.testing.assert_array_equal(np.asarray(state_off.perturb.base_centers[:, 0]),
                                  np.broadcast_to(np.float32([14.0, 0.0, 0.0]), base.shape))
    np.testing.assert_array_equal(np.asarray(state_off.perturb.velocity), 0.0)


def test_wind_pushes_and_lidar_noise_shows_in_the_scan():
    calm = _rollout(_params(), jax.random.PRNGKey(5))[1]
    windy = _rollout(_params(wind_mps=(4.0, 4.0)), jax.random.PRNGKey(5))[1]
    off = np.linalg.norm(np.asarray(windy[0])[:, :, 1:] - np.asarray(calm[0])[:, :, 1:], axis=-1)
    assert off.max() > 0.2  # blown sideways (the controller fights back)
    noisy = _rollout(_params(lidar_noise_m=(1.0, 1.0)), jax.random.PRNGKey(5))[1]
    seen = np.asarray(calm[2]) > 0
    diff = np.abs(np.asarray(noisy[2]) - np.asarray(calm[2]))[seen]
    assert diff.size and np.mean(diff) > 0.01 and np.all(np.asarray(noisy[2])[~seen] == 0)


def test_perturbations_off_change_nothing_and_none_is_the_default():
    assert qenv.make_params("intermediate").perturb is None
    state0, out = _rollout(_params(), jax.random.PRNGKey(6))
    plain = qenv.make(WORLD)
    # jitted: one small program instead of the reset's few hundred operations dispatched (and compiled) one by one
    obs, state = jax.jit(jax.vmap(plain.reset_env, in_axes=(0, None)))(
        jax.random.split(jax.random.PRNGKey(6), N_ENVS), plain.default_params)
    np.testing.assert_array_equal(np.asarray(state.quad), np.asarray(state0.quad))  # the same worlds and starts
    # the scan goes through the noise path (zero noise): the same to float32 rounding
    np.testing.assert_allclose(np.asarray(state.lidar), np.asarray(state0.lidar), atol=1e-6)


@pytest.mark.parametrize("ranges, word", [
    ({"lidar_noise_m": (-0.1, 0.2)}, "lidar_noise_m"),
    ({"lidar_dropout": (0.0, 1.5)}, "lidar_dropout"),
    ({"wind_mps": (3.0, 1.0)}, "low must be <= high"),
    ({"mass_scale": (0.0, 1.0)}, "mass_scale"),
    ({"gust_tau_s": 0.0}, "gust_tau_s"),
    ({"sphere_cross_eta_mps": -1.0}, "sphere_cross_eta_mps"),
    ({"wind": 3.0}, "unknown perturbation"),
    ({"wind_vertical_mps": (-2000.0, 0.0)}, "wind_vertical_mps"),
    ({"wind_vertical_mps": (1.0, -1.0)}, "low must be <= high"),
])
def test_bad_perturbation_ranges_are_one_line_errors(ranges, word):
    with pytest.raises(ValueError, match=word) as err:
        qenv.make_params("intermediate", perturb=ranges)
    assert "\n" not in str(err.value)


# ---------------------------------------------------------------------------------------------------------
# the robustness suite (evaluate.py --suite robustness)
# ---------------------------------------------------------------------------------------------------------
def test_robustness_suite_rows_levels_and_figure(tmp_path):
    from quadjax.evaluation import robustness

    rows = robustness.rows()
    first = len(robustness.WORLDS) * (1 + sum(len(v) - 1 for v in robustness.LEVELS.values()))
    added = sum(len(v) for kinds in robustness.ADDED.values() for v in kinds.values()) + 1  # + beginner/off
    assert len(rows) == first + added and len({r[0] for r in rows}) == len(rows)
    assert all(len(v) >= 4 and v[0] == 0.0 for v in robustness.LEVELS.values())  # off to severe
    # the first version's rows keep their places (their seeds); the added ones follow, named world/kind=level
    assert [r[0] for r in rows[:3]] == ["intermediate/off", "intermediate/lidar_noise=0.25",
                                        "intermediate/lidar_noise=0.5"]
    assert [r[0] for r in rows[first:first + 5]] == ["beginner/off"] + [f"beginner/wind={w}" for w in (2, 4, 6, 8)]
    names = {r[0] for r in rows}
    assert {f"{w}/wind={v}" for w in ("intermediate", "expert") for v in (2, 4, 6, 8)} <= names
    assert {"intermediate/mismatch=0.3", "expert/mismatch=0.3"} <= names
    assert robustness.world_levels("beginner") == {"wind": (0.0, 2.0, 4.0, 6.0, 8.0)}
    assert robustness.perturbation("wind", 8.0).gust_mps == (4.0, 4.0)  # turbulence grows with the mean
    assert robustness.row_perturbation("off", 0.0) == perturb.Perturbations()
    mismatch = robustness.perturbation("mismatch", 0.2)
    assert mismatch.mass_scale == (0.8, 1.2) and mismatch.thrust_scale == (0.8, 1.2)
    assert robustness.perturbation("wind", 2.0).gust_mps == (1.0, 1.0)
    with pytest.raises(ValueError, match="unknown robustness kind"):
        robustness.perturbation("rain", 1.0)
    fake = [{"scenario": name, "success_rate": 1.0 - level / 4} for name, _, level, _ in rows]
    robustness.plot({"a": fake, "b": [{**r, "success_rate": 0.5} for r in fake]}, tmp_path / "r.png")
    assert (tmp_path / "r.png").read_bytes()[:4] == b"\x89PNG"


def test_evaluate_robustness_suite_end_to_end(tmp_path, capsys):
    import json

    from quadjax.cli import evaluate

    out = tmp_path / "r.json"
    rc = evaluate.main(["--suite", "robustness", "--policy", "zero", "--episodes", "2", "--only", "intermediate/off",
                        "--only", "intermediate/moving=2", "--json", str(out), "--plots", str(tmp_path)])
    assert rc == 0
    data = json.loads(out.read_text())
    assert data["suite"] == "robustness" and [r["scenario"] for r in data["rows"]] == [
        "intermediate/off", "intermediate/moving=2"]
    assert data["rows"][0]["collision_rate"] == 1.0  # the controller alone flies into the sphere on the path
    assert (tmp_path / "robustness.png").exists()


def test_example_sweep_vmaps_over_levels():
    """examples/robustness_sweep.py (one compiled, vmapped evaluation over sphere speeds): at speed 0 the
    controller alone always meets the sphere on the path, at 4 m/s it does not always."""
    import importlib.util

    from conftest import REPO_ROOT

    spec = importlib.util.spec_from_file_location("robustness_sweep", REPO_ROOT / "examples" / "robustness_sweep.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    swept = example.sweep("sphere_speed_mps", [0.0, 4.0], scenario=WORLD, policy="zero", episodes=6,
                          max_agent_steps=120)
    assert swept["collision"].shape == (2,)
    assert float(swept["collision"][0]) == 1.0 and float(swept["collision"][1]) < 1.0
