# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Global graph search on the joint grid: shortest, hybrid_optimal, min_disturbance.

One search, three costs. A path's cost is the line integral

    J = length_weight * |dq|  +  coupling_weight * g(q, dq)

with g = 0 (``shortest``), g = H(q) |dq| with H the hybrid map (``hybrid_optimal``: length
plus weighted hybrid value along the path), or g = |J_bw(q) . dq| (``min_disturbance``:
the base rotation each step causes, so the total is the path's total attitude variation;
direction-aware, which no isotropic map can be).

Graph: one node per free cell; edges to the 16 neighbours (every primitive offset with
components in {-2..2}: 8-connected plus the knight moves), periodic joints wrapping. An
edge is usable when every cell its straight segment touches is free (paths.segment_cells:
no corner cutting) in every attitude layer (problem.attitude) its attitude can reach, so
paths are free while the base turns. Edge weights are the cost integrand at the
segment's ends averaged, times the step. No graph is stored: the compiled A* of
planning.dijkstra makes the edges on the fly from per-cell arrays (search_space, one per
maps) and carries the base attitude along; a search per start, cost and mode is kept
(search_tree) and goes on from where it stopped for a goal it has not settled, e.g. the goal
correction's. One search per start serves all of a plan's goal branches
(PlanRequest.other_goals extend it). The coupling costs' searches are steered by landmark
bounds (planning.landmarks), far tighter than the straight line's length bound (for
min_disturbance, 0.01 |dq|): the same costs, a small part of the grid settled. Cells
far enough from every obstruction of the searched attitude layers are open: their edges
need no footprint test (_window; a search takes about a fifth less time).

Any-angle shortcutting afterwards: from each kept vertex the farthest later vertex
reachable in a straight line is found by galloping then bisection over the vertices; a
shortcut is taken only when its segment is free in motion and does not cost more than
the path it replaces (for ``shortest`` a free straight line always wins). The galloping
candidates are tested in one batch and the search replayed on the verdicts; with a
coupling term the cost test goes first (it is the one that fails), with length alone the
free-cell test. Path costs are sums over half-cell steps priced at their midpoints, H
read in the midpoint's cell, J_bw interpolated there.

