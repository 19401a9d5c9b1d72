# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Scenarios: robot, obstacles, start and goal, grid, base and map options in one file.

YAML shape (SI units, angles in rad)::

    name: default                    # optional; defaults to the file stem
    robot: ffsr_default              # preset name, path (relative to this file) or inline mapping
    base: {pose: [0.0, 0.0, 0.0], mode: free_floating}   # optional; fixed | free_floating
    grid: {resolution: 0.01, ranges: [[0, 3.141592653589793], [0, 6.283185307179586]]}
                                     # optional; ranges default to the joint limits
    obstacles:                       # optional; simple polygons, inertial frame, m
      - {id: upper_left, polygon: [[-1.2, 2.9], [-0.6, 2.9], [-1.2, 3.5]]}
    start: {point: [-1.2, 2.6], branch: 1}    # or {joints: [q1, q2]}; branch optional
    goal: {joints: [1.0, 2.0]}
    maps: {factor: ..., scalar: ..., samples_per_cell: 9, coupling_weight: 1.0, ...}
                                     # samples_per_cell default: 3 per joint axis, 3^n
    planners: {...}                  # any other section is kept, unread, in Scenario.extra
    extends: default                 # optional: a shipped scenario (or a path relative to
                                     # this file) whose sections this file's replace, whole

``maps`` keys are MapOptions' fields (cspace.hybrid_map) except base_mode, base_pose
and reference_q. ``base.pose`` is the base CoM position and attitude at the START
configuration; in free-floating mode it fixes the system CoM for the whole scene.

Every problem raises ScenarioError naming the field (``start.joints``,
``obstacles[1]``, ...), prefixed with the file it came from.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path

from ffsr_core.cspace.grid import DEFAULT_RESOLUTION, GridError, JointGrid
from ffsr_core.cspace.hybrid_map import MapOptions
from ffsr_core.cspace.obstruction_map import default_samples_per_cell, samples_per_axis
from ffsr_core.cspace.polygons import Polygon, PolygonError, validate_polygons
from ffsr_core.robot.ik import ik_branches
from ffsr_core.robot.loader import load_robot, RobotConfigError
from ffsr_core.robot.model import FIXED, RobotModel
from ffsr_core.text import plain_repr
import numpy as np
import yaml

DEFAULT_SCENARIO = 'default'
SECTIONS = ('name', 'robot', 'base', 'grid', 'obstacles', 'start', 'goal', 'maps')
# MapOptions fields a scenario sets elsewhere (base:) or never (reference_q: the start).
_NOT_MAP_KEYS = ('base_mode', 'base_pose', 'reference_q')


class ScenarioError(ValueError):
    """
    An invalid scenario.

    field: the offending entry ('start.point', 'obstacles[2]', ...), reason: what is wrong, source:
    the file or name it came from (or None).
    """

    def __init__(self, field: str, reason: str, source: str | None = None):
        self.field, self.reason, self.source = field, reason, source
        prefix = f'scenario {source}: ' if source else ''
        super().__init__(f'{prefix}{field}: {reason}')


@dataclass(frozen=True)
class Target:
    """
    A start or goal.

    ``joints`` (n,) rad, or an end-effector ``point`` (2,) m in the inertial frame with an optional
    inverse-kinematics ``branch`` (planning.ik numbering, from 1; None: the planner chooses).
    """

    joints: tuple[float, ...] | None = None
    point: tuple[float, float] | None = None
    branch: int | None = None

    @classmethod
    def parse(cls, value, where: str = 'target', source=None) -> 'Target':
        """
        Parse an endpoint (the one endpoint parser).

        A Target, a mapping {joints: [...]} or {point: [x, y], branch: k} (the YAML shape), or
        joint angles (n,). Checks the shape and finite values, not the robot: ScenarioError naming
        ``where``'s field.
        """
        if isinstance(value, Target):
            value = {k: v for k, v in (('joints', value.joints), ('point', value.point),
                                       ('branch', value.branch)) if v is not None}
        elif not isinstance(value, Mapping):
            value = {'joints': value}
        unknown = set(value) - {'joints', 'point', 'branch'}
        if unknown:
            raise ScenarioError(where, f'unknown keys {sorted(unknown)} (use joints, or point '
                                'and an optional branch)', source)
        if ('joints' in value) == ('point' in value):
            raise ScenarioError(where, 'give exactly one of joints: [...] or point: [x, y]',
                                source)
        if 'joints' in value:
            if value.get('branch') is not None:
                raise ScenarioError(f'{where}.branch', 'only applies to a point', source)
            joints = _finite_vector(value['joints'], None, f'{where}.joints', source)
            return cls(joints=joints)
        point = _finite_vector(value['point'], 2, f'{where}.point', source)
        branch = value.get('branch')
        whole = isinstance(branch, (int, np.integer)) and not isinstance(branch, bool)
        if branch is not None and not (whole and branch >= 1):
            raise ScenarioError(f'{where}.branch', f'must be an integer >= 1, got {branch!r}',
                                source)
        return cls(point=point, branch=None if branch is None else int(branch))


