"""Privileged planner: a maximum-clearance corridor through spheres the agent only sees with its LiDAR.

The upper bound of every table, and the teacher of `quadjax.training.ppo`'s distillation loss: it *knows* the world's
spheres (the learned agent does not) but flies through exactly the agent's action space -- every 0.1 s it
commands a waypoint offset on the plane ``lookahead_m`` ahead (eq 3.26-3.27), and the same controller and
alternative path fly it.

Receding-horizon plan, recomputed at every agent step (pure JAX; jit and vmap over environments):

1. **Slices.** The path ahead of the closest point is cut every ``slice_m`` of arc length up to
   ``horizon_m``. Each slice carries a lateral grid (``cell_m`` spacing, ``half_width_m`` either side) in a
   *world-anchored* frame: h = unit(z x t) (horizontal, left of the tangent) and v = t x h. The thesis's
   Frenet n/b frame can spin by hundreds of degrees per metre on some random paths, so a grid in (n, b)
   coordinates would teleport from one slice to the next; h/v turns only as fast as the tangent does.
2. **Clearance.** For every cell, the distance to the nearest sphere surface minus the safety radius
   (collision at r + 1 m), capped at ``clearance_cap_m`` (beyond that more room buys nothing). Cells the
   action cannot command (|o.n| or |o.b| > the action scale, in that slice's own n/b frame) are blocked.
   The sphere centre is expressed in slice coordinates (x_c, y_c, z_c) so that
   |q - c|^2 = (x - x_c)^2 + (y - y_c)^2 + z_c^2 is separable over the grid axes.
3. **Widest path** (a bottleneck dynamic program, backwards over the slices, a `lax.scan`):
   W_S = C_S, W_s = min(C_s, maxpool_3x3(W_{s+1})): the best worst-clearance any corridor from a cell to the
   horizon can keep, moving at most one cell sideways per slice.
4. **Trace** forward from the quadcopter's own cell to the lookahead slice, each time to the neighbour with
   the largest W (ties to the cell nearest the path, which also pulls the plan back onto the path once the
   obstacles are behind; and among those to the left and up: ``side_bias_per_m`` is smaller than the pull to
   the path, so it never moves a plan off a free path, but where an obstacle is symmetric about the path --
   a sphere or a cup centred on it -- it makes the choice of side a function of what the quadcopter sees, not
   of grid-order accidents; a learner regressing on the teacher's actions would otherwise average the
   symmetric choices to the middle, straight into the obstacle). The plan's world-frame offset at the
   lookahead slice, expressed in the lookahead point's n/b frame and divided by the action scale, is the
   action.
5. **Escape** (``escape_shift_cells`` > 0, the ``escape`` teacher): where the best corridor's bottleneck is
   negative -- no corridor moving one cell per slice stays clear, typically because the quadcopter is already
   late for a detour (a student's state, not the planner's own) -- every corridor is equally "blocked", the
   bottleneck only ranks how deep each cuts into its worst sphere, and the trace falls back to the path. There
   the plan is redone with corridors that may move up to that many cells per slice (steeper than 45 degrees),
   which still find the way round where the controller can still fly it.
6. **Objective** (``objective``): "bottleneck" (the widest path above) or "deficit": the corridor of least
   sum over slices of the squared clearance deficit (``clearance_cap_m`` - C)^2, blocked slices costing more
   than any free corridor (`deficit_cost`), the same DP with a sum in place of the min. The widest path gives
   room only at its tightest point; the deficit corridor at every sphere it passes.
7. **Corner set** (`plan_corner_offsets`, for ``corner_tolerance_m`` > 0): instead of the one plan, the plan of
   every quadrant whose corridor is acceptable (within the tolerance of the best), the chosen plan in the rows
   of the others: the labels of the multiple-choice distillation loss (``bc_candidates``), with which a student
   learns one of several equally good detours instead of their mean.
8. **Label point** (``label_point``): the action reads the plan at the lookahead slice, or ("peak") at the
   plan's first peak -- the slice from which its distance from the path stops growing -- where the plan gets
   there at its steepest (``peak_slope`` cells per slice): round a closed obstacle the lookahead label ramps
   up over the approach (0.4 ... 0.6 on the dead end), the peak label asks for the corner from the first step.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from flax import struct

from quadjax import registry as qregistry
from quadjax.agents.policy import Policy
from quadjax.sim import lidar as qlidar
from quadjax.sim import path as qpath
from quadjax.sim.params import check_range

NEG = -1e9  # blocked cell value
FOLLOW_MIN_M = 0.5  # `PlannerParams.follow_per_m`: a displacement from the path shorter than this has no side
OBJECTIVES = ("bottleneck", "deficit")
LABEL_POINTS = ("lookahead", "peak")
CULL_MARGIN_M = 1e-3  # `clearance_grid`: slack of its lower bound on a sphere's nearest cell (float rounding)
BLOCKED_COST = 1e4  # deficit objective: a slice inside a sphere's safety radius costs more than any free corridor


@struct.dataclass
class PlannerParams:
    """Resolution and margins of the plan (static fields fix the array shapes of the compiled program)."""

    slice_m: float = struct.field(pytree_node=False, default=1.0)
    cell_m: float = struct.field(pytree_node=False, default=1.0)
    half_width_m: float = struct.field(pytree_node=False, default=14.0)
    horizon_m: float = struct.field(pytree_node=False, default=25.0)
    max_spheres: int = struct.field(pytree_node=False, default=8)  # nearest spheres considered
    clearance_cap_m: float = 3.0  # clearance beyond this (surface + safety radius) is not worth more
    tie_break_per_m: float = 0.02  # preference for cells near the path among equally wide corridors
    side_bias_per_m: float = 0.005  # among those, for cells to the left (+h) and above (+v): a consistent teacher
    # Plan around only the spheres the current LiDAR scan hits (`quadjax.sim.lidar.visible_spheres`): a teacher
    # whose labels are a function of what the student observes (no spheres between rays or behind others).
    visible_only: bool = struct.field(pytree_node=False, default=False)
    # Where the plan has no free corridor (bottleneck < 0: a state the student reached and the plan would not
    # have), replan letting the corridor move up to this many cells sideways per slice (0: no replan).
    escape_shift_cells: int = struct.field(pytree_node=False, default=0)
    # "bottleneck": the widest path (max over corridors of the min clearance). "deficit": the corridor of least
    # sum over slices of the squared clearance deficit (clearance_cap_m - C)^2 (`deficit_cost`), so that every
    # sphere passed is given room, not only the tightest one.
    objective: str = struct.field(pytree_node=False, default="bottleneck")
    # Clearance quantum (0: off): the bottleneck objective compares corridors on floor(C / step) step, so that
    # corridors whose worst clearances differ by a fraction of a step -- the corners round a shell, whose
    # ranking hangs on a sphere's jitter the scan cannot resolve -- tie, and the tie terms below choose.
    clearance_step_m: float = 0.0
    # Among tied corridors, preference per metre for cells on the side the quadcopter is already displaced to
    # (its offset from the path at slice 0, once over FOLLOW_MIN_M): a teacher whose choice between symmetric
    # detours follows the student's own commitment, an observable, instead of contradicting it.
    follow_per_m: float = 0.0
    # Quadrant choice (0: off): the widest corridor is planned separately for each quadrant of the lateral
    # frame (left/right x up/down; the corridor confined to it from the lookahead slice on). Every quadrant
    # whose bottleneck reaches tau = max(min(best, this), best - this) is acceptable, and among those the one
    # toward the quadcopter's displacement (beyond FOLLOW_MIN_M) is taken, else left/up; the plan is then that
    # quadrant's. Round a shell or a cup the corner is then the same for every world that looks alike.
    corner_tolerance_m: float = 0.0
    # Where on the plan the action is read: "lookahead" -- its offset at the lookahead slice (eq 3.27 inverted
    # there); "peak" -- its offset at its first peak from the lookahead slice on (where its distance from the
    # path stops growing): the displacement it is heading for. Round a closed obstacle the lookahead label ramps up
    # over the approach along the 45-degree corridor (0.1 ... 0.6 on the dead end); the peak label asks for the
    # corner from the first step the plan needs it, so a student that under-reacts still leaves early.
    label_point: str = struct.field(pytree_node=False, default="lookahead")
    # "peak" only: the peak is the label only where the plan gets there moving at least this many cells per
    # slice on average (1: the corridor's steepest, a detour that is just in time; the lookahead label
    # elsewhere). 0: always. Reading a far peak everywhere cuts corners round nearer spheres (as a policy:
    # forest 87 %, slope 0).
    peak_slope: float = 0.0

    @property
    def has_corner_set(self) -> bool:
        """Whether `plan_corner_offsets` applies: the quadrant choice on the bottleneck objective, no escape."""
        return self.corner_tolerance_m > 0.0 and self.objective == "bottleneck" and self.escape_shift_cells == 0

    @property
    def num_cells(self) -> int:
        return 2 * int(round(self.half_width_m / self.cell_m)) + 1

    @property
    def num_slices(self) -> int:
        return int(round(self.horizon_m / self.slice_m)) + 1

    def validate(self) -> PlannerParams:
        o = "PlannerParams"
        check_range(o, "slice_m", self.slice_m, 0.05, 10.0)
        check_range(o, "cell_m", self.cell_m, 0.05, 10.0)
        check_range(o, "half_width_m", self.half_width_m, self.cell_m, 100.0)
        check_range(o, "horizon_m", self.horizon_m, self.slice_m, 500.0)
        check_range(o, "max_spheres", self.max_spheres, 1, 4096)
        check_range(o, "clearance_cap_m", self.clearance_cap_m, 0.0, 100.0, low_inclusive=False)
        check_range(o, "tie_break_per_m", self.tie_break_per_m, 0.0, 1.0)
        check_range(o, "side_bias_per_m", self.side_bias_per_m, 0.0, 1.0)
        check_range(o, "escape_shift_cells", self.escape_shift_cells, 0, 5)
        check_range(o, "clearance_step_m", self.clearance_step_m, 0.0, 10.0)
        check_range(o, "follow_per_m", self.follow_per_m, 0.0, 1.0)
        check_range(o, "corner_tolerance_m", self.corner_tolerance_m, 0.0, 10.0)
        check_range(o, "peak_slope", self.peak_slope, 0.0, 1.0)
        if self.objective not in OBJECTIVES:
            raise ValueError(f"PlannerParams.objective = {self.objective!r}: allowed {OBJECTIVES}")
        if self.label_point not in LABEL_POINTS:
            raise ValueError(f"PlannerParams.label_point = {self.label_point!r}: allowed {LABEL_POINTS}")
        return self


def clearance_grid(
    points: jax.Array,
    h: jax.Array,
    v: jax.Array,
    tangents: jax.Array,
    centers: jax.Array,
    radii: jax.Array,
    mask: jax.Array,
    grid: jax.Array,
    safety_radius_m: float,
    cap: float | jax.Array | None = None,
) -> jax.Array:
    """Distance from each slice cell to the nearest sphere surface minus the safety radius, (S, G, G); with
    ``cap``, that distance capped there, min(C, cap) (the planner's ``clearance_cap_m``).

    Slice s has origin ``points[s]`` and lateral axes ``h[s]``, ``v[s]`` (normal ``tangents[s]``); cell
    (i, j) is the point points[s] + grid[i] h[s] + grid[j] v[s]. The sphere centre in slice coordinates
    (x_c, y_c, z_c) makes |q - c|^2 = (x - x_c)^2 + (y - y_c)^2 + z_c^2 separable over the grid axes. Spheres
    are folded in one at a time (a loop), so memory stays at one (S, G, G) slab whatever the obstacle count.

    Only the spheres that can matter are folded in: occupied slots (``mask``) and, with ``cap``, those whose
    surface comes within ``cap`` of some cell -- a sphere whose every cell value is >= cap leaves min(C, cap)
    as it is. The test is a lower bound on the fold's own cell values, per slice: the grid spans
    [-w, w]^2 (w = max |grid|), so (x - x_c)^2 >= max(|x_c| - w, 0)^2 for every cell (IEEE rounding is
    monotone), and likewise for y; a margin of 1 mm covers the different order of the sums. The minimum is
    exact and order-free, so the result is bitwise that of folding in every occupied slot. The loop runs as
    many times as there are such spheres (under `jax.vmap`, the most of any batch element): the training
    worlds' 16 slots hold ~7 spheres, a few of them within reach of the 20 m plan."""
    rel = centers[None, :, :] - points[:, None, :]  # (S, K, 3)
    xc = jnp.einsum("skd,sd->ks", rel, h)  # (K, S)
    yc = jnp.einsum("skd,sd->ks", rel, v)
    zc = jnp.einsum("skd,sd->ks", rel, tangents)
    use = mask
    if cap is not None:
        w = jnp.max(jnp.abs(grid))
        ex, ey = jnp.maximum(jnp.abs(xc) - w, 0.0), jnp.maximum(jnp.abs(yc) - w, 0.0)
        nearest = jnp.min(jnp.sqrt(zc * zc + ex * ex + ey * ey), axis=1) - radii - safety_radius_m  # (K,)
        use = mask & (nearest < cap + CULL_MARGIN_M)
    order = jnp.argsort(~use, stable=True)  # the spheres to fold first
    xc, yc, zc, radii = xc[order], yc[order], zc[order], radii[order]

    def fold(k, best):
        d2 = jnp.square(grid[:, None] - xc[k][:, None, None]) + jnp.square(grid[None, :] - yc[k][:, None, None])
        surface = jnp.sqrt(d2 + jnp.square(zc[k])[:, None, None]) - radii[k] - safety_radius_m
        return jnp.minimum(best, surface)

    init = jnp.full((points.shape[0], grid.shape[0], grid.shape[0]), jnp.inf, points.dtype)
    best = jax.lax.fori_loop(0, jnp.sum(use.astype(jnp.int32)), fold, init)
    return best if cap is None else jnp.minimum(best, cap)


def nearest_spheres(
    position: jax.Array, centers: jax.Array, radii: jax.Array, mask: jax.Array, count: int
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """The ``count`` spheres whose surfaces are nearest to ``position`` (masked slots last)."""
    if count >= centers.shape[0]:
        return centers, radii, mask
    gap = jnp.where(mask, jnp.linalg.norm(centers - position, axis=-1) - radii, jnp.inf)
    _, idx = jax.lax.top_k(-gap, count)
    return centers[idx], radii[idx], mask[idx]


def maxpool3(x: jax.Array) -> jax.Array:
    """3 x 3 max-pool with 'same' padding over the last two axes (separable shifted maxima; XLA's CPU
    reduce_window is several times slower)."""
    p = jnp.pad(x, [(0, 0)] * (x.ndim - 2) + [(1, 1), (0, 0)], constant_values=NEG)
    x = jnp.maximum(jnp.maximum(p[..., :-2, :], p[..., 1:-1, :]), p[..., 2:, :])
    p = jnp.pad(x, [(0, 0)] * (x.ndim - 1) + [(1, 1)], constant_values=NEG)
    return jnp.maximum(jnp.maximum(p[..., :-2], p[..., 1:-1]), p[..., 2:])


def maxpool(x: jax.Array, shift: int) -> jax.Array:
    """(2 shift + 1)^2 max-pool with 'same' padding over the last two axes (`maxpool3` for shift 1)."""
    if shift == 1:
        return maxpool3(x)
    w = 2 * shift + 1
    n0, n1 = x.shape[-2], x.shape[-1]
    p = jnp.pad(x, [(0, 0)] * (x.ndim - 2) + [(shift, shift), (0, 0)], constant_values=NEG)
    x = jnp.max(jnp.stack([p[..., k:k + n0, :] for k in range(w)]), axis=0)
    p = jnp.pad(x, [(0, 0)] * (x.ndim - 1) + [(shift, shift)], constant_values=NEG)
    return jnp.max(jnp.stack([p[..., k:k + n1] for k in range(w)]), axis=0)


def deficit_cost(clear: jax.Array, cap: float) -> jax.Array:
    """Per-cell reward (the negated cost) of the ``deficit`` objective from the clearance grid (NEG: out of reach).

    Free cells (0 <= C <= cap) cost (cap - C)^2; blocked cells (C < 0) cost BLOCKED_COST (1 + |C|), more than a
    whole corridor of free cells (S cap^2 < 1e3), deeper ones more; cells out of reach -NEG (never taken)."""
    c = jnp.minimum(clear, cap)
    cost = jnp.where(c >= 0.0, jnp.square(cap - c), BLOCKED_COST * (1.0 - c))
    return jnp.where(clear <= 0.5 * NEG, NEG, -cost)


def widest_values(cost: jax.Array, shift: int, additive: bool = False) -> jax.Array:
    """The backward pass of `widest_corridor`: W (S, G, G), W_S = C_S, W_s = min(C_s, maxpool(W_{s+1}))
    (``additive``: C_s + maxpool(W_{s+1}))."""

    def backward(w_next, c):
        w = jnp.maximum(c + maxpool(w_next, shift), NEG) if additive else jnp.minimum(c, maxpool(w_next, shift))
        return w, w

    w_last = cost[-1]
    _, w_rest = jax.lax.scan(backward, w_last, cost[:-1], reverse=True)
    return jnp.concatenate([w_rest, w_last[None]], axis=0)


def widest_corridor(
    cost: jax.Array, start: tuple[jax.Array, jax.Array], steps: jax.Array, dist_pen: jax.Array, shift: int,
    additive: bool = False, peak: bool = False, peak_slope: float | jax.Array = 0.0,
) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """Widest-path DP over slice costs (S, G, G) and its forward trace from cell ``start`` of slice 0, moving
    at most ``shift`` cells sideways per slice: (cell ix, cell iy at the label slice, bottleneck at start, the
    label slice: ``steps``, or with ``peak`` that of the trace's first peak, `trace_corridor`).

    ``additive``: W_s = C_s + maxpool(W_{s+1}) instead of min(C_s, maxpool(W_{s+1})): the corridor of the
    largest *sum* of C (with C = -cost, `deficit_cost`: the least total cost); the value returned is that sum."""
    return trace_corridor(widest_values(cost, shift, additive), start, steps, dist_pen, shift, peak, peak_slope)


def trace_corridor(
    widest: jax.Array, start: tuple[jax.Array, jax.Array], steps: jax.Array, dist_pen: jax.Array, shift: int,
    peak: bool = False, peak_slope: float | jax.Array = 0.0,
) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """The forward trace of `widest_corridor` through the DP values W (S, G, G) of `widest_values`: from cell
    ``start`` of slice 0, each slice to the neighbour (at most ``shift`` cells sideways) of largest
    W - ``dist_pen``: (cell ix, cell iy, W at the start, slice index) at slice ``steps``, or with ``peak``
    (static) at the trace's first peak from ``steps`` on -- the slice from which its distance from the path (in
    cells, Chebyshev: the action square's norm) stops growing, the displacement the plan is heading for -- where
    the trace gets there moving at least ``peak_slope`` cells per slice on average (`PlannerParams.label_point`)."""
    num_s, num_g = widest.shape[0], widest.shape[1]
    half = (num_g - 1) // 2
    k = 2 * shift + 1
    padded = jnp.pad(widest - dist_pen[None], ((0, 0), (shift, shift), (shift, shift)), constant_values=2 * NEG)

    def forward(carry, s):
        ix, iy, best = carry
        window = jax.lax.dynamic_slice(padded[s], (ix, iy), (k, k))  # neighbours ix-shift..ix+shift
        j = jnp.argmax(window.reshape(-1))
        moved = (jnp.clip(ix + j // k - shift, 0, num_g - 1), jnp.clip(iy + j % k - shift, 0, num_g - 1))
        if peak:  # static: trace on, keep the farthest cell from the lookahead slice on until the trace turns back
            ix, iy = moved
            far = jnp.maximum(jnp.abs(ix - half), jnp.abs(iy - half))  # Chebyshev: the action square's norm
            passed = best[4] | ((s > steps) & (far < best[3]))
            take = (s >= steps) & (far > best[3]) & ~passed
            best = (*(jnp.where(take, a, b) for a, b in zip((ix, iy, s, far), best[:4], strict=True)), passed,
                    *(jnp.where(s == steps, a, b) for a, b in zip((ix, iy), best[5:], strict=True)))
        else:
            keep = s > steps  # trace only up to the lookahead slice (``steps`` may be traced)
            ix, iy = jnp.where(keep, ix, moved[0]), jnp.where(keep, iy, moved[1])
        return (ix, iy, best), None

    ix0, iy0 = start
    bottleneck = widest[0, ix0, iy0]
    steps = jnp.asarray(steps, jnp.int32)
    # peak only: (peak cell x, y, its slice, its Chebyshev distance, passed, lookahead cell x, y)
    none = (ix0, iy0, steps, jnp.asarray(-1, jnp.int32), jnp.asarray(False), ix0, iy0) if peak else ()
    (ix, iy, best), _ = jax.lax.scan(forward, (ix0, iy0, none), jnp.arange(1, num_s))
    if not peak:
        return ix, iy, bottleneck, steps
    px, py, ps, _, _, lx, ly = best
    moved = jnp.maximum(jnp.abs(px - ix0), jnp.abs(py - iy0))
    urgent = moved >= peak_slope * ps
    return jnp.where(urgent, px, lx), jnp.where(urgent, py, ly), bottleneck, jnp.where(urgent, ps, steps)


class _Problem(NamedTuple):
    """One state's planning problem: slice costs, the trace's tie terms, its start and the lateral axes."""

    cost: jax.Array  # (S, G, G) clearance (or the deficit objective's reward); NEG out of reach
    dist_pen: jax.Array  # (G, G) subtracted from W when tracing: ties to the path, the side bias, follow
    start: tuple[jax.Array, jax.Array]  # the quadcopter's cell at slice 0
    steps: jax.Array  # the lookahead slice
    side: jax.Array  # (2,) the quadcopter's displacement direction on the h/v grid, or 0 (`_side`)
    grid: jax.Array  # (G,) cell coordinates
    h: jax.Array  # (S, 3) lateral axes of the slices
    v: jax.Array


def _problem(
    path: qpath.Path, centers: jax.Array, radii: jax.Array, mask: jax.Array, position: jax.Array,
    u_closest: jax.Array, lookahead_m: float, action_scale_m: float, safety_radius_m: float, planner: PlannerParams,
) -> _Problem:
    """Steps 1-2 of the module docstring and the trace's tie terms, before the objective's transformations."""
    num_s, num_g = planner.num_slices, planner.num_cells
    half = (num_g - 1) // 2
    grid = (jnp.arange(num_g, dtype=jnp.float32) - half) * planner.cell_m
    u = jnp.minimum(u_closest + planner.slice_m * jnp.arange(num_s, dtype=jnp.float32), path.length)
    pts, tans, nrm, bin_ = jax.vmap(lambda s: qpath.frame(path, s))(u)
    h, v = jax.vmap(qpath.lateral_frame)(tans)
    centers, radii, mask = nearest_spheres(position, centers, radii, mask, planner.max_spheres)
    clear = clearance_grid(pts, h, v, tans, centers, radii, mask, grid, safety_radius_m, planner.clearance_cap_m)
    # Reach: the offset o = x h + y v must be commandable, |o.n| and |o.b| <= scale in the slice's own frame.
    def coord(axis):  # o . axis for every cell of every slice
        return (grid[None, :, None] * jnp.sum(h * axis, -1)[:, None, None]
                + grid[None, None, :] * jnp.sum(v * axis, -1)[:, None, None])

    on, ob = coord(nrm), coord(bin_)
    reach = (jnp.abs(on) <= action_scale_m) & (jnp.abs(ob) <= action_scale_m)
    cost = jnp.where(reach, clear, NEG)

    # The quadcopter's cell at slice 0 (its offset from the closest path point, on the h/v grid).
    rel = position - pts[0]
    ix = jnp.clip(jnp.round(rel @ h[0] / planner.cell_m).astype(jnp.int32) + half, 0, num_g - 1)
    iy = jnp.clip(jnp.round(rel @ v[0] / planner.cell_m).astype(jnp.int32) + half, 0, num_g - 1)
    steps = jnp.clip(jnp.round(lookahead_m / planner.slice_m).astype(jnp.int32), 1, num_s - 1)
    dist_pen = planner.tie_break_per_m * jnp.sqrt(grid[:, None] ** 2 + grid[None, :] ** 2)
    dist_pen = dist_pen - planner.side_bias_per_m * (grid[:, None] + grid[None, :])
    side = _side(rel @ h[0], rel @ v[0])
    if planner.follow_per_m > 0.0:  # static
        dist_pen = dist_pen - planner.follow_per_m * (grid[:, None] * side[0] + grid[None, :] * side[1])
    if planner.objective == "deficit":  # static
        cost = deficit_cost(cost, planner.clearance_cap_m)
    elif planner.clearance_step_m > 0.0:  # static: see `PlannerParams.clearance_step_m`
        cost = jnp.where(cost > 0.5 * NEG, jnp.floor(cost / planner.clearance_step_m) * planner.clearance_step_m,
                         cost)
    return _Problem(cost, dist_pen, (ix, iy), steps, side, grid, h, v)


def plan_offset(
    path: qpath.Path,
    centers: jax.Array,
    radii: jax.Array,
    mask: jax.Array,
    position: jax.Array,
    u_closest: jax.Array,
    lookahead_m: float,
    action_scale_m: float,
    safety_radius_m: float,
    planner: PlannerParams,
) -> tuple[jax.Array, jax.Array]:
    """(world-frame offset at the lookahead point (3,), the plan's value ()) for one state: its bottleneck
    clearance, or for the ``deficit`` objective minus its total cost."""
    pb = _problem(path, centers, radii, mask, position, u_closest, lookahead_m, action_scale_m, safety_radius_m,
                  planner)
    cost = pb.cost
    additive = planner.objective == "deficit"  # static
    peak, slope = planner.label_point == "peak", planner.peak_slope  # static
    if planner.corner_tolerance_m > 0.0 and not additive:  # static: see `PlannerParams.corner_tolerance_m`
        confined, widest = _quadrants(pb)
        _, chosen = _quadrant_choice(widest[:, 0, pb.start[0], pb.start[1]], pb.side, planner.corner_tolerance_m)
        cost = confined[chosen]
        jx, jy, value, js = trace_corridor(widest[chosen], pb.start, pb.steps, pb.dist_pen, 1, peak, slope)
    else:
        jx, jy, value, js = widest_corridor(cost, pb.start, pb.steps, pb.dist_pen, 1, additive, peak, slope)
    if planner.escape_shift_cells > 0:  # static: the default compiles none of it
        # bottleneck < 0 / a deficit sum with at least one blocked slice: no corridor stays clear
        blocked = value <= -BLOCKED_COST if additive else value < 0.0
        escape = widest_corridor(cost, pb.start, pb.steps, pb.dist_pen, planner.escape_shift_cells, additive, peak,
                                 slope * planner.escape_shift_cells)
        jx, jy, value, js = (jnp.where(blocked, a, b) for a, b in zip(escape, (jx, jy, value, js), strict=True))
    offset = pb.grid[jx] * pb.h[js] + pb.grid[jy] * pb.v[js]
    return offset, value


def plan_corner_offsets(
    path: qpath.Path, centers: jax.Array, radii: jax.Array, mask: jax.Array, position: jax.Array,
    u_closest: jax.Array, lookahead_m: float, action_scale_m: float, safety_radius_m: float, planner: PlannerParams,
) -> tuple[jax.Array, jax.Array]:
    """The quadrant teacher's *set* of acceptable plans: (world-frame offsets at the lookahead point (4, 3), their
    bottlenecks (4,)), one per quadrant of `QUADRANTS`, the plan confined to it from the lookahead slice on.

    A quadrant whose corridor does not keep the tolerance tau of ``corner_tolerance_m`` (see `PlannerParams`)
    gets the chosen quadrant's plan instead -- the plan `plan_offset` returns with the same params -- so every
    row is acceptable and the chosen plan is always one of them. For the multiple-choice distillation loss
    (`quadjax.training.losses.distillation_sums` with a candidate axis): round a shell whose four corners are equally
    good the student is taught "one of these", not their mean."""
    if not planner.has_corner_set:
        raise ValueError("plan_corner_offsets: needs PlannerParams.objective 'bottleneck', corner_tolerance_m > 0 "
                         "and escape_shift_cells 0")
    pb = _problem(path, centers, radii, mask, position, u_closest, lookahead_m, action_scale_m, safety_radius_m,
                  planner)
    confined, widest = _quadrants(pb)
    widths = widest[:, 0, pb.start[0], pb.start[1]]
    ok, chosen = _quadrant_choice(widths, pb.side, planner.corner_tolerance_m)

    def plan(w):
        jx, jy, value, js = trace_corridor(w, pb.start, pb.steps, pb.dist_pen, 1, planner.label_point == "peak",
                                           planner.peak_slope)
        return pb.grid[jx] * pb.h[js] + pb.grid[jy] * pb.v[js], value

    offsets, values = jax.vmap(plan)(widest)
    offsets = jnp.where(ok[:, None], offsets, offsets[chosen])
    return offsets, jnp.where(ok, values, values[chosen])


QUADRANTS = ((1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0))  # (h, v) signs: left/up first


def _side(dx: jax.Array, dy: jax.Array) -> jax.Array:
    """Unit (h, v) direction of a displacement (dx, dy) from the path; zero under FOLLOW_MIN_M (no side yet)."""
    norm = jnp.sqrt(dx * dx + dy * dy)
    return jnp.where(norm > FOLLOW_MIN_M, jnp.stack([dx, dy]) / jnp.maximum(norm, 1e-6), 0.0)


def _quadrants(pb: _Problem) -> tuple[jax.Array, jax.Array]:
    """(the slice costs confined to each quadrant of `QUADRANTS` from the lookahead slice on (4, S, G, G), each
    quadrant's DP values W (4, S, G, G) of `widest_values`; W[:, 0] at the quadcopter's cell is its bottleneck)."""
    late = (jnp.arange(pb.cost.shape[0]) >= pb.steps)[:, None, None]
    grid = pb.grid

    def confined(sign):
        inside = (grid[:, None] * sign[0] >= 0.0) & (grid[None, :] * sign[1] >= 0.0)
        return jnp.where(late & ~inside[None], NEG, pb.cost)

    costs = jnp.stack([confined(jnp.asarray(sign, pb.cost.dtype)) for sign in QUADRANTS])
    return costs, jnp.stack([widest_values(c, 1) for c in costs])


def _quadrant_choice(widths: jax.Array, side: jax.Array, tolerance: float) -> tuple[jax.Array, jax.Array]:
    """(acceptable quadrants (4,) bool, the chosen one ()): every quadrant whose bottleneck reaches
    max(min(best, tolerance), best - tolerance) is acceptable; of those the one toward ``side``, else left/up."""
    signs = jnp.asarray(QUADRANTS, widths.dtype)
    best = jnp.max(widths)
    ok = widths >= jnp.maximum(jnp.minimum(best, tolerance), best - tolerance)
    pref = signs @ side + 1e-3 * (signs[:, 0] + signs[:, 1])
    return ok, jnp.argmax(jnp.where(ok, pref, -jnp.inf))


def _plan_args(state, params, planner: PlannerParams) -> tuple:
    """The arguments of `plan_offset` for one `quadjax.env.EnvState` (the visible spheres only if asked)."""
    world = state.world
    mask = world.mask
    if planner.visible_only:
        mask = qlidar.visible_spheres(
            state.quad[0:3], state.quad[3:6], world.centers, world.radii, mask, params.lidar_range_m
        )
    return (world.path, world.centers, world.radii, mask, state.quad[0:3], state.u_path,
            params.lookahead_m, params.action_scale_m, params.safety_radius_m, planner)


def _offset_action(offset: jax.Array, state, params) -> jax.Array:
    """A world-frame offset (3,) or (K, 3) at the lookahead point as the action of ``params.action``'s kind
    (its ``toward``: for the offset action eq 3.27 inverted, for the spherical one the direction to that point)."""
    kind = qregistry.resolve(qregistry.ACTIONS, params.action, "EnvParams.action")
    world = state.world
    toward = lambda o: kind.toward(world.path, state.u_path, state.quad[0:3], o, params)  # noqa: E731
    return toward(offset) if offset.ndim == 1 else jax.vmap(toward)(offset)


def planner_action(state, params, planner: PlannerParams | None = None) -> jax.Array:
    """The planner's action for one `quadjax.env.EnvState`: the plan's offset as an action of ``params.action``'s
    kind (`_offset_action`)."""
    planner = DEFAULT if planner is None else planner
    offset, _ = plan_offset(*_plan_args(state, params, planner))
    return _offset_action(offset, state, params)


def planner_corner_actions(state, params, planner: PlannerParams) -> jax.Array:
    """`plan_corner_offsets` as actions (4, action dim) for one `quadjax.env.EnvState`: the quadrant teacher's
    acceptable plans (its own choice among them, the others replaced by it where out of tolerance)."""
    offsets, _ = plan_corner_offsets(*_plan_args(state, params, planner))
    return _offset_action(offsets, state, params)


#: The planner of the upper-bound rows: 20 m horizon, +-14 m (the action square's corners), every sphere of the
#: world (up to 128 slots), ties broken to the left/up. Fewer spheres are cheaper but not safe: on the
#: dead-end, the 8 or 32 spheres nearest the quadcopter are the cup's rim, never its bottom, and the plan
#: flies into the cup (0/10 episodes with 8 and with 32 spheres, 10/10 with all 100).
DEFAULT = PlannerParams(horizon_m=20.0, max_spheres=128)

#: Teachers of the distillation loss (`quadjax.training.ppo`), by the config's ``bc_teacher``:
#: "local" -- 15 m horizon, +-10 m, the 6 nearest spheres, no side bias: about a quarter of the default's cost
#: (dead-end 0 %); "full" -- the evaluation planner `DEFAULT` (dead-end 100 %), the teacher of the shipped
#: policies; "quadrant" -- `DEFAULT` choosing its quadrant first (``corner_tolerance_m`` 1 m: every quadrant whose
#: corridor keeps max(min(best, 1 m), best - 1 m) is acceptable), the teacher of ``bc_candidates``'s
#: multiple-choice loss. Other planners are `PlannerParams` values (``DEFAULT.replace(horizon_m=25.0)``, ...).
VISIBLE = PlannerParams(horizon_m=20.0, max_spheres=128, visible_only=True)
TEACHERS = {
    "local": PlannerParams(half_width_m=10.0, horizon_m=15.0, max_spheres=6, side_bias_per_m=0.0),
    "full": DEFAULT,
    "quadrant": DEFAULT.replace(corner_tolerance_m=1.0),
}
TEACHER = TEACHERS["local"]


def plan_actions(states, params, planner: PlannerParams) -> jax.Array:
    """`planner_action` for a batch of `quadjax.env.EnvState` (leading axis), e.g. the distillation teacher."""
    return jax.vmap(planner_action, in_axes=(0, None, None))(states, params, planner)


def plan_corner_actions(states, params, planner: PlannerParams) -> jax.Array:
    """`planner_corner_actions` for a batch of `quadjax.env.EnvState`: (batch, 4, action dim), the candidate labels of
    the multiple-choice distillation loss (``bc_candidates`` of `quadjax.training.config.TrainConfig`)."""
    return jax.vmap(planner_corner_actions, in_axes=(0, None, None))(states, params, planner)


def make_planner_policy(planner: PlannerParams | None = None) -> Policy:
    """A privileged `Policy` for evaluation: ``act(obs, key, states, params)`` (batched states)."""
    planner = (DEFAULT if planner is None else planner).validate()

    def policy(obs, key, states, params):
        del obs, key
        return plan_actions(states, params, planner)

    return Policy(policy, privileged=True)
