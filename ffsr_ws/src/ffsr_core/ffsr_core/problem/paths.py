# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Joint paths on a JointGrid: densifying, arc length, map look-ups, free-cell checks.

A path is an (N, n) array of joint angles in rad, in order. Periodic joints are kept
continuous (unwrapped: a path may run past 2 pi) so that straight segments between
rows are the motions meant; the grid look-ups wrap them.

Free-cell check (segment_cells): a straight segment touches every cell whose closed
box, widened by LINE_TOLERANCE cells on each side, it meets. So a segment through a
cell corner touches every cell around that corner (no corner cutting), one along a grid
line touches the cells on both sides, and coordinates a rounding error away from a
grid line (51.00000000000001) count as on it. The cells are found by an exact grid
traversal in cell coordinates, compiled, segment by segment: the cells around the start,
then one slice of cells each time the segment enters a new cell index along some axis.
The verdict is a property of the segment as a set of points, so it does not depend on
how the segment is cut: a polyline's verdict is that of its segments, whatever points
it has on the way. On a non-periodic axis the range is closed (within LINE_TOLERANCE);
periodic axes wrap.
"""

from __future__ import annotations

from itertools import product

from ffsr_core.cspace.grid import JointGrid
from numba import njit
import numpy as np

# Steps of at most this fraction of a cell: the rows of a returned path (interface) and
# the samples that path costs are priced at (graph_search). The free-cell check does not
# need it: it is exact for segments of any length.
CHECK_STEP_CELLS = 0.5
# A coordinate within this many cells of a grid line is on it (touches both sides).
LINE_TOLERANCE = 1e-9


def joint_steps(path: np.ndarray) -> np.ndarray:
    """Euclidean length of every step, (N - 1,), rad."""
    return np.linalg.norm(np.diff(path, axis=0), axis=-1)


def arc_length(path: np.ndarray) -> np.ndarray:
    """Cumulative joint arc length at every row, (N,), rad, starting at 0."""
    return np.concatenate(([0.0], np.cumsum(joint_steps(path))))


def densify(path, max_step) -> np.ndarray:
    """
    Rows inserted on the straight segments so that no step exceeds ``max_step`` on any joint.

    max_step in rad, scalar or (n,); the original rows are kept. (M, n).
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if len(path) < 2:
        return path.copy()
    delta = np.diff(path, axis=0)
    pieces = np.maximum(1, np.ceil(np.max(np.abs(delta) / max_step, axis=-1) - 1e-12)).astype(int)
    seg = np.repeat(np.arange(len(delta)), pieces)
    frac = (np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)) \
        / np.repeat(pieces, pieces)
    return np.vstack((path[seg] + frac[:, None] * delta[seg], path[-1:]))