@dataclass(frozen=True, eq=False)  # identity: it holds a model and arrays
class Scenario:
    """
    A loaded, validated scenario.

    robot: RobotModel; obstacles: validated polygons (with their ids); start, goal:
    Targets; grid: the JointGrid built from resolution (rad, requested) and ranges
    ((n, 2) rad, None: the joint limits); maps: MapOptions, base_mode and base_pose
    included; extra: every other top-level section as read (e.g. 'planners');
    source: the file it came from (None for a mapping).
    """

    name: str
    robot: RobotModel
    obstacles: tuple[Polygon, ...]
    start: Target
    goal: Target
    grid: JointGrid
    maps: MapOptions
    resolution: float = DEFAULT_RESOLUTION
    ranges: tuple[tuple[float, float], ...] | None = None
    extra: dict = field(default_factory=dict)
    source: Path | None = None

    @property
    def base_pose(self) -> tuple[float, float, float]:
        """Return base CoM (x0, y0) m and attitude theta0 rad at the start configuration."""
        return self.maps.base_pose

    @property
    def base_mode(self) -> str:
        return self.maps.base_mode

    def reference_configuration(self) -> np.ndarray:
        """
        Return the start configuration (n,) rad, where base_pose holds.

        start.joints, or the IK solution of start.point (branch start.branch, default the
        lowest-numbered in range) with the base at base_pose (exact at the start in both base
        modes). Raises ScenarioError when the point has no branch in the joint ranges.
        """
        if self.start.joints is not None:
            return np.array(self.start.joints)
        branches = ik_branches(self.robot, self.start.point, self.base_pose, FIXED)
        if self.start.branch is not None:
            if self.start.branch not in branches:
                raise ScenarioError('start.branch', f'branch {self.start.branch} of the start '
                                    f'point is not in the joint ranges (have {sorted(branches)})',
                                    _name(self.source))
            return branches[self.start.branch]
        if not branches:
            raise ScenarioError('start.point', 'unreachable within the joint ranges',
                                _name(self.source))
        return branches[min(branches)]

    # ------------------------------------------------------- modified copies
    def with_obstacles(self, polygons) -> 'Scenario':
        """Return the same scenario with these obstacles instead (validated; PolygonError)."""
        return replace(self, obstacles=validate_polygons(polygons))

    def with_maps(self, **changes) -> 'Scenario':
        """
        Return the same scenario with MapOptions fields changed.

        ValueError naming the field.
        """
        return replace(self, maps=replace(self.maps, **changes))

    def with_base(self, pose=None, mode: str | None = None) -> 'Scenario':
        """Return the same scenario with another base pose at the start and/or base mode."""
        return self.with_maps(base_pose=self.base_pose if pose is None else tuple(pose),
                              base_mode=self.base_mode if mode is None else mode)

    def with_grid(self, resolution: float | None = None, ranges=None) -> 'Scenario':
        """
        Return the same scenario on another grid.

        (resolution rad; ranges (n, 2) rad, None: keep the current ones). GridError for a bad or
        too large grid.
        """
        resolution = self.resolution if resolution is None else float(resolution)
        ranges = self.ranges if ranges is None else _ranges_tuple(ranges)
        grid = JointGrid.for_robot(self.robot, resolution,
                                   None if ranges is None else np.array(ranges))
        return replace(self, grid=grid, resolution=resolution, ranges=ranges)

    def with_targets(self, start=None, goal=None) -> 'Scenario':
        """Return the same scenario with another start and/or goal (Target or the YAML mapping)."""
        where = _name(self.source)
        start = self.start if start is None else _target(start, 'start', self, where)
        goal = self.goal if goal is None else _target(goal, 'goal', self, where)
        return replace(self, start=start, goal=goal)


