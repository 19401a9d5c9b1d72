# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Dijkstra over the joint grid that carries the base attitude along (a compiled kernel).

Nodes are cells (flat C-order indices), edges the neighbour offsets of graph_search, periodic axes
wrapping. Each node keeps, besides its cost, the base attitude its cheapest path reaches it with:
theta(target) = theta(source) + J_bw . dq (the edge's line integral, J_bw averaged over its two
cell centres). An edge is usable when every cell its straight segment touches (its footprint) is
free in every attitude layer (problem.attitude) its attitude can reach: those of [min - v, max + v]
of its two ends' attitudes, v = rate_bound |dq| (the rule of AttitudeStack.segments_free_from), so
a path of usable edges is free in motion by construction. Edge costs are made on the fly from
per-cell arrays (no graph is stored): length_weight |dq| + coupling_weight g, g = 0, the hybrid
value times |dq|, or |J_bw . dq| (graph_search.PathCost).

One label per cell (``exhaustive=False``) follows the cheapest path's attitude only: a
cell first reached at one attitude is not tried again at another. ``exhaustive=True``
keeps one label per (cell, attitude layer): complete at the grid's and the layers'
resolution, and as many times larger.

Nodes are popped in the order of cost plus a lower bound of the cost to the goal: A*. The
bound is the larger of length_weight times the straight-line joint distance (periodic axes
the short way; no edge costs less than length_weight |dq|) and, when ``landmarks`` are
given, the landmark bound max_l |d_l(goal) - d_l(cell)| of planning.landmarks. Both are
consistent, so every settled node's cost is its optimum and the costs are those of
Dijkstra's search. A search stops as soon as its goal cell is settled and keeps its
frontier, so that it can go on (``resume``) to further goals: a plan's other IK branches,
or a goal the goal correction (planning.goal) moved. Each goal in turn re-keys the
frontier with its own bound; up to the first goal a search pops exactly what a search for
that goal alone would. With no goal it settles every reachable node (the landmarks' own
searches).
"""

from __future__ import annotations

from numba import njit
import numpy as np

TERMS = {'none': 0, 'hybrid': 1, 'attitude': 2}


@njit(cache=True, nogil=True)
def _push(keys, values, size, key, value):
    if size == keys.size:
        grown_keys = np.empty(2 * keys.size)
        grown_values = np.empty(2 * keys.size, dtype=np.int64)
        grown_keys[:size] = keys[:size]
        grown_values[:size] = values[:size]
        keys, values = grown_keys, grown_values
    i = size
    keys[i], values[i] = key, value
    while i > 0:
        parent = (i - 1) // 2
        if keys[parent] <= keys[i]:
            break
        keys[parent], keys[i] = keys[i], keys[parent]
        values[parent], values[i] = values[i], values[parent]
        i = parent
    return keys, values, size + 1


@njit(cache=True, nogil=True)
def _pop(keys, values, size):
    key, value = keys[0], values[0]
    size -= 1
    keys[0], values[0] = keys[size], values[size]
    i = 0
    while True:
        left, smallest = 2 * i + 1, i
        if left < size and keys[left] < keys[smallest]:
            smallest = left
        if left + 1 < size and keys[left + 1] < keys[smallest]:
            smallest = left + 1
        if smallest == i:
            break
        keys[smallest], keys[i] = keys[i], keys[smallest]
        values[smallest], values[i] = values[i], values[smallest]
        i = smallest
    return key, value, size


@njit(cache=True, nogil=True)
def _coordinates(cell, shape, strides, out):
    """Write the grid index of flat cell ``cell`` into out (n,)."""
    for k in range(shape.size):
        out[k] = (cell // strides[k]) % shape[k]


@njit(cache=True, nogil=True)
def _moved(coords, offsets, row, shape, strides, periodic, out):
    """
    Flat index of coords + offsets[row] (its grid index into out), -1 past a non-periodic end.

    Offsets are smaller than every axis, so one wrap suffices: no division in the search's
    inner loop, where a signed division costs more than the rest of an edge.
    """
    moved = 0
    for k in range(shape.size):
        index = coords[k] + offsets[row, k]
        if index < 0:
            if not periodic[k]:
                return -1
            index += shape[k]
        elif index >= shape[k]:
            if not periodic[k]:
                return -1
            index -= shape[k]
        out[k] = index
        moved += index * strides[k]
    return moved


@njit(cache=True, nogil=True)
def _layer(theta, turns, reference, width, first):
    if not turns:
        return 0
    return np.int64(np.floor((theta - reference) / width + 0.5)) - first


@njit(cache=True, nogil=True)
def _bound(coords, cell, goal, goal_at, shape, periodic, resolution, length_weight, landmarks):
    """
    Lower bound of the cost from cell (grid index coords) to goal (grid index goal_at); 0 for none.

    length_weight times the straight joint distance (rad), or the landmark bound if larger.
    """
    if goal < 0:
        return 0.0
    total = 0.0
    for k in range(shape.size):
        d = abs(coords[k] - goal_at[k])
        if periodic[k]:
            d = min(d, shape[k] - d)
        total += (d * resolution[k]) ** 2
    bound = length_weight * np.sqrt(total)
    for m in range(landmarks.shape[1]):
        d = abs(landmarks[goal, m] - landmarks[cell, m])
        if d > bound:
            bound = d
    return bound


@njit(cache=True, nogil=True)
def _footprint_free(coords, foot, lo, hi, shape, strides, periodic, scratch, free, k_low,
                    k_high):
    """Whether footprint cells foot[lo:hi] about coords are free in layers k_low..k_high."""
    for f in range(lo, hi):
        touched = _moved(coords, foot, f, shape, strides, periodic, scratch)
        if touched < 0:
            return False
        for k in range(k_low, k_high + 1):
            if not free[k, touched]:
                return False
    return True


@njit(cache=True, nogil=True)
def _reached(settled, cell, bins):
    for b in range(bins):
        if settled[cell * bins + b]:
            return True
    return False


@njit(cache=True, nogil=True)
def resume(shape, periodic, resolution, offsets, dqs, foot_ptr, foot, free, first_layer,
           open_cells, width, reference, turns, rate_bound, length_weight, coupling_weight,
           term, hybrid, jac, landmarks, cost, previous, attitude, settled, frontier, goals):
    """
    Settle each goal cell of ``goals`` in turn from ``frontier``; (frontier left, left the layers).

    Goes on with a search: its state arrays (search's) are updated in place; frontier (M,): the
    states pushed and not settled. The other arguments as search's (landmarks may differ: any
    consistent bound settles the same costs). No goals: every reachable state.
    """
    n = shape.size
    cells = free.shape[1]
    layers = free.shape[0]
    bins = cost.size // cells
    strides = np.ones(n, dtype=np.int64)
    for k in range(n - 2, -1, -1):
        strides[k] = strides[k + 1] * shape[k + 1]
    here = np.empty(n, dtype=np.int64)
    there = np.empty(n, dtype=np.int64)
    touched_at = np.empty(n, dtype=np.int64)
    goal_at = np.zeros(n, dtype=np.int64)
    # Per edge: its length, its length cost, and how far its attitude may stray (1e-9 rad
    # more than the bound: the labels' averaged J_bw differs from the exact line integral by
    # far less).
    lengths = np.empty(offsets.shape[0])
    length_costs = np.empty(offsets.shape[0])
    reaches = np.empty(offsets.shape[0])
    for e in range(offsets.shape[0]):
        squares = 0.0
        for k in range(n):
            squares += dqs[e, k] * dqs[e, k]
        lengths[e] = np.sqrt(squares)
        length_costs[e] = length_weight * lengths[e]
        reaches[e] = rate_bound * lengths[e] + 1e-9
    left_layers = False
    keys = np.empty(max(1024, 2 * frontier.size))
    values = np.empty(keys.size, dtype=np.int64)
    size = 0
    queued = frontier
    for g in range(max(1, goals.size)):
        goal = goals[g] if goals.size else -1
        if goal >= 0:
            if _reached(settled, goal, bins):
                continue
            _coordinates(goal, shape, strides, goal_at)
        # Re-key what is queued with this goal's bound (stale entries are dropped).
        size = 0
        for i in range(queued.size):
            state = queued[i]
            if settled[state]:
                continue
            cell = state // bins
            _coordinates(cell, shape, strides, here)
            keys, values, size = _push(keys, values, size, cost[state] + _bound(
                here, cell, goal, goal_at, shape, periodic, resolution, length_weight,
                landmarks), state)
        while size > 0:
            key, state, size = _pop(keys, values, size)
            # Lazy deletion: a state's first pop carries its smallest key, its final cost (a
            # cheaper path pushes it again with a smaller key), so later pops are stale.
            if settled[state]:
                continue
            cell = state // bins
            _coordinates(cell, shape, strides, here)
            settled[state] = True
            theta = attitude[state]
            for e in range(offsets.shape[0]):
                target = _moved(here, offsets, e, shape, strides, periodic, there)
                # (With one label per cell a settled target is final: skip its edge's tests.)
                if target < 0 or (bins == 1 and settled[target]):
                    continue
                change = 0.0
                for k in range(n):
                    change += 0.5 * (jac[k, cell] + jac[k, target]) * dqs[e, k]
                theta_to = theta + change if turns else theta
                length = lengths[e]
                reach = reaches[e]
                k_low = _layer(min(theta, theta_to) - reach, turns, reference, width,
                               first_layer)
                k_high = _layer(max(theta, theta_to) + reach, turns, reference, width,
                                first_layer)
                if k_low < 0 or k_high >= layers:
                    left_layers = True
                    continue
                if not open_cells[cell] and not _footprint_free(
                        here, foot, foot_ptr[e], foot_ptr[e + 1], shape, strides, periodic,
                        touched_at, free, k_low, k_high):
                    continue
                k_to = _layer(theta_to, turns, reference, width, first_layer)
                weight = length_costs[e]
                if term == 1:
                    weight += coupling_weight * 0.5 * (hybrid[cell] + hybrid[target]) * length
                elif term == 2:
                    weight += coupling_weight * abs(change)
                # A zero-cost edge (length weight 0 along J_bw . dq = 0) still has to be
                # ordered after its source.
                weight = max(weight, 1e-300)
                to = target * bins + (k_to if bins > 1 else 0)
                if settled[to]:
                    continue
                candidate = cost[state] + weight
                if candidate < cost[to]:
                    cost[to], previous[to], attitude[to] = candidate, state, theta_to
                    keys, values, size = _push(keys, values, size, candidate + _bound(
                        there, target, goal, goal_at, shape, periodic, resolution,
                        length_weight, landmarks), to)
            # A goal cell counts once, at its first settled state (in any layer).
            if cell == goal:
                break
        queued = values[:size].copy()
    kept = np.empty(queued.size, dtype=np.int64)
    count = 0
    for i in range(queued.size):
        if not settled[queued[i]]:
            kept[count] = queued[i]
            count += 1
    return kept[:count].copy(), left_layers


def kernel_inputs(grid, space, cost, free: np.ndarray, first_layer: int, open_cells: np.ndarray,
                  attitude: tuple = (1.0, 0.0, False, 0.0), values=None) -> tuple:
    """
    Return the arguments of ``search`` and ``resume`` before ``landmarks``, in their order.

    grid: the JointGrid; space: graph_search.SearchSpace (edges, footprints, J_bw, hybrid layer);
    cost: graph_search.PathCost; free (L, C) the layers first_layer.. searched and open_cells (C,)
    (search's doc); attitude: the layers' (width, reference, turns, rate_bound) rad (the default:
    one layer, the attitude not tracked); values: the cell values (C,) hybrid edges are priced
    with (None: the space's hybrid layer).
    """
    width, reference, turns, rate_bound = attitude
    return (np.asarray(grid.shape, dtype=np.int64), np.asarray(grid.periodic),
            np.asarray(grid.resolution, dtype=float), space.offsets, space.dqs, space.foot_ptr,
            space.foot, free, first_layer, open_cells, width, reference, turns, rate_bound,
            cost.length_weight, cost.coupling_weight, TERMS[cost.term],
            space.hybrid if values is None else values, space.jac)


def state_arrays(states: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return unreached state arrays (S,) for ``search``: cost, predecessor, attitude, settled."""
    return (np.full(states, np.inf), np.full(states, -1, dtype=np.int32), np.zeros(states),
            np.zeros(states, dtype=np.bool_))


@njit(cache=True, nogil=True)
def search(shape, periodic, resolution, offsets, dqs, foot_ptr, foot, free, first_layer,
           open_cells, width, reference, turns, rate_bound, length_weight, coupling_weight,
           term, hybrid, jac, landmarks, start, theta_start, goals, exhaustive, cost, previous,
           attitude, settled):
    """
    Search into the state arrays given, unreached (state_arrays); (frontier, left the layers).

    cost (S,), predecessor state (S,) int32, attitude (S,) and settled (S,), with S = cells x bins,
    bins = layers if exhaustive else 1, state = cell * bins + bin.

    shape, periodic (n,); offsets (K, n) int and dqs (K, n) rad: signed edge offsets
    and their joint steps; foot_ptr (K + 1,), foot (F, n): each offset's footprint cells
    relative to the source; free (L, C) bool: layers first_layer..; open_cells (C,) bool:
    cells whose every edge's footprint is free in every layer of ``free`` (their edges
    skip the footprint test; all False is exact too, only slower); hybrid (C,) finite;
    jac (n, C) J_bw at the cell centres; landmarks (C, M): planning.landmarks' distances
    for this cost (M = 0: none); goals (G,): their cells, settled in turn (none: all).
    frontier: the states queued and not settled, for ``resume``. 'Left the layers': some edge
    from a settled node needed a layer outside ``free`` (the caller may add layers).
    """
    layers = free.shape[0]
    bins = layers if exhaustive else 1
    k0 = _layer(theta_start, turns, reference, width, first_layer)
    if k0 < 0 or k0 >= layers:
        return np.empty(0, dtype=np.int64), True
    first = start * bins + (k0 if exhaustive else 0)
    cost[first], attitude[first] = 0.0, theta_start
    return resume(shape, periodic, resolution, offsets, dqs, foot_ptr, foot, free, first_layer,
                  open_cells, width, reference, turns, rate_bound, length_weight, coupling_weight,
                  term, hybrid, jac, landmarks, cost, previous, attitude, settled,
                  np.array([first], dtype=np.int64), goals)
