"""The privileged planner (quadjax.agents.planner), the LiDAR-reactive baseline (quadjax.agents.reactive) and the
generalisation world families (quadjax.worlds.families), each against an independent reference."""

from __future__ import annotations

import itertools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import quadjax.env as qenv
from quadjax.agents import planner
from quadjax.agents.reactive import reactive_action
from quadjax.evaluation.episodes import make_episode_runner, summarize, zero_policy
from quadjax.sim import lidar as qlidar
from quadjax.sim import path as qpath
from quadjax.worlds import families as novel
from quadjax.worlds import scenarios as qscen


# ---------------------------------------------------------------------------------------------------------
# planner pieces
# ---------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("shift", [1, 2])
def test_maxpool_matches_numpy(shift):
    x = np.random.default_rng(0).normal(size=(3, 7, 6)).astype(np.float32)
    ref = np.full_like(x, -np.inf)
    for i, j in itertools.product(range(7), range(6)):
        ref[:, i, j] = x[:, max(i - shift, 0): i + shift + 1, max(j - shift, 0): j + shift + 1].max(axis=(1, 2))
    np.testing.assert_array_equal(np.asarray(planner.maxpool(jnp.asarray(x), shift)), ref)


@pytest.mark.parametrize("cap", [None, 3.0])
def test_clearance_grid_matches_brute_force_distances(cap):
    """Every cell's distance to the nearest occupied sphere's surface minus the safety radius, against a loop over
    cells and spheres; with ``cap`` the same capped there, where the spheres that stay beyond the cap everywhere
    are left out of the fold (`clearance_grid`'s lower bound): some of these spheres are, some are not."""
    rng = np.random.default_rng(1)
    S, G, K = 4, 9, 7
    pts = rng.normal(size=(S, 3)) * 3
    tans = rng.normal(size=(S, 3))
    tans[:, 2] *= 0.3
    tans /= np.linalg.norm(tans, axis=1, keepdims=True)
    centers, radii = rng.normal(size=(K, 3)) * 5, rng.uniform(0.5, 2.0, K)
    mask = np.array([True, True, False, True, True, True, True])
    grid = (np.arange(G) - G // 2) * 0.7
    h, v = jax.vmap(qpath.lateral_frame)(jnp.asarray(tans, jnp.float32))
    h, v = np.asarray(h), np.asarray(v)
    np.testing.assert_allclose(np.einsum("sd,sd->s", h, tans), 0, atol=1e-6)
    np.testing.assert_allclose(np.einsum("sd,sd->s", v, tans), 0, atol=1e-6)
    np.testing.assert_allclose(h[:, 2], 0, atol=1e-6)  # h is horizontal: no spin with the Frenet frame
    got = planner.clearance_grid(*(jnp.asarray(a, jnp.float32) for a in (pts, h, v, tans, centers, radii)),
                                 jnp.asarray(mask), jnp.asarray(grid, jnp.float32), 1.0, cap)
    per_sphere = np.full((K, S, G, G), np.inf)
    for s, i, j, k in itertools.product(range(S), range(G), range(G), range(K)):
        if mask[k]:
            q = pts[s] + grid[i] * h[s] + grid[j] * v[s]
            per_sphere[k, s, i, j] = np.linalg.norm(q - centers[k]) - radii[k] - 1.0
    ref = per_sphere.min(axis=0)
    if cap is not None:
        nearest = per_sphere[mask].min(axis=(1, 2, 3))
        assert (nearest >= cap).any() and (nearest < cap).sum() >= 2  # the cull has something to leave out
        ref = np.minimum(ref, cap)
    np.testing.assert_allclose(np.asarray(got), ref, rtol=1e-4, atol=1e-4)


def test_clearance_grid_cap_is_bitwise_the_capped_fold_of_every_sphere():
    """The cull changes no bit: min(fold over every occupied slot, cap) against the culled fold, on planning
    problems of the training mixture's worlds (the spheres near the cap's edge included)."""
    rng = np.random.default_rng(3)
    S, G, K = 21, 29, 16
    tans = rng.normal(size=(S, 3))
    tans /= np.linalg.norm(tans, axis=1, keepdims=True)
    pts = np.cumsum(tans, axis=0)
    h, v = jax.vmap(qpath.lateral_frame)(jnp.asarray(tans, jnp.float32))
    grid = jnp.asarray((np.arange(G) - G // 2) * 1.0, jnp.float32)
    for trial in range(4):
        centers = pts[rng.integers(0, S, K)] + rng.normal(size=(K, 3)) * (6.0 + 6.0 * trial)
        radii, mask = rng.uniform(0.5, 3.0, K), rng.random(K) < 0.7
        args = [jnp.asarray(a, jnp.float32) for a in (pts, h, v, tans, centers, radii)]
        every = jnp.minimum(planner.clearance_grid(*args, jnp.asarray(mask), grid, 1.0), 3.0)
        culled = planner.clearance_grid(*args, jnp.asarray(mask), grid, 1.0, 3.0)
        np.testing.assert_array_equal(np.asarray(culled), np.asarray(every))


@pytest.mark.parametrize(("shift", "num_slices", "num_cells", "additive"),
                         [(1, 4, 4, False), (2, 3, 5, False), (1, 4, 4, True), (2, 3, 5, True)])
def test_widest_path_dp_equals_brute_force(shift, num_slices, num_cells, additive):
    """`widest_corridor`'s value -- W_s = min(C_s, maxpool(W_{s+1})), or C_s + maxpool(W_{s+1}) when additive --
    is the best bottleneck (sum) over every corridor that moves at most ``shift`` cells per slice, and its trace
    lands where one such best corridor is at the lookahead slice: enumerate all corridors of a small grid."""
    rng = np.random.default_rng(2)
    S, G = num_slices, num_cells
    cost = rng.normal(size=(S, G, G)).astype(np.float32)
    cells = list(itertools.product(range(G), range(G)))
    no_pen = jnp.zeros((G, G), jnp.float32)
    for start in cells:
        best, ends = -np.inf, set()
        for rest in itertools.product(cells, repeat=S - 1):
            route = (start, *rest)
            if all(max(abs(a[0] - b[0]), abs(a[1] - b[1])) <= shift for a, b in zip(route, route[1:], strict=False)):
                values = [float(cost[s][c]) for s, c in enumerate(route)]
                value = sum(values) if additive else min(values)
                if value > best + 1e-5:
                    best, ends = value, {route[-1]}
                elif value >= best - 1e-5:
                    ends.add(route[-1])
        ix, iy, value, _ = planner.widest_corridor(jnp.asarray(cost), (jnp.int32(start[0]), jnp.int32(start[1])),
                                                jnp.int32(S - 1), no_pen, shift, additive)
        assert float(value) == pytest.approx(best, abs=1e-4), start
        assert (int(ix), int(iy)) in ends, start


def test_deficit_cost_against_its_formula():
    clear = np.array([planner.NEG, -2.0, -0.1, 0.0, 1.0, 2.9, 3.0, 7.0], np.float32)
    got = np.asarray(planner.deficit_cost(jnp.asarray(clear), 3.0))
    ref = [planner.NEG, -3e4, -1.1e4, -9.0, -4.0, -0.01, 0.0, 0.0]
    np.testing.assert_allclose(got, ref, rtol=1e-5)
    # one blocked slice costs more than a whole horizon of free cells at zero clearance
    assert planner.BLOCKED_COST > planner.DEFAULT.num_slices * 3.0 ** 2


def _one_sphere_world(offset_b: float = 0.0):
    wp = [[0.0, 0.0, 0.0], [20.0, 0.0, 0.0], [40.0, 0.0, 0.0]]
    return qscen.fixed_spec(wp, [[18.0, 0.0, offset_b]], [4.0], start_noise_m=0.0)


def test_planner_action_dodges_a_sphere_and_stays_on_a_free_path():
    env = qenv.make(_one_sphere_world(offset_b=1.0))
    params = env.default_params
    _, state = env.reset(jax.random.PRNGKey(0), params)
    state = state.replace(quad=state.quad.at[0].set(8.0), u_path=jnp.float32(8.0))
    action = planner.planner_action(state, params)
    u_look = 8.0 + params.lookahead_m
    _, _, n, b = qpath.frame(state.world.path, jnp.float32(u_look))
    offset = 10.0 * (action[0] * n + action[1] * b)
    assert float(jnp.linalg.norm(offset)) > 1.5  # moves off the blocked path, 5 m before the sphere's front
    assert float(offset[2]) < 0.0  # the sphere sits 1 m above the path: going below is the wider way
    free = qenv.make(qscen.fixed_spec([[0, 0, 0], [20, 0, 0], [40, 0, 0]], [[18.0, 40.0, 0.0]], [2.0]))
    _, fstate = free.reset(jax.random.PRNGKey(0), free.default_params)
    np.testing.assert_allclose(np.asarray(planner.planner_action(fstate, free.default_params)), 0.0, atol=1e-6)


def test_planner_breaks_symmetry_to_the_same_side():
    """A sphere centred on a straight path: every side is as wide, and the plan goes up and left, the side
    bias's choice (without it, the grid's order decides; a learner would average the sides)."""
    env = qenv.make(qscen.fixed_spec([[0, 0, 0], [20, 0, 0], [40, 0, 0]], [[16.0, 0.0, 0.0]], [3.0]))
    _, state = env.reset(jax.random.PRNGKey(0), env.default_params)
    state = state.replace(quad=state.quad.at[0].set(6.0), u_path=jnp.float32(6.0))
    world = state.world
    h, v = qpath.lateral_frame(qpath.frame(world.path, jnp.float32(11.0))[1])
    offset, _ = planner.plan_offset(world.path, world.centers, world.radii, world.mask, state.quad[0:3],
                                    state.u_path, 5.0, 10.0, 1.0, planner.DEFAULT)
    assert float(offset @ h) > 1.0 and float(offset @ v) > 1.0, offset


def test_consistent_teacher_ties_corners_within_half_a_metre_and_follows_the_quadcopters_side():
    """A sphere (r 10.5 m) on a straight path along x, its centre 0.15 m to the left (+h = +y): no straight
    detour is in reach, the four corners of the action square are, the right-hand ones 0.2 m wider (worked out
    below). The evaluation planner takes the wider side, right (and up, the side bias). Comparing corridors by
    half metres of clearance (``clearance_step_m``), both sides tie and the side bias chooses, left and up;
    adding ``follow_per_m`` (``DEFAULT.replace(clearance_step_m=0.5, follow_per_m=0.01)``), the side the quadcopter
    is already displaced to chooses -- once the displacement exceeds FOLLOW_MIN_M."""
    centre = np.array([16.0, 0.15, 0.0])
    right = np.hypot(10.0 + 0.15, 10.0) - 10.5 - 1.0
    left = np.hypot(10.0 - 0.15, 10.0) - 10.5 - 1.0
    assert 0.1 < right - left < 0.3
    env = qenv.make(qscen.fixed_spec([[0, 0, 0], [20, 0, 0], [40, 0, 0]], [centre], [10.5]))
    _, state = env.reset(jax.random.PRNGKey(0), env.default_params)
    world = state.world
    h, v = qpath.lateral_frame(qpath.frame(world.path, jnp.float32(5.0))[1])
    np.testing.assert_allclose(np.asarray(h), [0.0, 1.0, 0.0], atol=1e-5)

    def side(params, y, z):
        pos = jnp.array([0.0, y, z], jnp.float32)
        offset, _ = planner.plan_offset(world.path, world.centers, world.radii, world.mask, pos, jnp.float32(0.0),
                                        5.0, 10.0, 1.0, params)
        assert float(jnp.linalg.norm(offset)) > 5.0  # a corner detour, not the path
        return list(np.sign([float(offset @ h), float(offset @ v)]))

    consistent = planner.DEFAULT.replace(clearance_step_m=0.5, follow_per_m=0.01)
    assert consistent.clearance_step_m == 0.5 and consistent.follow_per_m > 0.0
    assert side(planner.DEFAULT, 0.0, 0.0) == [-1, 1]
    assert side(planner.DEFAULT, -0.4, -0.4) == [-1, 1]
    assert side(consistent.replace(follow_per_m=0.0), 0.0, 0.0) == [1, 1]
    assert side(consistent.replace(follow_per_m=0.0), 0.4, -0.4) == [1, 1]
    assert side(consistent, 0.0, 0.0) == [1, 1]
    assert side(consistent, 0.4, -0.4) == [1, -1]
    assert side(consistent, -0.4, -0.4) == [-1, -1]
    assert side(consistent, 0.3, -0.3) == [1, 1]  # 0.42 m: under FOLLOW_MIN_M, no side yet


@pytest.mark.parametrize("centre_h, expected", [
    # 0.15 m to the left: every corner within the 1 m tolerance -- left/up on the path, else the displaced side
    (0.15, {(0.0, 0.0): [1, 1], (0.4, -0.4): [1, -1], (-0.7, -0.7): [-1, -1], (0.3, -0.3): [1, 1]}),
    # 1.5 m to the left: the left-hand corners (2 m narrower) are out of tolerance from the path
    (1.5, {(0.0, 0.0): [-1, 1], (0.8, -0.8): [1, -1]}),
])
def test_quadrant_teacher_takes_the_displaced_or_left_up_quadrant_among_those_within_tolerance(centre_h, expected):
    """`TEACHERS["quadrant"]` (``corner_tolerance_m`` 1 m) round a large sphere (r 10.5 m) on a straight path,
    whose only passages are the corners of the action square: the quadrant is the side bias's (left/up) or the
    displaced side's wherever that quadrant's corridor keeps max(min(best, 1 m), best - 1 m); from the path the
    evaluation planner takes the wider side instead (right, up)."""
    env = qenv.make(qscen.fixed_spec([[0, 0, 0], [20, 0, 0], [40, 0, 0]], [[16.0, centre_h, 0.0]], [10.5]))
    _, state = env.reset(jax.random.PRNGKey(0), env.default_params)
    world = state.world
    h, v = qpath.lateral_frame(qpath.frame(world.path, jnp.float32(5.0))[1])

    def side(params, y, z):
        pos = jnp.array([0.0, y, z], jnp.float32)
        offset, _ = planner.plan_offset(world.path, world.centers, world.radii, world.mask, pos, jnp.float32(0.0),
                                        5.0, 10.0, 1.0, params)
        return list(np.sign([float(offset @ h), float(offset @ v)]))

    assert side(planner.DEFAULT, 0.0, 0.0) == [-1, 1]
    quadrant = planner.TEACHERS["quadrant"]
    assert quadrant == planner.DEFAULT.replace(corner_tolerance_m=1.0)
    for (y, z), want in expected.items():
        assert side(quadrant, y, z) == want, (y, z)


@pytest.mark.parametrize("centre_h, acceptable", [
    (0.15, [[1, 1], [1, -1], [-1, 1], [-1, -1]]),  # every corner within the 1 m tolerance: four plans
    (1.5, [[-1, 1], [-1, -1]]),  # the left-hand corners 2 m narrower: the right-hand two, the chosen one twice
])
def test_corner_set_holds_one_plan_per_acceptable_quadrant_and_the_teachers_choice(centre_h, acceptable):
    """`plan_corner_offsets` round the large sphere of the quadrant test: each acceptable quadrant's plan is a
    corner detour in that quadrant; an unacceptable quadrant's row is the chosen plan (`plan_offset` with the
    same params), which is always in the set; as actions (`planner_corner_actions`) the rows are those offsets
    in the lookahead point's n/b frame."""
    env = qenv.make(qscen.fixed_spec([[0, 0, 0], [20, 0, 0], [40, 0, 0]], [[16.0, centre_h, 0.0]], [10.5]))
    _, state = env.reset(jax.random.PRNGKey(0), env.default_params)
    world = state.world
    h, v = qpath.lateral_frame(qpath.frame(world.path, jnp.float32(5.0))[1])
    quadrant = planner.TEACHERS["quadrant"]
    pos = jnp.zeros(3, jnp.float32)
    args = (world.path, world.centers, world.radii, world.mask, pos, jnp.float32(0.0), 5.0, 10.0, 1.0, quadrant)
    offsets, values = planner.plan_corner_offsets(*args)
    chosen, _ = planner.plan_offset(*args)
    offsets, chosen = np.asarray(offsets), np.asarray(chosen)
    signs = {tuple(int(x) for x in np.sign([o @ np.asarray(h), o @ np.asarray(v)])) for o in offsets}
    assert signs == {tuple(a) for a in acceptable}
    assert np.all(np.linalg.norm(offsets, axis=-1) > 5.0)  # corner detours, not the path
    assert np.min(np.abs(offsets - chosen).max(-1)) == 0.0
    for row, sign in zip(offsets, planner.QUADRANTS, strict=True):  # each row: its quadrant's plan, or the chosen one
        in_quadrant = np.sign([row @ np.asarray(h), row @ np.asarray(v)]).tolist() == list(sign)
        assert in_quadrant or np.array_equal(row, chosen)
    assert np.all(np.asarray(values) > 0.0)
    state = state.replace(quad=state.quad.at[0:3].set(pos), u_path=jnp.float32(0.0))
    actions = np.asarray(planner.planner_corner_actions(state, env.default_params, quadrant))
    _, _, n, b = qpath.frame(world.path, jnp.float32(5.0))
    np.testing.assert_allclose(actions, np.clip(offsets @ np.stack([n, b], 1) / 10.0, -1, 1), atol=1e-5)
    with pytest.raises(ValueError, match="corner_tolerance_m"):
        planner.plan_corner_offsets(*args[:-1], planner.DEFAULT)


def test_planner_flies_through_a_blocked_world_where_the_controller_crashes():
    """Closed loop through the env's controller and action space: the sphere covers the path.

    No start noise and no perturbation: every episode of this world starts in the same state and flies the
    same deterministic closed loop, so the planner flies one (its episodes are this one repeated); the
    controller alone flies 4, the 4-episode controller runner of test_regression / test_evaluation."""
    env = qenv.make(_one_sphere_world(), max_sim_steps=6000)
    runs = {}
    for name, pol, episodes in (("planner", planner.make_planner_policy(planner.TEACHER), 1),
                                ("zero", zero_policy, 4)):
        runner = make_episode_runner(env, pol, episodes)
        runs[name] = summarize(jax.device_get(runner(jax.random.PRNGKey(0), env.default_params)), name)
        assert runs[name]["episodes"] == episodes
    assert runs["zero"]["collision_rate"] == 1.0
    assert runs["planner"]["success_rate"] == 1.0, runs["planner"]


def test_escape_planner_labels_the_rim_where_the_plain_plan_gives_up():
    """A student's dead-end state at x = 38.7 m, 2.4 m off the axis, 6 m before the shell's rim: no
    corridor moving 1 m sideways per metre clears the rim (12.7 m out) any more, so the plain plan's bottleneck
    is negative everywhere and its trace falls back to the path (label ~ 0: "fly in"); the escape teacher's
    corridor (2 m per metre) still clears it through the action square's corner on the quadcopter's side."""
    env = qenv.make("dead_end")
    params = env.default_params
    _, state = env.reset(jax.random.PRNGKey(0), params)
    pos = jnp.array([38.7, 1.7, 1.7], jnp.float32)
    state = state.replace(quad=state.quad.at[0:3].set(pos), u_path=jnp.float32(38.7))
    plain = planner.planner_action(state, params, planner.DEFAULT)
    escape = planner.planner_action(state, params, planner.DEFAULT.replace(escape_shift_cells=2))
    assert float(jnp.max(jnp.abs(plain))) < 0.15, plain
    assert float(jnp.min(jnp.abs(escape))) > 0.8, escape
    _, _, n, b = qpath.frame(state.world.path, jnp.float32(38.7 + params.lookahead_m))
    offset = escape[0] * n + escape[1] * b
    assert float(offset[1]) > 0.5 and float(offset[2]) > 0.5, offset  # outward, on the quadcopter's side


def test_escape_planner_equals_the_plain_plan_wherever_a_corridor_is_free():
    env = qenv.make("expert")
    params = env.default_params
    _, states = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(jax.random.PRNGKey(3), 24), params)
    u = jnp.minimum(states.u_path + jax.random.uniform(jax.random.PRNGKey(4), (24,), minval=5.0, maxval=60.0),
                    states.world.path.length - 10.0)
    on_path = jax.vmap(lambda p, s: qpath.frame(p, s)[0])(states.world.path, u)
    states = states.replace(u_path=u, quad=states.quad.at[:, 0:3].set(on_path))

    def both(state):
        w = state.world
        args = (w.path, w.centers, w.radii, w.mask, state.quad[0:3], state.u_path, params.lookahead_m,
                params.action_scale_m, params.safety_radius_m)
        escape = planner.DEFAULT.replace(escape_shift_cells=2)
        return planner.plan_offset(*args, planner.DEFAULT), planner.plan_offset(*args, escape)

    (off_plain, neck_plain), (off_escape, _) = jax.jit(jax.vmap(both))(states)
    free = np.asarray(neck_plain) >= 0.0
    assert free.sum() >= 12, neck_plain
    np.testing.assert_array_equal(np.asarray(off_escape)[free], np.asarray(off_plain)[free])


# compiled once for the 520 calls below (eagerly, each call traced its scan again: ~25 s per slope)
widest_jit = jax.jit(planner.widest_values, static_argnums=(1,))
trace_jit = jax.jit(planner.trace_corridor, static_argnums=(4, 5))


@pytest.mark.parametrize("slope", [0.0, 0.8])
def test_peak_label_is_the_traces_first_chebyshev_peak_where_the_detour_is_steep(slope):
    """`trace_corridor` with ``peak``: the plain trace's cell at every slice (traced to that slice as the lookahead,
    the function the brute-force test checks) gives the whole corridor; NumPy then finds, from the lookahead
    slice on, the first slice after which the Chebyshev distance from the path stops growing, and takes it where
    the corridor got there at >= ``slope`` cells per slice on average, else the lookahead cell."""
    rng = np.random.default_rng(7)
    S, G = 12, 9
    half = (G - 1) // 2
    pen = jnp.asarray(0.02 * np.hypot(*np.meshgrid(np.arange(G) - half, np.arange(G) - half, indexing="ij")),
                      jnp.float32)
    kinds = {"urgent": 0, "lazy": 0}
    for trial in range(40):
        cost = rng.normal(size=(S, G, G)).astype(np.float32)
        if trial % 2:  # a wall from slice 6 on that leaves only the grid's edge: a steep detour
            cost[6:, 1:, :] = -5.0
        w = widest_jit(jnp.asarray(cost), 1)
        start = (jnp.int32(half), jnp.int32(half))
        steps = int(rng.integers(1, 4))
        cells = [tuple(int(c) for c in trace_jit(w, start, jnp.int32(s), pen, 1)[:2]) for s in range(S)]
        cheb = [max(abs(a - half), abs(b - half)) for a, b in cells]
        peak = steps
        for s in range(steps + 1, S):
            if cheb[s] > cheb[peak]:
                peak = s
            elif cheb[s] < cheb[peak]:
                break
        moved = max(abs(cells[peak][0] - half), abs(cells[peak][1] - half))
        urgent = moved >= slope * peak
        want = (cells[peak], peak) if urgent else (cells[steps], steps)
        kinds["urgent" if urgent and peak != steps else "lazy"] += 1
        ix, iy, value, at = trace_jit(w, start, jnp.int32(steps), pen, 1, True, jnp.float32(slope))
        assert ((int(ix), int(iy)), int(at)) == want, (trial, cells, steps)
        assert float(value) == float(w[0, half, half])
    assert kinds["urgent"] >= 5 and kinds["lazy"] >= 5, kinds  # both branches exercised


def test_peak_teacher_asks_for_the_corner_at_the_dead_ends_onset():
    """A student at the dead end's onset (x = 33.2 m, 0.9 m off the axis, 12 m before the rim): the
    lookahead label is the 45-degree corridor's offset 5 m ahead, |a| ~ 0.5, which a student that under-reacts
    halves; the peak teacher's label is the corner the corridor reaches at the rim (|a| ~ 0.8-1 in both axes),
    on the same side."""
    env = qenv.make("dead_end")
    params = env.default_params
    _, state = env.reset(jax.random.PRNGKey(0), params)
    state = state.replace(quad=state.quad.at[0:3].set(jnp.array([33.2, -0.6, -0.6], jnp.float32)),
                          u_path=jnp.float32(33.2))
    plain = np.asarray(planner.planner_action(state, params, planner.DEFAULT))
    peak_label = planner.DEFAULT.replace(label_point="peak", peak_slope=0.8)
    peak = np.asarray(planner.planner_action(state, params, peak_label))
    assert 0.3 <= np.abs(plain).max() <= 0.7, plain
    assert np.abs(peak).min() >= 0.75, peak
    np.testing.assert_array_equal(np.sign(peak), np.sign(plain))


def test_planner_params_validation_names_the_field():
    with pytest.raises(ValueError, match="PlannerParams.cell_m"):
        planner.PlannerParams(cell_m=-1.0).validate()
    with pytest.raises(ValueError, match="PlannerParams.objective"):
        planner.PlannerParams(objective="sum").validate()
    with pytest.raises(ValueError, match="PlannerParams.escape_shift_cells"):
        planner.PlannerParams(escape_shift_cells=9).validate()
    with pytest.raises(ValueError, match="PlannerParams.clearance_step_m"):
        planner.PlannerParams(clearance_step_m=-0.5).validate()
    with pytest.raises(ValueError, match="PlannerParams.corner_tolerance_m"):
        planner.PlannerParams(corner_tolerance_m=-1.0).validate()
    with pytest.raises(ValueError, match="PlannerParams.follow_per_m"):
        planner.PlannerParams(follow_per_m=2.0).validate()
    with pytest.raises(ValueError, match="PlannerParams.label_point"):
        planner.PlannerParams(label_point="end").validate()
    with pytest.raises(ValueError, match="PlannerParams.peak_slope"):
        planner.PlannerParams(peak_slope=1.5).validate()


# ---------------------------------------------------------------------------------------------------------
# reactive baseline
# ---------------------------------------------------------------------------------------------------------
def test_reactive_steers_away_from_what_the_lidar_sees():
    nav = jnp.zeros(12).at[3:6].set(jnp.array([0.0, 1.0, 0.0])).at[6:9].set(jnp.array([0.0, 0.0, 1.0]))
    euler = jnp.zeros(3)

    def act(center):
        scan = qlidar.scan(jnp.zeros(3), euler, jnp.asarray([center], jnp.float32), jnp.ones(1) * 3.0,
                           jnp.ones(1, bool))
        return np.asarray(reactive_action(scan, nav))

    left = act([12.0, 4.0, 0.0])  # ahead and to the left (+y = +n here): push to -n
    assert left[0] < -0.5 and abs(left[1]) < 0.3
    above = act([12.0, 0.0, 4.0])  # ahead and above (+z = +b): push to -b
    assert above[1] < -0.5 and abs(above[0]) < 0.3
    np.testing.assert_array_equal(act([-12.0, 0.0, 0.0]), 0.0)  # behind: ignored
    np.testing.assert_array_equal(np.asarray(reactive_action(jnp.zeros((15, 15)), nav)), 0.0)


# ---------------------------------------------------------------------------------------------------------
# generalisation families
# ---------------------------------------------------------------------------------------------------------
def _world_arrays(spec):
    m = np.asarray(spec.mask)
    n = int(spec.num_waypoints)
    return np.asarray(spec.waypoints)[:n], np.asarray(spec.centers)[m], np.asarray(spec.radii)[m]


def _path_points(wp):
    path = qpath.path_from_waypoints(jnp.asarray(wp, jnp.float32))
    u = jnp.linspace(0.0, path.length, 600)
    return np.asarray(jax.vmap(lambda s: qpath.evaluate(path, s)[0])(u))


def test_novel_families_are_seeded_and_never_training_scenarios():
    for name in novel.FAMILIES:
        assert name not in qscen.SCENARIOS
        a, b = novel.family_specs(name, 7, 3), novel.family_specs(name, 7, 3)
        c = novel.family_specs(name, 8, 3)
        np.testing.assert_array_equal(np.asarray(a[2].centers), np.asarray(b[2].centers))
        assert not np.array_equal(np.asarray(a[0].centers), np.asarray(c[0].centers))
    with pytest.raises(ValueError, match="unknown scenario"):
        qenv.make("forest")
    with pytest.raises(ValueError, match="unknown world family"):
        novel.family_specs("maze", 0, 3)


def test_wall_gap_blocks_the_path_and_leaves_one_opening_in_reach():
    for spec in novel.family_specs("wall_gap", 0, 10):
        wp, c, r = _world_arrays(spec)
        pts = _path_points(wp)
        gap = np.min(np.linalg.norm(pts[:, None] - c[None], axis=-1) - r[None], axis=1)
        assert gap.min() <= 1.0  # the path itself collides
        # the wall's plane: a grid of points around the middle; free ones (clear by > 2 m) lie within reach
        base = pts[len(pts) // 2]
        tan = pts[len(pts) // 2 + 1] - pts[len(pts) // 2 - 1]
        h, v = novel._normal_plane(tan / np.linalg.norm(tan))
        g = np.linspace(-16, 16, 65)
        q = base + g[:, None, None] * h + g[None, :, None] * v
        clear = np.min(np.linalg.norm(q[..., None, :] - c, axis=-1) - r, axis=-1)
        free = clear > 2.0
        assert free.any()
        rad = np.hypot(g[:, None], g[None, :])
        # the only way through is the opening (centre 6.5-9.5 m off the path, free radius <= 3 m + 1 m safety):
        # nothing near the path, nothing beyond the action's reach (14 m at the corners)
        reach = free & (rad <= 10.0 * np.sqrt(2.0))
        pts_free = np.stack(np.meshgrid(g, g, indexing="ij"), -1)[reach]
        assert len(pts_free) and rad[free].min() > 3.0
        # one opening: the free points within reach form one cluster, not a ring around the path
        assert np.max(np.linalg.norm(pts_free[:, None] - pts_free[None], axis=-1)) <= 16.0


def test_forest_and_slalom_geometry():
    for spec in novel.family_specs("forest", 1, 5):
        _, c, r = _world_arrays(spec)
        assert 40 <= len(c) <= 55 and np.all((0.8 <= r) & (r <= 2.0))
        d = np.linalg.norm(c[:, None] - c[None], axis=-1) - r[:, None] - r[None]
        assert np.min(d[~np.eye(len(c), dtype=bool)]) >= 4.0 - 1e-6
    for spec in novel.family_specs("slalom", 1, 5):
        wp, c, r = _world_arrays(spec)
        pts = _path_points(wp)
        for ck, rk in zip(c, r, strict=True):  # every sphere covers the path (by 1.5 m at least, minus polyline error)
            assert np.min(np.linalg.norm(pts - ck, axis=1)) < rk - 1.0


def test_chicane_and_open_clutter_geometry():
    """chicane: two spheres, each covering the path (by >= 2 m on the waypoint polyline, >= 1 m on the QPMI path),
    on opposite sides (their
    offsets from the path more than 120 degrees apart: 180 +- 20 in the normal plane, which turns with the
    path) with a passage between them beyond both safety radii;
    open_clutter: 25-40 spheres whose surfaces all stay >= 1.4 m from the QPMI path, beyond the 1 m safety radius
    (no detour needed)."""
    for spec in novel.family_specs("chicane", 3, 10):
        wp, c, r = _world_arrays(spec)
        pts = _path_points(wp)
        assert len(c) == 2
        dist = np.linalg.norm(pts[:, None] - c[None], axis=-1)
        assert np.all(dist.min(axis=0) < r - 1.0)  # covered by >= 2 m on the polyline; the QPMI path bends off it
        offsets = c - pts[dist.argmin(axis=0)]
        cos = offsets[0] @ offsets[1] / np.linalg.norm(offsets[0]) / np.linalg.norm(offsets[1])
        assert cos < -0.5, cos
        assert np.linalg.norm(c[0] - c[1]) - r.sum() - 2.0 >= 1.5
    for spec in novel.family_specs("open_clutter", 3, 10):
        wp, c, r = _world_arrays(spec)
        pts = _path_points(wp)
        assert 25 <= len(c) <= 40 and np.all((1.0 <= r) & (r <= 3.0))
        assert np.min(np.linalg.norm(pts[:, None] - c[None], axis=-1) - r[None]) >= 1.4


def test_visible_planner_plans_around_only_what_the_scan_hits():
    """A sphere hidden behind a larger one is not in the visible planner's world: its action equals the full
    planner's on the world without it. The same sphere moved into view, on the side the plan takes, does
    change the visible plan (so the equality is not vacuous)."""
    wp = [[0.0, 0.0, 0.0], [30.0, 0.0, 0.0], [60.0, 0.0, 0.0]]
    front = ([13.0, 0.0, 0.0], 4.0)
    worlds = {
        "hidden": [front, ([21.0, 2.0, 2.0], 2.5)],
        "in_view": [front, ([9.0, 4.0, 4.0], 2.5)],
        "alone": [front],
    }
    params, states = None, {}
    for name, spheres in worlds.items():
        env = qenv.make(qscen.fixed_spec(wp, [c for c, _ in spheres], [r for _, r in spheres], start_noise_m=0.0))
        params = env.default_params
        states[name] = env.reset(jax.random.PRNGKey(0), params)[1]  # at the path's start
    s = states["hidden"]
    seen = qlidar.visible_spheres(s.quad[0:3], s.quad[3:6], s.world.centers, s.world.radii, s.world.mask,
                                  params.lidar_range_m)
    np.testing.assert_array_equal(np.asarray(seen[:2]), [True, False])
    act = {name: np.asarray(planner.planner_action(st, params, planner.VISIBLE)) for name, st in states.items()}
    reference = np.asarray(planner.planner_action(states["alone"], params, planner.DEFAULT))
    np.testing.assert_allclose(act["hidden"], reference, atol=1e-6)
    np.testing.assert_allclose(act["alone"], reference, atol=1e-6)
    assert np.max(np.abs(act["in_view"] - reference)) > 0.05, (act, reference)