def resample(path, spacing: float) -> np.ndarray:
    """
    Rows equally spaced in joint arc length, at most ``spacing`` rad apart, both ends kept.

    (M, n); a path of zero length gives its single point.
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    s = arc_length(path)
    if s[-1] <= 0.0:
        return path[:1].copy()
    count = int(np.ceil(s[-1] / spacing)) + 1
    targets = np.linspace(0.0, s[-1], count)
    keep = np.concatenate(([True], np.diff(s) > 0.0))
    return np.stack([np.interp(targets, s[keep], path[keep, k]) for k in range(path.shape[1])],
                    axis=-1)


def grid_coordinates(grid: JointGrid, q) -> np.ndarray:
    """Continuous cell coordinates (..., n): cell i spans [i, i + 1) on each axis."""
    return (np.asarray(q, dtype=float) - grid.lower) / grid.resolution


def wrap_index(grid: JointGrid, k: int, index: np.ndarray) -> np.ndarray:
    """Integer indices of axis k wrapped (periodic) or clipped to its cells."""
    count = grid.shape[k]
    if grid.periodic[k]:
        return np.mod(index, count)
    return np.minimum(np.maximum(index, 0), count - 1)


def _flat_index(grid: JointGrid, cells: np.ndarray) -> np.ndarray:
    """
    Flat indices (...) of integer cells (..., n).

    periodic axes wrapped, the others clipped to their range.
    """
    flat = wrap_index(grid, 0, cells[..., 0])
    for k in range(1, grid.n_joints):
        flat = flat * grid.shape[k] + wrap_index(grid, k, cells[..., k])
    return flat


def cell_of(grid: JointGrid, q) -> np.ndarray:
    """
    Flat cell index (...) of configurations q (..., n).

    An angle exactly on a non-periodic upper bound falls in the last cell, angles beyond are
    clipped.
    """
    return _flat_index(grid, np.floor(grid_coordinates(grid, q)).astype(np.int64))


def cell_values(grid: JointGrid, layer: np.ndarray, q) -> np.ndarray:
    """Return the value of a grid layer (shape grid.shape) in the cell of each q (..., n)."""
    return np.asarray(layer).reshape(-1)[cell_of(grid, q)]


def interpolate(grid: JointGrid, fields: np.ndarray, q, finite: bool = False) -> np.ndarray:
    """
    Multilinear interpolation between cell centres of fields (F, *grid.shape) at q (..., n).

    (..., F). Periodic axes wrap; the others clamp at the outer centres. Infinite values (a
    clearance layer without obstacles) stay infinite where they weigh in; a centre of weight 0 adds
    nothing, whatever its value (not inf * 0). ``finite`` is accepted for the callers that know
    their fields are finite; both cases take the same compiled pass (_multilinear).
    """
    q = np.asarray(q, dtype=float)
    u = (grid_coordinates(grid, q) - 0.5).reshape(-1, grid.n_joints)
    flat = np.ascontiguousarray(fields).reshape(fields.shape[0], -1)
    if flat.dtype not in (np.float32, np.float64):   # float32 layers stay so: no copy per call
        flat = flat.astype(float)
    result = _multilinear(flat, np.asarray(grid.shape, dtype=np.int64),
                          np.asarray(grid.periodic, dtype=np.bool_), np.ascontiguousarray(u))
    return result.reshape(q.shape[:-1] + (fields.shape[0],))


@njit(cache=True)
def _multilinear(flat, shape, periodic, u):
    """
    Return the fields flat (F, C) interpolated at cell coordinates u (M, n) (centres at integers).

    The corners in the order of itertools.product((0, 1), repeat=n) (axis 0 slowest), their weights
    multiplied axis by axis, so that the sums are those of the straightforward numpy loop; a corner
    of weight 0 is skipped (an infinite value there adds nothing).
    """
    m_count, n = u.shape
    out = np.zeros((m_count, flat.shape[0]))
    base = np.empty(n, np.int64)
    frac = np.empty(n)
    for m in range(m_count):
        for k in range(n):
            x = u[m, k]
            if not periodic[k]:
                x = min(max(x, 0.0), shape[k] - 1.0)
            b = np.floor(x)
            base[k] = np.int64(b)
            frac[k] = x - b
        for corner in range(1 << n):
            weight = 1.0
            index = 0
            for k in range(n):
                bit = (corner >> (n - 1 - k)) & 1
                weight *= frac[k] if bit else 1.0 - frac[k]
                i = base[k] + bit
                if periodic[k]:
                    i %= shape[k]
                else:
                    i = min(max(i, 0), shape[k] - 1)
                index = index * shape[k] + i
            if weight > 0.0:
                for f in range(flat.shape[0]):
                    out[m, f] += weight * flat[f, index]
    return out


@njit(cache=True)
def _span(u: float, tolerance: float):
    """
    Return the lowest and highest cell index whose closed cell holds coordinate u.

    The closed cell widened by ``tolerance``: equal off grid lines, m - 1 and m on line m.
    """
    return np.int64(np.ceil(u - 1.0 - tolerance)), np.int64(np.floor(u + tolerance))


@njit(cache=True)
def _entries(a, b, low, high, count, first, step, edge):
    """
    Fill the spans of segment a -> b (n,) at its start and, per axis, its entries (n,).

    low, high: the start's spans; count: the new indices entered (a rising coordinate raises
    its highest index, a falling one lowers its lowest); first, step: the first index entered
    and the direction; edge: where that index's widened box [m - tol, m + 1 + tol] starts,
    relative to the index.
    """
    for k in range(a.size):
        low[k], high[k] = _span(a[k], LINE_TOLERANCE)
        low_b, high_b = _span(b[k], LINE_TOLERANCE)
        count[k] = max(high_b - high[k], 0) + max(low[k] - low_b, 0)
        rising = b[k] - a[k] > 0
        step[k] = 1 if rising else -1
        first[k] = high[k] + 1 if rising else low[k] - 1
        edge[k] = -LINE_TOLERANCE if rising else 1.0 + LINE_TOLERANCE


@njit(cache=True)
def _entry_row(a, b, k, index, edge, low, high):
    """
    Fill low, high (n,) with the row of segment a -> b's entry into index ``index`` on axis k.

    The other axes are read at that moment with twice the tolerance (segment_cells).
    """
    t = min(max((index + edge - a[k]) / (b[k] - a[k]), 0.0), 1.0)
    for j in range(a.size):
        if j == k:
            low[j] = high[j] = index
        else:
            low[j], high[j] = _span(a[j] + t * (b[j] - a[j]), 2.0 * LINE_TOLERANCE)


@njit(cache=True)
def _segment_rows(a, b):
    """
    Return the rows of segment_cells as index spans: (lows (R, n), highs (R, n), owner (R,)).

    Row r stands for the cells with lows[r, k] <= index_k <= highs[r, k] on every axis k, of
    segment owner[r]: per segment (a, b (S, n) in cell coordinates) its start, then its entries.
    """
    segments, n = a.shape
    low, high = np.empty(n, np.int64), np.empty(n, np.int64)
    count, first, step = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    edge = np.empty(n)
    total = 0
    for s in range(segments):
        _entries(a[s], b[s], low, high, count, first, step, edge)
        total += 1 + count.sum()
    lows, highs = np.empty((total, n), np.int64), np.empty((total, n), np.int64)
    owner = np.empty(total, np.int64)
    r = 0
    for s in range(segments):
        _entries(a[s], b[s], low, high, count, first, step, edge)
        lows[r], highs[r], owner[r] = low, high, s
        r += 1
        for k in range(n):
            for e in range(count[k]):
                _entry_row(a[s], b[s], k, first[k] + step[k] * e, edge[k], lows[r], highs[r])
                owner[r] = s
                r += 1
    return lows, highs, owner


def segment_cells(a, b) -> tuple[np.ndarray, np.ndarray]:
    """
    Integer cells touched by the straight segments a -> b (S, n).

    The segments are given in continuous cell coordinates (module doc), not wrapped or clipped to
    any grid.

    Returns (cells (K, 2^n, n), owner (K,)): row r holds cells touched by segment
    owner[r] (repeats allowed), and every touched cell is in some row of its segment.
    One row per segment for the cells around its start, then one per entry: when the
    segment's coordinate on axis k reaches the widened box of a new index m, the slice
    {m on axis k} x (the indices every other axis touches at that moment) is new. Exits
    add nothing, and the cells at the end have been entered by then, so this is the
    whole set. At an entry the other axes are read with twice the tolerance: through a
    corner two axes enter at the same moment, each exactly on the other's widened
    boundary, where rounding would otherwise decide (so a cell the segment passes
    within 2 LINE_TOLERANCE of may count too; within LINE_TOLERANCE always does).
    """
    a = np.ascontiguousarray(a, dtype=float)
    b = np.ascontiguousarray(b, dtype=float)
    low, high, owner = _segment_rows(a, b)
    corners = np.array(list(product((0, 1), repeat=a.shape[1])), dtype=np.int64)
    return low[:, None, :] + corners * (high - low)[:, None, :], owner


@njit(cache=True)
def _row_free(low, high, shape, periodic, free, layer) -> bool:
    """Whether the cells of a row (spans low, high (n,)) are free in free[layer] (L, C)."""
    n = shape.size
    for corner in range(1 << n):
        flat = 0
        for k in range(n):
            index = high[k] if (corner >> (n - 1 - k)) & 1 else low[k]
            # An index just past a closed range's end (its last line) is its end cell.
            index = index % shape[k] if periodic[k] else min(max(index, 0), shape[k] - 1)
            flat = flat * shape[k] + index
        if not free[layer, flat]:
            return False
    return True


@njit(cache=True)
def _segments_free(a, b, shape, periodic, free, layer):
    """segments_free's verdicts (S,) for a, b (S, n) in cell coordinates, free (L, C)."""
    segments, n = a.shape
    ok = np.ones(segments, np.bool_)
    low, high = np.empty(n, np.int64), np.empty(n, np.int64)
    count, first, step = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    edge = np.empty(n)
    row_low, row_high = np.empty(n, np.int64), np.empty(n, np.int64)
    for s in range(segments):
        for k in range(n):
            if not (np.isfinite(a[s, k]) and np.isfinite(b[s, k])) or (not periodic[k] and (
                    min(a[s, k], b[s, k]) < -LINE_TOLERANCE
                    or max(a[s, k], b[s, k]) > shape[k] + LINE_TOLERANCE)):
                ok[s] = False
        if not ok[s]:
            continue
        _entries(a[s], b[s], low, high, count, first, step, edge)
        ok[s] = _row_free(low, high, shape, periodic, free, layer[s])
        for k in range(n):
            for e in range(count[k]):
                if not ok[s]:
                    break
                _entry_row(a[s], b[s], k, first[k] + step[k] * e, edge[k], row_low, row_high)
                ok[s] = _row_free(row_low, row_high, shape, periodic, free, layer[s])
    return ok


