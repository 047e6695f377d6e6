"""Scenarios as data (thesis 3.5, ERRATA "Scenarios"): the named worlds, random obstacle placement and its
rejection rule, start noise, and custom worlds from arrays, dicts, JSON and YAML files."""

from __future__ import annotations

import json

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import yaml
from env_support import CAPACITY, params_for, reset, step

from quadjax.sim import path as qpath
from quadjax.worlds import scenarios as qscen

NUM_WORLDS = 64
RANDOM_SCENARIOS = ("train", "beginner", "beginner_off_path", "intermediate", "proficient", "expert")
SLOT0 = qscen.OBSTACLE_CAPACITY - qscen.RANDOM_SLOTS  # first random slot at the default capacity

# One compile per obstacle capacity: the spec is an argument.
generate_many = jax.jit(jax.vmap(qscen.generate_world, in_axes=(0, None)))
points_many = jax.jit(jax.vmap(jax.vmap(lambda path, u: qpath.evaluate(path, u)[0], in_axes=(None, 0))))


def worlds(spec: qscen.ScenarioSpec, seed: int = 0) -> qscen.World:
    return generate_many(jax.random.split(jax.random.key(seed), NUM_WORLDS), spec)


def path_points(world: qscen.World, fractions: np.ndarray) -> np.ndarray:
    """P(f L) for every world (NUM_WORLDS, len(f), 3)."""
    u = np.asarray(world.path.length)[:, None] * np.asarray(fractions)[None, :]
    return np.asarray(points_many(world.path, jnp.asarray(u, jnp.float32)), np.float64)


def active(spec_or_world, index: int | None = None):
    m = np.asarray(spec_or_world.mask)
    return m if index is None else m[index]


# --------------------------------------------------------------------------------------------------------
# The named scenarios, exactly as ERRATA's table
# --------------------------------------------------------------------------------------------------------
def test_scenario_names():
    for name in ("train", "beginner", "intermediate", "proficient", "expert", "helix", "dead_end", "vertical",
                 "horizontal"):
        assert name in qscen.SCENARIOS
    with pytest.raises(ValueError, match="unknown scenario"):
        qscen.named_spec("nightmare")


def _fixed(spec: qscen.ScenarioSpec):
    n = int(spec.num_waypoints)
    m = np.asarray(spec.mask)
    return (
        np.asarray(spec.waypoints, np.float64)[:n],
        np.asarray(spec.centers, np.float64)[m],
        np.asarray(spec.radii, np.float64)[m],
    )


@pytest.mark.parametrize("name, axis, middle", [("horizontal", 1, [50, 0.1, 0]), ("vertical", 2, [50, 0, 1])])
def test_column_scenarios(name, axis, middle):
    spec = qscen.named_spec(name)
    wp, c, r = _fixed(spec)
    np.testing.assert_allclose(wp, [[0, 0, 0], middle, [100, 0, 0]], atol=1e-6)
    expected = np.zeros((7, 3))
    expected[:, 0] = 50.0
    expected[:, axis] = np.arange(-30, 31, 10)
    np.testing.assert_allclose(np.sort(c, axis=0), np.sort(expected, axis=0), atol=1e-6)
    np.testing.assert_allclose(r, 5.0)
    assert float(spec.start_noise_m) == 5.0 and not bool(spec.random_path)
    assert not np.any(np.asarray(spec.slot_active))


def test_dead_end():
    spec = qscen.named_spec("dead_end", qscen.LARGE_OBSTACLE_CAPACITY)
    assert qscen.default_capacity("dead_end") == qscen.LARGE_OBSTACLE_CAPACITY
    wp, c, r = _fixed(spec)
    np.testing.assert_allclose(wp, [[0, 0, 0], [50, 0.5, 0], [100, 0, 0]], atol=1e-6)
    assert c.shape == (100, 3)
    np.testing.assert_allclose(r, 1.745, rtol=1e-6)
    expected = []
    for a in np.deg2rad(np.linspace(-90, 90, 10)):
        for b in np.deg2rad(np.linspace(-90, 90, 10)):
            expected.append([45 + 10 * np.cos(a) * np.cos(b), 10 * np.cos(a) * np.sin(b), -10 * np.sin(a)])
    expected = np.asarray(expected)
    order = lambda x: x[np.lexsort(np.round(x, 4).T)]  # noqa: E731
    np.testing.assert_allclose(order(c), order(expected), atol=1e-4)
    # A half shell of radius 10 around (45, 0, 0), open toward the start (every centre at x >= 45).
    np.testing.assert_allclose(np.linalg.norm(c - [45, 0, 0], axis=1), 10.0, atol=1e-4)
    assert c[:, 0].min() >= 45.0 - 1e-4
    assert float(spec.start_noise_m) == 5.0
    with pytest.raises(ValueError, match="capacity"):
        qscen.named_spec("dead_end", qscen.OBSTACLE_CAPACITY)


def test_helix():
    spec = qscen.named_spec("helix")
    wp, c, r = _fixed(spec)
    theta = np.linspace(0, 4 * np.pi, 26)
    i = np.arange(26)
    expected = np.stack([110 * np.cos(theta), 110 * np.sin(theta), 2 * i - 26], 1)
    np.testing.assert_allclose(wp, expected, atol=1e-4)
    np.testing.assert_allclose(c, [[0, 0, 0]])
    np.testing.assert_allclose(r, [100.0])
    w = worlds(spec)
    start = np.asarray(w.start_position)
    assert np.abs(start - [110, 0, -26]).max() <= 5.0 + 1e-4
    assert start.std(0).min() > 1.5  # U(-5, 5) per axis: std 2.9


