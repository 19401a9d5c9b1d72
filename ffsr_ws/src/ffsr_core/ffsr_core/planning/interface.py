# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
One interface for every planner: registry, typed options, request, result and ``plan``.

A planner is any object with a ``name``, ``defaults`` (an instance of its frozen options dataclass)
and ``solve(problem, request) -> path`` that raises PlanningError on failure (the Planner
protocol); an optional ``prepare(problem)`` does per-map work ahead of the first query
(``prepare_planners``); ``reaches_attitude = True`` marks a planner that honours
``goal_base_attitude``, ``drafts = True`` one that plans faster for PlanRequest.draft,
``random_paths = True`` one whose every solve samples a new path (OMPL's); an optional
``path_cost(problem, path, options) -> float`` is its objective (which of two routes is
the cheaper), an optional ``note(problem, request, path) -> str`` adds to the result's
message (attitude_restoring: the joint path its loops add). ``register_planner`` adds one
under its name; ``plan`` looks it up, so callers never change when planners are added.

``plan(scenario, planner, start, goal, maps, **options)``:

1. Options. Those of PlanOptions are plan()'s own; every other one must be a field of
   the planner's options dataclass (the scenario's ``planners: {name: {...}}`` section
   gives defaults, explicit options win). An unknown option, a weight the planner does
   not read (liu_apf has no coupling_weight, shortest no weights at all) or a bad value
   is INVALID_REQUEST naming it, as is goal_base_attitude for a planner that cannot
   reach one.