Continuous refinement last (``refine``): the grid's 16 directions make a gently curving
optimum cost up to a few per cent more than it should, which a continuous path (a
potential field's) could beat. The shortcut path's vertices descend J locally, coarse
to fine, keeping every segment free in motion. For a coupling cost the straight line and
the shortest path are refined too and the cheapest kept (GraphPlanner._best_of_seeds).
A draft request (goal correction) skips shortcut, refinement and seeds.
"""

from __future__ import annotations

from collections import OrderedDict
from contextlib import contextmanager
from dataclasses import dataclass, replace
from itertools import product
from math import gcd
import threading

from ffsr_core.planning import dijkstra
from ffsr_core.planning.landmarks import landmark_distances
from ffsr_core.planning.status import PlanningError, PlanStatus
from ffsr_core.problem import (attitude_stack, ATTITUDE_WINDOW, AttitudeStack, cached, cell_of,
                               CHECK_STEP_CELLS, densify, interpolate, PlanningProblem,
                               segment_cells, unwrap_periodic, wrap_index)
import numpy as np

COST_TERMS = ('none', 'hybrid', 'attitude')
# Refinement (refine): vertex spacings, coarse to fine (rad), and most sweeps per spacing.
REFINE_SPACINGS = (0.3, 0.1)
REFINE_SWEEPS = 6
# Neighbour offsets have components in [-NEIGHBOUR_RADIUS, NEIGHBOUR_RADIUS]: 2 gives
# 16-connected in 2-D, whose directions are within ~13 degrees of any heading.
NEIGHBOUR_RADIUS = 2


@dataclass(frozen=True)
class PathCost:
    """
    J = length_weight * |dq| + coupling_weight * g(q, dq); term names g (module doc).

    Weights are dimensionless per rad of joint motion.
    """

    term: str = 'none'
    length_weight: float = 1.0
    coupling_weight: float = 0.0

    def __post_init__(self):
        if self.term not in COST_TERMS:
            raise ValueError(f'cost term must be one of {COST_TERMS}, got {self.term!r}')
        if self.length_weight < 0 or self.coupling_weight < 0 \
                or self.length_weight + self.coupling_weight <= 0:
            raise PlanningError(PlanStatus.INVALID_REQUEST,
                                'length_weight and coupling_weight must be >= 0, not both 0')

    def step_costs(self, problem: PlanningProblem, path) -> np.ndarray:
        """
        Cost of every step of polylines (..., N, n), (..., N - 1).

        Steps are priced at their midpoints, so densify first (path_cost, segment_costs do).
        """
        path = np.asarray(path, dtype=float)
        return self._axis_step_costs(problem, [path[..., k] for k in range(path.shape[-1])])

    def _axis_step_costs(self, problem: PlanningProblem, axes) -> np.ndarray:
        """
        step_costs of polylines given joint by joint.

        axes[k] (..., N) holds joint k's angles (contiguous per joint: the look-ups are cheaper
        than on (..., N, n)).
        """
        delta = [x[..., 1:] - x[..., :-1] for x in axes]
        squares = delta[0] * delta[0]
        for d in delta[1:]:
            squares = squares + d * d
        length = np.sqrt(squares)
        cost = self.length_weight * length
        if self.coupling_weight == 0 or self.term == 'none':
            return cost
        if self.term == 'hybrid':
            grid, cells = problem.grid, None
            for k, x in enumerate(axes):
                middle = 0.5 * (x[..., 1:] + x[..., :-1])
                index = wrap_index(grid, k, np.floor((middle - grid.lower[k])
                                                     / grid.resolution[k]).astype(np.int64))
                cells = index if cells is None else cells * grid.shape[k] + index
            extra = problem.hybrid_cost.reshape(-1)[cells] * length
        else:
            # J_bw at each step's midpoint, interpolated between the cell centres (not
            # its cell's centre value): the midpoint rule on half-cell steps, so this term
            # is the path's total attitude variation up to O(cell^2) relative error.
            middle = np.stack([0.5 * (x[..., 1:] + x[..., :-1]) for x in axes], axis=-1)
            jac = interpolate(problem.grid, problem.attitude_fields, middle, finite=True)
            rate = np.einsum('...k,...k->...', jac, np.stack(delta, axis=-1))
            extra = np.abs(rate)
        return cost + self.coupling_weight * extra

    def path_cost(self, problem: PlanningProblem, path) -> float:
        """J of a polyline (N, n) (inf through an obstructed cell of the hybrid term)."""
        path = np.asarray(path, dtype=float)
        if len(path) == 2:
            return float(self.straight_costs(problem, path[:1], path[1:])[0])
        dense = densify(path, CHECK_STEP_CELLS * problem.grid.resolution)
        return float(np.sum(self.step_costs(problem, dense)))

    def straight_costs(self, problem: PlanningProblem, starts, ends) -> np.ndarray:
        """
        path_cost of each two-row path starts[m] -> ends[m] (M, n), priced together: (M,).

        Each is cut as densify cuts it, joint by joint, into one array (the steps from one
        segment's end to the next's start are priced too, and dropped).
        """
        starts, ends = np.asarray(starts, dtype=float), np.asarray(ends, dtype=float)
        delta = ends - starts
        max_step = CHECK_STEP_CELLS * problem.grid.resolution
        pieces = np.maximum(1, np.ceil(np.max(np.abs(delta) / max_step, axis=-1) - 1e-12)
                            ).astype(np.int64)
        if len(starts) == 1:
            frac = np.arange(pieces[0]) / pieces[0]
            axes = [np.append(starts[0, k] + frac * delta[0, k], ends[0, k])
                    for k in range(starts.shape[1])]
            return np.array([np.sum(self._axis_step_costs(problem, axes))])
        rows = pieces + 1
        offsets = np.cumsum(rows) - rows
        seg = np.repeat(np.arange(len(starts)), rows)
        rank = np.arange(int(rows.sum())) - offsets[seg]
        frac = rank / pieces[seg]
        last = rank == pieces[seg]
        axes = [np.where(last, ends[seg, k], starts[seg, k] + frac * delta[seg, k])
                for k in range(starts.shape[1])]
        steps = self._axis_step_costs(problem, axes)
        return np.array([np.sum(steps[o:o + p])
                         for o, p in zip(offsets.tolist(), pieces.tolist())])

    def segment_costs(self, problem: PlanningProblem, starts, ends) -> np.ndarray:
        """
        J of each straight segment starts[i] -> ends[i] (..., n), (...).

        All cut into the same number of steps, the longest into half cells.
        """
        starts, ends = np.asarray(starts, dtype=float), np.asarray(ends, dtype=float)
        delta = ends - starts
        max_step = CHECK_STEP_CELLS * problem.grid.resolution
        pieces = max(1, int(np.ceil(np.max(np.abs(delta) / max_step, initial=0.0) - 1e-12)))
        t = np.linspace(0.0, 1.0, pieces + 1)
        axes = [starts[..., k, None] + t * delta[..., k, None] for k in range(starts.shape[-1])]
        return np.sum(self._axis_step_costs(problem, axes), axis=-1)


def neighbour_offsets(n_joints: int, radius: int = NEIGHBOUR_RADIUS) -> np.ndarray:
    """
    Primitive integer offsets (K, n) with components in [-radius, radius].

    One of each +-pair (first nonzero component positive): the undirected edge directions.
    """
    offsets = []
    for o in product(range(-radius, radius + 1), repeat=n_joints):
        nonzero = [c for c in o if c]
        if nonzero and nonzero[0] > 0 and gcd(*map(abs, nonzero)) == 1:
            offsets.append(o)
    return np.array(offsets, dtype=np.int64)


def edge_footprint(offset: np.ndarray) -> np.ndarray:
    """
    Cells (F, n) that the straight segment between two cell centres ``offset`` apart touches.

    Relative to the source cell, with the source and target cells.
    """
    centre = np.full((1, offset.size), 0.5)
    cells, _ = segment_cells(centre, centre + offset)
    return np.unique(cells.reshape(-1, offset.size), axis=0)


# Search trees kept per maps object (one per start, cost and mode), of them at most
# EXHAUSTIVE_TREES exhaustive ones (up to a few hundred MB each on the paper grid): memory
# stays bounded whatever the requests send.
TREES_PER_MAPS = 8
EXHAUSTIVE_TREES = 2
# ... and at most this many bytes of them (the newest is always kept): 29 B per state
# reached, so a search steered by landmark bounds keeps 1-2 MB even at 0.005 rad, and a
# full search of three_link's 1.0 M cells 29 MB.
TREE_BYTES = 192 * 2 ** 20
# Open-cell masks kept per maps object (one per attitude window searched; 0.2 MB each on
# the paper grid).
OPEN_WINDOWS = 8
# The exhaustive (cell, attitude layer) search is refused above this many states.
MAX_EXHAUSTIVE_STATES = 20_000_000


@dataclass(frozen=True)
class SearchSpace:
    """
    The grid's edges for the kernel (planning.dijkstra).

    signed offsets (K, n), their joint steps dqs (K, n) rad, footprints (foot_ptr (K + 1,), foot
    (F, n) cells relative to the source), J_bw at the cell centres (n, C) and the hybrid layer made
    finite (C,). One per maps object.
    """

    offsets: np.ndarray
    dqs: np.ndarray
    foot_ptr: np.ndarray
    foot: np.ndarray
    jac: np.ndarray
    hybrid: np.ndarray


def search_space(problem: PlanningProblem) -> SearchSpace:
    def build():
        grid = problem.grid
        half = neighbour_offsets(grid.n_joints)
        offsets = np.concatenate((half, -half))
        footprints = [edge_footprint(o) for o in offsets]
        foot_ptr = np.concatenate(([0], np.cumsum([len(f) for f in footprints])))
        jac = problem.attitude_fields.reshape(grid.n_joints, grid.size)
        return SearchSpace(offsets, offsets * grid.resolution, foot_ptr.astype(np.int64),
                           np.concatenate(footprints).astype(np.int64), jac,
                           np.ascontiguousarray(problem.hybrid_cost.reshape(-1)))
    return cached(problem.maps, 'search_space', build)


# Dense state arrays for the kernel, reused: a fresh set per search would cost its page faults
# (about half a search's time at 0.005 rad, with large arrays returned to the system:
# ffsr_core.allocator), while a used set is reset where its search reached, a small part of
# the grid. At most this many bytes of sets are kept (two at 0.005 rad and for three_link,
# none of an exhaustive search's), the most recent first.
STATE_ARRAY_BYTES = 48 * 2 ** 20
_STATE_ARRAYS: list[tuple[np.ndarray, ...]] = []
_STATE_ARRAYS_LOCK = threading.Lock()


@contextmanager
def _state_arrays(states: int):
    """Unreached state arrays (S,) (dijkstra.state_arrays), kept for reuse when reset after use."""
    with _STATE_ARRAYS_LOCK:
        index = next((i for i, a in enumerate(_STATE_ARRAYS) if a[0].size == states), None)
        arrays = dijkstra.state_arrays(states) if index is None else _STATE_ARRAYS.pop(index)
    yield arrays   # not kept when the search raised: they may be left dirty
    with _STATE_ARRAYS_LOCK:
        _STATE_ARRAYS.insert(0, arrays)
        while sum(a.nbytes for kept in _STATE_ARRAYS for a in kept) > STATE_ARRAY_BYTES:
            _STATE_ARRAYS.pop()


class SearchTree:
    """
    A search from one start, resumable (planning.dijkstra.resume) to goals it has not settled.

    Per state (cell * bins + bin) its cost, predecessor (-1: none), attitude (rad: it steers the
    search; paths get their exact attitudes afterwards) and whether it was settled, kept for the
    states the search reached only (``states``, sorted: with landmark bounds a few per cent of the
    grid, so a kept search costs far less than the kernel's arrays over every state); the
    frontier and whether an edge left the searched layers. ``inputs``: the kernel's arguments
    before the landmarks (the cost, the edges, the layers searched).
    """

    def __init__(self, inputs: tuple, bins: int, arrays: tuple, frontier: np.ndarray,
                 left_layers: bool):
        self.inputs, self.bins = inputs, bins
        self.frontier, self.left_layers = frontier, left_layers
        self._keep(arrays)

    def _keep(self, arrays) -> None:
        """Keep the kernel's state arrays (S,) at the states reached, and reset them there."""
        cost, previous, attitude, settled = arrays
        self.size = cost.size
        self.states = np.flatnonzero(cost < np.inf)
        self._cost, self._previous, self._attitude, self._settled = (
            a[self.states] for a in arrays)
        cost[self.states], previous[self.states] = np.inf, -1
        attitude[self.states], settled[self.states] = 0.0, False

    def _fill(self, arrays) -> None:
        """Write the kept states into unreached state arrays (S,)."""
        for dense, kept in zip(arrays, (self._cost, self._previous, self._attitude,
                                        self._settled)):
            dense[self.states] = kept

    @property
    def cost(self) -> np.ndarray:
        """Return the states' costs (S,): inf where not reached."""
        cost = np.full(self.size, np.inf)
        cost[self.states] = self._cost
        return cost

    @property
    def settled(self) -> np.ndarray:
        """Return whether each state (S,) was settled."""
        settled = np.zeros(self.size, dtype=bool)
        settled[self.states[self._settled]] = True
        return settled

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.states, self._cost, self._previous, self._attitude,
                                      self._settled, self.frontier))

    def _slots(self, cell: int) -> slice:
        """Return where the reached states of ``cell`` lie in ``states``."""
        low, high = np.searchsorted(self.states, (cell * self.bins, (cell + 1) * self.bins))
        return slice(int(low), int(high))

    def reached(self, cell: int) -> bool:
        return bool(self._settled[self._slots(cell)].any())

    def extend(self, cells, landmarks: np.ndarray) -> None:
        """Go on until ``cells`` are settled or nothing is left to reach."""
        with _state_arrays(self.size) as arrays:
            self._fill(arrays)
            self.frontier, left = dijkstra.resume(*self.inputs, landmarks, *arrays,
                                                  self.frontier, np.asarray(cells, dtype=np.int64))
            self._keep(arrays)
        self.left_layers |= left

    def cells_to(self, cell: int) -> np.ndarray:
        """Return the cells from the start to ``cell`` on its cheapest settled state's path."""
        slots = self._slots(cell)
        costs = np.where(self._settled[slots], self._cost[slots], np.inf)
        slot = slots.start + int(np.argmin(costs))
        chain = [int(self.states[slot])]
        while self._previous[slot] >= 0:
            chain.append(int(self._previous[slot]))
            slot = int(np.searchsorted(self.states, chain[-1]))
        return np.array(chain[::-1]) // self.bins


