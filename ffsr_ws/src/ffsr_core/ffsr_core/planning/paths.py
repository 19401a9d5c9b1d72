"""Joint paths on a JointGrid: densifying, arc length, map look-ups, free-cell checks.

A path is an (N, n) array of joint angles in rad, in order. Periodic joints are kept
continuous (unwrapped: a path may run past 2 pi) so that straight segments between
rows are the motions meant; the grid look-ups wrap them.

Free-cell check: a step shorter than one cell per axis crosses at most one grid line
per axis, so the cells it passes through follow from the order of its crossing times
(step_cells); all must be free. This is exact, so it does not depend on how finely a
segment was cut, except at cell corners, where a step passing exactly through one
touches every cell around it (no corner cutting). Any segment is checked by cutting
it into steps of at most half a cell first.
"""

from __future__ import annotations

from itertools import product

import numpy as np

from ffsr_core.cspace.grid import JointGrid

# Densify to this fraction of a cell before a free-cell check (< 1 is required).
CHECK_STEP_CELLS = 0.5
# Grid-line crossing times (fractions of a step) closer than this count as simultaneous.
CROSSING_TIE = 1e-9


def joint_steps(path: np.ndarray) -> np.ndarray:
    """Euclidean length of every step, (N - 1,), rad."""
    return np.linalg.norm(np.diff(path, axis=0), axis=-1)


def arc_length(path: np.ndarray) -> np.ndarray:
    """Cumulative joint arc length at every row, (N,), rad, starting at 0."""
    return np.concatenate(([0.0], np.cumsum(joint_steps(path))))


def densify(path, max_step) -> np.ndarray:
    """Rows inserted on the straight segments so that no step exceeds ``max_step`` on
    any joint (rad, scalar or (n,)); the original rows are kept. (M, n)."""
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
    """Rows equally spaced in joint arc length, at most ``spacing`` rad apart, both ends
    kept. (M, n); a path of zero length gives its single point."""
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


def _flat_cells(grid: JointGrid, cells: np.ndarray):
    """Flat indices (...) of integer cells (..., n), periodic axes wrapped, and a mask
    of those inside the grid (non-periodic indices out of range are invalid)."""
    shape = np.asarray(grid.shape)
    cells = np.where(grid.periodic, np.mod(cells, shape), cells)
    inside = np.all((cells >= 0) & (cells < shape), axis=-1)
    cells = np.clip(cells, 0, shape - 1)
    return np.ravel_multi_index(tuple(np.moveaxis(cells, -1, 0)), grid.shape), inside


def cell_of(grid: JointGrid, q) -> np.ndarray:
    """Flat cell index (...) of configurations q (..., n); an angle exactly on a
    non-periodic upper bound falls in the last cell, angles beyond are clipped."""
    cells = np.floor(grid_coordinates(grid, q)).astype(np.int64)
    shape = np.asarray(grid.shape)
    cells = np.where(grid.periodic, cells, np.clip(cells, 0, shape - 1))
    return _flat_cells(grid, cells)[0]


def cell_values(grid: JointGrid, layer: np.ndarray, q) -> np.ndarray:
    """The value of a grid layer (shape grid.shape) in the cell of each q (..., n)."""
    return np.asarray(layer).reshape(-1)[cell_of(grid, q)]


def interpolate(grid: JointGrid, fields: np.ndarray, q) -> np.ndarray:
    """Multilinear interpolation between cell centres of fields (F, *grid.shape) at
    q (..., n): (..., F). Periodic axes wrap; the others clamp at the outer centres."""
    q = np.asarray(q, dtype=float)
    u = grid_coordinates(grid, q) - 0.5
    shape = np.asarray(grid.shape)
    u = np.where(grid.periodic, u, np.clip(u, 0.0, shape - 1.0))
    base = np.floor(u).astype(np.int64)
    frac = u - base
    flat = fields.reshape(fields.shape[0], -1)
    result = 0.0
    for corner in product((0, 1), repeat=grid.n_joints):
        corner = np.asarray(corner)
        cells = base + corner
        cells = np.where(grid.periodic, cells, np.minimum(cells, shape - 1))
        weight = np.prod(np.where(corner, frac, 1.0 - frac), axis=-1)
        result = result + weight[..., None] * flat[:, _flat_cells(grid, cells)[0]].T
    return result


