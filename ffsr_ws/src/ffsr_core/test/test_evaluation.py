# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Path evaluation: Eva, lengths, clearance, disturbance against the integrator, score.

And a plan's metrics are those of what it returns.
"""

from dataclasses import fields
from pathlib import Path
import re

from ffsr_core.cspace.collision import robot_collides
from ffsr_core.cspace.polygons import validate_polygons
from ffsr_core.dynamics.base_motion import integrate_base_motion
from ffsr_core.evaluation.metrics import evaluate_path, path_metrics, PathMetrics, ScoreWeights
from ffsr_core.planning.interface import plan
from ffsr_core.problem.paths import arc_length, cell_values, densify
from ffsr_core.problem.space import planning_problem
from ffsr_core.scenario import load_scenario
import numpy as np
import pytest

MESSAGE = Path(__file__).resolve().parents[2] / 'ffsr_msgs' / 'msg' / 'PathMetrics.msg'
PATH = np.array([[1.6, 1.3], [1.2, 1.8], [0.8, 1.6], [0.5, 1.35]])


@pytest.fixture(scope='module')
def scenario():
    return load_scenario('default')


@pytest.fixture(scope='module')
def metrics(scenario):
    return evaluate_path(scenario, PATH)


def test_fields_are_the_messages():
    names = re.findall(r'^(?:float64|bool)(?:\[\d+\])? (\w+)', MESSAGE.read_text(), re.MULTILINE)
    assert [f.name for f in fields(PathMetrics)] == names


def test_eva_is_the_arc_length_mean_of_the_hybrid_map(scenario, metrics):
    problem = planning_problem(scenario)
    # Rows bunched on one segment do not weigh it more: samples are equal in arc length.
    bunched = np.vstack((densify(PATH[:2], 0.001), PATH[2:]))
    assert evaluate_path(scenario, bunched).eva == pytest.approx(metrics.eva, abs=1e-3)
    # Inside a single cell Eva is that cell's value.
    centre = problem.grid.angle_of([100, 150])
    tiny = centre + np.array([[0.0, 0.0], [0.002, 0.001]])
    assert evaluate_path(scenario, tiny).eva == pytest.approx(
        float(cell_values(problem.grid, problem.maps.hybrid, centre)))
    # A cell obstructed at the maps' attitude counts with its overlay value at zero
    # clearance (finite: the turning base may really pass there).
    blocked = problem.grid.angle_of(np.argwhere(problem.maps.obstructed)[0])
    value = evaluate_path(scenario, blocked + np.array([[0.0, 0.0], [0.002, 0.001]])).eva
    assert np.isfinite(value) and value == pytest.approx(
        float(cell_values(problem.grid, problem.hybrid_cost, blocked)))
    assert 0.0 <= metrics.eva <= 1.0


def test_lengths_and_clearance(scenario, metrics):
    assert metrics.joint_length == pytest.approx(arc_length(PATH)[-1])
    fixed = scenario.with_base(mode='fixed')
    model = scenario.robot
    # Joint 1 alone on a fixed base: the end effector runs an arc of radius |p_e - p_1|.
    arc = np.array([[0.5, 2.0], [1.5, 2.0]])
    kin = model.forward_kinematics(arc[0], scenario.base_pose)
    radius = np.linalg.norm(kin.end_effector - kin.joint_positions[0])
    assert evaluate_path(fixed, arc).cartesian_length == pytest.approx(radius * 1.0, rel=1e-5)
    problem = planning_problem(scenario)
    start_clearance = problem.maps.clearance[tuple(problem.grid.index_of(PATH[0]))]
    assert 0.0 < metrics.min_clearance <= start_clearance + problem.grid.resolution.max()


def test_disturbance_matches_the_integrator(scenario, metrics):
    problem = planning_problem(scenario)
    dense = densify(PATH, 0.5 * problem.grid.resolution)
    # The base motion is timing-free: arc length serves as time.
    motion = integrate_base_motion(problem.model, (arc_length(dense), dense),
                                   problem.base_poses(dense[0]))
    # Relative tolerances: the quadrature and the integrator agree to ~1e-15 here, and a
    # sign or frame error would be off by the order of the value itself. The total
    # variation is summed over half-cell steps, the integrator's |theta0dot| continuously.
    assert metrics.final_attitude_change == pytest.approx(motion.final_attitude_change, rel=1e-7)
    assert metrics.peak_attitude_change == pytest.approx(motion.peak_attitude_change, rel=1e-7)
    assert metrics.total_attitude_variation == pytest.approx(motion.total_attitude_variation,
                                                             rel=1e-5)
    assert metrics.peak_base_displacement == pytest.approx(motion.peak_base_displacement, rel=1e-7)
    # The heavy base still turns noticeably (0.09 rad along this path), so the values
    # compared are far from 0 and a relative check means something.
    assert metrics.peak_attitude_change > 0.05 and metrics.peak_base_displacement > 0.02


def executed_motion(problem, path):
    """Return the base motion along a path, integrated here (timing-free: arc length as time)."""
    dense = densify(path, 0.5 * problem.grid.resolution)
    return dense, integrate_base_motion(problem.model, (arc_length(dense), dense),
                                        problem.base_poses(dense[0]))


def test_comprehensive_score(scenario, metrics):
    problem = planning_problem(scenario)
    dense, motion = executed_motion(problem, PATH)
    ends = problem.model.forward_kinematics(dense[[0, -1]], motion.base_poses[[0, -1]])
    chord = np.linalg.norm(np.diff(ends.end_effector, axis=0))
    w = ScoreWeights()
    assert metrics.comprehensive_score == pytest.approx(
        w.eva * metrics.eva + w.length * metrics.cartesian_length / chord)
    heavier = evaluate_path(scenario, PATH, weights=ScoreWeights(eva=1.0, length=0.0))
    assert heavier.comprehensive_score == pytest.approx(metrics.eva)


def test_goal_error_and_final_pose_are_those_of_the_executed_motion(scenario, metrics):
    problem = planning_problem(scenario)
    dense, motion = executed_motion(problem, PATH)
    np.testing.assert_allclose(metrics.final_base_pose, motion.base_poses[-1], atol=1e-9)
    end = problem.model.forward_kinematics(PATH[-1], motion.base_poses[-1]).end_effector
    goal = end + np.array([0.03, -0.04])
    assert evaluate_path(scenario, PATH, goal_point=goal).goal_error == pytest.approx(0.05)
    assert np.isnan(metrics.goal_error)  # no goal point given
    # The point the held-attitude map would predict is off by centimetres: the base turns.
    held = problem.model.forward_kinematics(PATH[-1], problem.base_poses(PATH[-1])).end_effector
    assert np.linalg.norm(held - end) > 0.1


def test_collision_under_the_real_base_motion_is_seen_where_the_map_cannot(scenario):
    """
    A small obstacle on the end effector's real route: free on the map, a collision in motion.

    The real route: the base turning as momentum conservation makes it. The obstacle is clear of
    every body at the map's base poses.
    """
    model, problem = scenario.robot, planning_problem(scenario)
    path = densify(PATH, 0.005)
    assert not evaluate_path(scenario, path).collides_in_motion
    motion = integrate_base_motion(model, (np.linspace(0.0, 1.0, len(path)), path),
                                   problem.base_poses(path[0]))
    real_route = model.forward_kinematics(path, motion.base_poses).end_effector
    planned_poses = problem.base_poses(path)
    probe_shape = np.array([[-0.01, -0.01], [0.01, -0.01], [0.0, 0.01]])
    probes = [real_route[k] + probe_shape for k in range(len(path) - 1, 0, -5)]
    clear_on_map = [p for p in probes if not robot_collides(
        model, path, planned_poses, validate_polygons([p])).any()]
    assert clear_on_map, 'the base turned too little to separate real and planned routes'
    moved = scenario.with_obstacles(list(scenario.obstacles) + [{'id': 'probe',
                                                                 'polygon': clear_on_map[0]}])
    assert evaluate_path(moved, path).collides_in_motion


@pytest.mark.parametrize('trajectory', [False, True], ids=['path', 'trajectory'])
def test_a_plan_reports_the_complete_metrics_of_what_it_returns(scenario, trajectory):
    """Pairings are compared by score alone; the chosen one's metrics are whole."""
    result = plan(scenario, 'shortest', trajectory=trajectory)
    assert result.succeeded, result.message
    executed = result.trajectory.positions if trajectory else result.path
    expected = path_metrics(planning_problem(scenario), executed,
                            start_pose=result.start_base_pose, goal_point=result.goal_point)
    assert np.isfinite(result.metrics.min_clearance) and result.metrics.min_clearance > 0
    for name in ('min_clearance', 'collides_in_motion', 'comprehensive_score', 'eva'):
        assert getattr(result.metrics, name) == pytest.approx(getattr(expected, name),
                                                              rel=1e-12), name
