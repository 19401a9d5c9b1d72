# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Draw every figure of ffsr_nodes.tools.figures from synthetic data (a script).

    python draw_all_figures.py OUT_DIR

Run by test_figures_mpl36 under the project venv and under a venv with Ubuntu 24.04's
matplotlib 3.6.3 and numpy 1.26 (scripts/mpl36_venv.sh), which has neither ROS nor
ffsr_core: figures.py is loaded from its file, and the robot is a planar stand-in with
RobotModel.forward_kinematics' interface. A matplotlib deprecation warning is an
error, so that the code keeps working with the newer releases too. Prints the
matplotlib version, then one line per figure written.
"""

import importlib.util
from pathlib import Path
import sys
import warnings

import matplotlib
from matplotlib import MatplotlibDeprecationWarning
import numpy as np

FIGURES = Path(__file__).resolve().parents[1] / 'ffsr_nodes' / 'tools' / 'figures.py'
LINKS = (1.5, 1.5)     # m, the default robot's arm
MOUNT = (0.0, 0.5)     # m, the arm's mount on the 1 m base, base frame
STEPS = 60


class Kinematics:
    """The fields of ffsr_core.robot.model.Kinematics the figures read."""

    def __init__(self, joint_positions, base_corners):
        self.joint_positions = joint_positions
        self.base_corners = base_corners

    @property
    def end_effector(self):
        return self.joint_positions[..., -1, :]


class PlanarRobot:
    """A two-link arm on a square 1 m base (RobotModel.forward_kinematics' interface)."""

    @staticmethod
    def forward_kinematics(q, base_pose):
        q = np.asarray(q, dtype=float)
        pose = np.broadcast_to(np.asarray(base_pose, dtype=float), q.shape[:-1] + (3,))
        theta = pose[..., 2]

        def rotate(angle, xy):
            c, s = np.cos(angle), np.sin(angle)
            return np.stack([c * xy[..., 0] - s * xy[..., 1],
                             s * xy[..., 0] + c * xy[..., 1]], axis=-1)

        origin = pose[..., None, :2]
        mount = rotate(theta[..., None], np.broadcast_to(MOUNT, theta.shape + (1, 2))) + origin
        phi1 = theta + q[..., 0]
        phi2 = phi1 + q[..., 1]
        elbow = mount[..., 0, :] + LINKS[0] * np.stack([np.cos(phi1), np.sin(phi1)], -1)
        tip = elbow + LINKS[1] * np.stack([np.cos(phi2), np.sin(phi2)], -1)
        corners = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
        corners = rotate(theta[..., None], np.broadcast_to(corners, theta.shape + (4, 2)))
        return Kinematics(np.stack([mount[..., 0, :], elbow, tip], axis=-2), corners + origin)


def load_figures():
    spec = importlib.util.spec_from_file_location('figures', FIGURES)
    module = importlib.util.module_from_spec(spec)
    sys.modules['figures'] = module     # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def runs(figures):
    """
    Five runs on two branches.

    executed (with a predicted attitude and a goal), one path drawn over another (as shortest under
    hybrid_optimal), a replan executed under its plan's label, and one not executed.
    """
    robot = PlanarRobot()
    made = []
    # The third: a replan of the second, executed too, under the same label and with fewer
    # samples (a scene whose obstacles moved).
    for i, (label, start, goal, steps) in enumerate([
            ('shortest A1->B1', (0.4, 0.5), (2.6, 5.9), STEPS),
            ('hybrid_optimal A1->B1', (0.4, 0.5), (2.6, 5.9), STEPS),
            ('hybrid_optimal A1->B1', (1.0, 2.0), (2.6, 5.9), STEPS // 2),
            ('liu_apf A2->B2', (2.2, 4.0), (0.9, 8.4), STEPS),
            ('min_disturbance A2->B2', (2.2, 4.0), (0.9, 8.4), STEPS)]):
        s = np.linspace(0.0, 1.0, steps)[:, None]
        path = np.asarray(start) + s * (np.asarray(goal) - start)
        theta = 0.05 * np.sin(np.pi * s[:, 0]) * (i + 1)
        base = np.stack([0.02 * s[:, 0], -0.01 * s[:, 0], theta], axis=1)
        tip = robot.forward_kinematics(path[-1], base[-1]).end_effector
        executed = i < 4
        made.append(figures.Run(
            label, path, *((4.0 * s[:, 0], path, base) if executed else ()),
            predicted_attitude=theta + 1e-4 * s[:, 0], goal=tip + 1e-4))
    return robot, made


def main(out: Path) -> int:
    warnings.simplefilter('error', MatplotlibDeprecationWarning)
    matplotlib.use('Agg')
    figures = load_figures()
    robot, made = runs(figures)
    print(f'matplotlib {matplotlib.__version__}, numpy {np.__version__}')
    lower, upper = np.array([0.0, 0.0]), np.array([np.pi, 2 * np.pi])
    x = np.linspace(0, np.pi, 40)[:, None]
    y = np.linspace(0, 2 * np.pi, 80)[None, :]
    raw = 0.1 + 0.3 * np.abs(np.sin(x) * np.cos(y))
    obstructed = (np.abs(x - 1.5) < 0.3) & (np.abs(y - 3.0) < 0.8)
    hybrid = np.where(obstructed, np.inf, raw / raw.max())
    obstacles = [np.array([[0.5, 2.5], [1.2, 2.5], [1.2, 3.2]]),
                 np.array([[-2.0, 1.0], [-1.4, 1.0], [-1.4, 1.8]])]
    ends = figures.branch_endpoints(made)
    assert sorted(ends) == ['A1', 'A2', 'B1', 'B2'], ends

    def layer(values):
        return figures.Layer(values, lower, upper)
    written = [
        figures.coupling_figure(layer(raw), out / 'coupling_map.png',
                                'joint_to_base_rotational, sigma_max', ends),
        figures.obstruction_figure(layer(obstructed), out / 'obstruction_map.png', ends),
        figures.hybrid_figure(layer(hybrid), made, (False, True), out / 'hybrid_map_paths.png'),
        figures.snapshot_figure(robot, made, obstacles, out / 'robot_snapshots.png'),
        figures.workspace_figure(robot, made, obstacles, out / 'workspace.png'),
        figures.attitude_figure(made, out / 'attitude_predicted_measured.png'),
        figures.goal_error_figure(robot, made, out / 'goal_error.png'),
        figures.joint_figure(made, out / 'joint_angles.png'),
        figures.base_figure(made, out / 'base_motion.png'),
        # A bag without an executed plan still gives every figure.
        figures.workspace_figure(robot, made[4:], obstacles, out / 'workspace_none.png'),
        figures.attitude_figure([], out / 'attitude_none.png'),
        figures.goal_error_figure(robot, made[4:], out / 'goal_error_none.png'),
    ]
    for path in written:
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main(Path(sys.argv[1])))
