# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Sampling planners from OMPL (PyPI ``ompl``, OMPL 2's bindings): ompl_rrtconnect, ompl_rrtstar.

OMPL's parts stay apart, as OMPL means them to:

- state space: one subspace per joint, SO2 for a periodic joint (its value the joint angle
  shifted to [-pi, pi)), a bounded RealVector(1) otherwise; any number of joints;
- validity checker: the state's cell is free in the attitude layer of the start's attitude;
- motion validator: the straight segment's cells are all free in that layer, by the exact
  segment-cell traversal of problem.paths (OMPL's default validator checks states a
  resolution apart, so its paths can clip obstructed cells);
- objective: RRTConnect does not optimise; RRT* optimises hybrid_optimal's cost, J =
  length_weight |dq| + coupling_weight * integral of the hybrid value along the path (the
  planner's finite hybrid layer, PlanningProblem.hybrid_cost), each motion priced at
  MOTION_SAMPLES midpoints (_HybridObjective: pure Python per motion, which OMPL calls
  some 10^5 times a second); coupling_weight 0 is OMPL's path length. The path simplifier
  gets the same objective, so it keeps what RRT* optimised;
- termination: the options' solve time (the request's share of it: a plan's pairings share
  it), cut to what the request's Termination leaves, or its cancel request, whichever comes
  first (OMPL's planner termination condition). A draft
  (the goal correction's first plans, PlanRequest.draft: only the final attitude matters)
  gets DRAFT_FRACTION of the time, and the rest only if it has found no path by then.

The base turns along a path by an amount only the whole path fixes, while a tree checks each
edge on its own (RRTConnect grows a tree from the goal too, whose attitude is not known, and
a union of layers over an attitude window can obstruct the start itself). So the trees grow
on the start attitude's layer, and each solution is checked at the attitudes the base really
has along it (AttitudeStack.path_is_free); one that is not free there is planned again, with
new samples, up to TRIES times in all.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from ffsr_core.planning.goal import nearest_turn
from ffsr_core.planning.status import PlanningError, PlanStatus
from ffsr_core.problem import (attitude_stack, cell_of, PlanningProblem, segments_free,
                               unwrap_periodic)
import numpy as np
from ompl import base as ob, geometric as og, util as ou

ou.setLogLevel(ou.LogLevel.LOG_WARN)  # OMPL's info lines would fill every node's log

# Solutions planned (fresh samples each) until one is free at the base's real attitudes.
TRIES = 3
# Midpoints per motion at which _HybridObjective reads the hybrid layer: more cost more
# time per motion (fewer RRT* iterations), fewer price long motions coarsely.
MOTION_SAMPLES = 4
# A draft's share of the solve time (RRT* improves a path it has: a draft needs a first one).
DRAFT_FRACTION = 0.2


@dataclass(frozen=True)
class SamplingOptions:
    """
    Options of the OMPL planners.

    time: solve time of a plan, s, shared evenly by the start and goal branch pairings it
    tries (PlanRequest.share: a request naming both branches gives its one pairing all of it;
    one naming none of a 3-link arm's, 3 x 4 pairings, each a twelfth); RRTConnect returns at
    its first solution, RRT* improves its path until its share is spent. simplify: OMPL's path
    simplification (shortcuts checked by the same exact motion validator).
    """

    time: float = 0.05
    simplify: bool = True

    def __post_init__(self):
        if isinstance(self.time, bool) or not isinstance(self.time, (int, float)) \
                or not 0 < self.time <= 60:
            raise ValueError(f'time must be a number of seconds in (0, 60], got {self.time!r}')
        if not isinstance(self.simplify, (bool, np.bool_)):
            raise ValueError(f'simplify must be true or false, got {self.simplify!r}')


@dataclass(frozen=True)
class OptimizingOptions(SamplingOptions):
    """
    Options of the optimising OMPL planner (RRT*): SamplingOptions and its cost's weights.

    length_weight, coupling_weight: J = length_weight |dq| + coupling_weight * integral of the
    hybrid value ds (hybrid_optimal's cost and default weights); both >= 0, not both 0.
    """

    time: float = 0.5
    length_weight: float = 1.0
    coupling_weight: float = 2.0

    def __post_init__(self):
        super().__post_init__()
        weights = (self.length_weight, self.coupling_weight)
        if not all(isinstance(w, (int, float)) and not isinstance(w, bool) and np.isfinite(w)
                   and w >= 0 for w in weights) or sum(weights) <= 0:
            raise ValueError('length_weight and coupling_weight must be finite numbers >= 0, '
                             f'not both 0; got {weights}')


class _Space:
    """The joint grid as an OMPL state space, with conversions both ways (rad)."""

    def __init__(self, problem: PlanningProblem):
        grid = self.grid = problem.grid
        self.space = ob.CompoundStateSpace()
        for k in range(grid.n_joints):
            if grid.periodic[k]:
                self.space.addSubspace(ob.SO2StateSpace(), 1.0)
                continue
            joint = ob.RealVectorStateSpace(1)
            bounds = ob.RealVectorBounds(1)
            bounds.setLow(float(grid.lower[k]))
            bounds.setHigh(float(grid.upper[k]))
            joint.setBounds(bounds)
            self.space.addSubspace(joint, 1.0)

    def joints(self, state) -> np.ndarray:
        """Return the joint angles (n,) rad of an OMPL state, periodic ones in the grid's range."""
        grid = self.grid
        return np.array([state[k].value + grid.lower[k] + np.pi if grid.periodic[k]
                         else state[k][0] for k in range(grid.n_joints)])

    def state(self, q):
        """Return a new OMPL state at joint angles q (n,) rad."""
        state = self.space.allocState()
        grid = self.grid
        for k, value in enumerate(np.asarray(q, dtype=float)):
            if grid.periodic[k]:
                state[k].value = float(np.mod(value - grid.lower[k], 2 * np.pi) - np.pi)
            else:
                state[k][0] = float(value)
        return state


class _HybridObjective(ob.OptimizationObjective):
    """
    OptimizingOptions' J of a straight motion (periodic joints the short way), in plain Python.

    length * (length_weight + coupling_weight * mean of the hybrid value at MOTION_SAMPLES
    midpoints): OMPL calls it for every motion it weighs, so it reads the layer through a
    memoryview (Python floats, no numpy call per value, no copy per solve).
    """

    def __init__(self, info, space: _Space, hybrid: np.ndarray, options: OptimizingOptions):
        super().__init__(info)
        grid = space.grid
        self.values = memoryview(np.ascontiguousarray(hybrid, dtype=float).reshape(-1))
        # Per joint: periodic, lower bound (rad), resolution (rad), cells, flat stride.
        strides = np.cumprod((grid.shape[1:] + (1,))[::-1])[::-1]
        self.axes = [(bool(grid.periodic[k]), float(grid.lower[k]), float(grid.resolution[k]),
                      int(grid.shape[k]), int(strides[k])) for k in range(grid.n_joints)]
        self.weights = (float(options.length_weight), float(options.coupling_weight))

    def stateCost(self, state):  # noqa: N802 (OMPL's name)
        return ob.Cost(0.0)

    def motionCost(self, s1, s2):  # noqa: N802 (OMPL's name)
        starts, deltas, squares = [], [], 0.0
        for k, (periodic, lower, _, _, _) in enumerate(self.axes):
            if periodic:   # SO2 values in [-pi, pi): the joint is value + lower + pi
                a, d = s1[k].value + lower + math.pi, s2[k].value - s1[k].value
                d = d - 2 * math.pi if d > math.pi else d + 2 * math.pi if d < -math.pi else d
            else:
                a, d = s1[k][0], s2[k][0] - s1[k][0]
            starts.append(a)
            deltas.append(d)
            squares += d * d
        total = 0.0
        for m in range(MOTION_SAMPLES):
            f, index = (m + 0.5) / MOTION_SAMPLES, 0
            for (periodic, lower, resolution, count, stride), a, d in zip(self.axes, starts,
                                                                          deltas):
                i = int(math.floor((a + f * d - lower) / resolution))
                index += stride * (i % count if periodic else min(max(i, 0), count - 1))
            total += self.values[index]
        length_weight, coupling_weight = self.weights
        return ob.Cost(math.sqrt(squares)
                       * (length_weight + coupling_weight * total / MOTION_SAMPLES))


class _StraightMotion(ob.MotionValidator):
    """Exact straight-segment checks on one free-cell layer (periodic joints the short way)."""

    def __init__(self, info, space: _Space, free: np.ndarray):
        super().__init__(info)
        self.space, self.free = space, free

    def checkMotion(self, s1, s2, *last_valid) -> bool:
        grid, a = self.space.grid, self.space.joints(s1)
        b = nearest_turn(self.space.joints(s2), a, grid.periodic)
        return bool(segments_free(grid, self.free, a, b))


@dataclass(frozen=True)
class SamplingPlanner:
    """An OMPL planner behind ffsr's Planner interface: ``name`` and OMPL's planner class."""

    name: str
    make: object
    defaults: SamplingOptions = SamplingOptions()
    # A draft request solves for DRAFT_FRACTION of the time (module doc).
    drafts: bool = True
    # Each solve samples a new path: the goal correction finishes the final one as it is
    # (planning.interface) rather than replanning it.
    random_paths: bool = True

    def solve(self, problem: PlanningProblem, request) -> np.ndarray:
        """
        Vertices (K, n) rad from request.start to request.goal, periodic joints continuous.

        Free in motion unless request.in_motion is False; PlanningError(NO_VALID_PATH) when
        OMPL finds no exact solution in its time, or none of TRIES solutions is free once the
        base turns.
        """
        theta = request.start_attitude
        stack = attitude_stack(problem, request.in_motion)
        for _ in range(TRIES):
            path = self._sample(problem, request, stack.free(stack.index(theta)))
            if stack.path_is_free(path, theta):
                return path
        raise PlanningError(PlanStatus.NO_VALID_PATH, f'{self.name}: {TRIES} paths, each free '
                            "at the start's attitude, touched an obstructed layer at the "
                            'attitudes the base really has along them')

    def _sample(self, problem: PlanningProblem, request, free: np.ndarray) -> np.ndarray:
        """Return OMPL's path (K, n) rad on the free cells ``free`` (grid.shape)."""
        request.termination.check(f'{self.name}: sampling')
        space = _Space(problem)
        info = ob.SpaceInformation(space.space)
        flat, grid = free.reshape(-1), problem.grid
        info.setStateValidityChecker(
            lambda state: bool(flat[int(cell_of(grid, space.joints(state)))]))
        validator = _StraightMotion(info, space, free)
        info.setMotionValidator(validator)
        info.setup()
        definition = ob.ProblemDefinition(info)
        definition.setStartAndGoalStates(space.state(request.start), space.state(request.goal))
        objective = None
        if isinstance(request.options, OptimizingOptions):
            objective = _HybridObjective(info, space, problem.hybrid_cost, request.options)
            definition.setOptimizationObjective(objective)
        planner = self.make(info)
        planner.setProblemDefinition(definition)
        planner.setup()
        budget = request.options.time * request.share
        remaining = request.termination.remaining()
        seconds = budget if remaining is None else max(1e-3, min(budget, remaining))
        cancelled = request.termination.cancelled

        def solve(time):
            # OMPL's own condition: the time, or a cancel request as soon as it comes (a solve
            # runs its whole time otherwise: RRT* keeps improving until then).
            return planner.solve(time if cancelled is None else ob.plannerOrTerminationCondition(
                ob.timedPlannerTerminationCondition(time),
                ob.PlannerTerminationCondition(lambda: bool(cancelled()))))
        first = DRAFT_FRACTION * seconds if request.draft else seconds
        status = solve(first)
        if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION and first < seconds:
            request.termination.check(f'{self.name}: sampling')
            status = solve(seconds - first)  # the same tree grows on
        request.termination.check(f'{self.name}: sampling')
        if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:
            raise PlanningError(PlanStatus.NO_VALID_PATH, f'{self.name} found no path in '
                                f'{budget:g} s ({status.asString()})')
        solution = definition.getSolutionPath()
        if request.options.simplify:
            og.PathSimplifier(info, definition.getGoal(), objective).simplifyMax(solution)
        path = unwrap_periodic(grid, np.array([space.joints(solution.getState(i))
                                               for i in range(solution.getStateCount())]))
        # The ends exactly as asked (the states' round trip through SO2 costs an ulp).
        path[0], path[-1] = request.start, nearest_turn(request.goal, path[-1], grid.periodic)
        return path


OMPL_RRTCONNECT = SamplingPlanner('ompl_rrtconnect', og.RRTConnect)
OMPL_RRTSTAR = SamplingPlanner('ompl_rrtstar', og.RRTstar, OptimizingOptions())