def _worlds_via_env(name: str, n: int = 16) -> qscen.World:
    """Worlds drawn by the env's (already compiled, capacity-128) reset: no extra compile for dead_end."""
    params = params_for(name)
    ws = [reset(jax.random.key(1000 + i), params)[1].world for i in range(n)]
    return jax.tree.map(lambda *x: np.stack(x), *ws)


@pytest.mark.parametrize("name", ["horizontal", "vertical", "dead_end"])
def test_fixed_worlds_start_noise_bounds(name):
    w = _worlds_via_env(name) if name == "dead_end" else worlds(qscen.named_spec(name), seed=1)
    start = np.asarray(w.start_position)
    assert np.abs(start).max() <= 5.0 + 1e-5
    assert start.std(0).min() > 1.5 and np.abs(start).max() > 4.0
    # The fixed world itself never changes between episodes.
    np.testing.assert_array_equal(np.asarray(w.centers)[0], np.asarray(w.centers)[-1])
    np.testing.assert_array_equal(np.asarray(w.path.waypoints)[0], np.asarray(w.path.waypoints)[-1])


U_MID = (0.5, 0.5, False)
EXPECTED_SLOTS = {
    "beginner": [],
    "beginner_off_path": [],
    "intermediate": [U_MID],
    "proficient": [U_MID, (1 / 6, 1 / 6, True), (5 / 6, 5 / 6, True)],
    "expert": [U_MID] + [(u, u, True) for u in np.linspace(1.5 / 6, 5 / 6, 5)],
    "train": [U_MID] + [(1 / 6, 5 / 6, True)] * 5,
}


@pytest.mark.parametrize("name", RANDOM_SCENARIOS)
def test_random_scenario_specs(name):
    spec = qscen.named_spec(name)
    assert bool(spec.random_path)
    assert not np.any(active(spec)), "random scenarios have no fixed obstacles"
    slots = EXPECTED_SLOTS[name]
    n = len(slots)
    act = np.asarray(spec.slot_active)
    assert act[:n].all() and not act[n:].any()
    if n:
        lo, hi, off = (np.asarray(x)[:n] for x in (spec.slot_u_lo, spec.slot_u_hi, spec.slot_offset))
        np.testing.assert_allclose(lo, [s[0] for s in slots], atol=1e-6)
        np.testing.assert_allclose(hi, [s[1] for s in slots], atol=1e-6)
        np.testing.assert_array_equal(off, [s[2] for s in slots])
    assert (float(spec.radius_lo_m), float(spec.radius_hi_m)) == (4.0, 10.0)
    assert float(spec.start_noise_m) == (10.0 if name == "beginner_off_path" else 0.0)
    assert spec.obstacle_capacity == qscen.OBSTACLE_CAPACITY


@pytest.mark.parametrize("name", RANDOM_SCENARIOS)
def test_random_worlds(name):
    spec = qscen.named_spec(name)
    w = worlds(spec, seed=2)
    wp = np.asarray(w.path.waypoints, np.float64)
    assert np.all(np.asarray(w.path.num_waypoints) == 7)
    # Random 7-waypoint paths from the origin, 50 m segments, different in every world.
    np.testing.assert_allclose(wp[:, 0], 0.0, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(np.diff(wp[:, :7], axis=1), axis=-1), 50.0, rtol=1e-4)
    assert np.abs(wp[0, :7] - wp[1, :7]).max() > 1.0
    start = np.asarray(w.start_position)
    if name == "beginner_off_path":
        assert np.abs(start).max() <= 10.0 + 1e-5 and start.std(0).min() > 3.0
    else:
        np.testing.assert_array_equal(start, 0.0)

    mask = np.asarray(w.mask)
    centers, radii = np.asarray(w.centers, np.float64), np.asarray(w.radii, np.float64)
    slots = EXPECTED_SLOTS[name]
    assert not mask[:, :SLOT0].any() and not mask[:, SLOT0 + len(slots):].any()
    end = wp[:, 6]
    for k in range(NUM_WORLDS):
        m = mask[k]
        c, r = centers[k, m], radii[k, m]
        assert np.all((r >= 4.0) & (r <= 10.0))
        # Rejection rule: no sphere within r + 5 m of the path end or r1 + r2 + 5 m of another sphere.
        assert np.all(np.linalg.norm(c - end[k], axis=-1) > r + 5.0)
        d = np.linalg.norm(c[:, None] - c[None], axis=-1)
        iu = np.triu_indices(len(r), 1)
        assert np.all(d[iu] > (r[:, None] + r[None] + 5.0)[iu])
    if not slots:
        return
    # The midpoint sphere sits exactly on the path at u = L / 2 (never rejected: the end is >= 75 m away).
    assert mask[:, SLOT0].all()
    mid = path_points(w, np.array([0.5]))[:, 0]
    np.testing.assert_allclose(centers[:, SLOT0], mid, atol=1e-3)
    # Offset spheres: within U(-(r + 10), r + 10)^3 of the path point at the slot's u.
    for j, (lo, hi, offset) in enumerate(slots[1:], start=1):
        fractions = np.linspace(lo, hi, 1 if lo == hi else 401)  # 0.5 m apart on a 300 m path
        pts = path_points(w, fractions)  # (N, F, 3)
        placed = mask[:, SLOT0 + j]
        cheb = np.abs(centers[:, SLOT0 + j, None] - pts).max(-1).min(-1)
        bound = radii[:, SLOT0 + j] + 10.0 + (0.5 if lo != hi else 1e-3)  # + sampling slack over [lo, hi]
        assert np.all(cheb[placed] <= bound[placed])
        assert offset and placed.mean() > 0.5  # most are accepted within PLACEMENT_TRIES draws
    if name in ("expert", "train"):
        assert mask.sum(1).mean() > 4.0


