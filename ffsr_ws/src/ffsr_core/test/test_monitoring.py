# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Replanning mid-execution: the forecast of what is left, plans from a reached state, hand-over.

Checked against independent integrations of the whole motion and brute-force contact tests.
"""

from __future__ import annotations

from ffsr_core import (Execution, Forecast, HANDOVER_TOLERANCE, integrate_base_motion,
                       load_scenario, plan, PlanStatus)
from ffsr_core.cspace import validate_polygons
from ffsr_core.cspace.collision import robot_collides_exhaustive
from ffsr_core.dynamics import DisturbanceSummary
import numpy as np
import pytest

SCENARIO = load_scenario('default')
ROBOT = SCENARIO.robot


@pytest.fixture(scope='module')
def first():
    """Return the scenario's A1 -> B1 plan (hybrid_optimal, timed) and its executed base motion."""
    result = plan(SCENARIO, 'hybrid_optimal', start_branch=1, goal_branch=1, trajectory=True)
    assert result.succeeded, result.message
    trajectory = result.trajectory
    motion = integrate_base_motion(ROBOT, (trajectory.times, trajectory.positions),
                                   result.start_base_pose)
    return result, motion


def square(centre, half: float, name: str):
    x, y = centre
    return {'id': name, 'polygon': [[x - half, y - half], [x + half, y - half],
                                    [x + half, y + half], [x - half, y + half]]}


def test_the_forecast_from_a_reached_state_is_the_rest_of_the_whole_motion(first):
    result, motion = first
    tr = result.trajectory
    t = 0.37 * tr.duration
    pose = motion.pose_at(t)
    forecast = Forecast(ROBOT, tr.times, tr.positions, t, pose)
    for s in (t, 0.5 * tr.duration, 0.9 * tr.duration, tr.duration):
        q, p = forecast.state_at(s)
        whole = motion.sample(np.array([s]))
        assert q == pytest.approx(whole.joint_positions[0], abs=1e-12)
        assert p == pytest.approx(whole.base_poses[0], abs=1e-10)
    times = forecast.check_times()
    assert times[0] == t and times[-1] == tr.duration
    q = forecast.motion.sample(times).joint_positions
    assert np.max(np.abs(np.diff(q, axis=0))) <= 0.005 + 1e-12


def test_the_first_contact_is_where_a_brute_force_dense_check_finds_it(first):
    result, motion = first
    tr = result.trajectory
    ahead = motion.sample(np.array([0.7 * tr.duration]))
    point = ROBOT.forward_kinematics(ahead.joint_positions[0], ahead.base_poses[0]).end_effector
    polygons = validate_polygons([*SCENARIO.obstacles, square(point, 0.1, 'drifting')])
    t = 0.2 * tr.duration
    forecast = Forecast(ROBOT, tr.times, tr.positions, t, motion.pose_at(t))
    contact = forecast.first_contact(polygons)
    assert contact is not None and contact.obstacles == ('drifting',)
    # Brute force on a grid of times four times finer than the forecast's check.
    dense = np.linspace(t, tr.duration, 4 * len(forecast.check_times()))
    sample = motion.sample(dense)
    hits = robot_collides_exhaustive(ROBOT, sample.joint_positions, sample.base_poses, polygons)
    first_hit = dense[np.argmax(hits)]
    assert hits.any() and abs(contact.time - first_hit) <= 2 * (dense[1] - dense[0]) + 0.05
    assert t < contact.time <= 0.7 * tr.duration + 1e-9
    assert robot_collides_exhaustive(ROBOT, contact.positions, contact.base_pose, polygons)
    # The scene's own obstacles: the plan is clear of them, from here to the end.
    assert forecast.first_contact(validate_polygons(SCENARIO.obstacles)) is None
    assert forecast.first_contact(polygons, until=0.5 * (t + contact.time)) is None


def test_a_replan_from_a_reached_state_starts_there_and_reaches_the_goal(first):
    result, motion = first
    tr = result.trajectory
    t = 0.4 * tr.duration
    q, pose = Forecast(ROBOT, tr.times, tr.positions, t, motion.pose_at(t)).state_at(t)
    replan = plan(SCENARIO, 'shortest', start=q, goal_branch=1, trajectory=True,
                  start_base_pose=pose)
    assert replan.succeeded, replan.message
    assert replan.start_base_pose == pytest.approx(pose, abs=0)
    # Executed independently from that state: the end effector at B.
    rest = integrate_base_motion(ROBOT, (replan.trajectory.times, replan.trajectory.positions),
                                 pose)
    end = ROBOT.forward_kinematics(rest.joint_positions[-1], rest.base_poses[-1]).end_effector
    assert np.linalg.norm(end - np.asarray(SCENARIO.goal.point)) <= 1e-3
    # The whole motion keeps the system CoM: a free base.
    assert ROBOT.system_com(rest.joint_positions[-1], rest.base_poses[-1]) == pytest.approx(
        ROBOT.system_com(tr.positions[0], result.start_base_pose), abs=1e-9)
    # A pose the maps do not describe, or one without start joints, is refused.
    moved = plan(SCENARIO, 'shortest', start=q, goal_branch=1,
                 start_base_pose=pose + np.array([0.01, 0.0, 0.0]))
    assert moved.status == PlanStatus.INVALID_REQUEST and 'system CoM' in moved.message
    pointed = plan(SCENARIO, 'shortest', goal_branch=1, start_base_pose=pose)
    assert pointed.status == PlanStatus.INVALID_REQUEST and 'joint angles' in pointed.message


def test_a_handed_over_execution_measures_the_whole_motion(first):
    result, motion = first
    tr = result.trajectory
    a = Execution(ROBOT, tr.times, tr.positions, tr.velocities, result.start_base_pose)
    at = 0.45 * tr.duration
    a.advance(at)
    q, pose = a.state_at(at)
    replan = plan(SCENARIO, 'shortest', start=q, goal_branch=1, trajectory=True,
                  start_base_pose=pose)
    r = replan.trajectory
    b = Execution(ROBOT, r.times, r.positions, r.velocities, replan.start_base_pose)
    assert b.handover_error(a, at) <= HANDOVER_TOLERANCE
    assert b.handover_error(a, 0.5 * at) > 1e-3
    b.continue_from(a)
    for step in np.linspace(0.0, r.duration, 7)[1:]:
        b.advance(step)
    # Independently: the poses of both pieces as one history from the first start.
    poses = np.vstack((motion.sample(np.linspace(0, at, 400)).base_poses,
                       integrate_base_motion(ROBOT, (r.times, r.positions), pose,
                                             times=np.linspace(0, r.duration, 400)).base_poses))
    whole = DisturbanceSummary.from_poses(poses)
    assert b.disturbance.final_attitude_change == pytest.approx(whole.final_attitude_change,
                                                                abs=1e-9)
    assert b.disturbance.peak_attitude_change == pytest.approx(whole.peak_attitude_change,
                                                               abs=1e-4)
    assert b.disturbance.peak_base_displacement == pytest.approx(whole.peak_base_displacement,
                                                                 abs=1e-4)
    assert b.origin_pose == pytest.approx(result.start_base_pose)
    with pytest.raises(ValueError, match='before it advances'):
        b.continue_from(a)
