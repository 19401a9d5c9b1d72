# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Evaluating a joint path: Eva, lengths, clearance, base disturbance, comprehensive score.

Field names follow ffsr_msgs/msg/PathMetrics.msg.

Everything is measured on the motion the robot really executes from its start state
(``start_pose``; default the maps' convention, PlanningProblem.base_poses): the base
attitude integrated along the path, the base CoM where the fixed system CoM puts it
(held in place with a fixed base).

- ``eva``: this project's reading of the source paper's equation 43 (whose text is not
  available, docs/physics.md section 5): the mean of the hybrid map along the path,
  sampled at points equally spaced in joint arc length (every EVA_SPACING_CELLS of a
  cell) and read in the cell each sample falls in. In [0, 1], lower is better; a cell
  obstructed at the maps' attitude (which the turning base may pass) counts with its
  overlay value at zero clearance (PlanningProblem.hybrid_cost).
- ``joint_length``: sum of |dq| (rad). ``cartesian_length``: the executed end-effector
  path's length (m).
- ``min_clearance``: smallest clearance (rad, interpolated between cell centres) along
  the path, each point in the attitude layer (problem.attitude) the base is in there.
- ``goal_error``: distance (m) of the executed end effector's final position from the
  goal point (nan when none is given); ``final_base_pose``: (x0, y0, theta0) at the end,
  m and rad.
- Base disturbance of the free-floating base (in fixed mode too: what the base would
  do if it were let go): the attitude is the line integral of J_bw(q) . dq along the
  path (dynamics.attitude_change_along_path: exact for the straight segments and
  independent of timing, so the same as integrating the base along any timing of the
  path, without an ODE solve); the base CoM follows from the fixed system CoM. Peak
  |theta0 - theta0_start|, final theta0 - theta0_start, total variation sum |d theta0|
  over steps shorter than half a cell, and peak |r0 - r0_start|.
- ``comprehensive_score``: the paper weighs normalised length against Eva without
  giving the weights; here score = w_eva * Eva + w_length * cartesian_length / chord,
  chord = |p_e(end) - p_e(start)| (the straight-line lower bound, so the length term is
  >= 1 per unit weight), with w_eva = 0.8, w_length = 0.2: Eva dominates, as in the
  paper's figures (0.8537 vs 0.7148 for Eva 0.7625 vs 0.5843 with lengths within 3 %).
  Lower is better.
- ``collides_in_motion``: whether the robot touches an obstacle along the path with the
  base where it really is (problem.motion; the dense check against the polygons).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ffsr_core.dynamics.disturbance import DisturbanceSummary
from ffsr_core.problem import (attitude_stack, base_poses_along, cell_values, CHECK_STEP_CELLS,
                               collides_in_motion, densify, executed_base_poses,
                               planning_problem, PlanningProblem, resample)
import numpy as np

# Eva samples every this fraction of a cell of joint arc length.
EVA_SPACING_CELLS = 0.5
# A chord shorter than this (m) cannot normalise a length: the score uses metres then.
MIN_CHORD = 1e-9


@dataclass(frozen=True)
class ScoreWeights:
    """Weights of the comprehensive score (module doc); dimensionless."""

    eva: float = 0.8
    length: float = 0.2


@dataclass(frozen=True)
class PathMetrics:
    """Metrics of one joint path (module doc for each; PathMetrics.msg's fields)."""

    eva: float
    joint_length: float
    cartesian_length: float
    min_clearance: float
    peak_attitude_change: float
    final_attitude_change: float
    total_attitude_variation: float
    peak_base_displacement: float
    comprehensive_score: float
    collides_in_motion: bool
    goal_error: float = float('nan')
    final_base_pose: tuple[float, float, float] = (float('nan'),) * 3

    def as_dict(self) -> dict[str, float | bool | tuple]:
        return asdict(self)


def path_eva(problem: PlanningProblem, path) -> float:
    """Mean hybrid-map value at samples equally spaced in joint arc length (module doc)."""
    spacing = EVA_SPACING_CELLS * float(np.min(problem.grid.resolution))
    return float(np.mean(cell_values(problem.grid, problem.hybrid_cost, resample(path, spacing))))


def comprehensive_score(eva: float, cartesian_length: float, chord: float,
                        weights: ScoreWeights = ScoreWeights()) -> float:
    """
    w_eva * Eva + w_length * cartesian_length / chord.

    (chord in m; below MIN_CHORD the length enters in m).
    """
    normalised = cartesian_length / chord if chord > MIN_CHORD else cartesian_length
    return float(weights.eva * eva + weights.length * normalised)


def min_clearance_in_motion(problem: PlanningProblem, dense, attitudes) -> float:
    """
    Return the smallest clearance (rad) over the rows of ``dense`` (N, n).

    Interpolated between cell centres, each row in the attitude layer of its base attitude
    (N,) rad (module doc; AttitudeStack.min_clearance).
    """
    stack = attitude_stack(problem)
    layers = stack.index(attitudes)
    return min(stack.min_clearance(k, dense[layers == k]) for k in np.unique(layers))


def path_metrics(problem: PlanningProblem, path, weights: ScoreWeights = ScoreWeights(), *,
                 start_pose=None, goal_point=None, complete: bool = True) -> PathMetrics:
    """
    Return PathMetrics of ``path`` (N, n) rad executed from base pose ``start_pose`` (3,).

    The start pose defaults to the maps' convention at path[0]; on a planning problem, with the end
    effector meant to reach ``goal_point`` (2,) m (module doc). complete=False leaves out the two
    slowest figures, for candidates compared by their score only: min_clearance nan,
    collides_in_motion False.
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    model = problem.model
    dense = densify(path, CHECK_STEP_CELLS * problem.grid.resolution)
    theta0 = float((problem.base_poses(path[0]) if start_pose is None else start_pose)[2])
    poses = base_poses_along(problem, dense, theta0)
    executed = executed_base_poses(problem, dense, theta0)
    effector = model.forward_kinematics(dense, executed).end_effector
    chord = float(np.linalg.norm(effector[-1] - effector[0]))
    disturbance = DisturbanceSummary.from_poses(poses)
    eva = path_eva(problem, path)
    cartesian = float(np.sum(np.linalg.norm(np.diff(effector, axis=0), axis=-1)))
    goal_error = (float('nan') if goal_point is None
                  else float(np.linalg.norm(effector[-1] - np.asarray(goal_point, dtype=float))))
    return PathMetrics(
        eva=eva,
        joint_length=float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=-1))),
        cartesian_length=cartesian,
        min_clearance=(min_clearance_in_motion(problem, dense, executed[:, 2]) if complete
                       else float('nan')),
        **asdict(disturbance),
        comprehensive_score=comprehensive_score(eva, cartesian, chord, weights),
        collides_in_motion=complete and collides_in_motion(problem, dense, theta0, executed),
        goal_error=goal_error,
        final_base_pose=tuple(float(v) for v in executed[-1]),
    )


def evaluate_path(scenario, path, maps=None, weights: ScoreWeights = ScoreWeights(), *,
                  goal_point=None) -> PathMetrics:
    """
    Return PathMetrics of a joint path (N, n) rad on a scenario.

    On its own maps, built once and cached, unless ``maps`` are given; executed from the maps'
    start-state convention; ``goal_point`` (2,) m gives goal_error.
    """
    return path_metrics(planning_problem(scenario, maps), path, weights, goal_point=goal_point)