def segments_free(grid: JointGrid, free: np.ndarray, starts, ends, layer=None) -> np.ndarray:
    """
    (...) True where the straight segment starts -> ends (..., n) rad stays free.

    Free: in free cells and inside the joint ranges; exact for any segment length (module doc).

    ``free``: bool layer of grid.shape, or layers (L, *grid.shape) with ``layer`` (...)
    naming each segment's (one traversal serves segments checked in different layers,
    e.g. problem.attitude's). Compiled, one segment at a time: the cells of segment_cells'
    rows, each row's read as soon as it is found.
    """
    starts = np.asarray(starts, dtype=float)
    ends = np.asarray(ends, dtype=float)
    if starts.shape != ends.shape:
        starts, ends = np.broadcast_arrays(starts, ends)
    lead, n = starts.shape[:-1], starts.shape[-1]
    a = np.ascontiguousarray(grid_coordinates(grid, starts).reshape(-1, n))
    b = np.ascontiguousarray(grid_coordinates(grid, ends).reshape(-1, n))
    if layer is None:
        layers, layer = free.reshape(1, -1), np.zeros(len(a), dtype=np.int64)
    else:
        layers = free.reshape(len(free), -1)
        layer = np.ascontiguousarray(np.broadcast_to(np.asarray(layer, dtype=np.int64), lead)
                                     .reshape(-1))
    ok = _segments_free(a, b, np.asarray(grid.shape, dtype=np.int64),
                        np.asarray(grid.periodic, dtype=np.bool_), layers, layer)
    return ok.reshape(lead)


def path_is_free(grid: JointGrid, free: np.ndarray, path) -> bool:
    """
    Return True when every straight segment of ``path`` (N, n) stays free.

    Free: in free cells (``free``: bool layer of grid.shape) and inside the joint ranges (a single
    row: its point).
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if len(path) == 1:
        path = np.vstack((path, path))
    return bool(np.all(segments_free(grid, free, path[:-1], path[1:])))


def unwrap_periodic(grid: JointGrid, path) -> np.ndarray:
    """Periodic joints made continuous along the path (steps below half a turn)."""
    path = np.array(path, dtype=float)
    for k in np.flatnonzero(grid.periodic):
        path[:, k] = np.unwrap(path[:, k], period=2.0 * np.pi)
    return path