def _window(problem: PlanningProblem, stack: AttitudeStack, first: int,
            last: int) -> tuple[np.ndarray, int, np.ndarray]:
    """
    Return (layers first..last (L, C), first, open cells (C,)) for the kernel.

    The layers are cut from the stack's window. A cell is open when the footprint of every
    edge from it is free in all those layers: the kernel skips its footprint tests (far
    from obstacles most cells are open). Both are kept per maps for the last OPEN_WINDOWS
    windows (the kept search trees share them).
    """
    windows = cached(problem.maps, 'open_cells', OrderedDict)
    key = (stack.turns, stack.width, first if stack.turns else 0, last if stack.turns else 0)
    if key not in windows:
        low, layers = stack.free_layers(first, last)
        if stack.turns:
            layers = np.ascontiguousarray(layers[first - low:last - low + 1])
        grid, foot = problem.grid, search_space(problem).foot
        free = layers.all(axis=0).reshape(grid.shape)
        windows[key] = (layers, key[2], np.logical_and.reduce(
            [shifted(free, step, grid.periodic) for step in np.unique(foot, axis=0)]
        ).reshape(-1))
        while len(windows) > OPEN_WINDOWS:
            windows.popitem(last=False)
    windows.move_to_end(key)
    return windows[key]


def shifted(cells: np.ndarray, step, periodic) -> np.ndarray:
    """
    Return cells[index + step] for every index of a bool grid (periodic axes wrapping).

    False where index + step leaves a non-periodic axis.
    """
    out = cells
    for axis, (k, wraps) in enumerate(zip(step, periodic)):
        k = int(k)
        if k == 0:
            continue
        if wraps:
            out = np.roll(out, -k, axis=axis)
            continue
        moved = np.zeros_like(out)
        source = [slice(None)] * out.ndim
        target = [slice(None)] * out.ndim
        source[axis], target[axis] = (slice(k, None), slice(None, -k)) if k > 0 \
            else (slice(None, k), slice(-k, None))
        moved[tuple(target)] = out[tuple(source)]
        out = moved
    return out


