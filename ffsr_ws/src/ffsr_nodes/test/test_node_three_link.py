# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
A 3-link robot through the nodes over DDS: map server -> planner -> simulator.

Every node runs the three_link scenario (robot ffsr_3link, 63 x 126 x 126 cells of 0.05 rad). The
map server publishes the 3-D layers (CSpaceLayers) and their joints-1-2 slice as OccupancyGrids;
the planner plans on the layers, the simulator executes the plan. Checked here independently: the
slice is the layers' cells at the start configuration's joint-3 cell; the trajectory, integrated
here from its start state (ffsr_core.integrate_base_motion) and put through forward kinematics,
ends on the goal point B, free of the obstacles, as the simulator measured.
"""

from __future__ import annotations

from ffsr_core import (DEFAULT_GOAL_TOLERANCE, integrate_base_motion, load_robot, load_scenario,
                       slice_cut)
from ffsr_msgs.msg import PlanEndpoint
from ffsr_msgs.srv import PlanPath
from ffsr_nodes import qos
from ffsr_nodes.conversions import joint_names, trajectory_samples
from node_suite import (assert_measured_matches_prediction, collides_densely, new_maps, NODES,
                        predicted_motion, running_suite, wait_until)
import numpy as np
import pytest

SCENARIO = load_scenario('three_link')
ROBOT = SCENARIO.robot
# Every node on the 3-link scenario (its own parameter section wins over the file's /**).
PARAMS = {name: {'scenario': 'three_link'} for name in NODES}
PARAMS['simulator']['time_scale'] = 50.0


@pytest.fixture(scope='module')
def three_link_suite(ros_domain_id, tmp_path_factory):
    """Yield the four nodes on the three_link scenario."""
    with running_suite(ros_domain_id, tmp_path_factory.mktemp('three_link'), PARAMS) as s:
        yield s


def test_the_map_server_publishes_3d_layers_and_their_slice(three_link_suite):
    client = three_link_suite.client
    assert wait_until(lambda: client.latest(qos.MAP_CSPACE) is not None, 30)
    info, layers = client.latest(qos.MAP_INFO), client.latest(qos.MAP_CSPACE)
    assert list(layers.shape) == [63, 126, 126] and info.robot == 'ffsr_3link'
    grid = SCENARIO.grid
    cut = slice_cut(grid, SCENARIO.reference_configuration())
    assert list(info.slice_joints) == pytest.approx(cut.tolist(), abs=1e-12)
    obstructed = np.frombuffer(layers.obstructed, dtype=np.uint8).reshape(tuple(layers.shape))
    k = int(np.floor((cut[0] - grid.lower[2]) / grid.resolution[2]))
    grid_msg = client.latest(qos.MAP_LAYERS['obstruction'])
    assert (grid_msg.info.width, grid_msg.info.height) == (63, 126)
    plane = np.frombuffer(grid_msg.data, dtype=np.int8).reshape(126, 63).T
    np.testing.assert_array_equal(plane == 100, obstructed[:, :, k].astype(bool))
    assert obstructed[:, :, k].any() and not obstructed[:, :, k].all()


def test_a_plan_for_three_joints_is_executed_to_the_goal(three_link_suite):
    client = three_link_suite.client
    # One pairing, A1 -> B1 (all 3 x 4 pairings of the arm's branches take ~20 s here).
    branch = PlanEndpoint(kind=PlanEndpoint.SCENARIO, branch=1)
    answer = client.plan('shortest', branch, branch, timeout=120.0)
    assert answer.error_code == PlanPath.Response.NONE, answer.error_msg
    assert (answer.start_branch, answer.goal_branch) == (1, 1)
    assert list(answer.trajectory.joint_names) == joint_names(3)
    times, positions, _ = trajectory_samples(answer.trajectory, 3)
    # Independently of planner and simulator: the base motion integrated here from the
    # plan's start state, the end effector by forward kinematics at the last point.
    motion = integrate_base_motion(ROBOT, (times, positions), answer.start_base_pose)
    end = ROBOT.forward_kinematics(positions[-1], motion.base_poses[-1]).end_effector
    goal = np.array(SCENARIO.goal.point)
    assert np.linalg.norm(end - goal) <= DEFAULT_GOAL_TOLERANCE
    assert not collides_densely(answer.trajectory, SCENARIO.obstacles, answer.start_base_pose,
                                model=ROBOT)
    # The base really turns on the way: uncorrected goal joints would miss B.
    assert abs(motion.base_poses[-1][2] - answer.start_base_pose[2]) > 0.01
    measured = client.final_disturbance(answer.plan_id, timeout=120.0)
    assert measured.complete and not measured.collided
    assert measured.goal_error <= DEFAULT_GOAL_TOLERANCE
    predicted = predicted_motion(answer.trajectory, answer.start_base_pose, ROBOT)
    assert list(measured.base_pose) == pytest.approx(list(predicted.base_poses[-1]), abs=1e-6)
    assert list(measured.base_pose) == pytest.approx(list(motion.base_poses[-1]), abs=1e-6)
    three_link_suite.assert_alive()


def test_the_nodes_follow_the_map_servers_robot_to_another_joint_count(three_link_suite):
    """
    The map server switched to the 2-joint default arm: planner and simulator follow MapInfo.

    A plan of two joints is executed by the simulator as ffsr_default (its measured motion is the
    one ffsr_core predicts for that robot); the planner's new maps are 2-D.
    """
    client, simulator = three_link_suite.client, three_link_suite.procs['simulator']
    two = load_robot('ffsr_default')
    map_id = client.latest(qos.MAP_INFO).map_id
    [result] = client.set_parameters('map_server', robot='ffsr_default')
    assert result.successful, result.reason
    info = new_maps(three_link_suite, map_id, timeout=60.0)
    assert info.robot == 'ffsr_default' and len(info.resolution) == 2
    assert list(info.slice_joints) == []
    simulator.wait_for_log(r'executing robot ffsr_default from now on', 30)
    assert wait_until(lambda: client.latest(qos.MAP_CSPACE).map_id == info.map_id, 30)
    assert len(client.latest(qos.MAP_CSPACE).shape) == 2
    branch = PlanEndpoint(kind=PlanEndpoint.SCENARIO, branch=1)
    answer = client.plan('shortest', branch, branch, timeout=120.0)
    assert answer.error_code == PlanPath.Response.NONE, answer.error_msg
    assert list(answer.trajectory.joint_names) == joint_names(2)
    measured = client.final_disturbance(answer.plan_id, timeout=120.0)
    assert measured.complete and measured.goal_error <= DEFAULT_GOAL_TOLERANCE
    assert_measured_matches_prediction(measured, answer.trajectory, answer.start_base_pose, two)
    three_link_suite.assert_alive()
