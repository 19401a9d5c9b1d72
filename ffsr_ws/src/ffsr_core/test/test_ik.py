"""Inverse kinematics: closed form (both base modes), virtual manipulator, numerical
branches for three joints, branch numbering and range filtering."""

import numpy as np
import pytest

from ffsr_core.planning.ik import (FIXED, FREE_FLOATING, chain_end, ik_branches, virtual_chain,
                                   within_limits)


POSE = np.array([0.1, -0.2, 0.3])


def _end_effector(model, q, mode, com):
    """p_e of q with the base as the mode places it (fixed at POSE, or CoM kept)."""
    if mode == FIXED:
        pose = POSE
    else:
        pose = np.concatenate((model.base_position_for_com(q, POSE[2], com), [POSE[2]]))
    return model.forward_kinematics(q, pose).end_effector


@pytest.mark.parametrize("mode", (FIXED, FREE_FLOATING))
def test_every_branch_reaches_the_point(robot, mode):
    rng = np.random.default_rng(3)
    com = robot.system_com(np.full(robot.n_joints, 0.7), POSE)
    for _ in range(5):
        q_true = rng.uniform(-1.0, 1.0, robot.n_joints) + np.linspace(0.5, 1.5, robot.n_joints)
        point = _end_effector(robot, q_true, mode, com)
        branches = ik_branches(robot, point, POSE, mode, com)
        assert branches, "a point the arm reaches must have a branch"
        for q in branches.values():
            np.testing.assert_allclose(_end_effector(robot, q, mode, com), point, atol=1e-9)
            assert within_limits(robot, q)


def test_virtual_manipulator_is_the_free_floating_end_effector(robot):
    """p_e - r_g = (m0/M) R(theta0) b0 + sum V_k u(phi_k) for any q (derivation check)."""
    rng = np.random.default_rng(5)
    q = rng.uniform(-np.pi, np.pi, (20, robot.n_joints))
    theta0 = 0.4
    com = np.array([0.3, -0.1])
    origin, lengths = virtual_chain(robot, (0.0, 0.0, theta0), FREE_FLOATING, com)
    assert np.all(lengths > 0)
    r0 = robot.base_position_for_com(q, theta0, com)
    pose = np.concatenate((r0, np.full((20, 1), theta0)), axis=-1)
    np.testing.assert_allclose(chain_end(origin, lengths, theta0, q),
                               robot.forward_kinematics(q, pose).end_effector, atol=1e-12)


def test_two_link_branch_numbering(robot_presets):
    model = robot_presets["spart_2dof"]
    point = model.forward_kinematics(np.array([0.4, 1.1]), POSE).end_effector
    branches = ik_branches(model, point, POSE, FIXED)
    assert sorted(branches) == [1, 2]
    assert np.sin(branches[1][1]) > 0 > np.sin(branches[2][1])
    np.testing.assert_allclose(branches[1], [0.4, 1.1], atol=1e-12)


def test_branch_numbers_stay_when_one_is_out_of_range(robot_presets):
    """ffsr_default's joint 1 is limited to [0, pi]: near either end of its range only
    one elbow fits (the other's joint 1 would pass the limit), and it keeps its number."""
    model = robot_presets["ffsr_default"]
    for q, number in (([3.0, 0.5], 1), ([0.1, 2 * np.pi - 0.5], 2)):
        point = model.forward_kinematics(np.array(q), POSE).end_effector
        branches = ik_branches(model, point, POSE, FIXED)
        assert list(branches) == [number]
        np.testing.assert_allclose(branches[number], q, atol=1e-9)


def test_unreachable_point_has_no_branch(robot):
    far = np.array([10.0 * robot.reach, 0.0])
    assert ik_branches(robot, far, POSE, FIXED) == {}
    assert ik_branches(robot, far, POSE, FREE_FLOATING, com=(0.0, 0.0)) == {}


def test_three_joints_one_branch_per_elbow_pattern(robot_presets):
    model = robot_presets["three_joint_payload"]
    point = model.forward_kinematics(np.array([0.3, 0.8, 0.6]), POSE).end_effector
    branches = ik_branches(model, point, POSE, FIXED)
    assert 1 in branches and set(branches) <= {1, 2, 3, 4}
    patterns = [(1, 1), (1, -1), (-1, 1), (-1, -1)]
    for number, q in branches.items():
        assert tuple(np.where(np.sin(q[1:]) >= 0, 1, -1)) == patterns[number - 1]


def test_free_floating_needs_the_system_com(robot):
    with pytest.raises(ValueError, match="CoM"):
        ik_branches(robot, (0.5, 0.5), POSE, FREE_FLOATING)
    with pytest.raises(ValueError, match="base mode"):
        ik_branches(robot, (0.5, 0.5), POSE, "wobbly")