def search_tree(problem: PlanningProblem, stack: AttitudeStack, cost: PathCost, start,
                theta_start: float, goal_cell: int, exhaustive: bool = False,
                other_goals=()) -> SearchTree | None:
    """
    Return the search from configuration ``start`` (n,) at base attitude ``theta_start`` (rad).

    The search settles ``goal_cell``, and the cells ``other_goals`` that can be reached (the
    plan's other goals: one search per start); None when ``goal_cell`` cannot be reached
    (module doc, kernel: planning.dijkstra). Searches are kept (TREES_PER_MAPS per maps,
    EXHAUSTIVE_TREES of them exhaustive) and resumed for a goal they have not settled.
    """
    grid, space = problem.grid, search_space(problem)
    start_cell = int(cell_of(grid, start))
    # The start cell's label: the attitude at its centre, one short straight step away.
    centre = grid.angle_of(np.unravel_index(start_cell, grid.shape))
    theta = theta_start + float(space.jac[:, start_cell] @ (centre - start)) if stack.turns \
        else theta_start
    landmarks = landmark_distances(problem, space, cost, start=False)
    goals = np.array([goal_cell, *other_goals], dtype=np.int64)
    trees = cached(problem.maps, 'search_trees', OrderedDict)
    key = (cost, start_cell, theta, stack.turns, stack.width, exhaustive)
    tree = trees.get(key)
    if tree is not None:
        trees.move_to_end(key)
        if not tree.reached(goal_cell):
            tree.extend(goals, landmarks)
        if tree.reached(goal_cell) or not tree.left_layers:
            return tree if tree.reached(goal_cell) else None
    # ATTITUDE_WINDOW either side of the start's attitude first; widened (doubled, up to half
    # a turn) when the search needed layers beyond it and found no path.
    window = stack.layers_within(ATTITUDE_WINDOW)
    k0 = int(stack.index(theta))
    while True:
        first, last = k0 - window, k0 + window
        if exhaustive and grid.size * (last - first + 1) > MAX_EXHAUSTIVE_STATES:
            raise PlanningError(PlanStatus.NO_VALID_PATH, 'no path is free in motion with one '
                                'attitude per cell, and the exhaustive search over (cell, '
                                f'attitude layer) would need {grid.size * (last - first + 1):.3g} '
                                f'states (limit {MAX_EXHAUSTIVE_STATES:.3g})')
        layers, first_layer, open_cells = _window(problem, stack, first, last)
        inputs = dijkstra.kernel_inputs(
            grid, space, cost, layers, first_layer, open_cells,
            (stack.width, stack.reference, stack.turns, stack.rate_bound if stack.turns else 0.0))
        bins = len(layers) if exhaustive else 1
        with _state_arrays(grid.size * bins) as arrays:
            tree = SearchTree(inputs, bins, arrays, *dijkstra.search(
                *inputs, landmarks, start_cell, theta, goals, exhaustive, *arrays))
        if tree.reached(goal_cell) or not tree.left_layers or window * stack.width >= np.pi:
            break
        window *= 2
    trees[key] = tree
    exhaustive_keys = [k for k in trees if k[-1]]
    for old in exhaustive_keys[:max(0, len(exhaustive_keys) - EXHAUSTIVE_TREES)]:
        del trees[old]
    while len(trees) > TREES_PER_MAPS or (
            len(trees) > 1 and sum(t.nbytes for t in trees.values()) > TREE_BYTES):
        trees.popitem(last=False)
    return tree if tree.reached(goal_cell) else None


