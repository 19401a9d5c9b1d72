# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
OMPL's planners behind ffsr's interface: judged by what the robot does, like every planner.

Each plan is executed here under momentum conservation (integrate_base_motion) and checked
densely against the polygons and at the goal point; the motion validator is exact where
OMPL's discrete one is not; the periodic joint's SO2 round trip is exact; a plan's pairings
share its solve time.
"""

from dataclasses import replace

from ffsr_core.cspace.collision import robot_collides
from ffsr_core.dynamics.base_motion import integrate_base_motion
from ffsr_core.planning.graph_search import PathCost
from ffsr_core.planning.interface import (DEFAULT_GOAL_TOLERANCE, plan, REGISTRY,
                                          SAMPLING_PLANNERS)
from ffsr_core.planning.ompl_planners import (_HybridObjective, _Space, _StraightMotion,
                                              DRAFT_FRACTION, OMPL_RRTCONNECT, OptimizingOptions)
from ffsr_core.planning.status import PlanStatus
from ffsr_core.problem import densify
from ffsr_core.problem.space import planning_problem
from ffsr_core.scenario import load_scenario
import numpy as np
from ompl import base as ob, geometric as og
import pytest


@pytest.fixture(scope='module')
def scenario():
    return load_scenario('default')


@pytest.mark.parametrize('name', SAMPLING_PLANNERS)
def test_a_sampling_plan_reaches_b_without_contact_under_the_real_base_motion(scenario, name):
    result = plan(scenario, name, start_branch=1, goal_branch=1, trajectory=True)
    assert result.succeeded, result.message
    problem = planning_problem(scenario)
    positions = densify(result.trajectory.positions, 0.002)
    motion = integrate_base_motion(problem.model, (np.arange(len(positions)), positions),
                                   result.start_base_pose)
    hits = robot_collides(problem.model, positions, motion.base_poses, problem.maps.polygons)
    assert not hits.any(), positions[hits][:3]
    end = problem.model.forward_kinematics(positions[-1], motion.base_poses[-1]).end_effector
    assert np.linalg.norm(end - np.asarray(scenario.goal.point)) <= DEFAULT_GOAL_TOLERANCE


def test_the_motion_validator_refuses_a_segment_that_clips_a_cell(scenario):
    """Both ends free, the straight segment through one obstructed cell: refused."""
    problem = planning_problem(scenario)
    grid = problem.grid
    free = np.ones(grid.shape, dtype=bool)
    free[100, 200] = False
    space = _Space(problem)
    info = ob.SpaceInformation(space.space)
    validator = _StraightMotion(info, space, free)
    centre = grid.angle_of(np.array([100, 200]))
    step = grid.resolution * np.array([1.0, 1.0])
    a, b = space.state(centre - 3 * step), space.state(centre + 3 * step)
    assert not validator.checkMotion(a, b)
    beside = grid.resolution * np.array([0.0, 1.5])   # the parallel segment one cell over
    assert validator.checkMotion(space.state(centre - 3 * step + beside),
                                 space.state(centre + 3 * step + beside))


def test_a_periodic_joint_round_trips_through_so2_and_a_seam_crossing_is_short(scenario):
    problem = planning_problem(scenario)
    grid, space = problem.grid, _Space(problem)
    assert grid.periodic.tolist() == [False, True]
    for q in ([0.3, grid.lower[1] + 1e-9], [2.0, grid.upper[1] - 1e-9], [1.0, 3.0]):
        assert space.joints(space.state(q)) == pytest.approx(q, abs=1e-12)
    wall = np.ones(grid.shape, dtype=bool)
    wall[:, grid.shape[1] // 2] = False   # obstructs the long way round joint 2 only
    validator = _StraightMotion(ob.SpaceInformation(space.space), space, wall)
    assert validator.checkMotion(space.state([1.0, grid.upper[1] - 0.05]),
                                 space.state([1.0, grid.lower[1] + 0.05]))


def test_a_bad_solve_time_is_an_invalid_request(scenario):
    result = plan(scenario, 'ompl_rrtconnect', time=-1.0)
    assert result.status is PlanStatus.INVALID_REQUEST
    assert 'time must be a number of seconds' in result.message


def test_the_hybrid_objective_prices_a_motion_as_the_hybrid_cost_does(scenario):
    """
    _HybridObjective's motion cost against hybrid_optimal's PathCost of the same segment.

    Short motions (a few cells, the ones RRT* weighs most) agree to the midpoint rules'
    difference; the length weight alone is the joint length exactly, the seam the short way.
    """
    problem = planning_problem(scenario)
    grid, space = problem.grid, _Space(problem)
    info = ob.SpaceInformation(space.space)
    exact = PathCost('hybrid', 1.0, 2.0)
    objective = _HybridObjective(info, space, problem.hybrid_cost, OptimizingOptions())
    rng = np.random.default_rng(3)
    for a in rng.uniform(grid.lower + 0.2, grid.upper - 0.2, (30, 2)):
        b = a + rng.uniform(-0.03, 0.03, 2)
        got = objective.motionCost(space.state(a), space.state(b)).value()
        want = float(exact.straight_costs(problem, a[None], b[None])[0])
        assert got == pytest.approx(want, rel=0.05)
    length_only = _HybridObjective(info, space, problem.hybrid_cost,
                                   OptimizingOptions(coupling_weight=0.0))
    a, b = [1.0, grid.upper[1] - 0.05], [1.3, grid.lower[1] + 0.05]
    assert length_only.motionCost(space.state(a), space.state(b)).value() == pytest.approx(
        np.hypot(0.3, 0.1), abs=1e-9)


def test_rrtstar_comes_near_the_exact_hybrid_optimum(scenario):
    """RRT* optimising hybrid_optimal's J (its default objective) ends within 3 % of the best."""
    problem = planning_problem(scenario)
    cost = PathCost('hybrid', 1.0, 2.0)
    optimum = plan(scenario, 'hybrid_optimal', start_branch=1, goal_branch=1)
    assert optimum.succeeded, optimum.message
    best = cost.path_cost(problem, optimum.path)
    result = plan(scenario, 'ompl_rrtstar', start_branch=1, goal_branch=1, time=1.0)
    assert result.succeeded, result.message
    assert best - 1e-9 <= cost.path_cost(problem, result.path) <= 1.03 * best
    assert plan(scenario, 'ompl_rrtstar', coupling_weight=-1.0).status \
        is PlanStatus.INVALID_REQUEST
    assert plan(scenario, 'ompl_rrtconnect', coupling_weight=1.0).status \
        is PlanStatus.INVALID_REQUEST


def test_a_plans_pairings_share_its_solve_time(scenario, monkeypatch):
    """Each pairing's solves get time / pairings: a request naming no branch costs one budget."""
    budgets = []

    class Recorded(og.RRTConnect):
        def solve(self, seconds):
            budgets.append(seconds)
            return super().solve(seconds)
    planner = replace(OMPL_RRTCONNECT, make=Recorded)
    monkeypatch.setitem(REGISTRY, OMPL_RRTCONNECT.name, planner)
    for branches, pairings in (({'start_branch': 1, 'goal_branch': 1}, 1), ({}, 4)):
        budgets.clear()
        result = plan(scenario, OMPL_RRTCONNECT.name, time=0.4, **branches)
        assert result.succeeded, result.message
        # A draft's first solve: DRAFT_FRACTION of its share; every solve within its share.
        share = 0.4 / pairings
        assert budgets and all(b <= share + 1e-12 for b in budgets), budgets
        assert any(b == pytest.approx(DRAFT_FRACTION * share) for b in budgets), budgets