def test_rejection_rule_drops_overlapping_and_end_spheres():
    # Two spheres at the same path point: the second always comes within r1 + r2 + 5 m of the first.
    w = worlds(qscen.random_spec([U_MID, U_MID]), seed=3)
    np.testing.assert_array_equal(np.asarray(w.mask).sum(1), 1)
    # A sphere on the path's end point is always within r + 5 m of it.
    w = worlds(qscen.random_spec([(1.0, 1.0, False)]), seed=4)
    assert not np.asarray(w.mask).any()
    # A sphere 45 m before the end (a 50 m segment's chord), radius <= 10: always accepted.
    w = worlds(qscen.random_spec([(5 / 6, 5 / 6, False)]), seed=5)
    assert np.asarray(w.mask).sum(1).min() == 1


def test_generate_world_is_deterministic_per_key():
    spec = qscen.named_spec("expert")
    a, b = worlds(spec, seed=6), worlds(spec, seed=6)
    chex.assert_trees_all_equal(a, b)
    c = worlds(spec, seed=7)
    assert not np.allclose(np.asarray(a.path.waypoints), np.asarray(c.path.waypoints))


# --------------------------------------------------------------------------------------------------------
# Custom worlds: arrays, dicts, JSON, YAML
# --------------------------------------------------------------------------------------------------------
CUSTOM = {
    "waypoints": [[0, 0, 0], [30, 5, 0], [60, 0, 5], [90, 0, 0]],
    "obstacles": [{"center": [30, 0, 0], "radius": 3.0}, {"center": [60, 8, 5], "radius": 2.5}],
    "start_noise_m": 5,
}


def _custom_from_arrays(**kwargs) -> qscen.ScenarioSpec:
    return qscen.fixed_spec(
        np.array(CUSTOM["waypoints"], float),
        np.array([o["center"] for o in CUSTOM["obstacles"]], float),
        np.array([o["radius"] for o in CUSTOM["obstacles"]], float),
        start_noise_m=5.0,
        **kwargs,
    )


def test_custom_world_from_json_and_yaml_equals_arrays(tmp_path):
    from_arrays = _custom_from_arrays()
    json_file = tmp_path / "world.json"
    json_file.write_text(json.dumps(CUSTOM))
    yaml_file = tmp_path / "world.yaml"
    yaml_file.write_text(yaml.safe_dump(CUSTOM))
    yml_file = tmp_path / "world.yml"
    yml_file.write_text(yaml.safe_dump(CUSTOM))
    for spec in (qscen.world_from_dict(CUSTOM), *(qscen.load_world_file(f) for f in (json_file, yaml_file,
                                                                                        yml_file))):
        chex.assert_trees_all_equal(spec, from_arrays)
    # Same key -> identical worlds; the fixed data round-trips.
    wa = worlds(from_arrays, seed=8)
    chex.assert_trees_all_equal(worlds(qscen.load_world_file(yaml_file), seed=8), wa)
    m = np.asarray(wa.mask)[0]
    np.testing.assert_allclose(np.asarray(wa.centers)[0][m], [[30, 0, 0], [60, 8, 5]])
    np.testing.assert_allclose(np.asarray(wa.radii)[0][m], [3.0, 2.5])
    assert int(wa.path.num_waypoints[0]) == 4
    assert np.abs(np.asarray(wa.start_position)).max() <= 5.0 + 1e-5


def test_custom_world_minimal_dict_defaults():
    spec = qscen.world_from_dict({"waypoints": CUSTOM["waypoints"]})
    assert float(spec.start_noise_m) == 0.0 and not np.asarray(spec.mask).any()
    assert spec.obstacle_capacity == qscen.OBSTACLE_CAPACITY
    many = {"waypoints": CUSTOM["waypoints"], "obstacles": [{"center": [i, 50, 0], "radius": 1} for i in range(11)]}
    assert qscen.world_from_dict(many).obstacle_capacity == qscen.LARGE_OBSTACLE_CAPACITY
    assert float(spec.time_limit_scale) == 1.0
    long = qscen.world_from_dict({"waypoints": CUSTOM["waypoints"], "time_limit_scale": 3.5})
    assert float(long.time_limit_scale) == 3.5  # as the helix's (named_spec("helix"))


def test_custom_world_file_runs_in_the_env(tmp_path):
    """A world file is a scenario like any other: same compiled step as the named scenarios."""
    f = tmp_path / "world.json"
    f.write_text(json.dumps(CUSTOM))
    params = params_for(qscen.load_world_file(f, obstacle_capacity=CAPACITY))
    obs, state = reset(jax.random.key(0), params)
    obs, state, reward, terminated, truncated, _ = step(jax.random.key(1), state, jnp.zeros(2), params)
    chex.assert_tree_all_finite((obs, reward))
    assert not bool(terminated | truncated)