def shortcut(problem: PlanningProblem, cost: PathCost, stack: AttitudeStack, theta0: float,
             path: np.ndarray) -> np.ndarray:
    """
    Any-angle string pulling of a polyline (N, n) that starts at base attitude theta0 (rad).

    The kept vertices (module doc). A shortcut must be free in motion in ``stack``, its attitude
    starting where the path's does at its first vertex.
    """
    attitudes = stack.attitudes(path, theta0)
    cumulative = np.concatenate(
        ([0.0], np.cumsum(cost.segment_costs(problem, path[:-1], path[1:]))))
    # Both tests are pure, so their order only changes the time: with a coupling term the
    # cost test is the one that fails (a path priced by direction bends to stay cheap),
    # with length alone it hardly ever does.
    cost_first = cost.term != 'none' and cost.coupling_weight > 0

    def cheap(i: int, js: np.ndarray) -> np.ndarray:
        return cost.straight_costs(problem, np.broadcast_to(path[i], (js.size, path.shape[1])),
                                   path[js]) <= cumulative[js] - cumulative[i] + 1e-12

    def clear(i: int, js: np.ndarray) -> np.ndarray:
        return stack.segments_free_from(np.broadcast_to(path[i], (js.size, path.shape[1])),
                                        path[js], attitudes[i])

    def straight(i: int, js: np.ndarray) -> np.ndarray:
        """
        Whether i -> j is a shortcut, for js in order, up to the first that is not.

        (the rest False, untested).
        """
        verdict = np.zeros(js.size, bool)
        first, second = (cheap, clear) if cost_first else (clear, cheap)
        passed = first(i, js)
        upto = int(np.argmin(passed)) if not passed.all() else js.size
        if upto:
            passed = second(i, js[:upto])
            upto = int(np.argmin(passed)) if not passed.all() else upto
            verdict[:upto] = True
        return verdict

    kept, i, last = [0], 0, len(path) - 1
    while i < last:
        # Galloping: i + 2, i + 4, i + 8, ... while straight (tested in one batch, then
        # replayed), then bisection between the last good and the first bad vertex.
        good, step, gallop = i + 1, 1, []
        while good + step <= last:
            gallop.append(good + step)
            good, step = good + step, 2 * step
        good, step = i + 1, 1
        if gallop:
            for ok in straight(i, np.array(gallop)):
                if not ok:
                    break
                good, step = good + step, 2 * step
        bad = min(good + step, last + 1)
        while bad - good > 1:
            middle = (good + bad) // 2
            if straight(i, np.array([middle]))[0]:
                good = middle
            else:
                bad = middle
        kept.append(good)
        i = good
    return path[kept]


