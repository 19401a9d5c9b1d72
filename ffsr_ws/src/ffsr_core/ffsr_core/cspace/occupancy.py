# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Map layers to and from the nav_msgs/OccupancyGrid layout, as plain arrays.

An OccupancyGrid is 2-D: a map of two joints is laid out whole, one of more joints as
its joints-1-2 slice (``planar_slice``) through one cell of each further joint, the
cells that hold a given configuration (the map server: the scenario's start; the cut's
cell-centre angles, ``slice_cut``, travel in ffsr_msgs/MapInfo.slice_joints). Layout (the
nodes copy these fields into the message):

- x = joint 1 = column index ``i`` (0..width-1), y = joint 2 = row index ``j``
  (0..height-1); ``data[j * width + i]`` is cell (i, j) of a layer of grid.shape
  (width, height), i.e. row-major from cell (0, 0) at the origin;
- ``resolution`` (OccupancyGrid.info.resolution): joint 1's cell size, rad;
  ``resolution_y``: joint 2's, rad (an OccupancyGrid has one resolution; ffsr_msgs'
  MapInfo carries the second and the periodic flags);
- ``origin`` (info.origin.position x, y): the lower corner of cell (0, 0), rad;
- ``data``: int8 values 0..100, -1 unknown.

Layer encodings (``kind``):

- 'obstruction': obstructed 100, free 0; -1 (unknown) decodes as obstructed;
- 'coupling': round(100 * value) for values in [0, 1]; NaN <-> -1; decodes to
  value / 100 (within 0.005 of the original);
- 'hybrid': free cells round(99 * value) in 0..99, obstructed (inf) 100, NaN <-> -1;
  decodes to value / 99 (within 1/198) and inf.
Encoding then decoding the int8 data is exact, and so is the obstruction layer.
"""

from __future__ import annotations

from dataclasses import dataclass

from ffsr_core.cspace.grid import JointGrid
import numpy as np

KINDS = ('obstruction', 'coupling', 'hybrid')
UNKNOWN = -1
OCCUPIED = 100


@dataclass(frozen=True)
class OccupancyLayout:
    """
    One layer in OccupancyGrid layout (module doc).

    data int8 (height * width,), width (joint-1 cells), height (joint-2 cells), resolution and
    resolution_y (rad per cell), origin (joint 1, joint 2) rad of cell (0, 0)'s lower corner,
    periodic flags.
    """

    data: np.ndarray
    width: int
    height: int
    resolution: float
    resolution_y: float
    origin: tuple[float, float]
    periodic: tuple[bool, bool]

    def grid(self) -> JointGrid:
        """Return the JointGrid this layout covers."""
        lower = np.asarray(self.origin, dtype=float)
        cells = np.array([self.width, self.height])
        res = np.array([self.resolution, self.resolution_y])
        return JointGrid(lower, lower + cells * res, res, self.periodic)


def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")


def slice_cut(grid: JointGrid, through) -> np.ndarray:
    """
    Return the cell-centre angles (n - 2,) rad of joints 3..n of the cell holding ``through``.

    ``through``: a configuration (n,) rad inside the grid (GridError otherwise); for two joints
    the cut is empty.
    """
    through = np.asarray(through, dtype=float).reshape(-1)
    if through.shape != (grid.n_joints,):
        raise ValueError(f'the slice goes through a configuration of {grid.n_joints} joints, '
                         f'got {through.tolist()}')
    return grid.angle_of(grid.index_of(through))[2:]


def planar_slice(layer, grid: JointGrid, cut=()) -> tuple[np.ndarray, JointGrid]:
    """
    Return (the joints-1-2 slice (shape[0], shape[1]) of a layer of grid.shape, its grid).

    ``cut``: angles (n - 2,) rad of joints 3..n (slice_cut; each selects the cell holding it),
    empty for two joints, whose layer and grid come back as they are. Raises ValueError for a
    cut of the wrong length, GridError for one outside the grid.
    """
    cut = np.asarray(cut, dtype=float).reshape(-1)
    layer = np.asarray(layer)
    if cut.shape != (grid.n_joints - 2,):
        raise ValueError(f'a slice of a {grid.n_joints}-joint grid is cut at {grid.n_joints - 2} '
                         f'angles (joints 3..n), got {cut.tolist()}')
    if grid.n_joints == 2:
        return layer, grid
    cells = grid.index_of(np.concatenate((grid.lower[:2], cut)))[2:]
    plane = JointGrid(grid.lower[:2], grid.upper[:2], grid.resolution[:2], grid.periodic[:2])
    return layer[(slice(None), slice(None), *cells)], plane


def to_occupancy_grid(layer, grid: JointGrid, kind: str) -> OccupancyLayout:
    """Encode a layer of grid.shape (two joints) as an OccupancyLayout."""
    _check_kind(kind)
    if grid.n_joints != 2:
        raise ValueError(f'an OccupancyGrid holds 2 joints, this grid has {grid.n_joints}: '
                         'lay out its planar_slice')
    layer = np.asarray(layer)
    if layer.shape != grid.shape:
        raise ValueError(f'layer of shape {layer.shape} does not match the grid {grid.shape}')
    if kind == 'obstruction':
        cells = np.where(layer.astype(bool), OCCUPIED, 0)
    else:
        value = layer.astype(float)
        finite = np.isfinite(value)
        scale = 100.0 if kind == 'coupling' else 99.0
        scaled = np.rint(np.clip(np.where(finite, value, 0.0), 0.0, 1.0) * scale)
        cells = np.where(finite, scaled, UNKNOWN)
        if kind == 'hybrid':
            cells = np.where(value == np.inf, OCCUPIED, cells)
    # Column i = joint 1, row j = joint 2: transpose so that rows run along joint 2.
    data = np.ascontiguousarray(cells.T, dtype=np.int8).reshape(-1)
    return OccupancyLayout(data, grid.shape[0], grid.shape[1], float(grid.resolution[0]),
                           float(grid.resolution[1]), (float(grid.lower[0]), float(grid.lower[1])),
                           (bool(grid.periodic[0]), bool(grid.periodic[1])))


def from_occupancy_grid(layout: OccupancyLayout, kind: str) -> np.ndarray:
    """
    Decode an OccupancyLayout into a layer of shape (width, height).

    (see the module doc for each kind's values).
    """
    _check_kind(kind)
    data = np.asarray(layout.data, dtype=np.int8)
    if data.shape != (layout.width * layout.height,):
        raise ValueError(f'data has {data.size} values, width x height is '
                         f'{layout.width} x {layout.height}')
    bad = (data < UNKNOWN) | (data > OCCUPIED)
    if bad.any():
        raise ValueError(f'occupancy values must be -1..100, found {int(data[bad][0])}')
    cells = data.reshape(layout.height, layout.width).T
    if kind == 'obstruction':
        return (cells == OCCUPIED) | (cells == UNKNOWN)
    value = cells / (100.0 if kind == 'coupling' else 99.0)
    value = np.where(cells == UNKNOWN, np.nan, value)
    if kind == 'hybrid':
        value = np.where(cells == OCCUPIED, np.inf, value)
    return value