BAD_WORLDS = [
    ({"obstacles": []}, "missing key 'waypoints'"),
    ({"waypoints": CUSTOM["waypoints"], "obstacles": [{"center": [1, 2, 3], "radius": -1.0}]}, "radius"),
    ({"waypoints": CUSTOM["waypoints"], "obstacles": [{"center": [1, 2, 3], "radius": 0.0}]}, "radius"),
    ({"waypoints": [[0, 0, 0], [1, float("nan"), 0], [2, 0, 0]]}, "NaN"),
    ({"waypoints": CUSTOM["waypoints"], "obstacles": [{"center": [float("nan"), 0, 0], "radius": 1}]}, "NaN"),
    ({"waypoints": [[0, 0, 0], [1, 0, 0]]}, "at least 3 waypoints"),
    ({"waypoints": CUSTOM["waypoints"], "colour": "red"}, "unknown keys \\['colour'\\]"),
    ({"waypoints": CUSTOM["waypoints"], "obstacles": [{"center": [1, 2, 3]}]}, "obstacle 0 must have"),
    ({"waypoints": [[0, 0], [1, 1], [2, 2]]}, "waypoints must be a list of \\[x, y, z\\]"),
    ({"waypoints": [[0, 0, 0], [0, 0, 0], [2, 0, 0]]}, "distinct"),
    ({"waypoints": [[i, 0, 0] for i in range(40)]}, "at most 32 waypoints"),
    ({"waypoints": [["a", 0, 0], [1, 0, 0], [2, 0, 0]]}, "must be numbers"),
    ({"waypoints": CUSTOM["waypoints"], "start_noise_m": -2}, "start_noise_m"),
    ({"waypoints": CUSTOM["waypoints"], "start_noise_m": "lots"}, "start_noise_m = 'lots' must be a number"),
    ({"waypoints": CUSTOM["waypoints"], "time_limit_scale": 0}, r"time_limit_scale = 0 must be a number in \(0, 100\]"),
    ({"waypoints": CUSTOM["waypoints"], "time_limit_scale": "long"}, "time_limit_scale = 'long'"),
]


@pytest.mark.parametrize("data, message", BAD_WORLDS)
def test_bad_world_dicts_are_rejected_with_a_message(data, message):
    with pytest.raises(ValueError, match=message):
        qscen.world_from_dict(data)


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_bad_world_files_are_rejected_naming_the_file(tmp_path, suffix):
    cases = {
        "missing": ({"obstacles": []}, "missing key 'waypoints'"),
        "negative": ({"waypoints": CUSTOM["waypoints"], "obstacles": [{"center": [1, 2, 3], "radius": -1}]},
                     "radius must be > 0"),
        "short": ({"waypoints": [[0, 0, 0], [1, 0, 0]]}, "at least 3 waypoints"),
        "unknown": ({"waypoints": CUSTOM["waypoints"], "speed": 3}, "unknown keys"),
    }
    for stem, (data, message) in cases.items():
        f = tmp_path / f"{stem}{suffix}"
        f.write_text(json.dumps(data) if suffix == ".json" else yaml.safe_dump(data))
        with pytest.raises(ValueError, match=message) as err:
            qscen.load_world_file(f)
        assert str(f) in str(err.value)
    nan_file = tmp_path / f"nan{suffix}"
    if suffix == ".json":
        nan_file.write_text('{"waypoints": [[0, 0, 0], [1, NaN, 0], [2, 0, 0]]}')
    else:
        nan_file.write_text("waypoints:\n- [0, 0, 0]\n- [1, .nan, 0]\n- [2, 0, 0]\n")
    with pytest.raises(ValueError, match="NaN"):
        qscen.load_world_file(nan_file)
    broken = tmp_path / f"broken{suffix}"
    broken.write_text('{"waypoints": [[0, 0, 0], [1, 0, 0]' if suffix == ".json" else "waypoints: [[0, 0, 0]\n  - :")
    with pytest.raises(ValueError, match=f"{broken}: not valid {'JSON' if suffix == '.json' else 'YAML'}"):
        qscen.load_world_file(broken)
    with pytest.raises(ValueError, match="cannot read the world file"):
        qscen.load_world_file(tmp_path / f"does-not-exist{suffix}")
    not_a_mapping = tmp_path / f"list{suffix}"
    not_a_mapping.write_text(json.dumps(CUSTOM["waypoints"]))
    with pytest.raises(ValueError, match="expected a mapping"):
        qscen.load_world_file(not_a_mapping)


def test_too_many_obstacles_for_capacity():
    centers = np.stack([np.arange(11.0), np.full(11, 50.0), np.zeros(11)], 1)
    with pytest.raises(ValueError, match="exceed the capacity"):
        qscen.fixed_spec(CUSTOM["waypoints"], centers, np.ones(11), obstacle_capacity=qscen.OBSTACLE_CAPACITY)
    with pytest.raises(ValueError, match="radii for"):
        qscen.fixed_spec(CUSTOM["waypoints"], centers, np.ones(3))
    with pytest.raises(ValueError, match="at most 6 random obstacles"):
        qscen.random_spec([U_MID] * 7)


def test_stack_specs_needs_one_capacity():
    a = qscen.named_spec("expert")
    b = qscen.named_spec("dead_end", qscen.LARGE_OBSTACLE_CAPACITY)
    with pytest.raises(ValueError, match="one obstacle capacity"):
        qscen.stack_specs([a, b])
    stacked = qscen.stack_specs([a, qscen.named_spec("helix")])
    chex.assert_trees_all_equal(qscen.select_spec(stacked, 1), qscen.named_spec("helix"))


