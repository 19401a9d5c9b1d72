# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""OccupancyGrid layout: index mapping, metadata and exact round trips."""

from ffsr_core.cspace.grid import GridError, JointGrid
from ffsr_core.cspace.occupancy import (from_occupancy_grid, OccupancyLayout, planar_slice,
                                        slice_cut, to_occupancy_grid)
import numpy as np
import pytest


@pytest.fixture
def grid():
    return JointGrid(resolution=0.2)  # the paper's ranges: 16 x 31 cells


def test_layout_is_row_major_from_cell_zero_with_x_joint_1(grid):
    obstructed = np.zeros(grid.shape, bool)
    obstructed[3, 7] = True  # joint 1 index 3 (column), joint 2 index 7 (row)
    layout = to_occupancy_grid(obstructed, grid, 'obstruction')
    assert (layout.width, layout.height) == grid.shape
    assert layout.data.dtype == np.int8 and layout.data.shape == (grid.size,)
    assert np.flatnonzero(layout.data).tolist() == [7 * layout.width + 3]
    assert layout.data[7 * layout.width + 3] == 100
    assert layout.resolution == grid.resolution[0] and layout.resolution_y == grid.resolution[1]
    assert layout.origin == (0.0, 0.0) and layout.periodic == (False, True)
    assert layout.grid() == grid


def test_round_trips_are_exact(grid):
    rng = np.random.default_rng(0)
    obstructed = rng.random(grid.shape) < 0.3
    back = from_occupancy_grid(to_occupancy_grid(obstructed, grid, 'obstruction'), 'obstruction')
    np.testing.assert_array_equal(back, obstructed)

    coupling = rng.random(grid.shape)
    coupling[0, 0] = np.nan
    layout = to_occupancy_grid(coupling, grid, 'coupling')
    assert layout.data.min() == -1 and layout.data.max() <= 100
    decoded = from_occupancy_grid(layout, 'coupling')
    assert np.isnan(decoded[0, 0])
    assert np.nanmax(np.abs(decoded - coupling)) <= 0.005 + 1e-12
    # The int8 data survive decoding and encoding again bit for bit.
    np.testing.assert_array_equal(to_occupancy_grid(decoded, grid, 'coupling').data, layout.data)

    hybrid = np.where(obstructed, np.inf, rng.random(grid.shape))
    layout = to_occupancy_grid(hybrid, grid, 'hybrid')
    assert np.all(layout.data[obstructed.T.ravel()] == 100)
    assert layout.data[~obstructed.T.ravel()].max() <= 99
    decoded = from_occupancy_grid(layout, 'hybrid')
    np.testing.assert_array_equal(np.isinf(decoded), obstructed)
    assert np.max(np.abs(decoded[~obstructed] - hybrid[~obstructed])) <= 1 / 198 + 1e-12
    np.testing.assert_array_equal(to_occupancy_grid(decoded, grid, 'hybrid').data, layout.data)


def test_unknown_cells_and_bad_layouts():
    grid = JointGrid([-1.0, 0.5], [1.0, 1.5], [0.5, 0.25])
    layout = to_occupancy_grid(np.zeros(grid.shape), grid, 'coupling')
    assert layout.origin == (-1.0, 0.5) and layout.grid() == grid

    def filled(data):
        return OccupancyLayout(np.asarray(data, np.int8), *grid.shape, 0.5, 0.25, (-1.0, 0.5),
                               (False, False))

    # Unknown cells count as obstructed.
    assert from_occupancy_grid(filled([-1] * grid.size), 'obstruction').all()
    with pytest.raises(ValueError, match='-1..100'):
        from_occupancy_grid(filled([101] * grid.size), 'coupling')
    with pytest.raises(ValueError, match='width x height'):
        from_occupancy_grid(filled([0, 0, 0]), 'coupling')
    with pytest.raises(ValueError, match='kind'):
        to_occupancy_grid(np.zeros(grid.shape), grid, 'clearance')
    with pytest.raises(ValueError, match='does not match'):
        to_occupancy_grid(np.zeros((2, 2)), grid, 'coupling')
    with pytest.raises(ValueError, match='2 joints'):
        three = JointGrid([0, 0, 0], [1, 1, 1], 0.5)
        to_occupancy_grid(np.zeros(three.shape), three, 'coupling')


def test_a_three_joint_layer_is_laid_out_as_its_slice_through_a_configuration():
    """The slice holds exactly the cells whose joints 3.. are those of the configuration's cell."""
    grid = JointGrid([0.0, 0.0, 0.0], [np.pi, 2 * np.pi, 2 * np.pi], 0.3, [False, True, True])
    rng = np.random.default_rng(1)
    obstructed = rng.random(grid.shape) < 0.3
    q = np.array([1.0, 2.0, 4.4])
    k = int(4.4 // grid.resolution[2])   # joint 3's cell, counted by hand
    cut = slice_cut(grid, q)
    np.testing.assert_allclose(cut, [(k + 0.5) * grid.resolution[2]])
    plane, plane_grid = planar_slice(obstructed, grid, cut)
    np.testing.assert_array_equal(plane, obstructed[:, :, k])
    assert plane_grid.shape == grid.shape[:2] and list(plane_grid.periodic) == [False, True]
    np.testing.assert_allclose(plane_grid.resolution, grid.resolution[:2], rtol=1e-12)
    back = from_occupancy_grid(to_occupancy_grid(plane, plane_grid, 'obstruction'),
                               'obstruction')
    np.testing.assert_array_equal(back, obstructed[:, :, k])
    # A cut angle anywhere in that cell selects it; two joints need no cut.
    np.testing.assert_array_equal(planar_slice(obstructed, grid, cut + 0.4 * grid.resolution[2])
                                  [0], plane)
    two = JointGrid(resolution=0.5)
    layer = rng.random(two.shape)
    assert planar_slice(layer, two)[0] is layer and planar_slice(layer, two)[1] is two
    assert slice_cut(two, [1.0, 1.0]).shape == (0,)


def test_a_slice_needs_one_cut_angle_per_further_joint_inside_the_grid():
    grid = JointGrid([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], 0.25)
    layer = np.zeros(grid.shape)
    with pytest.raises(ValueError, match='cut at 1 angles'):
        planar_slice(layer, grid)
    with pytest.raises(GridError, match='outside'):
        planar_slice(layer, grid, [1.5])
    with pytest.raises(ValueError, match='3 joints'):
        slice_cut(grid, [0.5, 0.5])