def refine(problem: PlanningProblem, cost: PathCost, stack: AttitudeStack, theta0: float,
           path: np.ndarray) -> np.ndarray:
    """
    Local continuous descent of J over the vertices of a polyline (module doc).

    The polyline starts at base attitude theta0 (rad).

    Coarse to fine: for each spacing in REFINE_SPACINGS the path is densified to that
    spacing; then, alternately for the odd and the even interior vertices (each moves
    only its own two segments, so all of one parity move at once), every vertex steps
    down its central-difference gradient of J and keeps the step if its two segments
    get cheaper and stay free. The step starts at spacing / 8 and halves whenever no
    vertex moves, down to spacing / 64. (A vertex's best move shrinks with the square
    of the spacing, so fine spacings alone would take very many sweeps to bend a
    path.) A moved vertex's two segments must stay free in motion in ``stack``, with the
    attitudes of the path as it was at the sweep's start. Returns the refined vertices;
    J never increases.
    """
    grid = problem.grid
    points = np.asarray(path, dtype=float)
    n = points.shape[1]
    eye = np.eye(n) * float(np.min(grid.resolution))

    def local_cost(i, q):
        """Cost of the two segments around vertices i when they sit at q (..., S, n)."""
        before = np.broadcast_to(points[i - 1], q.shape)
        after = np.broadcast_to(points[i + 1], q.shape)
        return cost.segment_costs(problem, np.concatenate((before, q)),
                                  np.concatenate((q, after))) \
            .reshape((2,) + q.shape[:-1]).sum(axis=0)

    for spacing in REFINE_SPACINGS:
        points = densify(points, spacing)
        step = spacing / 8.0
        for _ in range(REFINE_SWEEPS):
            moved = False
            attitudes = stack.attitudes(points, theta0)
            for parity in (1, 2):
                i = np.arange(parity, len(points) - 1, 2)
                if i.size == 0:
                    continue
                q = points[i]
                shifted = local_cost(i, q + np.concatenate((eye, -eye))[:, None, :])
                # A probe in an obstructed cell (hybrid cost inf) gives no direction.
                plus, minus = shifted[:n], shifted[n:]
                probed = np.isfinite(plus) & np.isfinite(minus)
                gradient = np.subtract(plus, minus, out=np.zeros(plus.shape), where=probed).T
                norm = np.linalg.norm(gradient, axis=-1, keepdims=True)
                trial = q - step * gradient / np.where(norm > 0, norm, 1.0)
                costs = local_cost(i, np.stack((trial, q)))
                better = np.flatnonzero((norm[:, 0] > 0) & (costs[0] < costs[1]))
                if better.size:
                    # Only the cheaper trials need the free-cell check (it is per segment).
                    moving, to = i[better], trial[better]
                    ends = stack.segments_free_from(
                        np.concatenate((points[moving - 1], to)),
                        np.concatenate((to, points[moving + 1])),
                        np.concatenate((attitudes[moving - 1], attitudes[moving])))
                    better = better[ends[:better.size] & ends[better.size:]]
                    points[i[better]] = trial[better]
                    moved |= bool(better.size)
            if not moved:
                step *= 0.5
                if step < spacing / 64.0:
                    break
    return points