# --------------------------------------------------------------------------------------------------------
# train_cups: a random concave cup of spheres (quadjax's training world kind)
# --------------------------------------------------------------------------------------------------------
def _frame_at_mid(w: qscen.World, k: int):
    """Midpoint and unit tangent of world k's path, by finite differences of the path points (NumPy)."""
    f = np.array([0.5 - 1e-3, 0.5, 0.5 + 1e-3])
    u = np.asarray(w.path.length)[k] * f
    pts = np.asarray(points_many(jax.tree.map(lambda x: x[k : k + 1], w.path), jnp.asarray(u[None], jnp.float32)))[0]
    t = pts[2] - pts[0]
    return pts[1].astype(np.float64), t / np.linalg.norm(t)


def test_cup_geometry_without_randomness_is_an_equal_area_spiral_on_the_cap():
    n, shell, r, theta = qscen.CUP_SLOTS, 7.0, 3.0, 90.0
    cup = qscen.CupRange(count=n, shell_m=(shell, shell), sphere_m=(r, r), half_angle_deg=(theta, theta),
                         jitter_m=(0.0, 0.0), tilt_deg=0.0, offset_m=0.0)
    w = worlds(qscen.random_spec((), cup=cup), seed=3)
    for k in range(4):
        mid, tan = _frame_at_mid(w, k)
        m = np.asarray(w.mask)[k]
        assert m[:n].all() and not m[n:].any()
        c = np.asarray(w.centers, np.float64)[k, :n] - mid
        np.testing.assert_allclose(np.asarray(w.radii)[k, :n], r, rtol=1e-6)
        np.testing.assert_allclose(np.linalg.norm(c, axis=-1), shell, atol=2e-3)
        # cos(phi_i) = 1 - (1 - cos theta)(i + 1/2)/N: equal areas of the cap, the bottom first, open backwards.
        cos_phi = c @ tan / shell
        np.testing.assert_allclose(cos_phi, 1.0 - (np.arange(n) + 0.5) / n, atol=2e-3)
        # Successive spheres turn by the golden angle about the axis.
        lat = c - np.outer(c @ tan, tan)
        lat /= np.linalg.norm(lat, axis=-1, keepdims=True)
        turn = np.arccos(np.clip(np.sum(lat[1:] * lat[:-1], -1), -1, 1))
        golden = np.pi * (3.0 - np.sqrt(5.0))
        np.testing.assert_allclose(turn, min(golden, 2 * np.pi - golden), atol=1e-2)


def test_train_cups_block_the_path_but_leave_the_rim_within_reach():
    w = worlds(qscen.named_spec("train_cups"), seed=4)
    cup = qscen.CupRange()
    fractions = np.linspace(0.3, 0.7, 801)
    pts = path_points(w, fractions)
    blocked = 0
    for k in range(NUM_WORLDS):
        mid, tan = _frame_at_mid(w, k)
        m = np.asarray(w.mask)[k]
        assert m[: cup.count].all() and m.sum() <= cup.count + 1
        c = np.asarray(w.centers, np.float64)[k, : cup.count]
        r = float(np.asarray(w.radii)[k, 0])
        assert cup.sphere_m[0] - 1e-5 <= r <= cup.sphere_m[1] + 1e-5
        np.testing.assert_allclose(np.asarray(w.radii)[k, : cup.count], r)
        # Every sphere within shell + centre offset + jitter of the midpoint, and its outer edge within
        # outer_max (+ the same slack) of it: the rim can be passed inside the action's +-10 m square corners.
        slack = np.sqrt(2.0) * cup.offset_m + np.sqrt(3.0) * cup.jitter_m[1] + 1e-3
        dist = np.linalg.norm(c - mid, axis=-1)
        assert np.all(dist <= min(cup.shell_m[1], cup.outer_max_m - r) + slack)
        lateral = np.linalg.norm((c - mid) - np.outer((c - mid) @ tan, tan), axis=-1)
        assert np.all(lateral + r <= cup.outer_max_m + slack)
        # Blocking: the path itself comes within r + 1 m (a collision) of a cup sphere.
        gap = np.linalg.norm(pts[k][:, None] - c[None], axis=-1).min() - r
        blocked += gap < 1.0
    assert blocked >= 0.8 * NUM_WORLDS, f"only {blocked}/{NUM_WORLDS} cups block the path"


def _line_clearance(c, r, centroid, axis, e1, e2, angles, rho):
    """Per angle, min over spheres of (distance from the line centroid + rho e(angle) + t axis to the centre
    - r - 1 m): negative where a quadcopter flying that line collides."""
    offs = rho * (np.cos(angles)[:, None] * e1 + np.sin(angles)[:, None] * e2)  # (A, 3)
    rel = c[None] - (centroid + offs)[:, None]  # (A, K, 3)
    dist = np.linalg.norm(rel - (rel @ axis)[..., None] * axis, axis=-1)
    return (dist - r[None] - 1.0).min(axis=1)