def _looks_like_path(text: str) -> bool:
    """Return a YAML suffix or a directory part: a path, not a preset or scenario name."""
    return Path(text).suffix in ('.yaml', '.yml') or len(Path(text).parts) > 1


def _name(source) -> str | None:
    return None if source is None else str(source)


def _ranges_tuple(ranges) -> tuple[tuple[float, float], ...]:
    return tuple(tuple(float(v) for v in row) for row in np.asarray(ranges, dtype=float))


def _mapping(value, where: str, source) -> Mapping:
    if not isinstance(value, Mapping):
        raise ScenarioError(where, f'must be a mapping, got {value!r}', source)
    return value


def _finite_vector(value, size: int | None, where: str, source) -> tuple[float, ...]:
    """Return a tuple of ``size`` finite floats (None: any non-empty 1-D list)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    fits = arr is not None and arr.ndim == 1 and (arr.size == size if size else arr.size > 0)
    shown = plain_repr(value)
    if not fits:
        wanted = f'{size} numbers' if size else 'numbers'
        raise ScenarioError(where, f'must be a list of {wanted}, got {shown}', source)
    if not np.all(np.isfinite(arr)):
        raise ScenarioError(where, f'must be finite, got {shown}', source)
    return tuple(arr.tolist())


def _target(value, where: str, scenario_like, source) -> Target:
    """
    Target.parse of a Target or mapping (a file's entry: a bare list is no endpoint).

    Then the robot's checks: joint count and the joint ranges.
    """
    if not isinstance(value, Target):
        _mapping(value, where, source)
    target = Target.parse(value, where, source)
    if target.joints is not None:
        n = scenario_like.robot.n_joints
        if len(target.joints) != n:
            raise ScenarioError(f'{where}.joints', f'must be a list of {n} numbers, got '
                                f'{list(target.joints)}', source)
        if not scenario_like.grid.contains(np.array(target.joints)):
            raise ScenarioError(f'{where}.joints', f'{list(target.joints)} is outside the joint '
                                'ranges', source)
    return target


def _robot(value, folder: Path, source) -> RobotModel:
    """Preset name, path (relative to ``folder``) or inline mapping."""
    try:
        if isinstance(value, str) and _looks_like_path(value):
            value = folder / value
        return load_robot(value)
    except (RobotConfigError, OSError) as exc:
        raise ScenarioError('robot', str(exc), source) from None


def scenario_from_dict(data: Mapping, folder: Path | None = None, source=None) -> Scenario:
    """
    Validate a parsed scenario.

    relative paths resolve against ``folder`` (default the working directory). ScenarioError naming
    the field.
    """
    where = _name(source)
    data = _mapping(data, 'scenario', where)
    for key in ('robot', 'start', 'goal'):
        if key not in data:
            raise ScenarioError(key, 'is required', where)
    robot = _robot(data['robot'], Path.cwd() if folder is None else folder, where)

    grid_spec = _mapping(data.get('grid', {}) or {}, 'grid', where)
    unknown = set(grid_spec) - {'resolution', 'ranges'}
    if unknown:
        raise ScenarioError('grid', f'unknown keys {sorted(unknown)} (resolution, ranges)', where)
    try:
        resolution = float(grid_spec.get('resolution', DEFAULT_RESOLUTION))
        ranges = None if grid_spec.get('ranges') is None else _ranges_tuple(grid_spec['ranges'])
        grid = JointGrid.for_robot(robot, resolution, None if ranges is None else np.array(ranges))
    except (GridError, TypeError, ValueError) as exc:
        raise ScenarioError('grid', str(exc), where) from None

    base = _mapping(data.get('base', {}) or {}, 'base', where)
    unknown = set(base) - {'pose', 'mode'}
    if unknown:
        raise ScenarioError('base', f'unknown keys {sorted(unknown)} (pose, mode)', where)
    pose = _finite_vector(base.get('pose', (0.0, 0.0, 0.0)), 3, 'base.pose', where)
    try:
        base_options = MapOptions(base_mode=base.get('mode', 'free_floating'), base_pose=pose)
    except ValueError as exc:
        raise ScenarioError('base.mode', str(exc), where) from None

    maps = dict(_mapping(data.get('maps', {}) or {}, 'maps', where))
    allowed = {f.name for f in fields(MapOptions)} - set(_NOT_MAP_KEYS)
    unknown = set(maps) - allowed
    if unknown:
        raise ScenarioError('maps', f'unknown keys {sorted(unknown)}; allowed: {sorted(allowed)}',
                            where)
    try:
        options = replace(base_options, **maps)
        samples_per_axis(options.samples_per_cell, robot.n_joints)
        if options.samples_per_cell is None:
            options = replace(options, samples_per_cell=default_samples_per_cell(robot.n_joints))
    except ValueError as exc:
        raise ScenarioError('maps', str(exc), where) from None

    try:
        obstacles = validate_polygons(data.get('obstacles', []) or [])
    except PolygonError as exc:
        label = f'obstacles[{exc.index}]' + ('' if exc.id is None else f' (id {exc.id!r})')
        raise ScenarioError(label, exc.reason, where) from None

    name = data.get('name', Path(source).stem if source else 'scenario')
    partial = Scenario(str(name), robot, obstacles, Target(), Target(), grid, options,
                       resolution, ranges, {k: v for k, v in data.items() if k not in SECTIONS},
                       None if source is None else Path(source))
    return partial.with_targets(data['start'], data['goal'])


def _scenario_path(source, relative_to: Path | None = None) -> Path:
    """Return the YAML file of a shipped scenario name or a path (relative to ``relative_to``)."""
    path = Path(source)
    if isinstance(source, str) and not _looks_like_path(source) and not path.is_file():
        shipped = resources.files('ffsr_core').joinpath('scenarios')
        names = sorted(p.name[:-5] for p in shipped.iterdir() if p.name.endswith('.yaml'))
        if source not in names:
            raise ScenarioError('scenario', f'unknown scenario {source!r}; shipped: '
                                f"{', '.join(names)} (or give a path to a YAML file)")
        return Path(str(shipped.joinpath(f'{source}.yaml')))
    return path if relative_to is None or path.is_absolute() else relative_to / path


def _scenario_data(path: Path, extended: tuple = ()):
    """Return the YAML of ``path``, on top of the scenario it ``extends`` (module doc)."""
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError('scenario', f'invalid YAML: {exc}', str(path)) from None
    if not isinstance(data, Mapping) or 'extends' not in data:
        return data
    base = _scenario_path(data['extends'], path.parent)
    if base.resolve() in extended:
        raise ScenarioError('extends', f'{data["extends"]!r} extends itself', str(path))
    under = _scenario_data(base, (*extended, path.resolve()))
    if not isinstance(under, Mapping):
        raise ScenarioError('extends', f'{base} is not a scenario mapping', str(path))
    return {**under, **{k: v for k, v in data.items() if k != 'extends'}}


def load_scenario(source=DEFAULT_SCENARIO) -> Scenario:
    """
    Return a Scenario from a shipped scenario name ('default'), a YAML path or a mapping.

    A string is a shipped name unless it looks like a path (a .yaml/.yml suffix or a
    directory part) or names an existing file. Raises ScenarioError (unknown name,
    invalid YAML or content) or FileNotFoundError.
    """
    if isinstance(source, Mapping):
        return scenario_from_dict(source)
    path = _scenario_path(source)
    return scenario_from_dict(_scenario_data(path), path.parent, str(path))
