# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Plan with every planner over DDS, execute on the simulator, compare with ffsr_core.

The four nodes run as separate processes from their installed executables (node_suite).
For each planner: the answer is a timed JointTrajectory within the joint limits, the
robot touches no obstacle anywhere along it with the base where the free-floating
motion really takes it (dense check), the simulator executes it from the plan's start
state (start_base_pose), and its measured base disturbance matches ffsr_core's offline
prediction (node_suite's tolerances). The goal point is reached under the real base
motion: as the simulator measures it, and by an integration of the returned trajectory
done here, independently of the planner's own prediction. The planning action
(ComputePlan) answers what the service does, with feedback, and ends TIMEOUT past its
budget and CANCELED when cancelled, the planner going on. The simulator's execution
action (ExecutePlan) returns what it measured, is preempted by whatever arrives next, and
stops where it is when cancelled.
"""

import math
import re
import xml.etree.ElementTree as ET

from action_msgs.msg import GoalStatus
from builtin_interfaces.msg import Duration
from ffsr_core import (ATTITUDE_TOLERANCE, base_poses, build_maps, DEFAULT_GOAL_TOLERANCE,
                       integrate_base_motion, PLANNERS, robot_urdf)
from ffsr_msgs.action import ExecutePlan
from ffsr_msgs.msg import Plan, PlanEndpoint
from ffsr_msgs.srv import PlanPath
from ffsr_nodes import qos
from ffsr_nodes.conversions import (duration_msg, joint_names, maps_from_grids, scenario_on_maps,
                                    trajectory_samples)
from geometry_msgs.msg import Point
from node_suite import (assert_measured_matches_prediction,  # noqa: F401  (suite is a fixture)
                        collides_densely, joints, long_trajectory, LONG_TRAJECTORY_S, ROBOT,
                        SCENARIO, suite, wait_until)
import numpy as np
import pytest
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

VELOCITY_LIMIT, ACCELERATION_LIMIT = 0.5, 1.0   # the planner's defaults, rad/s and rad/s^2
# How closely the simulator's final base pose repeats the plan's predicted one, rad and m.
FINAL_POSE_TOLERANCE = 1e-4


def scenario_endpoints(start_branch: int, goal_branch: int) -> dict:
    """plan() keyword arguments: the scenario's start A and goal B on the given branches."""
    return {'start': PlanEndpoint(kind=PlanEndpoint.SCENARIO, branch=start_branch),
            'goal': PlanEndpoint(kind=PlanEndpoint.SCENARIO, branch=goal_branch)}


def published_plan(client, plan_id: str):
    """Return the Plan message of ``plan_id`` on /ffsr/plan (bounded wait)."""
    msg = wait_until(lambda: next((p for p in client.received(qos.PLAN)
                                   if p.plan_id == plan_id), None), 10)
    assert msg is not None, f'{plan_id} was not published on {qos.PLAN}'
    return msg


def assert_reaches_goal(answer, measured):
    """
    Assert that the plan ends at the scenario's goal point B under the real base motion.

    The simulator's measurement (final BaseDisturbance) and an integration of the returned
    trajectory from its start state, done here, both within DEFAULT_GOAL_TOLERANCE; the measured
    final base pose is the one the response predicted.
    """
    goal = np.array(SCENARIO.goal.point)
    assert [answer.goal_point.x, answer.goal_point.y] == pytest.approx(goal, abs=1e-12)
    assert measured.complete and measured.goal_error <= DEFAULT_GOAL_TOLERANCE
    assert list(measured.base_pose) == pytest.approx(list(answer.metrics.final_base_pose),
                                                     abs=FINAL_POSE_TOLERANCE)
    times, positions, _ = trajectory_samples(answer.trajectory, ROBOT.n_joints)
    motion = integrate_base_motion(ROBOT, (times, positions), answer.start_base_pose)
    end = ROBOT.forward_kinematics(positions[-1], motion.base_poses[-1]).end_effector
    assert np.linalg.norm(end - goal) <= DEFAULT_GOAL_TOLERANCE


@pytest.mark.parametrize('planner', PLANNERS)
def test_plan_execute_and_measure(suite, planner):  # noqa: F811
    client = suite.client
    answer = client.plan(planner)
    assert answer.error_code == PlanPath.Response.NONE, answer.error_msg
    assert answer.planner == planner and answer.plan_id
    assert answer.start_branch >= 1 and answer.goal_branch >= 1   # the scenario's points
    trajectory = answer.trajectory
    assert list(trajectory.joint_names) == joint_names(ROBOT.n_joints)
    times, positions, velocities = trajectory_samples(trajectory, ROBOT.n_joints)
    accelerations = np.array([p.accelerations for p in trajectory.points])
    assert velocities[0] == pytest.approx(0.0) and velocities[-1] == pytest.approx(0.0)
    assert np.abs(velocities).max() <= VELOCITY_LIMIT + 1e-9
    assert np.abs(accelerations).max() <= ACCELERATION_LIMIT + 1e-6
    assert answer.planning_time.sec + answer.planning_time.nanosec > 0
    assert 0.0 < answer.metrics.eva < 1.0 and answer.metrics.joint_length > 0

    # Collision free along the real free-floating motion. (Not necessarily on the
    # published obstruction layer: it holds the start attitude only, and the planners
    # keep the path free at the attitude the base really has along it.)
    assert not collides_densely(trajectory, SCENARIO.obstacles, answer.start_base_pose)

    # The same plan, with its start state and goal, was published latched, and the
    # simulator executed it from that start state to the goal point.
    published = published_plan(client, answer.plan_id)
    assert list(published.start_base_pose) == list(answer.start_base_pose)
    assert published.goal_point == answer.goal_point and published.metrics == answer.metrics
    measured = client.final_disturbance(answer.plan_id)
    assert not measured.collided and list(measured.collided_obstacles) == []
    assert_measured_matches_prediction(measured, trajectory, answer.start_base_pose)
    assert_reaches_goal(answer, measured)


def test_each_plan_runs_from_its_own_start_state(suite):  # noqa: F811
    """
    A2->B2 starts with the base elsewhere than the scenario's base pose.

    The scenario's base pose is the maps' convention at the reference configuration (A1).
    The simulator executes the plan from its start_base_pose and reaches B.
    """
    client = suite.client
    answer = client.plan('shortest', **scenario_endpoints(2, 2))
    assert answer.error_code == PlanPath.Response.NONE, answer.error_msg
    assert (answer.start_branch, answer.goal_branch) == (2, 2)
    assert np.max(np.abs(np.subtract(answer.start_base_pose, SCENARIO.base_pose))) > 1e-3
    measured = client.final_disturbance(answer.plan_id)
    assert_measured_matches_prediction(measured, answer.trajectory, answer.start_base_pose)
    assert_reaches_goal(answer, measured)


def test_attitude_restoring_ends_at_the_start_attitude(suite):  # noqa: F811
    """
    attitude_restoring (A1->B1) reaches B with the base's attitude.

    As the simulator measures it, back at the start's; its Plan carries that goal attitude.
    """
    client = suite.client
    answer = client.plan('attitude_restoring', **scenario_endpoints(1, 1))
    assert answer.error_code == PlanPath.Response.NONE, answer.error_msg
    start_attitude = answer.start_base_pose[2]
    published = published_plan(client, answer.plan_id)
    assert published.has_goal_base_attitude
    assert published.goal_base_attitude == pytest.approx(start_attitude, abs=1e-12)
    measured = client.final_disturbance(answer.plan_id)
    assert abs(measured.base_pose[2] - start_attitude) <= ATTITUDE_TOLERANCE
    assert not measured.collided
    assert_reaches_goal(answer, measured)


def test_direct_trajectory_execution(suite):  # noqa: F811
    """
    A trajectory sent on /ffsr/execute_trajectory runs too.

    The simulator streams joint states, odometry (world -> base) and markers while it does.
    """
    client = suite.client
    before = {t: len(client.received(t)) for t in (qos.JOINT_STATES, qos.BASE_ODOM, qos.MARKERS)}
    reference = SCENARIO.reference_configuration()
    q0 = reference + [0.3, -0.2]
    msg = JointTrajectory(joint_names=['joint_2', 'joint_1'])   # any order, by name
    for k, t in enumerate(np.linspace(0.0, 2.0, 21)):
        q = q0 + [-0.2 * t, 0.1 * t]
        msg.points.append(JointTrajectoryPoint(positions=[q[1], q[0]], velocities=[0.1, -0.2],
                                               time_from_start=duration_msg(t)))
    client.execute_trajectory(msg)
    measured = client.final_disturbance('')
    assert not measured.collided
    assert abs(measured.final_attitude_change) > 1e-3      # the arm's motion turned the base
    # From where the maps put the free base at the first point (the system CoM of the
    # scenario's start, its attitude), with no goal to measure.
    start = base_poses(ROBOT, q0, 'free_floating', SCENARIO.base_pose, reference)
    assert np.max(np.abs(start - SCENARIO.base_pose)) > 1e-3
    assert_measured_matches_prediction(measured, msg, start)
    assert math.isnan(measured.goal_error)
    for topic, count in before.items():
        assert len(client.received(topic)) > count, topic
    odom = client.latest(qos.BASE_ODOM)
    assert (odom.header.frame_id, odom.child_frame_id) == ('world', 'base')
    theta = 2.0 * math.atan2(odom.pose.pose.orientation.z, odom.pose.pose.orientation.w)
    assert theta == pytest.approx(start[2] + measured.final_attitude_change, abs=1e-9)
    assert [odom.pose.pose.position.x, odom.pose.pose.position.y, theta] == pytest.approx(
        list(measured.base_pose), abs=1e-9)
    state = client.latest(qos.JOINT_STATES)
    assert list(state.name) == ['joint_1', 'joint_2']
    assert list(state.position) == pytest.approx(list(q0 + [-0.4, 0.2]), abs=1e-9)


def test_service_introspection_and_parameters(suite):  # noqa: F811
    """
    The planning service publishes its events (ros2 bag record --all-services).

    And every node parameter has a description, numeric ones a range.
    """
    node = suite.client.node
    assert wait_until(lambda: node.get_publishers_info_by_topic(
        qos.PLAN_PATH + '/_service_event'), 10)
    for name in suite.procs:
        descriptors = suite.client.describe_parameters(name)
        own = [d for d in descriptors
               if d.name not in ('use_sim_time', 'start_type_description_service')]
        assert own, name
        for d in own:
            assert d.description, f'{name}.{d.name} has no description'
            if d.type in (2, 3):   # PARAMETER_INTEGER, PARAMETER_DOUBLE
                assert d.integer_range or d.floating_point_range, f'{name}.{d.name} has no range'


@pytest.mark.parametrize('planner', ['shortest', 'liu_apf'])
def test_start_equal_to_goal_is_executed(suite, planner):  # noqa: F811
    """
    ``start == goal``: a success with a trajectory the simulator accepts and executes.

    It refused the one-point trajectory this used to be; the base does not move at all.
    """
    client = suite.client
    q = list(SCENARIO.reference_configuration())
    answer = client.plan(planner, start=joints(*q), goal=joints(*q))
    assert answer.error_code == PlanPath.Response.NONE, answer.error_msg
    assert len(answer.trajectory.points) >= 2
    measured = client.final_disturbance(answer.plan_id)
    assert measured.complete and not measured.collided
    assert measured.peak_attitude_change == 0.0 and measured.goal_error <= 1e-12


def test_the_simulator_publishes_the_robots_urdf(suite):  # noqa: F811
    """
    /robot_description (latched) is the URDF of the robot the simulator executes.

    joint_1..joint_n, the names of /ffsr/joint_states, on a chain from base.
    """
    client = suite.client
    msg = wait_until(lambda: client.latest(qos.ROBOT_DESCRIPTION), 30.0)
    assert msg is not None, f'nothing on {qos.ROBOT_DESCRIPTION}'
    assert msg.data == robot_urdf(ROBOT)
    root = ET.fromstring(msg.data)
    moving = [j.get('name') for j in root.iter('joint') if j.get('type') != 'fixed']
    assert moving == joint_names(ROBOT.n_joints)


# ------------------------------------------------------------ the planning action
def test_the_planning_action_answers_what_the_service_does(suite):  # noqa: F811
    """A ComputePlan goal: SUCCEEDED, the service's trajectory, feedback on every stage."""
    client = suite.client
    status, result, feedback = client.compute_plan(planner='shortest')
    assert status == GoalStatus.STATUS_SUCCEEDED, result.error_msg
    assert result.error_code == PlanPath.Response.NONE and result.plan_id
    published = published_plan(client, result.plan_id)
    assert published.trajectory == result.trajectory
    answer = client.plan('shortest')
    assert answer.error_code == PlanPath.Response.NONE, answer.error_msg
    times, positions, _ = trajectory_samples(result.trajectory, ROBOT.n_joints)
    expected_times, expected, _ = trajectory_samples(answer.trajectory, ROBOT.n_joints)
    np.testing.assert_array_equal(positions, expected)
    np.testing.assert_array_equal(times, expected_times)
    # Feedback is a volatile topic: under load its first messages can go before the
    # client's subscription matched, and the last can come after the result. Every stage
    # that arrives (at least one, in a bounded wait) is one the planner goes through.
    assert wait_until(lambda: feedback, 10), 'no feedback arrived'
    stages = [f.stage for f in feedback]
    known = re.compile(r'waiting for the planner|planning branches \d->\d|correcting the goal '
                       r'of branches \d->\d for the final base attitude|shortest: (searching '
                       r'the grid|shortcutting the path|refining the path)|timing the trajectory')
    assert all(known.fullmatch(stage) for stage in stages), stages


def test_a_goal_whose_budget_runs_out_is_aborted_with_timeout(suite):  # noqa: F811
    status, result, _ = suite.client.compute_plan(planner='min_disturbance',
                                                  time_budget=Duration(nanosec=1))
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == PlanPath.Response.TIMEOUT, result.error_msg
    assert 'time budget of 1e-09 s ran out' in result.error_msg
    assert not result.trajectory.points and not result.plan_id


def test_a_goal_waits_for_the_maps_it_names_within_its_session(suite):  # noqa: F811
    """
    min_map_id of the planner's own map session: waited for (past the budget: TIMEOUT).

    Of another session (a restarted map server counts from 1 again): the maps it has serve.
    """
    client = suite.client
    info = client.latest(qos.MAP_INFO)
    status, result, _ = client.compute_plan(
        planner='shortest', min_map_id=info.map_id + 1000, min_map_session_id=info.session_id,
        time_budget=Duration(sec=1))
    assert result.error_code == PlanPath.Response.TIMEOUT, result.error_msg
    assert f'waiting for maps #{info.map_id + 1000}' in result.error_msg
    status, result, _ = client.compute_plan(
        planner='shortest', min_map_id=info.map_id + 1000, min_map_session_id='another',
        time_budget=Duration(sec=30))
    assert result.error_code == PlanPath.Response.NONE, result.error_msg
    assert (result.map_session_id, result.map_id) == (info.session_id, info.map_id)


def test_a_negative_budget_is_an_invalid_request(suite):  # noqa: F811
    status, result, _ = suite.client.compute_plan(time_budget=Duration(sec=-1))
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == PlanPath.Response.INVALID_REQUEST
    assert 'time_budget must be >= 0 s' in result.error_msg
    assert result.start_branch == -1 and result.goal_branch == -1


def test_a_cancelled_goal_ends_canceled_and_the_planner_goes_on(suite):  # noqa: F811
    """
    Cancelled at its first feedback, the goal stops at the next stage boundary.

    attitude_restoring plans for about a second after that, far longer than a cancel
    request travels; should one still come too late under load, the goal is sent again
    (up to three times).
    """
    client = suite.client
    for _ in range(3):
        status, result, _ = client.compute_plan(planner='attitude_restoring',
                                                cancel_at='planning branches')
        if status != GoalStatus.STATUS_SUCCEEDED:
            break
    assert status == GoalStatus.STATUS_CANCELED, (result.error_code, result.error_msg)
    assert result.error_code == PlanPath.Response.CANCELED
    assert result.error_msg.startswith('cancelled while ') and not result.trajectory.points
    assert client.plan('shortest').error_code == PlanPath.Response.NONE


# ----------------------------------------------------------- the execution action
def execute(client, plan, **kwargs):
    return client.send_goal(client.execute_client, ExecutePlan.Goal(plan=plan), **kwargs)


def test_an_execution_goal_returns_what_the_simulator_measured(suite):  # noqa: F811
    client = suite.client
    answer = client.plan('hybrid_optimal')
    assert answer.error_code == PlanPath.Response.NONE, answer.error_msg
    plan = published_plan(client, answer.plan_id)
    plan.plan_id = f'{answer.plan_id}_again'   # its own run: the published one may still go
    status, result, feedback = execute(client, plan)
    feedback = list(feedback)   # as it was when the result came
    assert status == GoalStatus.STATUS_SUCCEEDED, result.error_string
    assert result.error_code == ExecutePlan.Result.SUCCESSFUL
    measured = result.disturbance
    assert measured.plan_id == plan.plan_id and measured.complete and not measured.collided
    assert measured.goal_error <= DEFAULT_GOAL_TOLERANCE
    assert_measured_matches_prediction(measured, plan.trajectory, plan.start_base_pose)
    progress = [f.progress for f in feedback]
    assert progress and progress == sorted(progress) and 0.0 < progress[-1] <= 1.0
    times, positions, _ = trajectory_samples(plan.trajectory, ROBOT.n_joints)
    assert list(feedback[-1].positions) == pytest.approx(
        [np.interp(progress[-1] * times[-1], times, positions[:, k]) for k in range(2)],
        abs=1e-9)


def long_plan(plan_id: str) -> Plan:
    """Return a Plan of long_trajectory from the scenario's base pose, without a goal point."""
    return Plan(plan_id=plan_id, trajectory=long_trajectory(),
                start_base_pose=list(SCENARIO.base_pose),
                goal_point=Point(x=math.nan, y=math.nan))


def test_a_trajectory_sent_meanwhile_preempts_a_goal(suite):  # noqa: F811
    client = suite.client

    def preempt(feedback):
        assert wait_until(lambda: feedback, 30), 'the goal never started'
        client.execute_trajectory(JointTrajectory(
            joint_names=joint_names(2), points=long_trajectory().points[:1] + [
                JointTrajectoryPoint(positions=[0.61, 1.91], time_from_start=duration_msg(1.0))]))
    status, result, _ = execute(client, long_plan('long'), sent=preempt)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ExecutePlan.Result.PREEMPTED
    assert result.error_string == 'preempted by a direct trajectory'
    assert not result.disturbance.complete and result.disturbance.elapsed < LONG_TRAJECTORY_S
    assert math.isnan(result.disturbance.goal_error)
    assert client.final_disturbance('').complete   # the preempting trajectory ran to its end


def test_a_cancelled_goal_stops_where_it_is(suite):  # noqa: F811
    status, result, feedback = execute(suite.client, long_plan('cancelled'),
                                       cancel_when=lambda seen: len(seen) >= 2)
    assert status == GoalStatus.STATUS_CANCELED
    assert result.error_code == ExecutePlan.Result.CANCELED
    assert not result.disturbance.complete
    assert feedback[-1].progress < 1.0


def test_a_goal_of_one_point_is_refused(suite):  # noqa: F811
    plan = long_plan('short')
    plan.trajectory.points = plan.trajectory.points[:1]
    status, result, _ = execute(suite.client, plan)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ExecutePlan.Result.INVALID_GOAL
    assert 'at least 2 points' in result.error_string


def test_the_planner_gets_the_layers_as_built_not_quantised(suite):  # noqa: F811
    """
    /ffsr/map/layers carries the map server's layers in float32, n-dimensional.

    Equal to an offline build with the published options to float32 rounding, where the
    OccupancyGrid layers (for RViz) hold the coupling to 1/100 only.
    """
    client = suite.client
    exact = client.maps()
    offline = build_maps(scenario_on_maps(SCENARIO, ROBOT, exact))
    assert np.array_equal(exact.obstructed, offline.obstructed)
    assert np.array_equal(exact.coupling, offline.coupling.astype(np.float32))
    free = ~offline.obstructed
    assert np.array_equal(exact.hybrid[free], offline.hybrid[free].astype(np.float32))
    assert np.isinf(exact.hybrid[~free]).all()
    grids = maps_from_grids(client.latest(qos.MAP_INFO),
                            {k: client.latest(t) for k, t in qos.MAP_LAYERS.items()})
    quantised = np.abs(grids.coupling - exact.coupling)
    assert 1e-3 < quantised.max() <= 0.005 + 1e-6   # what the planner no longer plans on