def _assert_closed_within(c, r, origin, axis, closed_m, clear_m, angles, world):
    """Every line parallel to ``axis`` up to ``closed_m`` from it (0.5 m steps) collides; every line ``clear_m``
    out is clear."""
    axis = axis / np.linalg.norm(axis)
    e1 = np.cross(axis, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    for rho in np.arange(0.0, closed_m + 0.01, 0.5):
        assert np.all(_line_clearance(c, r, origin, axis, e1, e2, angles, rho) < 0.0), (world, rho)
    assert np.all(_line_clearance(c, r, origin, axis, e1, e2, angles, clear_m) > 0.0), world


def test_deep_cups_close_every_straight_line_within_reach_but_not_the_corners():
    """train_deep_cups (ring layout): a drone flying parallel to the cup's axis collides (comes within r + 1 m
    of a sphere) on every line up to 10.3 m from the axis -- beyond the action's straight reach of 10 m -- and
    is clear on every line 13.6 m out (outer edge 12 m + jitter + 1 m), inside the action square's corner."""
    w = worlds(qscen.named_spec("train_deep_cups"), seed=5)
    cup = qscen.DEEP_CUP
    angles = np.linspace(0.0, 2.0 * np.pi, 90, endpoint=False)
    for k in range(16):
        c = np.asarray(w.centers, np.float64)[k, : cup.count]
        r = np.asarray(w.radii, np.float64)[k, : cup.count]
        assert np.asarray(w.mask)[k, : cup.count].all()
        assert cup.sphere_m[0] - 1e-5 <= r[1] <= cup.sphere_m[1] + 1e-5
        np.testing.assert_allclose(r[1:], r[1])  # the ring's spheres share a radius
        assert r[0] >= r[1] - 1e-5  # the bottom plug is at least as large
        # Neighbouring ring spheres (consecutive slots, wrapping) leave surface gaps under 2 m.
        ring = c[1:]
        gaps = np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=-1) - 2.0 * r[1]
        assert np.all(gaps < 2.0), gaps
        centroid = ring.mean(0)
        _assert_closed_within(c, r, centroid, c[0] - centroid, 10.3, 13.6, angles, k)


def _fit_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares sphere through points: |x|^2 = 2 c.x + (R^2 - |c|^2), linear in (c, R^2 - |c|^2)."""
    a = np.concatenate([2.0 * points, np.ones((len(points), 1))], axis=1)
    sol, *_ = np.linalg.lstsq(a, (points**2).sum(1), rcond=None)
    centre = sol[:3]
    return centre, float(np.sqrt(sol[3] + centre @ centre))


def test_train_shells_are_dense_caps_closed_within_the_straight_reach_but_not_at_the_corners():
    """train_shells (SHELL_CUP at SHELL_CAPACITY slots): 58 small spheres on a cap, so dense that a drone
    flying parallel to the cap's axis collides (within r + 1 m of a sphere) on every line up to 7.5 m from it,
    and clear of it on every line 13.6 m out (outer edge 12 m + jitter + 1 m), inside the action square's
    corner. The cap's centre and axis are recovered by a least-squares sphere fit, independent of the
    generator's parametrisation."""
    spec = qscen.named_spec("train_shells")
    assert spec.obstacle_capacity == qscen.SHELL_CAPACITY
    cup = qscen.SHELL_CUP
    w = worlds(spec, seed=6)
    angles = np.linspace(0.0, 2.0 * np.pi, 90, endpoint=False)
    for k in range(16):
        m = np.asarray(w.mask)[k]
        assert m[: cup.count].all() and m.sum() <= cup.count + 1
        c = np.asarray(w.centers, np.float64)[k, : cup.count]
        r = np.asarray(w.radii, np.float64)[k, : cup.count]
        assert cup.sphere_m[0] - 1e-5 <= r[0] <= cup.sphere_m[1] + 1e-5
        np.testing.assert_allclose(r, r[0])
        centre, shell = _fit_sphere(c)
        assert cup.shell_m[0] - 0.5 <= shell <= min(cup.shell_m[1], cup.outer_max_m - r[0]) + 0.5, shell
        _assert_closed_within(c, r, centre, c.mean(0) - centre, 7.5, 13.6, angles, k)


def test_cup_counts_are_checked_against_the_capacity():
    with pytest.raises(ValueError, match=r"cup count = 58 must be in \[0, 10\]"):
        qscen.random_spec(cup=qscen.SHELL_CUP)
    assert qscen.named_spec("train_shells").obstacle_capacity == qscen.SHELL_CAPACITY
    with pytest.raises(ValueError, match="cup count"):
        qscen.named_spec("train_shells", qscen.OBSTACLE_CAPACITY)


@pytest.mark.parametrize("cup, message", [
    (qscen.CupRange(count=qscen.CUP_SLOTS + 1), "cup count"),
    (qscen.CupRange(shell_m=(9.0, 5.0)), "cup shell_m"),
    (qscen.CupRange(sphere_m=(-1.0, 2.0)), "cup sphere_m"),
    (qscen.CupRange(half_angle_deg=(10.0, 190.0)), "cup half_angle_deg"),
    (qscen.CupRange(tilt_deg=120.0), "cup tilt_deg"),
    (qscen.CupRange(outer_max_m=0.0), "cup outer_max_m"),
    (qscen.CupRange(layout="spiral"), "cup layout"),
    (qscen.CupRange(layout="ring", count=3), "cup count"),
    (qscen.CupRange(layout="annulus", opening_m=(3.0, 2.0)), "cup opening_m"),
])
def test_bad_cup_ranges_name_the_field(cup, message):
    with pytest.raises(ValueError, match=message):
        qscen.random_spec((), cup=cup)
    with pytest.raises(ValueError, match="one of a wall, a cup, clutter or a chicane"):
        qscen.random_spec((), cup=qscen.CupRange(), wall=(3, 4, 1.0, 2.0, 0.0))


