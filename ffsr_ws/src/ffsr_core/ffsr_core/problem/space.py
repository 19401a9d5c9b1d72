# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
What every planner plans on: a scenario's robot and its maps, with per-map caches.

Maps do not change between queries (the map server rebuilds them as new objects), so
anything derived from one CSpaceMaps object (search graphs, gradient fields, J_bw on
the cell centres, attitude layers) is computed once and kept for as long as
that object lives.
"""

from __future__ import annotations

from dataclasses import dataclass
import weakref

from ffsr_core.cspace.collision import base_poses
from ffsr_core.cspace.hybrid_map import build_maps, CSpaceMaps, hybrid_layer
from ffsr_core.robot.model import RobotModel
import numpy as np

# id(object) -> (weak reference to it, value). Keyed by identity: maps and scenarios
# hold arrays and are not hashable; the weak reference drops the entry with the object.
_MAPS_CACHES: dict[int, tuple[weakref.ref, dict]] = {}
_SCENARIO_MAPS: dict[int, tuple[weakref.ref, CSpaceMaps]] = {}


def _per_object(store: dict, obj, compute):
    """Return store's value for ``obj`` (by identity), ``compute()``d on first use."""
    key = id(obj)
    entry = store.get(key)
    if entry is None or entry[0]() is not obj:
        entry = (weakref.ref(obj, lambda _, key=key: store.pop(key, None)), compute())
        store[key] = entry
    return entry[1]


def maps_cache(maps: CSpaceMaps) -> dict:
    """Return a dict private to this maps object, dropped when the object is collected."""
    return _per_object(_MAPS_CACHES, maps, dict)


def cached(maps: CSpaceMaps, key, compute):
    """maps_cache(maps)[key], computed by ``compute()`` on first use."""
    cache = maps_cache(maps)
    if key not in cache:
        cache[key] = compute()
    return cache[key]


@dataclass(frozen=True)
class PlanningProblem:
    """
    A robot on its maps: the context a planner gets with each request.

    model: the RobotModel; maps: CSpaceMaps (their options carry the base mode, the
    base pose (x0, y0, theta0) and the reference configuration where it holds; their
    polygons are the obstacles, inertial frame, m).
    """

    model: RobotModel
    maps: CSpaceMaps

    @property
    def grid(self):
        return self.maps.grid

    @property
    def free(self) -> np.ndarray:
        """Bool layer of grid.shape, True where a planner may go."""
        return cached(self.maps, 'free', lambda: np.asarray(self.maps.free))

    @property
    def base_mode(self) -> str:
        return self.maps.options.base_mode

    @property
    def reference_q(self) -> np.ndarray:
        ref = self.maps.options.reference_q
        return np.zeros(self.model.n_joints) if ref is None else np.asarray(ref, dtype=float)

    @property
    def base_pose(self) -> np.ndarray:
        """(x0, y0, theta0) at the reference configuration, m and rad."""
        return np.asarray(self.maps.options.base_pose, dtype=float)

    @property
    def system_com(self) -> np.ndarray:
        """Return the system CoM r_g (2,) m that the free-floating base keeps."""
        return self.model.system_com(self.reference_q, self.base_pose)

    def base_poses(self, q) -> np.ndarray:
        """
        Return base pose (..., 3) the maps assume at configurations q (..., n).

        fixed, or free floating with the CoM kept and the attitude at the reference value.
        """
        return base_poses(self.model, q, self.base_mode, self.base_pose, self.reference_q)

    @property
    def hybrid_cost(self) -> np.ndarray:
        """
        Return the hybrid layer with every cell finite (grid.shape).

        obstructed cells get the overlay's value at zero clearance. An obstructed cell at the maps'
        attitude may be free where the turning base really reaches it, so planners and Eva price it
        instead of refusing it (problem.attitude decides what is free).
        """
        maps = self.maps
        return cached(maps, 'hybrid_cost', lambda: hybrid_layer(
            maps.coupling, np.zeros(maps.grid.shape, dtype=bool),
            np.where(maps.obstructed, 0.0, maps.clearance), maps.options))

    @property
    def attitude_fields(self) -> np.ndarray:
        """
        J_bw at every cell centre as fields (n, *grid.shape), rad/rad.

        Contiguous per joint (paths.interpolate, the graph search's kernel): the one copy.
        """
        return cached(self.maps, 'attitude_fields', lambda: np.ascontiguousarray(np.moveaxis(
            self.model.attitude_jacobian(self.grid.cell_centres()), -1, 0)))

    @property
    def attitude_jacobian(self) -> np.ndarray:
        """J_bw at every cell centre, (*grid.shape, n), rad/rad: a view of attitude_fields."""
        return np.moveaxis(self.attitude_fields, 0, -1)


def scenario_maps(scenario) -> CSpaceMaps:
    """build_maps(scenario), built once per Scenario object and kept while it lives."""
    return _per_object(_SCENARIO_MAPS, scenario, lambda: build_maps(scenario))


def planning_problem(scenario, maps: CSpaceMaps | None = None) -> PlanningProblem:
    """Return the scenario's robot on ``maps`` (default: the scenario's own, cached)."""
    return PlanningProblem(scenario.robot, scenario_maps(scenario) if maps is None else maps)
