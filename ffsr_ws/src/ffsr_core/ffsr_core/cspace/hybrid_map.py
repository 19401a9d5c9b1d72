# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Coupling layer, clearance and the hybrid map: the grids the planners search.

Layers (all of grid.shape, joint 1 first axis):

- ``coupling_raw``: the coupling factor (coupling.coupling_map: ``factor``, ``scalar``,
  ceiling ``coupling_clip``, optional percentile ceiling and log10 scaling) at the cell
  centres, in the factor's units.
- ``coupling``: coupling_raw normalised to [0, 1] by its minimum and maximum over ALL
  cells (finite values; +inf maps to 1), recorded as CouplingNormalisation. Over all
  cells rather than the free ones so that the layer does not change when obstacles do
  (build_maps reuses a previous maps' layer when only obstacles change) and the same configuration
  keeps the same value across scenes.
- ``obstructed``: obstruction_map (True = obstructed).
- ``clearance``: Euclidean distance in joint space (rad, each axis scaled by its cell
  size) from a cell's centre to the nearest obstructed cell's centre; 0 on obstructed
  cells, inf when none is obstructed. Periodic axes wrap (the nearest obstacle may lie
  across the seam); the ends of a non-periodic axis are not obstacles.
- ``hybrid``: on free cells
      (coupling_weight * coupling + clearance_weight * max(0, 1 - clearance / clearance_range))
      / (coupling_weight + clearance_weight),
  in [0, 1] (low is good: cold zones far from obstacles); obstructed cells are np.inf
  (forbidden: any cost that adds them is infinite, and ``np.isfinite`` is the free mask).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import time
import weakref

from ffsr_core.coupling import (coupling_map, DEFAULT_CLIP, DEFAULT_FACTOR, DEFAULT_SCALAR,
                                FACTORS, SCALARS)
from ffsr_core.cspace.collision import LINK_GEOMETRIES
from ffsr_core.cspace.grid import JointGrid
from ffsr_core.cspace.obstruction_map import (default_samples_per_cell, obstruction_map,
                                              samples_per_axis)
from ffsr_core.cspace.polygons import Polygon, validate_polygons
from ffsr_core.robot.model import BASE_MODES, RobotModel
from numba import njit
import numpy as np


def _finite_number(value, name: str, minimum: float | None = None,
                   positive: bool = False) -> float:
    """float(value), finite, >= minimum (if given), > 0 if positive; ValueError naming it."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if not np.isfinite(number) or (minimum is not None and number < minimum) \
            or (positive and number <= 0):
        bound = ' > 0' if positive else (f' >= {minimum}' if minimum is not None else '')
        raise ValueError(f'{name} must be a finite number{bound}, got {value!r}')
    return number


@dataclass(frozen=True)
class MapOptions:
    """
    How the maps are built.

    (each field is also a key of a scenario's ``maps:`` section, except base_mode/base_pose, which
    come from ``base:``).

    factor, scalar: the coupling factor and scalar (ffsr_core.coupling.FACTORS,
    SCALARS); coupling_clip: ceiling on raw values (None: none); coupling_clip_percentile:
    also cap at this percentile of the map; coupling_log: log10 of the values.
    samples_per_cell: s^n samples for n joints, s in {1, 2, 3} (1, 4, 9 for two joints,
    1, 8, 27 for three), None (3 per axis: 9 for two joints; build_maps and scenarios
    fill in the number) or 'conservative' (obstruction_map); link_geometry:
    'rectangle' or 'segment'; base_mode: 'fixed' or 'free_floating'; base_pose:
    (x0, y0, theta0) m, rad, at reference_q (the start configuration, None: resolved by
    build_maps); coupling_weight, clearance_weight >= 0 (not both 0); clearance_range:
    rad, the clearance at which the clearance term reaches 0.
    Raises ValueError naming the field.
    """

    factor: str = DEFAULT_FACTOR
    scalar: str = DEFAULT_SCALAR
    coupling_clip: float | None = DEFAULT_CLIP
    coupling_clip_percentile: float | None = None
    coupling_log: bool = False
    samples_per_cell: int | str | None = None
    link_geometry: str = 'rectangle'
    base_mode: str = 'free_floating'
    base_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    reference_q: tuple[float, ...] | None = None
    coupling_weight: float = 1.0
    clearance_weight: float = 0.0
    clearance_range: float = 0.5

    def __post_init__(self):
        for name, valid in (('factor', FACTORS), ('scalar', SCALARS),
                            ('link_geometry', LINK_GEOMETRIES), ('base_mode', BASE_MODES)):
            if getattr(self, name) not in valid:
                raise ValueError(f"{name} must be one of {', '.join(valid)}, "
                                 f'got {getattr(self, name)!r}')
        spc = self.samples_per_cell
        whole = isinstance(spc, (int, np.integer)) and not isinstance(spc, bool)
        if spc is not None and spc != 'conservative' and not (whole and spc >= 1):
            raise ValueError(f'samples_per_cell must be s^n for n joints (s in 1, 2, 3: '
                             f"1, 4, 9 for two joints) or 'conservative', got {spc!r}")
        if self.coupling_clip is not None:
            object.__setattr__(self, 'coupling_clip',
                               _finite_number(self.coupling_clip, 'coupling_clip', positive=True))
        if self.coupling_clip_percentile is not None:
            pct = _finite_number(self.coupling_clip_percentile, 'coupling_clip_percentile', 0.0)
            if pct > 100:
                raise ValueError(f'coupling_clip_percentile must be in [0, 100], got {pct}')
            object.__setattr__(self, 'coupling_clip_percentile', pct)
        if not isinstance(self.coupling_log, (bool, np.bool_)):
            raise ValueError(f'coupling_log must be true or false, got {self.coupling_log!r}')
        pose = np.asarray(self.base_pose, dtype=float)
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            raise ValueError('base_pose must be 3 finite numbers (x0, y0, theta0), '
                             f'got {self.base_pose!r}')
        object.__setattr__(self, 'base_pose', tuple(pose.tolist()))
        if self.reference_q is not None:
            ref = np.asarray(self.reference_q, dtype=float).reshape(-1)
            if not np.all(np.isfinite(ref)):
                raise ValueError(f'reference_q must be finite joint angles, '
                                 f'got {self.reference_q!r}')
            object.__setattr__(self, 'reference_q', tuple(ref.tolist()))
        for name in ('coupling_weight', 'clearance_weight'):
            object.__setattr__(self, name, _finite_number(getattr(self, name), name, 0.0))
        if self.coupling_weight + self.clearance_weight <= 0:
            raise ValueError('coupling_weight and clearance_weight must not both be 0')
        object.__setattr__(self, 'clearance_range',
                           _finite_number(self.clearance_range, 'clearance_range', positive=True))


@dataclass(frozen=True)
class CouplingNormalisation:
    """
    coupling = (raw - min) / (max - min), clipped to [0, 1].

    min and max over every cell's finite raw value (factor units, or log10 of them); a constant map
    gives 0.
    """

    min: float  # noqa: A003
    max: float  # noqa: A003
    factor: str
    scalar: str

    def apply(self, raw) -> np.ndarray:
        """Normalised values of raw coupling values (any shape); +inf -> 1, -inf -> 0."""
        raw = np.asarray(raw, dtype=float)
        span = self.max - self.min
        if span <= 0:
            return np.where(raw == np.inf, 1.0, 0.0)
        with np.errstate(invalid='ignore'):
            return np.clip((raw - self.min) / span, 0.0, 1.0)


def normalise_coupling(raw, factor: str, scalar: str):
    """
    (coupling in [0, 1], CouplingNormalisation) of a raw coupling layer.

    Raises ValueError for NaN values or a layer without a finite value.
    """
    raw = np.asarray(raw, dtype=float)
    has_nan, low, high = _finite_range(raw.ravel())
    if has_nan:
        raise ValueError('the coupling layer has NaN values')
    if low > high:
        raise ValueError('the coupling layer has no finite value to normalise by')
    norm = CouplingNormalisation(low, high, factor, scalar)
    return norm.apply(raw), norm


@njit(cache=True)
def _finite_range(values):
    """Return (any NaN, min, max of the finite values; inf, -inf if none) of values (m,)."""
    low, high = np.inf, -np.inf
    for value in values:
        if np.isnan(value):
            return True, low, high
        if np.isfinite(value):
            low, high = min(low, value), max(high, value)
    return False, low, high


@njit(cache=True)
def _parabola_envelope_pass(field, step, periodic, out):
    """
    Set out[o, j, i] = min over k of field[o, k, i] + ((j - k) step)^2, over the middle axis.

    field, out (outer, c, inner): squared distances, rad^2 (inf: none yet); step: the axis'
    cell size, rad; periodic: k also ranges over the images k +- c (the nearest one counts).
    Felzenszwalb and Huttenlocher's lower envelope of parabolas, O(c) per line, over the
    positions -h .. c + h - 1 (h = c // 2 + 1) of a periodic axis. Each value is taken as
    the smallest of the envelope's piece at j and its two neighbours, computed as
    field + (offset * step)^2: the float minimum over the candidates, the same number
    scipy's distance_transform_edt gives for the feature it picks.
    """
    outer, c, inner = field.shape
    h = c // 2 + 1 if periodic else 0
    m = c + 2 * h
    values = np.empty(m)
    where = np.empty(m, np.int64)  # positions (+ h) of the envelope's parabolas
    bounds = np.empty(m + 1)  # where each parabola's piece of the envelope starts, rad
    for o in range(outer):
        for i in range(inner):
            count = 0
            start = 0.0
            for p in range(m):
                k = p - h
                k = k + c if k < 0 else (k - c if k >= c else k)
                value = field[o, k, i]
                if value == np.inf:
                    continue
                x = (p - h) * step
                while count > 0:
                    u = where[count - 1]
                    xu = (u - h) * step
                    start = ((value + x * x) - (values[u] + xu * xu)) / (2.0 * (x - xu))
                    if start > bounds[count - 1]:
                        break
                    count -= 1
                values[p] = value
                where[count] = p
                bounds[count] = -np.inf if count == 0 else start
                count += 1
                bounds[count] = np.inf
            piece = 0
            for j in range(c):
                if count == 0:
                    out[o, j, i] = np.inf
                    continue
                while bounds[piece + 1] < j * step:
                    piece += 1
                best = np.inf
                for q in range(max(piece - 1, 0), min(piece + 2, count)):
                    d = (j + h - where[q]) * step
                    best = min(best, values[where[q]] + d * d)
                out[o, j, i] = best


def clearance_map(obstructed: np.ndarray, grid: JointGrid) -> np.ndarray:
    """
    Distance (rad) from each cell centre to the nearest obstructed cell's centre, shape grid.shape.

    periodic axes wrap (see the module doc). Exact Euclidean distance transform, separable:
    one compiled pass per axis over the squared distances (_parabola_envelope_pass); equal
    to the bit to scipy.ndimage.distance_transform_edt of the wrap-padded map (tests).
    """
    obstructed = np.asarray(obstructed, dtype=bool)
    if not obstructed.any():
        return np.full(grid.shape, np.inf)
    field = np.where(obstructed, 0.0, np.inf)
    out = np.empty_like(field)
    shape = obstructed.shape
    for axis, (size, step, periodic) in enumerate(zip(shape, grid.resolution, grid.periodic)):
        lines = (int(np.prod(shape[:axis])), size, int(np.prod(shape[axis + 1:])))
        _parabola_envelope_pass(field.reshape(lines), float(step), bool(periodic),
                                out.reshape(lines))
        field, out = out, field
    return np.sqrt(field, out=field)


@njit(cache=True)
def _overlay(coupling, obstructed, clearance, clearance_range, coupling_weight, clearance_weight,
             out):
    """Fill out (m,) with hybrid_layer's values, one pass over the flat layers (m,)."""
    total = coupling_weight + clearance_weight
    for i in range(out.shape[0]):
        if obstructed[i]:
            out[i] = np.inf
        else:
            closeness = max(0.0, 1.0 - clearance[i] / clearance_range)
            out[i] = (coupling_weight * coupling[i] + clearance_weight * closeness) / total


def hybrid_layer(coupling: np.ndarray, obstructed: np.ndarray, clearance: np.ndarray,
                 options: MapOptions) -> np.ndarray:
    """
    Return the weighted overlay in [0, 1] on free cells, np.inf on obstructed ones.

    The module doc's formula; the three layers broadcast to one shape, which the result has.
    One compiled pass (the numpy expression took 8 passes over the cells).
    """
    coupling, obstructed, clearance = np.broadcast_arrays(
        np.asarray(coupling, dtype=float), np.asarray(obstructed, dtype=bool),
        np.asarray(clearance, dtype=float))
    out = np.empty(coupling.shape)
    _overlay(coupling.ravel(), obstructed.ravel(), clearance.ravel(), options.clearance_range,
             options.coupling_weight, options.clearance_weight, out.reshape(-1))
    return out


@dataclass(frozen=True, eq=False)  # identity: it holds arrays
class CSpaceMaps:
    """
    Every layer of one scene's configuration space (module doc for their meaning).

    grid: the JointGrid; coupling (normalised, [0, 1]), coupling_raw (factor units),
    obstructed (bool, True = obstructed), clearance (rad), hybrid ([0, 1], inf on
    obstructed cells): arrays of grid.shape. normalisation: CouplingNormalisation;
    options: the MapOptions used (reference_q filled in); polygons: the obstacles;
    timings: seconds per stage ('coupling', 'obstruction', 'clearance', 'hybrid',
    'total'; 'coupling' is only the comparison when the layer was reused);
    coupling_inputs: what the coupling layers depend on (coupling_inputs(); build_maps
    reuses them when a new build's are equal), () when not known (maps decoded from
    messages: never reused); obstruction_inputs: the same for the obstruction
    (obstruction_inputs()); predecessor_ref: a weak reference to the maps these were
    updated from (build_maps' ``previous`` with equal obstruction_inputs: only the
    obstacles differ), None when built afresh (read it as ``predecessor``).
    """

    grid: JointGrid
    coupling: np.ndarray
    coupling_raw: np.ndarray
    normalisation: CouplingNormalisation
    obstructed: np.ndarray
    clearance: np.ndarray
    hybrid: np.ndarray
    options: MapOptions
    polygons: tuple[Polygon, ...] = ()
    timings: dict[str, float] = field(default_factory=dict)
    coupling_inputs: tuple = ()
    obstruction_inputs: tuple = ()
    predecessor_ref: weakref.ref | None = None

    @property
    def free(self) -> np.ndarray:
        """~obstructed."""
        return ~self.obstructed

    @property
    def predecessor(self) -> 'CSpaceMaps | None':
        """Return the maps these were updated from while they live (else None)."""
        return None if self.predecessor_ref is None else self.predecessor_ref()


def coupling_inputs(model: RobotModel, grid: JointGrid, options: MapOptions) -> tuple:
    """
    Return everything the coupling layers of maps built with these depend on, for ==.

    The robot's mass and geometry parameters as the coupling kernel reads them
    (RobotModel.kernel_parameters and the joint 1 mount), the grid's cell centres, the
    factor, scalar, ceilings and log scaling, and the base attitude; not the obstacles,
    the base position or mode, the samples, the weights or the reference configuration.
    Arrays as bytes, so that equal values compare equal whichever objects hold them.
    """
    links, constants = model.kernel_parameters()
    return (links.shape, links.tobytes(), constants.tobytes(), tuple(model.base.joint_offset),
            tuple(axis.tobytes() for axis in grid.axes), options.factor, options.scalar,
            options.coupling_clip, options.coupling_clip_percentile, options.coupling_log,
            options.base_pose[2])


def obstruction_inputs(model: RobotModel, grid: JointGrid, options: MapOptions) -> tuple:
    """
    Return everything the obstruction layer of maps built with these depends on, for ==.

    The robot's bodies and masses (its Base and Links, the payload), the grid's cell
    centres, the samples, the link geometry, the base mode and pose and the reference
    configuration; not the obstacles, the coupling options or the weights.
    """
    return (model.base, model.links, model.payload_mass,
            tuple(axis.tobytes() for axis in grid.axes), options.samples_per_cell,
            options.link_geometry, options.base_mode, options.base_pose, options.reference_q)


def successor_maps(maps: CSpaceMaps, model: RobotModel, previous: CSpaceMaps | None
                   ) -> CSpaceMaps:
    """
    Return ``maps`` (built elsewhere: decoded from messages) with their obstruction_inputs.

    Named the successor of ``previous`` (predecessor_ref) when only the obstacles differ (equal
    obstruction_inputs for ``model``), as build_maps' ``previous`` does, so that what is kept per
    maps (the planners' attitude layers) is updated from previous's instead of built anew.
    Keep ``previous`` alive until then: the reference is weak.
    """
    key = obstruction_inputs(model, maps.grid, maps.options)
    linked = previous is not None and previous.obstruction_inputs == key
    return replace(maps, obstruction_inputs=key,
                   predecessor_ref=weakref.ref(previous) if linked else None)


def build_maps(source, polygons=None, grid: JointGrid | None = None,
               options: MapOptions | None = None, *, reference_q=None,
               previous: CSpaceMaps | None = None) -> CSpaceMaps:
    """
    All layers for a scenario (``source`` a Scenario) or for a RobotModel.

    Scenario: polygons, grid and options default to the scenario's; the reference
    configuration (where the base pose holds, free-floating mode) is ``reference_q``,
    else options.reference_q, else scenario.reference_configuration() (its start).
    RobotModel: polygons default to none, grid to JointGrid.for_robot(model), options to
    MapOptions(); reference_q, else options.reference_q (else the zero configuration).
    previous: maps built before (e.g. the scene's before its obstacles changed): their
    coupling layers (raw, normalised, normalisation: the same arrays) are reused when
    their coupling_inputs equal this build's, else computed anew; when their
    obstruction_inputs are equal too, the obstruction layer is updated from theirs
    (obstruction_map's ``previous``: only the cells the changed obstacles can reach are
    computed) and the new maps name them as their predecessor. Clearance and hybrid
    layers are computed whole. Every layer equals a build without ``previous``.
    """
    start = time.perf_counter()
    if isinstance(source, RobotModel):
        model = source
        polygons = () if polygons is None else polygons
        grid = JointGrid.for_robot(model) if grid is None else grid
        options = MapOptions() if options is None else options
    else:
        model = source.robot
        polygons = source.obstacles if polygons is None else polygons
        grid = source.grid if grid is None else grid
        options = source.maps if options is None else options
        needs_reference = options.base_mode == 'free_floating' and options.reference_q is None
        if reference_q is None and needs_reference:
            reference_q = source.reference_configuration()
    if reference_q is not None:
        options = replace(options, reference_q=tuple(np.asarray(reference_q, float).tolist()))
    samples_per_axis(options.samples_per_cell, grid.n_joints)  # before the costly work
    if options.samples_per_cell is None:
        options = replace(options, samples_per_cell=default_samples_per_cell(grid.n_joints))
    polygons = validate_polygons(polygons)
    timings = {}

    tic = time.perf_counter()
    inputs = coupling_inputs(model, grid, options)
    if previous is not None and previous.coupling_inputs == inputs:
        coupling_raw, coupling, norm = previous.coupling_raw, previous.coupling, \
            previous.normalisation
    else:
        coupling_raw = coupling_map(model, grid.axes, options.factor, options.scalar,
                                    theta0=options.base_pose[2], clip=options.coupling_clip,
                                    clip_percentile=options.coupling_clip_percentile,
                                    log=options.coupling_log)
        coupling, norm = normalise_coupling(coupling_raw, options.factor, options.scalar)
    timings['coupling'] = time.perf_counter() - tic

    tic = time.perf_counter()
    obstruction_key = obstruction_inputs(model, grid, options)
    update = previous is not None and previous.obstruction_inputs == obstruction_key
    obstructed = obstruction_map(model, polygons, grid, options.samples_per_cell,
                                 options.base_mode, options.base_pose, options.reference_q,
                                 options.link_geometry, previous=(
                                     previous.obstructed, previous.polygons) if update else None)
    timings['obstruction'] = time.perf_counter() - tic

    tic = time.perf_counter()
    clearance = clearance_map(obstructed, grid)
    timings['clearance'] = time.perf_counter() - tic

    tic = time.perf_counter()
    hybrid = hybrid_layer(coupling, obstructed, clearance, options)
    timings['hybrid'] = time.perf_counter() - tic
    timings['total'] = time.perf_counter() - start
    return CSpaceMaps(grid, coupling, coupling_raw, norm, obstructed, clearance, hybrid, options,
                      polygons, timings, inputs, obstruction_key,
                      weakref.ref(previous) if update else None)