def test_train_rings_leave_an_opening_between_a_closed_ring_and_a_plug_on_the_path():
    """train_rings against a NumPy check of every world: the plug (slot 0) covers the path (its centre closer to
    the path than its radius plus the 1 m safety radius), the 9 ring spheres lie on a circle round it in one plane
    and neighbours overlap (no way between them), and the passage between the plug's and each ring sphere's
    surfaces, less both safety radii, is within opening_m: the one way through is the opening."""
    cup = qscen.RING_OPENING
    w = worlds(qscen.named_spec("train_rings"), seed=3)
    m = active(w)
    c, r = np.asarray(w.centers, np.float64), np.asarray(w.radii, np.float64)
    pts = path_points(w, np.linspace(0.0, 1.0, 3001))
    assert m[:, : cup.count].all() and not m[:, cup.count: qscen.CUP_SLOTS].any()
    for k in range(NUM_WORLDS):
        plug, ring, ring_r = c[k, 0], c[k, 1: cup.count], r[k, 1: cup.count]
        assert np.linalg.norm(pts[k] - plug, axis=1).min() < r[k, 0] + 1.0
        rho = np.linalg.norm(ring - plug, axis=1)
        assert cup.shell_m[0] - 1e-3 <= rho.min() and rho.max() <= cup.shell_m[1] + 1e-3
        normal = np.cross(ring[0] - plug, ring[2] - plug)
        assert np.abs((ring - plug) @ normal / np.linalg.norm(normal)).max() < 1e-3  # one plane
        angle = np.arctan2(*np.linalg.lstsq(np.stack([ring[0] - plug, ring[2] - plug], 1), (ring - plug).T,
                                              rcond=None)[0][::-1])
        order = np.argsort(angle)
        neighbours = np.linalg.norm(ring[order] - np.roll(ring[order], 1, axis=0), axis=1)
        assert (neighbours < ring_r[order] + np.roll(ring_r[order], 1)).all()  # the ring is closed
        passage = rho - ring_r - r[k, 0] - 2.0
        assert cup.opening_m[0] - 1e-3 <= passage.min() and passage.max() <= cup.opening_m[1] + 1e-3


def test_train_clutter_spheres_are_small_separated_and_around_a_stretch_of_the_path():
    """train_clutter against a brute-force NumPy check of every world: the cluster's spheres (the first
    CUP_SLOTS slots) have radii in range, keep at least gap_m surface to surface from every other sphere of the
    world, lie within tube_m of the path (distance to a dense polyline of it) and within half_length_m of
    arc length of one another's centre stretch; nearly all slots are filled."""
    clutter = qscen.CLUTTER
    w = worlds(qscen.named_spec("train_clutter"), seed=3)
    m = active(w)
    c, r = np.asarray(w.centers, np.float64), np.asarray(w.radii, np.float64)
    fractions = np.linspace(0.0, 1.0, 3001)
    pts = path_points(w, fractions)
    placed = m[:, : clutter.count].sum(axis=1)
    assert placed.mean() >= 0.9 * clutter.count, placed
    assert not m[:, clutter.count : qscen.CUP_SLOTS].any()
    for k in range(NUM_WORLDS):
        idx = np.flatnonzero(m[k, : clutter.count])
        assert np.all((r[k, idx] >= clutter.radius_m[0] - 1e-5) & (r[k, idx] <= clutter.radius_m[1] + 1e-5))
        others = np.flatnonzero(m[k])
        gap = np.linalg.norm(c[k, idx][:, None] - c[k, others][None], axis=-1) - r[k, idx][:, None] - r[k, others][None]
        gap[idx[:, None] == others[None]] = np.inf
        # Clutter keeps gap_m from the spheres placed before it; the random slots (placed after) keep 5 m.
        assert gap.min() >= clutter.gap_m - 1e-3, (k, gap.min())
        d = np.linalg.norm(c[k, idx][:, None] - pts[k][None], axis=-1)  # (n, samples)
        assert d.min(axis=1).max() <= clutter.tube_m + 0.05, k
        u = fractions[d.argmin(axis=1)] * float(w.path.length[k])
        assert u.max() - u.min() <= 2.0 * clutter.half_length_m + 1.0, (k, u)


@pytest.mark.parametrize("clutter, message", [
    (qscen.ClutterRange(count=qscen.CUP_SLOTS + 1), "clutter count"),
    (qscen.ClutterRange(count=4, radius_m=(2.0, 1.0)), "clutter radius_m"),
    (qscen.ClutterRange(count=4, tube_m=-1.0), "clutter tube_m"),
    (qscen.ClutterRange(count=4, gap_m=float("nan")), "clutter gap_m"),
])
def test_bad_clutter_ranges_name_the_field(clutter, message):
    with pytest.raises(ValueError, match=message):
        qscen.random_spec((), clutter=clutter)
    with pytest.raises(ValueError, match="one of a wall, a cup, clutter or a chicane"):
        qscen.random_spec((), cup=qscen.CupRange(), clutter=qscen.CLUTTER)


