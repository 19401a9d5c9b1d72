# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Obstruction layers over the base attitude: what makes planning exact while the base turns.

docs/physics.md section 4b. The maps hold one base attitude theta_ref (the start's), but
a free-floating base turns along every joint path by the line integral of J_bw . dq, so
a cell free on the map may be obstructed where the path really reaches it. Layer k of
the stack covers the attitudes [theta_ref + (k - 1/2) w, theta_ref + (k + 1/2) w] (w the
layer width) with the system CoM kept: a cell is free in layer k only when the robot at
every configuration in the cell and every attitude of the layer touches no obstacle
(cspace.obstruction_map's conservative bound, grown by the rigid turn about the system
CoM). A straight segment is free in motion when its cells are free in every layer its
attitude can reach on the way (AttitudeStack.segments_free_from bounds that with
max |J_bw|): every configuration and attitude on it is then covered.

Layers are built on first use and kept per maps object; the layers a window needs are
built together in one cspace.obstruction_layers call (the same cells as one
obstruction_map per layer, far faster: the layers differ by a rigid turn about the system
CoM). With a fixed base the attitude never changes: one layer, the maps' own cells.
Maps updated from others (build_maps' ``previous``: only the obstacles differ) get a stack
that updates the layers their predecessor's stack has built (obstruction_layers'
``previous``: only the cells the changed obstacles can reach), the same cells as anew.
"""

from __future__ import annotations

import weakref

from ffsr_core.cspace.grid import JointGrid
from ffsr_core.cspace.hybrid_map import clearance_map, obstruction_inputs
from ffsr_core.cspace.obstruction_map import obstruction_layers
from ffsr_core.dynamics.base_motion import attitude_change_along_path, segment_attitude_changes
from ffsr_core.problem.paths import grid_coordinates, interpolate, segments_free
from ffsr_core.problem.space import cached, maps_cache, PlanningProblem
import numpy as np

# Width of one attitude layer, rad: a conservative layer grows every body by its distance
# from the system CoM times w / 2 (under 2 cm at the default arm's tip), so a narrower
# layer is less conservative and costs more layers per attitude range.
DEFAULT_LAYER_WIDTH = 0.01
# The layers prepared when maps arrive (AttitudeStack.prepare), rad either side of the maps'
# attitude: the graph planners' first search window (planning.graph_search), which the
# potential fields' descents and the checks rarely leave either.
ATTITUDE_WINDOW = 0.25
# First margin (cells) of the window about a path's points that AttitudeStack.min_clearance
# transforms, widened until the window holds what it needs.
CLEARANCE_MARGIN = 16


class AttitudeStack:
    """
    Conservative obstruction layers of one planning problem over base attitude.

    Layer indices k are integers (0 is the maps' attitude theta_ref); free(k) is a bool
    layer of grid.shape (True: free at every attitude of layer k), clearance(k) its
    distance (rad) from each cell centre to the nearest obstructed cell centre.
    predecessor: the stack of the maps these maps were updated from (CSpaceMaps.predecessor),
    same robot, width and attitudes, kept weakly: a layer it has built is updated from it
    for the changed obstacles instead of built anew.
    """

    def __init__(self, problem: PlanningProblem, width: float = DEFAULT_LAYER_WIDTH,
                 in_motion: bool = True, predecessor: 'AttitudeStack | None' = None):
        self.problem = problem
        self._predecessor = None if predecessor is None else weakref.ref(predecessor)
        self.width = float(width)
        self.reference = float(problem.base_pose[2])
        # With a fixed base every attitude is the maps' one, and in_motion=False plans on
        # the maps alone: a single layer, the maps' own free cells.
        self.turns = in_motion and problem.base_mode == 'free_floating'
        self._free: dict[int, np.ndarray] = {}
        self._clearance: dict[int, np.ndarray] = {}
        # Layers first..last stacked (L, C), grown as checks and searches need more.
        self._window = (0, -1, np.zeros((0, problem.grid.size), dtype=bool))

    def index(self, theta) -> np.ndarray:
        """Return the layer index of base attitudes theta (rad): int, same shape."""
        theta = np.asarray(theta, dtype=float)
        if not self.turns:
            return np.zeros(theta.shape, dtype=np.int64)
        return np.floor((theta - self.reference) / self.width + 0.5).astype(np.int64)

    def attitude(self, k: int) -> float:
        """Return the centre attitude of layer k, rad."""
        return self.reference + k * self.width if self.turns else self.reference

    def free(self, k: int) -> np.ndarray:
        """
        Layer k: True where every configuration of the cell is free at every attitude of the layer.

        (built on first use).
        """
        k = int(k) if self.turns else 0
        self._build([k])
        return self._free[k]

    def layers_within(self, radius: float) -> int:
        """Return the layers either side of one that cover ``radius`` rad (0 without turns)."""
        return int(np.ceil(radius / self.width)) if self.turns else 0

    def prepare(self) -> None:
        """Build the layers within ATTITUDE_WINDOW of the maps' attitude, in one call."""
        window = self.layers_within(ATTITUDE_WINDOW)
        self.free_layers(-window, window)

    def free_layers(self, first: int, last: int) -> tuple[int, np.ndarray]:
        """
        (f, layers f.. stacked, (L, grid.size) bool) covering at least first..last.

        The stack's window, grown to cover them (row k - f is layer k); the layers it lacks
        are built in one call.
        """
        low, high, layers = self._window
        if not self.turns:
            first = last = 0
        if first < low or last > high or len(layers) == 0:
            low, high = (first, last) if len(layers) == 0 else (min(low, first), max(high, last))
            built = self._build(range(low, high + 1))
            if built is not None and built.shape[0] == high - low + 1:
                layers = built.reshape(high - low + 1, -1)   # just built, in order: no copy
            else:
                layers = np.stack([self._free[k].reshape(-1) for k in range(low, high + 1)])
            self._window = (low, high, layers)
            # The layers live once: in the window, each layer a view of its row.
            for row, k in enumerate(range(low, high + 1)):
                self._free[k] = layers[row].reshape(self.problem.grid.shape)
        return low, layers

    def _build(self, ks) -> np.ndarray | None:
        """
        Build the layers ``ks`` (ints) not built yet: one obstruction_layers call.

        Two when the predecessor has some of them: those updated from its layers, the others
        anew. Without turns the single layer is the maps' own free cells. Returns the free
        layers (len(ks), *grid.shape) when one call built them all, in the order of ``ks``.
        """
        ks = list(ks)
        missing = [k for k in ks if k not in self._free]
        if not missing:
            return None
        problem = self.problem
        if not self.turns:
            self._free[0] = problem.free
            return None
        built = None
        prior = None if self._predecessor is None else self._predecessor()
        if prior is not None and (prior.width, prior.reference) != (self.width, self.reference):
            prior = None
        known = [] if prior is None else [k for k in missing if k in prior._free]
        previous = None if not known else (~np.stack([prior._free[k] for k in known]),
                                           prior.problem.maps.polygons)
        for batch, previous in ((known, previous),
                                ([k for k in missing if k not in known], None)):
            if batch:
                obstructed = obstruction_layers(
                    problem.model, problem.maps.polygons, problem.grid, problem.base_pose,
                    problem.reference_q, problem.maps.options.link_geometry,
                    [self.attitude(k) for k in batch], attitude_halfwidth=0.5 * self.width,
                    previous=previous)
                free = ~obstructed
                self._free.update(zip(batch, free))
                if batch == ks:
                    built = free
        return built

    def clearance(self, k: int) -> np.ndarray:
        """
        Distance (rad, grid.shape) from each cell centre to the nearest cell obstructed in layer k.

        inf without any; periodic axes wrap. Kept as float32 (6e-8 relative): it is a reported
        distance and the potential fields' input, never what decides a cell free, and a path's
        metrics read one layer per 0.01 rad of base turn.
        """
        k = int(k) if self.turns else 0
        if k not in self._clearance:
            self._clearance[k] = clearance_map(~self.free(k), self.problem.grid).astype(
                np.float32)
        return self._clearance[k]

    def min_clearance(self, k: int, points) -> float:
        """
        Return the smallest clearance(k) at ``points`` (M, n) rad, read as paths.interpolate does.

        rad (inf without any obstructed cell). From layer k's clearance when it is built (the
        potential fields build theirs), else from the distance transform of a window about the
        points: no layer of the grid's size per attitude a path crosses (a path's metrics read one
        per 0.01 rad of base turn). The window's values are upper bounds (it holds fewer
        obstructed cells); its smallest interpolated value U is the layer's once every cut side
        is at least U + |resolution| from the points' cell corners: a corner whose nearest
        obstructed cell lies beyond a side is that far from it, and clearance is 1-Lipschitz, so
        every row with such a corner is at least U away. Two windows at most, unless the first
        holds no obstructed cell.
        """
        k = int(k) if self.turns else 0
        points = np.atleast_2d(np.asarray(points, dtype=float))
        grid = self.problem.grid
        if k in self._clearance:
            return float(np.min(interpolate(grid, self._clearance[k][None], points)))
        obstructed = ~self.free(k)
        shape, periodic = np.array(grid.shape), np.asarray(grid.periodic)
        # Each point reads the cell centres below and above it on every axis (interpolate).
        below = np.floor(grid_coordinates(grid, points) - 0.5).astype(np.int64)
        corners = np.concatenate((below, below + 1))
        corners = np.where(periodic, corners, np.clip(corners, 0, shape - 1))
        diagonal, step = float(np.linalg.norm(grid.resolution)), float(np.min(grid.resolution))
        margin = CLEARANCE_MARGIN
        while True:
            first, last = corners.min(axis=0) - margin, corners.max(axis=0) + margin
            whole = periodic & (last - first + 1 >= shape)
            first = np.where(whole, 0, np.where(periodic, first, np.maximum(first, 0)))
            last = np.where(whole, shape - 1, np.where(periodic, last,
                                                       np.minimum(last, shape - 1)))
            # Whether the window ends short of the grid's ends (a periodic axis has none).
            cut = ~whole & (periodic | (first > 0) | (last < shape - 1))
            count = last - first + 1
            window = obstructed[np.ix_(*[np.arange(a, b + 1) % n
                                         for a, b, n in zip(first, last, shape)])]
            lower = np.where(whole, grid.lower, grid.lower + first * grid.resolution)
            upper = np.where(whole, grid.upper, lower + count * grid.resolution)
            local = JointGrid(lower, upper, grid.resolution, whole)
            inside = np.where(periodic & ~whole,
                              lower + np.mod(points - lower, grid.upper - grid.lower), points)
            smallest = float(np.min(interpolate(local, clearance_map(window, local)[None],
                                                inside)))
            if not cut.any() or (margin + 1) * step - diagonal >= smallest:
                return smallest
            margin = 2 * margin if np.isinf(smallest) else \
                int(np.ceil((smallest + diagonal) / step))

    def attitudes(self, path, theta0: float) -> np.ndarray:
        """
        Return base attitude (N,) rad at each row of the polyline ``path`` (N, n).

        Starting at theta0.

        The exact line integral of J_bw . dq (constant when the base does not turn).
        """
        path = np.atleast_2d(np.asarray(path, dtype=float))
        if not self.turns:
            return np.full(len(path), float(theta0))
        return attitude_change_along_path(self.problem.model, path, theta0)

    @property
    def rate_bound(self) -> float:
        """
        Return max |J_bw| (rad of attitude per rad of joint motion) over the cell centres.

        With a 10 % margin for the variation inside a cell: no straight piece of joint length s
        turns the base by more than rate_bound * s.
        """
        return cached(self.problem.maps, 'attitude_rate_bound', lambda: 1.1 * float(
            np.max(np.linalg.norm(self.problem.attitude_jacobian, axis=-1))))

    def segments_free_from(self, starts, ends, theta_starts) -> np.ndarray:
        """
        (M,) True where the straight segment starts[m] -> ends[m] (M, n) stays free.

        Along the segment the base attitude starts at theta_starts[m] (rad) and follows the exact
        line integral of J_bw . dq; free: it stays inside the joint ranges and in cells free in
        every layer its attitude can reach.

        Each segment is cut into pieces short enough to turn the base by at most half a
        layer (rate_bound); a piece from attitude a to b never leaves [min(a, b) - v,
        max(a, b) + v], v its own bound, so it is checked in every layer that interval
        touches: at most three, usually one.
        """
        starts, ends = np.asarray(starts, dtype=float), np.asarray(ends, dtype=float)
        count = len(starts)
        theta_starts = np.broadcast_to(np.asarray(theta_starts, dtype=float), (count,))
        grid = self.problem.grid
        if not self.turns or count == 0:
            return segments_free(grid, self.free(0), starts, ends)
        lengths = np.linalg.norm(ends - starts, axis=-1)
        piece = 0.5 * self.width / self.rate_bound
        pieces = np.maximum(1, np.ceil(lengths / piece)).astype(np.int64)
        owner = np.repeat(np.arange(count), pieces)
        rank = np.arange(owner.size) - np.repeat(np.cumsum(pieces) - pieces, pieces)
        fraction = np.stack((rank, rank + 1), axis=-1) / pieces[owner, None]   # (P, 2)
        a = starts[owner] + fraction[:, :1] * (ends - starts)[owner]
        b = starts[owner] + fraction[:, 1:] * (ends - starts)[owner]
        changes = segment_attitude_changes(self.problem.model, np.stack((a, b), axis=-2))[:, 0]
        # Attitude at each piece's start: the segment's start plus the pieces before it.
        before = np.cumsum(changes) - changes
        first = np.repeat(np.cumsum(pieces) - pieces, pieces)
        theta_a = theta_starts[owner] + before - before[first]
        theta_b = theta_a + changes
        bound = self.rate_bound * lengths[owner] / pieces[owner]
        low = self.index(np.minimum(theta_a, theta_b) - bound)
        high = self.index(np.maximum(theta_a, theta_b) + bound)
        first, layers = self.free_layers(int(low.min()), int(high.max()))
        # One row per (piece, layer it can reach), all checked in one traversal.
        reach = high - low + 1
        piece = np.repeat(np.arange(owner.size), reach)
        layer = low[piece] + np.arange(piece.size) - np.repeat(np.cumsum(reach) - reach, reach)
        ok = segments_free(grid, layers, a[piece], b[piece], layer - first)
        return np.bincount(owner[piece], weights=(~ok).astype(float), minlength=count) == 0

    def path_is_free(self, path, theta0: float) -> bool:
        """
        Whether the polyline ``path`` (N, n) starting at theta0 (rad) is free in motion.

        theta0 is the base attitude; segments_free_from along it; one row: its point.
        """
        path = np.atleast_2d(np.asarray(path, dtype=float))
        if len(path) == 1:
            path = np.vstack((path, path))
        thetas = self.attitudes(path, theta0)
        return bool(np.all(self.segments_free_from(path[:-1], path[1:], thetas[:-1])))


def attitude_stack(problem: PlanningProblem, in_motion: bool = True) -> AttitudeStack:
    """
    Return the problem's AttitudeStack, one per maps object (layers built as needed).

    ``in_motion=False``: the single layer of the maps alone. Maps updated from others
    (CSpaceMaps.predecessor, still alive) whose stack was made for the same robot: that
    stack is the new one's predecessor (AttitudeStack).
    """
    key = ('attitude_stack', in_motion)

    def make():
        maps, previous = problem.maps, problem.maps.predecessor
        prior = None if previous is None else maps_cache(previous).get(key)
        same = prior is not None and prior.turns and obstruction_inputs(
            prior.problem.model, maps.grid, maps.options) == obstruction_inputs(
            problem.model, maps.grid, maps.options)
        return AttitudeStack(problem, in_motion=in_motion, predecessor=prior if same else None)
    return cached(problem.maps, key, make)