@dataclass(frozen=True)
class GraphOptions:
    """
    Options of ``shortest`` (a length alone needs no weights).

    shortcut, refine: run the any-angle shortcut and the continuous refinement (module
    doc); exhaustive: search (cell, attitude layer) states right away instead of only
    when one attitude per cell finds nothing.
    """

    shortcut: bool = True
    refine: bool = True
    exhaustive: bool = False

    def __post_init__(self):
        for name in ('shortcut', 'refine', 'exhaustive'):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ValueError(f'{name} must be true or false, got {getattr(self, name)!r}')


@dataclass(frozen=True)
class WeightedGraphOptions(GraphOptions):
    """
    Options of ``hybrid_optimal`` and ``min_disturbance``.

    GraphOptions and the weights of J = length_weight |dq| + coupling_weight g (module doc; None:
    the planner's).
    """

    length_weight: float | None = None
    coupling_weight: float | None = None

    def __post_init__(self):
        super().__post_init__()
        for name in ('length_weight', 'coupling_weight'):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(
                    value, (int, float, np.integer, np.floating)) or not np.isfinite(value)
                    or value < 0):
                raise ValueError(f'{name} must be a finite number >= 0, got {value!r}')


@dataclass(frozen=True)
class GraphPlanner:
    """A graph-search planner: ``name``, its default PathCost and its default options."""

    name: str
    cost: PathCost
    defaults: GraphOptions = GraphOptions()
    # A draft request (PlanRequest.draft) skips the shortcut, the refinement and the seeds.
    drafts: bool = True

    def prepare(self, problem: PlanningProblem) -> None:
        """
        Build (and cache) what every query on these maps needs.

        The search space and the first attitude layers; the landmark table of this planner's
        cost starts in the background (planning.landmarks), if it has one and the robot and grid
        have none yet.
        """
        landmark_distances(problem, search_space(problem), self.cost)
        attitude_stack(problem).prepare()

    def cost_for(self, options) -> PathCost:
        """Return the PathCost with the options' weights (None: the default's)."""
        weights = [getattr(options, name, None) for name in ('length_weight', 'coupling_weight')]
        return PathCost(self.cost.term,
                        self.cost.length_weight if weights[0] is None else float(weights[0]),
                        self.cost.coupling_weight if weights[1] is None else float(weights[1]))

    def path_cost(self, problem: PlanningProblem, path, options=None) -> float:
        """Return this planner's objective J for any path (N, n)."""
        return self.cost_for(options or self.defaults).path_cost(problem, path)

    def solve(self, problem: PlanningProblem, request) -> np.ndarray:
        """
        Vertices (K, n) of the path from request.start to request.goal.

        In rad, periodic joints continuous, free in motion unless request.in_motion is False;
        raises PlanningError(NO_VALID_PATH).
        """
        start, goal, options = request.start, request.goal, request.options
        check = request.termination.check
        check(f'{self.name}: searching the grid')
        cost = self.cost_for(options)
        stack = attitude_stack(problem, request.in_motion)
        theta = request.start_attitude
        grid = problem.grid
        goal_cell = int(cell_of(grid, goal))
        others = [int(cell_of(grid, q)) for q in request.other_goals]
        tree = search_tree(problem, stack, cost, start, theta, goal_cell, options.exhaustive,
                           others)
        if tree is None and stack.turns and not options.exhaustive:
            tree = search_tree(problem, stack, cost, start, theta, goal_cell, True, others)
        if tree is None:
            raise PlanningError(PlanStatus.NO_VALID_PATH, 'the goal lies in a different free '
                                'region of the configuration space' + (
                                    ' once the base turns as momentum conservation makes it'
                                    if stack.turns else ''))
        cells = tree.cells_to(goal_cell)
        centres = grid.angle_of(np.stack(np.unravel_index(cells, grid.shape), axis=-1))
        # The start and goal join their own cells' centres: a step inside one cell.
        searched = unwrap_periodic(grid, np.vstack((start, centres, goal)))
        candidates = [searched]
        # A draft only has to end with about the right attitude: the search path does.
        if options.shortcut and not request.draft:
            check(f'{self.name}: shortcutting the path')
            candidates.append(shortcut(problem, cost, stack, theta, candidates[-1]))
        polish = options.refine and not request.draft
        if polish:
            check(f'{self.name}: refining the path')
            candidates.append(refine(problem, cost, stack, theta, candidates[-1]))
        # The last improvement that is still free in motion along its exact attitudes.
        path = next((p for p in candidates[::-1] if stack.path_is_free(p, theta)), None)
        if path is None:
            raise PlanningError(PlanStatus.NO_VALID_PATH, f'{self.name}: the searched path '
                                'touches an obstructed layer along its exact attitudes')
        if polish and cost.term != 'none' and cost.coupling_weight > 0:
            path = self._best_of_seeds(problem, request, cost, stack, path)
        return path

    def _best_of_seeds(self, problem, request, cost, stack, path) -> np.ndarray:
        """
        Return the cheapest (this planner's J) of ``path`` and the refinements of two other seeds.

        The straight line and the shortest path. The grid's 16 directions price a direction between
        them (a low-coupling one, say) as a zigzag whose |J_bw . dq| terms do not cancel, which can
        send the search round the wrong way (another homotopy class); a continuous seed there is
        refined to the true optimum.
        """
        theta, grid = request.start_attitude, problem.grid
        seeds = [unwrap_periodic(grid, np.vstack((request.start, request.goal)))]
        try:
            # Shortcut, not refined: it is refined under this planner's cost below.
            unrefined = replace(SHORTEST.defaults, refine=False)
            seeds.append(SHORTEST.solve(problem, replace(request, options=unrefined)))
        except PlanningError:
            pass
        best, best_cost = path, cost.path_cost(problem, path)
        for seed in seeds:
            request.termination.check(f'{self.name}: refining other seeds')
            if not stack.path_is_free(seed, theta):
                continue
            refined = refine(problem, cost, stack, theta, seed)
            if not stack.path_is_free(refined, theta):
                refined = seed
            value = cost.path_cost(problem, refined)
            if value < best_cost:
                best, best_cost = refined, value
        return best


SHORTEST = GraphPlanner('shortest', PathCost('none', 1.0, 0.0))
HYBRID_OPTIMAL = GraphPlanner('hybrid_optimal', PathCost('hybrid', 1.0, 2.0),
                              WeightedGraphOptions())
# min_disturbance's length term must stay small against |J_bw| (rad of base rotation per
# rad of joint motion), or it prices length above the disturbance it is meant to
# minimise. Both weights are absolute, so this is tuned to ffsr_default: its |J_bw| over
# the paper grid lies in [0.029, 0.13], median 0.079 (a 1000 kg m^2 base), and 0.01 is
# about a third of the smallest, an eighth of the median. (0.05, chosen for a 33 kg m^2
# base whose |J_bw| was 0.40-0.75, was already above the smallest coupling here: the
# planner then mostly shortened the path and disturbed the base as much as liu_apf.)
MIN_DISTURBANCE_LENGTH_WEIGHT = 0.01
MIN_DISTURBANCE = GraphPlanner('min_disturbance',
                               PathCost('attitude', MIN_DISTURBANCE_LENGTH_WEIGHT, 1.0),
                               WeightedGraphOptions())