2. Start and goal: None (the scenario's), a scenario Target, its YAML mapping or joint
   angles (n,) (scenario.Target.parse). A point becomes its inverse-kinematics branches
   (robot.ik); joints are branch 0. Distinct failures: joints outside the grid
   (START/GOAL_OUTSIDE_MAP), a point without any branch in the joint ranges
   (START/GOAL_UNREACHABLE), every branch (or the requested one) in an obstructed cell
   (START/GOAL_OCCUPIED), a branch number that does not exist for this arm
   (INVALID_REQUEST).
3. The start state (one for the maps, the planner, the metrics and the simulator): the
   start joints with the base where the maps' free-floating convention puts it
   (PlanningProblem.base_poses: the system CoM of the maps' reference configuration,
   the maps' attitude); a start point is each of its IK branches in that state, the end
   effector exactly on the point. ``start_base_pose`` gives the state instead, for a start
   as joints (a replan from where an execution got to): the base at any attitude, the
   system CoM the maps' (check_start_state), the start free in that attitude's layer.
4. Every pairing of start and goal branches is planned; the result is the successful
   pairing with the lowest comprehensive score (evaluation.metrics), unless
   ``start_branch`` / ``goal_branch`` (or a Target's branch) pick one. A goal point is
   reached under the real base motion (planning.goal: the goal joints are corrected for
   the attitude the motion ends with, keeping the branch, and the last row finished on
   what is executed), within ``goal_tolerance`` m, or the pairing fails with
   GOAL_UNREACHABLE saying why. When the corrected goal makes the planner switch between two
   routes and back, the routes are finished as they are (only the last row moved), as is a
   sampling planner's final path (its plans are random: replanning does not converge). With
   ``goal_base_attitude`` (attitude_restoring) the goal joints are the IK at that attitude
   and the planner ends there.
5. Planners keep their paths free in motion (problem.attitude); the path is densified so
   that no step exceeds half a cell, and checked once more, densely, against the
   polygons with the base's integrated motion (problem.motion.collides_in_motion). A
   failure is never returned as a path. ``check_motion=False`` plans and checks on the
   map alone (one attitude).
6. With ``trajectory=True`` the path is timed (planning.trajectory; velocity_limits,
   acceleration_limits, sample_time, smoothing) and the goal finish is redone on the
   trajectory's samples, which are what an executor follows. Should a smoothed timing
   touch an obstacle in motion, less smoothing is tried, down to none, and last the
   polyline itself (trajectory.time_polyline: stops at every corner, executes the checked
   path exactly); if none passes, the result is NO_VALID_PATH saying so. Metrics describe
   what is executed: the trajectory's samples when timed, else the path.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from itertools import product
import time
from typing import Protocol

from ffsr_core.cspace.hybrid_map import CSpaceMaps
from ffsr_core.evaluation.metrics import path_metrics, PathMetrics, ScoreWeights
from ffsr_core.planning.attitude_restoring import ATTITUDE_RESTORING
from ffsr_core.planning.goal import (end_effector, final_base_pose, finish_at_point, FINISH_RANGE,
                                     GOAL_ITERATIONS, goal_joints, nearest_turn)
from ffsr_core.planning.graph_search import HYBRID_OPTIMAL, MIN_DISTURBANCE, SHORTEST
from ffsr_core.planning.ompl_planners import OMPL_RRTCONNECT, OMPL_RRTSTAR
from ffsr_core.planning.potential_field import HYBRID_APF, LIU_APF
from ffsr_core.planning.status import PlanningError, PlanStatus
from ffsr_core.planning.termination import STOPPED, Termination, UNLIMITED
from ffsr_core.planning.trajectory import (DEFAULT_ACCELERATION_LIMIT, DEFAULT_SAMPLE_TIME,
                                           DEFAULT_SMOOTHING, DEFAULT_VELOCITY_LIMIT,
                                           time_parameterize, time_polyline, Trajectory)
from ffsr_core.problem import (attitude_stack, cell_of, CHECK_STEP_CELLS, collides_in_motion,
                               densify, planning_problem, PlanningProblem)
from ffsr_core.robot.ik import ik_branches
from ffsr_core.scenario import ScenarioError, Target
import numpy as np

# Branch number of an endpoint given as joint angles.
JOINTS_BRANCH = 0
# Default distance (m) within which the executed end effector must reach a goal point.
DEFAULT_GOAL_TOLERANCE = 1e-3
# How close (rad) the executed final base attitude must come to goal_base_attitude.
ATTITUDE_TOLERANCE = 1e-3
# How far (m; rad for a fixed base's attitude) a start_base_pose may put the system CoM from
# the maps' before the maps no longer describe the state.
STATE_TOLERANCE = 1e-6


@dataclass(frozen=True)
class PlanOptions:
    """
    plan()'s own options (module doc).

    start_branch, goal_branch: IK branch numbers (None: every branch); trajectory: time the path;
    velocity_limits (rad/s), acceleration_limits (rad/s^2): scalars or (n,); sample_time (s);
    smoothing (rad); score_weights: the pairing choice's ScoreWeights; check_motion: plan free in
    motion (False: on the map alone); goal_tolerance (m): how close the executed end effector must
    come to a goal point; goal_base_attitude (rad, inertial frame): the base attitude to end with
    (None: not asked; attitude_restoring: the start's); start_base_pose (3,): the base pose (x0, y0
    m, theta0 rad, inertial frame) at a start given as joints, e.g. a state reached mid-execution
    (None: the maps' convention, module doc step 3). Its system CoM must be the maps' (a free
    base keeps it), or the request is refused: such a state needs maps built for it.
    """

    start_branch: int | None = None
    goal_branch: int | None = None
    trajectory: bool = False
    velocity_limits: object = DEFAULT_VELOCITY_LIMIT
    acceleration_limits: object = DEFAULT_ACCELERATION_LIMIT
    sample_time: float = DEFAULT_SAMPLE_TIME
    smoothing: float = DEFAULT_SMOOTHING
    score_weights: ScoreWeights = ScoreWeights()
    check_motion: bool = True
    goal_tolerance: float = DEFAULT_GOAL_TOLERANCE
    goal_base_attitude: float | None = None
    start_base_pose: tuple | None = None

    def __post_init__(self):
        for name in ('start_branch', 'goal_branch'):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(
                    value, (int, np.integer))):
                raise ValueError(f'{name} must be a whole number, got {value!r}')
        for name, positive in (('sample_time', True), ('smoothing', False),
                               ('goal_tolerance', True)):
            value = float(getattr(self, name))
            if not np.isfinite(value) or value < 0 or (positive and value == 0):
                raise ValueError(f"{name} must be a finite number {'> 0' if positive else '>= 0'}"
                                 f', got {value}')
        for name in ('velocity_limits', 'acceleration_limits'):
            value = np.asarray(getattr(self, name), dtype=float)
            if not np.all(np.isfinite(value)) or np.any(value <= 0):
                raise ValueError(f'{name} must be positive and finite, got {value.tolist()}')
        if self.goal_base_attitude is not None and not np.isfinite(self.goal_base_attitude):
            raise ValueError(f'goal_base_attitude must be finite, got {self.goal_base_attitude}')
        if self.start_base_pose is not None:
            pose = np.asarray(self.start_base_pose, dtype=float)
            if pose.shape != (3,) or not np.all(np.isfinite(pose)):
                raise ValueError('start_base_pose must be 3 finite numbers (x0, y0, theta0), got '
                                 f'{pose.tolist()}')
            object.__setattr__(self, 'start_base_pose', tuple(float(v) for v in pose))


PLAN_OPTIONS = tuple(f.name for f in fields(PlanOptions))


@dataclass(frozen=True)
class PlanRequest:
    """
    What a planner solves.

    start and goal joint angles (n,) rad, in the grid's ranges (periodic joints wrapped); options:
    the planner's typed options; start_attitude: the base attitude at the start (rad); in_motion:
    keep the path free while the base turns (False: on the map alone); goal_attitude: the base
    attitude the path must end with (rad; None: any), for planners that reach one; draft: only the
    final attitude matters yet (the goal correction's first plans), a planner may skip its
    polishing; other_goals: joint angles (n,) rad of the goals the same plan asks for next
    from this start (the goal's other IK branches), which a planner may answer from the same
    work (a graph search settles them all); termination: the plan's deadline and cancel
    request, which a planner checks between its stages (planning.termination); share: this
    request's part of the plan's planning time (1 / the start and goal branch pairings the plan
    tries), which a planner with a time budget (OMPL's) spends of it.
    """

    start: np.ndarray
    goal: np.ndarray
    options: object
    start_attitude: float = 0.0
    in_motion: bool = True
    goal_attitude: float | None = None
    draft: bool = False
    other_goals: tuple = ()
    termination: Termination = UNLIMITED
    share: float = 1.0


class Planner(Protocol):
    """
    A planner: returns the path (K, n) rad from request.start to request.goal.

    Rows in order, periodic joints continuous, straight segments meant; raises PlanningError.
    """

    name: str
    defaults: object

    def solve(self, problem: PlanningProblem, request: PlanRequest) -> np.ndarray: ...


@dataclass(frozen=True)
class PlanResult:
    """
    Outcome of ``plan``.

    status: PlanStatus (NONE = success); path: (N, n) rad, consecutive rows at most half
    a cell apart per joint, empty (0, n) on failure; planning_time: s; message: what
    happened; planner: its name; start_branch, goal_branch: IK branch numbers (0: given
    as joints, -1 when the failure came before a pairing was tried); metrics:
    PathMetrics of what is executed (None on failure); trajectory: the timed path when
    asked for; start_base_pose (3,): the start state's base pose (x0, y0, theta0; None
    before it is known); goal_point (2,) m: the point the end effector must reach (for a
    joint goal, where the goal joints put it at the final base pose); goal_base_attitude:
    the attitude asked for (rad; None: none).
    """

    status: PlanStatus
    path: np.ndarray
    planning_time: float
    message: str = ''
    planner: str = ''
    start_branch: int = -1
    goal_branch: int = -1
    metrics: PathMetrics | None = None
    trajectory: Trajectory | None = None
    start_base_pose: np.ndarray | None = None
    goal_point: np.ndarray | None = None
    goal_base_attitude: float | None = None

    @property
    def succeeded(self) -> bool:
        return self.status == PlanStatus.NONE


REGISTRY: dict[str, Planner] = {}


def register_planner(planner: Planner, replace: bool = False) -> Planner:
    """
    Make ``planner`` available to ``plan`` under planner.name.

    (ValueError if the name is taken and ``replace`` is False).
    """
    if planner.name in REGISTRY and not replace:
        raise ValueError(f'a planner named {planner.name!r} is already registered')
    REGISTRY[planner.name] = planner
    return planner


def get_planner(name: str) -> Planner:
    """Return the registered planner ``name``; PlanningError(INVALID_PLANNER) if none."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise PlanningError(PlanStatus.INVALID_PLANNER, f'unknown planner {name!r}; available: '
                            f"{', '.join(REGISTRY)}") from None


def prepare_planners(problem: PlanningProblem, names=None) -> None:
    """
    Let each planner precompute what it caches per maps, so that query times are query times.

    Each planner: by default all registered. What it caches: search spaces, attitude layers, field
    layers.
    """
    for name in REGISTRY if names is None else names:
        prepare = getattr(get_planner(name), 'prepare', None)
        if prepare is not None:
            prepare(problem)


def planner_options(planner: Planner, given: Mapping):
    """
    planner.defaults with ``given`` applied.

    PlanningError(INVALID_REQUEST) naming an option the planner does not have (and the ones it has)
    or a bad value.
    """
    known = [f.name for f in fields(planner.defaults)]
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise PlanningError(PlanStatus.INVALID_REQUEST, f'{planner.name} does not use '
                            f"{', '.join(unknown)}; its options: {', '.join(known) or 'none'}")
    try:
        return replace(planner.defaults, **given)
    except (TypeError, ValueError) as error:
        raise PlanningError(PlanStatus.INVALID_REQUEST, f'{planner.name}: {error}') from None


def plan_options(given: Mapping) -> PlanOptions:
    """Return PlanOptions of ``given``; PlanningError(INVALID_REQUEST) for a bad value."""
    try:
        return PlanOptions(**given)
    except (TypeError, ValueError) as error:
        raise PlanningError(PlanStatus.INVALID_REQUEST, str(error)) from None


_ROLE_STATUS = {
    'start': (PlanStatus.START_OUTSIDE_MAP, PlanStatus.START_UNREACHABLE,
              PlanStatus.START_OCCUPIED),
    'goal': (PlanStatus.GOAL_OUTSIDE_MAP, PlanStatus.GOAL_UNREACHABLE, PlanStatus.GOAL_OCCUPIED),
}


def as_target(spec, default: Target) -> Target:
    """Target.parse of a start or goal (None: ``default``); INVALID_REQUEST if malformed."""
    if spec is None:
        return default
    try:
        return Target.parse(spec, 'endpoint')
    except ScenarioError as error:
        raise PlanningError(PlanStatus.INVALID_REQUEST, str(error)) from None


def endpoint_branches(problem: PlanningProblem, target: Target, role: str,
                      branch: int | None = None, theta: float | None = None,
                      free: np.ndarray | None = None) -> dict[int, np.ndarray]:
    """
    {branch number: joint angles (n,)} of a start or goal that lie in free cells of the grid.

    The role is 'start' | 'goal'; ``branch`` (or the Target's) keeps only that branch; a point is
    solved with the base at attitude ``theta`` (None: the maps'); ``free`` (bool, grid.shape):
    the cells it may lie in (None: the maps' free cells). Raises PlanningError with the role's
    status (module doc, step 2).
    """
    outside, unreachable, occupied = _ROLE_STATUS[role]
    grid, model = problem.grid, problem.model
    branch = target.branch if branch is None or branch < 0 else branch
    if target.joints is not None:
        q = np.asarray(target.joints, dtype=float).reshape(-1)
        if q.size != model.n_joints:
            raise PlanningError(PlanStatus.INVALID_REQUEST, f'{role} needs {model.n_joints} '
                                f'joint angles, got {q.tolist()}')
        candidates = {JOINTS_BRANCH: q}
    else:
        count = 2 ** (model.n_joints - 1)
        if branch is not None and not 1 <= branch <= count:
            raise PlanningError(PlanStatus.INVALID_REQUEST,
                                f'{role} branch {branch} does not exist: a {model.n_joints}-joint '
                                f'arm has branches 1..{count}')
        pose = problem.base_pose if theta is None else np.array([*problem.base_pose[:2], theta])
        candidates = ik_branches(model, target.point, pose, problem.base_mode, problem.system_com)
        if not candidates:
            raise PlanningError(unreachable, f'{role} point {list(target.point)} is unreachable '
                                'within the joint ranges')
        if branch is not None:
            if branch not in candidates:
                raise PlanningError(unreachable,
                                    f'{role} point {list(target.point)}: branch {branch} '
                                    f'is outside the joint ranges (have {sorted(candidates)})')
            candidates = {branch: candidates[branch]}
    inside = {b: grid.wrap(q) for b, q in candidates.items() if grid.contains(q)}
    if not inside:
        raise PlanningError(outside, f"{role} {_describe(candidates)} is outside the grid's "
                            'joint ranges')
    free = (problem.free if free is None else free).reshape(-1)
    clear = {b: q for b, q in inside.items() if free[cell_of(grid, q)]}
    if not clear:
        raise PlanningError(occupied, f'{role} {_describe(inside)} is in an obstructed cell')
    return clear


def _describe(candidates: dict[int, np.ndarray]) -> str:
    return ', '.join(f'branch {b} {np.round(q, 4).tolist()}' if b else f'{np.round(q, 4).tolist()}'
                     for b, q in candidates.items())


@dataclass
class _Pairing:
    """One start/goal branch pairing being planned."""

    start_branch: int
    goal_branch: int
    q_start: np.ndarray
    q_goal: np.ndarray
    path: np.ndarray = field(default=None)
    metrics: PathMetrics | None = None


class _Planning:
    """The steps of plan() (module doc) for one request, on one problem."""

    def __init__(self, problem: PlanningProblem, chosen: Planner, planner_opts,
                 options: PlanOptions, goal: Target, termination: Termination = UNLIMITED):
        self.problem, self.chosen, self.planner_opts = problem, chosen, planner_opts
        self.options, self.goal, self.termination = options, goal, termination
        self.stack = attitude_stack(problem, options.check_motion)
        given = options.start_base_pose
        self.given_pose = None if given is None else np.array(given, dtype=float)
        self.theta0 = float(problem.base_pose[2] if given is None else given[2])
        reaches = getattr(chosen, 'reaches_attitude', False)
        if options.goal_base_attitude is not None and not reaches:
            raise PlanningError(PlanStatus.INVALID_REQUEST, f'{chosen.name} cannot reach a '
                                'goal base attitude (attitude_restoring can); leave '
                                'goal_base_attitude unset')
        attitude = options.goal_base_attitude
        self.goal_attitude = (None if not reaches
                              else self.theta0 if attitude is None else float(attitude))
        # Every goal branch's joints (plan() sets them): each request names the others.
        self.goals: dict[int, np.ndarray] = {}
        # Each pairing's part of the plan's planning time (plan(): 1 / the pairings tried).
        self.share = 1.0

    def start_pose(self, q_start) -> np.ndarray:
        """
        Return the start state's base pose (3,).

        start_base_pose when given, else the maps' convention (module doc, step 3).
        """
        if self.given_pose is not None:
            return self.given_pose.copy()
        return np.array(self.problem.base_poses(q_start), dtype=float)

    def start_free(self) -> np.ndarray | None:
        """
        Return the cells a start may lie in (bool, grid.shape).

        None (the maps' free cells) in the maps' convention; with start_base_pose the layer of its
        attitude (problem.attitude), where the base really is.
        """
        if self.given_pose is None:
            return None
        return self.stack.free(int(self.stack.index(self.theta0)))

    def check_start_state(self, q_start) -> None:
        """
        Refuse (INVALID_REQUEST) a start_base_pose that the maps do not describe.

        Free floating: the system CoM at (q_start, start_base_pose) must be the maps' within
        STATE_TOLERANCE (a free base keeps it: a state reached by executing a plan on these maps
        has it); a fixed base must be at the maps' base pose.
        """
        if self.given_pose is None:
            return
        problem = self.problem
        if problem.base_mode == 'fixed':
            offset = float(np.max(np.abs(self.given_pose - problem.base_pose)))
            what = f'the fixed base pose {np.round(problem.base_pose, 6).tolist()}'
        else:
            com = problem.model.system_com(q_start, self.given_pose)
            offset = float(np.linalg.norm(com - problem.system_com))
            ours = np.round(problem.system_com, 6).tolist()
            what = f'the system CoM {np.round(com, 6).tolist()} m, not the maps {ours} m'
        if offset > STATE_TOLERANCE:
            raise PlanningError(PlanStatus.INVALID_REQUEST,
                                f'start_base_pose {np.round(self.given_pose, 6).tolist()} with '
                                f'the start joints puts {what} ({offset:.3g} away, more than '
                                f'{STATE_TOLERANCE:g}): plan on maps built for this state')

    def request(self, pairing: _Pairing, draft: bool = False) -> PlanRequest:
        return PlanRequest(pairing.q_start, pairing.q_goal, self.planner_opts, self.theta0,
                           self.options.check_motion, self.goal_attitude, draft,
                           tuple(q for b, q in self.goals.items() if b != pairing.goal_branch),
                           self.termination, self.share)

    def solve(self, pairing: _Pairing, draft: bool = False) -> np.ndarray:
        raw = self.chosen.solve(self.problem, self.request(pairing, draft))
        return densify(raw, CHECK_STEP_CELLS * self.problem.grid.resolution)

    def plan_pairing(self, pairing: _Pairing) -> _Pairing:
        """
        Return the pairing's path, reaching the goal point under the real motion (step 4).

        replan to the goal joints corrected for the final attitude until they hold still
        (planning.goal), then finish the last row; a finished path no longer free in motion is
        replanned to its finished goal joints. Plans that alternate between routes (the corrected
        goal joints back at an earlier plan's) are finished as they are, the cheapest first, and
        so is a sampling planner's (random_paths) final plan.
        """
        point, name = self.goal.point, self.chosen.name
        self.termination.check(f'planning branches {pairing.start_branch}->'
                               f'{pairing.goal_branch}')
        correct = point is not None and self.goal_attitude is None
        if correct:
            pairing.q_goal = self._predicted_goal(pairing)
        # Drafts until the goal joints hold still, then the polished plan to them (for a
        # planner that polishes: drafts = True).
        draft = correct and getattr(self.chosen, 'drafts', False)
        # A sampling planner's next plan is a new random path, no nearer the fixed point: one
        # draft for the goal, then its final plan finished as it is when it can be.
        sampled = getattr(self.chosen, 'random_paths', False)
        path = self.solve(pairing, draft)
        grid = self.problem.grid
        tried = []  # the fixed point's plans so far, drafts or final ones
        for _ in range(GOAL_ITERATIONS):
            if not correct:
                break
            self.termination.check(f'correcting the goal of branches {pairing.start_branch}->'
                                   f'{pairing.goal_branch} for the final base attitude')
            theta = final_base_pose(self.problem, self.stack, path, self.theta0)[2]
            q = goal_joints(self.problem, point, pairing.goal_branch, theta)
            if q is None:
                raise PlanningError(PlanStatus.GOAL_UNREACHABLE,
                                    self._out_of_range(theta, pairing))
            settled = float(np.max(np.abs(grid.wrap(q) - grid.wrap(path[-1])))) <= FINISH_RANGE
            # Back at an earlier plan's goal joints: the plans alternate between routes.
            alternating = not settled and any(
                np.max(np.abs(grid.wrap(q) - grid.wrap(p[-1]))) <= FINISH_RANGE for p in tried)
            tried.append(path)
            if (alternating or sampled) and not settled and not draft:
                finished, failures = self._finished(tried if alternating else [path], pairing)
                if finished is not None:
                    path = finished
                    break
                if alternating:
                    raise PlanningError(PlanStatus.GOAL_UNREACHABLE, f'{name}: the goal joints '
                                        "corrected for the base's final attitude alternate "
                                        f'between {len(tried)} routes, and none finished at the '
                                        f"goal point holds ({'; '.join(failures)})")
            if (settled or alternating or sampled) and draft:
                draft, tried = False, []
                pairing.q_goal = grid.wrap(q)
                path = self.solve(pairing)
                continue
            if settled:
                finished, _, error = finish_at_point(self.problem, self.stack, path, point,
                                                     pairing.goal_branch, self.theta0)
                self._check_goal(error, pairing)
                if self._free_in_motion(finished):
                    path = densify(finished, CHECK_STEP_CELLS * grid.resolution)
                    break
                q = finished[-1]
            pairing.q_goal = grid.wrap(q)
            path = self.solve(pairing, draft)
        else:
            raise PlanningError(PlanStatus.GOAL_UNREACHABLE,
                                f'{name}: the goal joints corrected '
                                "for the base's final attitude did not settle in "
                                f'{GOAL_ITERATIONS} plans')
        if not self._free_in_motion(path):
            raise PlanningError(PlanStatus.NO_VALID_PATH, f"{name}'s path enters a cell "
                                'obstructed at the attitude the base has there')
        if self.options.check_motion and collides_in_motion(self.problem, path, self.theta0):
            raise PlanningError(PlanStatus.NO_VALID_PATH, f"{name}'s path touches an obstacle "
                                'under the dense check of the real base motion')
        pairing.path = path
        # Enough to choose between pairings: plan() completes the chosen one's.
        pairing.metrics = self.metrics(path, pairing, complete=False)
        return pairing

    def _finished(self, paths, pairing: _Pairing) -> tuple[np.ndarray | None, list[str]]:
        """
        Return the first of ``paths`` (planner cost first) that the finish step brings to the goal.

        Only the last row moved (planning.goal, step 2), which converges however far the goal
        moved: for routes that replanning would not settle (the corrected goal joints back at
        an earlier plan's: two routes of about the same cost whose final attitudes each make
        the other the cheaper; or a sampling planner's random paths). (None when no finished
        path is within goal_tolerance and free in motion, why each failed.)
        """
        cost = getattr(self.chosen, 'path_cost', None)
        if cost is not None:
            paths = sorted(paths, key=lambda p: cost(self.problem, p, self.planner_opts))
        failures = []
        for path in paths:
            finished, _, error = finish_at_point(self.problem, self.stack, path, self.goal.point,
                                                 pairing.goal_branch, self.theta0)
            why = self._goal_failure(error, pairing) or (
                None if self._free_in_motion(finished) else 'the finished path is obstructed '
                'at the attitudes the base has along it')
            if why is None:
                return densify(finished, CHECK_STEP_CELLS * self.problem.grid.resolution), []
            failures.append(why)
        return None, failures

    def _predicted_goal(self, pairing: _Pairing) -> np.ndarray:
        """
        Return the goal joints for the attitude the straight line to them would end with.

        (Two rounds.)

        A first guess of the fixed point that usually saves the first replan. The uncorrected goal
        joints when the guess leaves the free cells.
        """
        grid, q_goal = self.problem.grid, pairing.q_goal
        for _ in range(2):
            line = np.vstack((pairing.q_start, nearest_turn(q_goal, pairing.q_start,
                                                            grid.periodic)))
            theta = final_base_pose(self.problem, self.stack, line, self.theta0)[2]
            guess = goal_joints(self.problem, self.goal.point, pairing.goal_branch, theta)
            if guess is None or not grid.contains(guess) or \
                    not self.problem.free.reshape(-1)[cell_of(grid, guess)]:
                return pairing.q_goal
            q_goal = grid.wrap(guess)
        return q_goal

    def _free_in_motion(self, path) -> bool:
        """
        Free in the attitude layers along its exact attitudes (problem.attitude).

        Or on the map alone with check_motion=False.
        """
        return self.stack.path_is_free(path, self.theta0)

    def _out_of_range(self, theta: float, pairing: _Pairing) -> str:
        return (f'goal point {list(self.goal.point)}: with the base turned to {theta:.4f} rad '
                f'by the motion, branch {pairing.goal_branch} is outside the joint ranges')

    def _goal_failure(self, error, pairing: _Pairing) -> str | None:
        """
        Return why a finish step that ended ``error`` m from the goal point misses it, or None.

        error None: the branch left the joint ranges on the way (finish_at_point).
        """
        if error is None:
            return (f'goal point {list(self.goal.point)}: branch {pairing.goal_branch} leaves '
                    "the joint ranges while correcting the goal for the base's final attitude")
        if error > self.options.goal_tolerance:
            return (f'the executed end effector would end {error:.3g} m from the goal point '
                    f'{list(self.goal.point)}, more than goal_tolerance '
                    f'{self.options.goal_tolerance:g} m')
        return None

    def _check_goal(self, error, pairing: _Pairing) -> None:
        why = self._goal_failure(error, pairing)
        if why is not None:
            raise PlanningError(PlanStatus.GOAL_UNREACHABLE, why)

    def _ends_as_asked(self, positions) -> bool:
        """
        Whether the executed ``positions`` end within goal_tolerance of a goal point.

        And, with a goal attitude, within ATTITUDE_TOLERANCE of it.
        """
        pose = final_base_pose(self.problem, self.stack, positions, self.theta0)
        if self.goal.point is not None and np.linalg.norm(
                end_effector(self.problem, positions[-1], pose) - self.goal.point) \
                > self.options.goal_tolerance:
            return False
        return (self.goal_attitude is None
                or abs(pose[2] - self.goal_attitude) <= ATTITUDE_TOLERANCE)

    def goal_point(self, positions) -> np.ndarray:
        if self.goal.point is not None:
            return np.asarray(self.goal.point, dtype=float)
        pose = final_base_pose(self.problem, self.stack, positions, self.theta0)
        return end_effector(self.problem, positions[-1], pose)

    def metrics(self, positions, pairing: _Pairing, complete: bool = True) -> PathMetrics:
        """Return the PathMetrics of executed ``positions`` (complete=False: to compare scores)."""
        start_pose = self.start_pose(pairing.q_start)
        return path_metrics(self.problem, positions, self.options.score_weights,
                            start_pose=start_pose, goal_point=self.goal_point(positions),
                            complete=complete)

    def timed(self, pairing: _Pairing) -> tuple[Trajectory | None, _Pairing]:
        """
        Return the trajectory of the chosen pairing (step 6) and the pairing.

        The pairing with the path it times.

        (its last row finished on the trajectory's samples).
        """
        o = self.options
        # Less and less smoothing, then (None) the polyline itself, corner for corner.
        for level in (o.smoothing, o.smoothing / 4.0, 0.0, None):
            self.termination.check('timing the trajectory')

            def timing(path):
                if level is None:
                    return time_polyline(path, o.velocity_limits, o.acceleration_limits,
                                         sample_time=float(o.sample_time))
                return time_parameterize(path, o.velocity_limits, o.acceleration_limits,
                                         sample_time=float(o.sample_time), smoothing=level)
            path, trajectory = pairing.path, None
            if self.goal.point is not None and self.goal_attitude is None:
                timed = {}

                def executed(p):
                    timed['trajectory'] = timing(p)
                    return timed['trajectory'].positions
                path, _, error = finish_at_point(self.problem, self.stack, path, self.goal.point,
                                                 pairing.goal_branch, self.theta0, executed)
                if error is None or error > o.goal_tolerance:
                    continue
                trajectory = timed['trajectory']
                path = densify(path, CHECK_STEP_CELLS * self.problem.grid.resolution)
            else:
                trajectory = timing(path)
            positions = trajectory.positions
            if not self._ends_as_asked(positions):
                continue
            if not self._free_in_motion(positions) or (
                    o.check_motion and collides_in_motion(self.problem, positions, self.theta0)):
                continue
            done = replace(pairing, path=path, metrics=self.metrics(positions, pairing))
            return trajectory, done
        return None, pairing


def plan(scenario, planner: str, start=None, goal=None, maps: CSpaceMaps | None = None,
         termination: Termination = UNLIMITED, **options) -> PlanResult:
    """
    Plan on the scenario's maps with the registered planner ``planner`` (module doc).

    Or on ``maps``, e.g. rebuilt from what the map server published. ``termination`` bounds the
    time and takes a cancel request (TIMEOUT, CANCELED: planning.termination). Never raises for a
    planning failure: the result's status says what went wrong.
    """
    tic = time.perf_counter()
    n = scenario.robot.n_joints
    try:
        chosen = get_planner(planner)
        defaults = dict(scenario.extra.get('planners', {}).get(planner, {}) or {})
        given = {**defaults, **{k: v for k, v in options.items() if v is not None}}
        plan_opts = plan_options({k: v for k, v in given.items() if k in PLAN_OPTIONS})
        planner_opts = planner_options(chosen, {k: v for k, v in given.items()
                                                if k not in PLAN_OPTIONS})
        problem = planning_problem(scenario, maps)
        goal_target = as_target(goal, scenario.goal)
        work = _Planning(problem, chosen, planner_opts, plan_opts, goal_target, termination)
        start_target = as_target(start, scenario.start)
        if plan_opts.start_base_pose is not None and start_target.joints is None:
            raise PlanningError(PlanStatus.INVALID_REQUEST, 'start_base_pose needs a start '
                                'given as joint angles (the state it holds at)')
        starts = endpoint_branches(problem, start_target, 'start', plan_opts.start_branch,
                                   free=work.start_free())
        for q_start in starts.values():
            work.check_start_state(q_start)
        goals = endpoint_branches(problem, goal_target, 'goal', plan_opts.goal_branch,
                                  work.goal_attitude)
        work.goals, work.share = goals, 1.0 / (len(starts) * len(goals))
        best, failures = None, []
        for (sb, q_start), (gb, q_goal) in product(starts.items(), goals.items()):
            pairing = _Pairing(sb, gb, q_start, q_goal)
            try:
                done = work.plan_pairing(pairing)
            except PlanningError as error:
                if error.status in STOPPED:
                    raise
                failures.append((sb, gb, error))
                continue
            if best is None or done.metrics.comprehensive_score < best.metrics.comprehensive_score:
                best = done
        if best is None:
            sb, gb, error = failures[0]
            detail = '; '.join(f'{s}->{g}: {e.message}' for s, g, e in failures)
            return PlanResult(error.status, np.zeros((0, n)), time.perf_counter() - tic, detail,
                              planner, sb, gb)
        trajectory, message = None, 'ok'
        if not plan_opts.trajectory:
            best = replace(best, metrics=work.metrics(best.path, best))
        else:
            trajectory, best = work.timed(best)
            if trajectory is None:
                return PlanResult(PlanStatus.NO_VALID_PATH, np.zeros((0, n)),
                                  time.perf_counter() - tic, 'a path was found, but every '
                                  'timing of it (smoothed less and less, down to the polyline '
                                  'itself) touched an obstacle in motion or missed the goal '
                                  'point', planner,
                                  best.start_branch, best.goal_branch)
        note = getattr(chosen, 'note', None)  # e.g. what attitude_restoring's loops cost
        if note is not None:
            message = f'{message}; ' + note(problem, work.request(best), best.path)
        executed = best.path if trajectory is None else trajectory.positions
        return PlanResult(PlanStatus.NONE, best.path, time.perf_counter() - tic, message, planner,
                          best.start_branch, best.goal_branch, best.metrics, trajectory,
                          work.start_pose(best.q_start), work.goal_point(executed),
                          work.goal_attitude)
    except PlanningError as error:
        return PlanResult(error.status, np.zeros((0, n)), time.perf_counter() - tic,
                          error.message, planner)


for _planner in (LIU_APF, HYBRID_APF, SHORTEST, HYBRID_OPTIMAL, MIN_DISTURBANCE,
                 ATTITUDE_RESTORING):
    register_planner(_planner)
# The built-in grid planners' names (the suite's defaults, figures and comparisons).
PLANNERS = tuple(REGISTRY)
for _planner in (OMPL_RRTCONNECT, OMPL_RRTSTAR):
    register_planner(_planner)
# OMPL's sampling planners, registered too (planning.ompl_planners; random, so kept out of
# the comparisons of PLANNERS). REGISTRY also holds any registered later.
SAMPLING_PLANNERS = (OMPL_RRTCONNECT.name, OMPL_RRTSTAR.name)
