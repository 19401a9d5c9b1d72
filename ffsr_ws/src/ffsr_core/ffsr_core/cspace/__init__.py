# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Configuration space.

joint grids, obstacle polygons, collision checks and the maps (obstruction, coupling layer,
clearance, hybrid) with their OccupancyGrid layout.
"""

from ffsr_core.cspace.collision import (  # noqa: F401
    BASE_MODES, base_poses, Boxes, LINK_GEOMETRIES, robot_boxes, robot_collides)
from ffsr_core.cspace.grid import (  # noqa: F401
    DEFAULT_MAX_CELLS, DEFAULT_RESOLUTION, GridError, JointGrid)
from ffsr_core.cspace.hybrid_map import (  # noqa: F401
    build_maps, clearance_map, CouplingNormalisation, CSpaceMaps, hybrid_layer, MapOptions,
    normalise_coupling, successor_maps)
from ffsr_core.cspace.obstruction_map import (  # noqa: F401
    attitude_displacement_bounds, displacement_bounds, obstruction_layer, obstruction_layers,
    obstruction_map, sample_offsets, samples_per_axis)
from ffsr_core.cspace.occupancy import (  # noqa: F401
    from_occupancy_grid, OccupancyLayout, planar_slice, slice_cut, to_occupancy_grid)
from ffsr_core.cspace.polygons import (  # noqa: F401
    MAX_VERTICES, Polygon, PolygonError, validate_polygons)
