# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Landmark lower bounds (ALT) of a graph cost's cost to go, for the A* of planning.dijkstra.

For a landmark cell l, d_l(c) is the cheapest cost from l to cell c on the grid with every edge
usable: no obstacle, the base attitude not tracked. Obstacles and the attitude layers only take
edges away, and the edge costs are symmetric (length_weight |dq| plus coupling_weight times
|J_bw . dq| or the two cells' mean hybrid value times |dq| is the same both ways), so by the
triangle inequality every usable path from c to a goal g costs at
least |d_l(g) - d_l(c)|. The largest over the landmarks is a consistent bound: A* settles the same
costs with it, popping far fewer nodes. min_disturbance gains most: its length term is small
(0.01 |dq|), so the straight-line bound alone is weak and its searches settled most of the grid.

The coupling terms have tables. The attitude term (min_disturbance) prices edges from J_bw
alone, which no obstacle changes. The hybrid term (hybrid_optimal) prices them from the hybrid
layer, whose values grow near obstacles (the clearance part); its table is made with the hybrid
layer of the same coupling and no obstacle, which is no larger anywhere, so its distances are
lower bounds for any maps of the robot and grid too. (A length alone is bounded exactly by the
straight line.) Landmarks are chosen farthest first (each the cell farthest, by the cost, from
those chosen). A table depends on the robot's J_bw (and coupling) over the grid, the grid and
the cost, not on the obstacles, so it is kept across maps (TABLES_KEPT tables). It is computed
in a background thread (one for all tables; its searches release the GIL) when a planner
prepares for maps (its own weights: a request's other weights never start one): until it is
done searches run without it, with the same costs.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field
import hashlib
import itertools
import os
import queue
import threading

from ffsr_core.cspace.hybrid_map import hybrid_layer
from ffsr_core.planning import dijkstra
from ffsr_core.problem import cached, PlanningProblem
import numpy as np

# Landmarks per table, fewer when the table would exceed TABLE_BYTES (float64 per cell and
# landmark): 16 on the paper grid (0.01 rad), 10 at 0.005 rad, 8 for three_link.
LANDMARKS = 16
TABLE_BYTES = 64 * 2 ** 20
# Tables kept (one per robot, grid and cost), the least recently used dropped first.
TABLES_KEPT = 4


@dataclass
class _Table:
    """A table being computed (``done`` unset) or done: distances (C, M), or the error."""

    done: threading.Event = field(default_factory=threading.Event)
    distances: np.ndarray | None = None
    error: BaseException | None = None


_TABLES: OrderedDict[tuple, _Table] = OrderedDict()
_LOCK = threading.Lock()
# Tables are made on one background thread (a core at most, whatever the requests, at the
# lowest priority), one landmark's search at a time: after each, the most urgent table goes
# on, min_disturbance's before hybrid_optimal's (its searches gain most), the older first.
_JOBS: queue.PriorityQueue = queue.PriorityQueue()
_ORDER = itertools.count()
_WORKER: list[threading.Thread] = []


def _work() -> None:
    # Precomputation at the lowest CPU priority (Linux: per thread), so that it takes only
    # what the planner and the processes beside it leave.
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)
    except (AttributeError, OSError):
        pass
    while True:
        priority, order, job = _JOBS.get()
        if not job.step():
            _JOBS.put((priority, order, job))


class _Job:
    """The farthest-first landmarks of one table, one search per ``step``."""

    def __init__(self, table: _Table, grid, space, values, cost, count: int):
        self.table, self.grid, self.space = table, grid, space
        self.values, self.cost = values, cost
        self.distances = np.empty((grid.size, count))
        self.nearest = np.full(grid.size, np.inf)
        self.done = 0
        self.source = 0   # the first landmark: the grid's first cell

    def step(self) -> bool:
        """Search from the next landmark; whether the table is done (or failed)."""
        try:
            distance = _distances_from(self.grid, self.space, self.values, self.cost,
                                       self.source)
            self.distances[:, self.done] = distance
            np.minimum(self.nearest, distance, out=self.nearest)
            self.source = int(np.argmax(self.nearest))   # farthest from those chosen
            self.done += 1
            if self.done < self.distances.shape[1]:
                return False
            self.table.distances = self.distances
        except BaseException as err:  # noqa: B902  (reported to whoever waits for it)
            self.table.error = err
        self.distances = self.nearest = None   # the job outlives its table's work
        self.table.done.set()
        return True


def has_table(cost) -> bool:
    """Whether ``cost`` (graph_search.PathCost) gets landmarks: a coupling term."""
    return cost.term in ('attitude', 'hybrid') and cost.coupling_weight > 0


def cell_values(problem: PlanningProblem, space, cost) -> np.ndarray:
    """
    Return the per-cell values (C,) a table's edges are priced with (the kernel's ``hybrid``).

    For the hybrid term the hybrid layer of the same coupling with no obstacle (every cell
    beyond clearance_range): the hybrid value only grows near obstacles, so these edges cost
    no more than any maps' of this robot and grid. The attitude term reads none (space's).
    """
    if cost.term != 'hybrid':
        return space.hybrid
    maps = problem.maps
    return cached(maps, 'obstacle_free_hybrid', lambda: np.ascontiguousarray(hybrid_layer(
        maps.coupling, np.zeros(maps.grid.shape, dtype=bool), np.full(maps.grid.shape, np.inf),
        maps.options).reshape(-1)))


def landmark_count(cells: int) -> int:
    """Landmarks of a table over ``cells`` cells: LANDMARKS within TABLE_BYTES."""
    return int(min(LANDMARKS, TABLE_BYTES // (8 * cells)))


def landmark_distances(problem: PlanningProblem, space, cost, wait: bool = False,
                       start: bool = True) -> np.ndarray:
    """
    Return the landmark table d_l(c) (C, M) of ``cost`` on these maps' robot and grid.

    space: the maps' graph_search.SearchSpace (its edges, J_bw at the cell centres).

    C-contiguous float64, M = landmark_count; (C, 0) when the cost has none (has_table), while
    the table is still being computed (``wait``: until it is; its error, if it failed) or, with
    ``start`` False, when no table was asked for before (a request's own weights make none).
    """
    cells = problem.grid.size
    count = landmark_count(cells)
    if not has_table(cost) or count == 0:
        return np.zeros((cells, 0))
    values = cell_values(problem, space, cost)
    key = cached(problem.maps, ('landmark_key', cost),
                 lambda: _key(problem, space, values, cost, count))
    with _LOCK:
        table = _TABLES.get(key)
        if table is None and not (start or wait):
            return np.zeros((cells, 0))
        if table is None:
            table = _TABLES[key] = _Table()
            _JOBS.put((0 if cost.term == 'attitude' else 1, next(_ORDER),
                       _Job(table, problem.grid, space, values, cost, count)))
            if not _WORKER:
                _WORKER.append(threading.Thread(target=_work, name='ffsr-landmarks',
                                                daemon=True))
                _WORKER[0].start()
            while len(_TABLES) > TABLES_KEPT:
                _TABLES.popitem(last=False)
        _TABLES.move_to_end(key)
    if wait:
        table.done.wait()
        if table.error is not None:
            raise table.error
    return table.distances if table.distances is not None else np.zeros((cells, 0))


def _key(problem: PlanningProblem, space, values: np.ndarray, cost, count: int) -> tuple:
    """
    Return what a table depends on.

    J_bw at the cell centres and the cell values (cell_values), the grid, the cost, the count.
    """
    grid = problem.grid
    digest = hashlib.blake2b(digest_size=16)
    digest.update(space.jac.tobytes())
    if cost.term == 'hybrid':
        digest.update(values.tobytes())
    return (digest.hexdigest(), grid.shape, tuple(np.asarray(grid.periodic, bool).tolist()),
            tuple(np.asarray(grid.resolution, float).tolist()), cost, count)


def _distances_from(grid, space, values, cost, source: int) -> np.ndarray:
    """Return the cheapest cost (C,) from cell ``source`` to every cell, every edge usable."""
    free = np.ones((1, grid.size), dtype=bool)
    states = dijkstra.state_arrays(grid.size)
    dijkstra.search(*dijkstra.kernel_inputs(grid, space, cost, free, 0, free[0], values=values),
                    np.zeros((grid.size, 0)), source, 0.0, np.empty(0, dtype=np.int64), False,
                    *states)
    return states[0]