def test_train_clear_clutter_surrounds_the_path_without_blocking_it():
    """train_clear_clutter against a dense polyline of every world's path: every sphere's surface is farther from
    the path than the safety radius (no detour needed; path_clear_m is measured at the sphere's own path point, so
    a bend may bring the path a little closer), the spheres lie within tube_m, and most slots are filled."""
    clutter = qscen.CLEAR_CLUTTER
    w = worlds(qscen.named_spec("train_clear_clutter"), seed=5)
    m = active(w)
    c, r = np.asarray(w.centers, np.float64), np.asarray(w.radii, np.float64)
    pts = path_points(w, np.linspace(0.0, 1.0, 3001))
    assert m[:, : clutter.count].sum(axis=1).mean() >= 0.8 * clutter.count
    assert not m[:, qscen.CUP_SLOTS:].any()  # no random sphere on the path
    for k in range(NUM_WORLDS):
        idx = np.flatnonzero(m[k])
        d = np.linalg.norm(c[k, idx][:, None] - pts[k][None], axis=-1).min(axis=1)
        assert (d - r[k, idx]).min() >= 1.0, (k, (d - r[k, idx]).min())
        assert d.max() <= clutter.tube_m + 0.05


def test_train_clear_large_puts_large_spheres_beside_a_clear_path():
    """train_clear_large against a dense polyline of every world's path (3001 points, not the 96 the placement
    checks): every sphere's surface stays farther than path_clear_m - 0.6 m from the whole path, the spheres are
    large (r within radius_m) and near (centre within tube_m of the path), and most worlds hold at least 3."""
    large = qscen.CLEAR_LARGE
    w = worlds(qscen.named_spec("train_clear_large"), seed=11)
    m = active(w)
    c, r = np.asarray(w.centers, np.float64), np.asarray(w.radii, np.float64)
    pts = path_points(w, np.linspace(0.0, 1.0, 3001))
    assert not m[:, qscen.CUP_SLOTS:].any()  # no random sphere on the path
    assert not m[:, large.count: qscen.CUP_SLOTS].any()
    assert (m.sum(axis=1) >= 3).mean() >= 0.75
    for k in range(NUM_WORLDS):
        idx = np.flatnonzero(m[k])
        d = np.linalg.norm(c[k, idx][:, None] - pts[k][None], axis=-1).min(axis=1)
        assert (d - r[k, idx]).min() >= large.path_clear_m - 0.6, (k, (d - r[k, idx]).min())
        assert d.max() <= large.tube_m + 0.05
        assert ((r[k, idx] >= large.radius_m[0]) & (r[k, idx] <= large.radius_m[1])).all()


def test_train_chicane_spheres_block_the_path_from_alternating_sides_and_leave_a_passage():
    """train_chicane against a NumPy check of every world: 2-3 chicane spheres, each covering the path (centre
    closer to the path than its radius minus cover_m's low), consecutive ones on opposite sides of it (their
    offsets from the path point away from each other: 180 +- 30 deg in the normal plane,
    cosine <= -0.5 allowing for the path turning between them) and their surfaces apart by both safety radii
    plus a passage (passage_m is met on
    a straight path with exactly opposite sides; the jitter and the path's bends narrow it:
    >= 0.5 m for 95 % of the pairs, a sharp bend of the random path can close one)."""
    chicane = qscen.CHICANE
    w = worlds(qscen.named_spec("train_chicane"), seed=7)
    m = active(w)
    c, r = np.asarray(w.centers, np.float64), np.asarray(w.radii, np.float64)
    fractions = np.linspace(0.0, 1.0, 6001)
    pts = path_points(w, fractions)
    counts = m[:, : qscen.CUP_SLOTS].sum(axis=1)
    gaps = []
    assert counts.min() >= 1 and counts.max() <= chicane.count and (counts >= 2).mean() >= 0.9, counts
    for k in range(NUM_WORLDS):
        idx = np.flatnonzero(m[k, : qscen.CUP_SLOTS])
        dist = np.linalg.norm(c[k, idx][:, None] - pts[k][None], axis=-1)
        nearest = pts[k][dist.argmin(axis=1)]
        assert np.all(dist.min(axis=1) <= r[k, idx] - chicane.cover_m[0] + 0.05), k
        assert np.all(r[k, idx] >= chicane.radius_m[0] - 1e-5) and np.all(r[k, idx] <= chicane.radius_m[1] + 1e-5)
        offsets = c[k, idx] - nearest
        offsets /= np.linalg.norm(offsets, axis=1, keepdims=True)
        for a, b in zip(range(len(idx) - 1), range(1, len(idx)), strict=True):
            assert offsets[a] @ offsets[b] <= -0.5, (k, offsets[a] @ offsets[b])
            gaps.append(np.linalg.norm(c[k, idx[a]] - c[k, idx[b]]) - r[k, idx[a]] - r[k, idx[b]] - 2.0)
    assert np.mean(np.asarray(gaps) >= 0.5) >= 0.95, sorted(gaps)[:5]


def test_bad_chicane_ranges_name_the_field():
    with pytest.raises(ValueError, match="chicane count"):
        qscen.random_spec((), chicane=qscen.ChicaneRange(count=1))
    with pytest.raises(ValueError, match="chicane cover_m"):
        qscen.random_spec((), chicane=qscen.ChicaneRange(count=2, radius_m=(3.0, 4.0), cover_m=(1.0, 3.5)))
    with pytest.raises(ValueError, match="one of a wall, a cup, clutter or a chicane"):
        qscen.random_spec((), chicane=qscen.CHICANE, clutter=qscen.CLUTTER)