def step_cells(u: np.ndarray) -> np.ndarray:
    """Integer cells (..., S, 2^n, n) each step of polylines in continuous cell
    coordinates u (..., S + 1, n) passes through; steps must be shorter than one cell
    per axis (module doc).

    Slot c of the 2^n holds the cell reached after crossing the grid lines of the axes
    in corner pattern c, when the step crosses them before the others (the exact order
    of its crossing times); slots the step never reaches repeat its start cell. Crossing
    times within CROSSING_TIE of each other count as both orders, so a step through a
    cell corner touches all cells at that corner (no corner cutting).
    """
    a, b = u[..., :-1, :], u[..., 1:, :]
    start, end = np.floor(a).astype(np.int64), np.floor(b).astype(np.int64)
    changes = start != end
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(changes, (np.maximum(start, end) - a) / (b - a), np.inf)
    corners = np.array(list(product((False, True), repeat=u.shape[-1])))
    crossed = corners & changes[..., None, :]
    uncrossed = ~corners & changes[..., None, :]
    last_in = np.max(np.where(crossed, t[..., None, :], -np.inf), axis=-1)
    first_out = np.min(np.where(uncrossed, t[..., None, :], np.inf), axis=-1)
    cells = np.where(crossed, end[..., None, :], start[..., None, :])
    return np.where((last_in <= first_out + CROSSING_TIE)[..., None], cells, start[..., None, :])


def touched_cells(grid: JointGrid, points) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices (..., S, 2^n) of the cells each step of polylines (..., S + 1, n)
    may touch (steps shorter than a cell per axis), and whether each lies in the grid.
    A point exactly on the upper bound of a non-periodic axis belongs to its last cell."""
    u = grid_coordinates(grid, points)
    top = np.asarray(grid.shape, dtype=float)
    u = np.where(~grid.periodic & (u == top), np.nextafter(top, 0.0), u)
    return _flat_cells(grid, step_cells(u))


def path_is_free(grid: JointGrid, free: np.ndarray, path) -> bool:
    """True when every straight segment of ``path`` stays in free cells (``free``: bool
    layer of grid.shape) and inside the joint ranges."""
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if len(path) == 1:
        path = np.vstack((path, path))
    cells, inside = touched_cells(grid, densify(path, CHECK_STEP_CELLS * grid.resolution))
    return bool(np.all(inside) and np.all(free.reshape(-1)[cells]))


def segment_points(starts, ends, max_step) -> np.ndarray:
    """Every straight segment starts -> ends (..., n) cut into the same number of equal
    steps, none longer than ``max_step`` on any joint: (..., K + 1, n)."""
    starts, ends = np.asarray(starts, dtype=float), np.asarray(ends, dtype=float)
    pieces = max(1, int(np.ceil(np.max(np.abs(ends - starts) / max_step, initial=0.0) - 1e-12)))
    t = np.linspace(0.0, 1.0, pieces + 1)[:, None]
    return starts[..., None, :] + t * (ends - starts)[..., None, :]


def segments_free(grid: JointGrid, free: np.ndarray, starts, ends) -> np.ndarray:
    """(...) True where the straight segment starts -> ends (..., n) stays in free cells
    and inside the joint ranges."""
    points = segment_points(starts, ends, CHECK_STEP_CELLS * grid.resolution)
    cells, inside = touched_cells(grid, points)
    return np.all(inside & free.reshape(-1)[cells], axis=(-2, -1))


def unwrap_periodic(grid: JointGrid, path) -> np.ndarray:
    """Periodic joints made continuous along the path (steps below half a turn)."""
    path = np.array(path, dtype=float)
    for k in np.flatnonzero(grid.periodic):
        path[:, k] = np.unwrap(path[:, k], period=2.0 * np.pi)
    return path
