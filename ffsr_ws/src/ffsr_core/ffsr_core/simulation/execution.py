# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Executing a joint trajectory on the free-floating robot, a chunk of time at a time.

What the simulator node does between two of its steps, without ROS: the joints follow
the trajectory's points, linearly in between (as the offline prediction assumes); the
base starts at a given pose from rest (zero momentum) and moves by momentum
conservation. Nothing that happens during the execution changes that motion (no
thrusters, no feedback, contacts are reported, not simulated), so it is integrated once,
over the whole trajectory, when the Execution is made (integrate_base_motion, a few ms
for a minute of trajectory), and each step only samples it at every trajectory point
on the way and at its end: executing in many small chunks ends exactly where one
integration over the whole trajectory does. The robot is checked against the obstacles
(which may move between steps) at every one of those samples with the base where it
actually is (robot_collides); the disturbance summary is kept up to date.
"""

from __future__ import annotations

from ffsr_core.cspace import robot_collides
from ffsr_core.dynamics import DisturbanceSummary, integrate_base_motion
import numpy as np

# How far (rad for joints, m and rad for the base pose) a trajectory that continues another
# may start from that one's state at the hand-over (Execution.continue_from).
HANDOVER_TOLERANCE = 1e-6


class Execution:
    """
    One trajectory being executed.

    model: RobotModel; times (T,) s from 0, strictly increasing; positions (T, n) rad;
    velocities (T, n) rad/s; base_pose (3,): (x0, y0, theta0) at the first point, base
    CoM (m) and attitude (rad), inertial frame; goal_point: optional (2,) end-effector
    target, m, inertial frame (for :attr:`goal_error`).

    State after each :meth:`advance`: t (s), q (n,), qdot (n,), pose (3,), disturbance
    (DisturbanceSummary since the start), collided (ids of every obstacle touched so
    far), in_contact (touching one at t). motion: the BaseMotion of the whole
    trajectory, integrated here. origin_pose (3,): the pose the disturbance counts from,
    this trajectory's first unless it continues another (:meth:`continue_from`).
    """

    def __init__(self, model, times, positions, velocities, base_pose, goal_point=None):
        self.model = model
        self.times = np.asarray(times, dtype=float)
        self.positions = np.asarray(positions, dtype=float)
        self.velocities = np.asarray(velocities, dtype=float)
        self.goal_point = None if goal_point is None else np.asarray(goal_point, float).reshape(2)
        self.t = 0.0
        self.q, self.qdot = self.positions[0], self.velocities[0]
        self.start_pose = self.pose = np.asarray(base_pose, dtype=float).reshape(3)
        self.origin_pose = self.start_pose
        self.motion = integrate_base_motion(model, (self.times, self.positions), self.start_pose)
        self.disturbance = DisturbanceSummary()
        self.collided: set = set()
        self.in_contact = False

    @property
    def duration(self) -> float:
        """Return the trajectory's duration, s."""
        return float(self.times[-1])

    @property
    def done(self) -> bool:
        return self.t >= self.duration

    @property
    def final_base_pose(self) -> np.ndarray | None:
        """Return the base pose (3,) at the end of the trajectory; None until done."""
        return self.pose if self.done else None

    @property
    def end_effector(self) -> np.ndarray:
        """End-effector position (2,) now, m, inertial frame."""
        return self.model.forward_kinematics(self.q, self.pose).end_effector

    @property
    def goal_error(self) -> float | None:
        """
        |end effector - goal_point| now, m; None without a goal_point.

        At the end: how far from the goal the real base motion left it.
        """
        if self.goal_point is None:
            return None
        return float(np.linalg.norm(self.end_effector - self.goal_point))

    def state_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Return the joints (n,) rad and base pose (3,) at trajectory time t (s)."""
        sample = self.motion.sample(np.array([np.clip(t, 0.0, self.duration)]))
        return sample.joint_positions[0], sample.base_poses[0]

    def handover_error(self, previous: 'Execution', t: float) -> float:
        """
        Return how far this trajectory's start is from ``previous``'s state at time t (s).

        The largest difference of a joint (rad) or base pose component (m, rad).
        """
        q, pose = previous.state_at(t)
        return float(max(np.max(np.abs(self.positions[0] - q)),
                         np.max(np.abs(self.start_pose - pose))))

    def continue_from(self, previous: 'Execution') -> None:
        """
        Make this execution, not yet advanced, the continuation of ``previous`` (a replan).

        Its disturbance counts from previous.origin_pose and goes on from previous's summary,
        and obstacles previous touched stay touched: the summary is that of the whole motion.
        """
        if self.t > 0:
            raise ValueError('an execution can only continue another before it advances')
        self.origin_pose = previous.origin_pose
        self.disturbance = previous.disturbance
        self.collided = set(previous.collided)

    def _interpolate(self, values: np.ndarray, t) -> np.ndarray:
        """Return values (T, n) interpolated linearly at times t (...): (..., n)."""
        return np.stack([np.interp(t, self.times, values[:, k]) for k in range(values.shape[1])],
                        axis=-1)

    def advance(self, t_end: float, polygons=(), link_geometry: str = 'rectangle') -> None:
        """
        Execute up to trajectory time t_end (s; clipped to the end).

        Through every trajectory point on the way, checking each step against ``polygons``
        (validated Polygons, inertial frame) with links as ``link_geometry``.
        """
        t_end = min(t_end, self.duration)
        if t_end <= self.t:
            return
        inner = self.times[(self.times > self.t) & (self.times < t_end)]
        chunk = self.motion.sample(np.concatenate(([self.t], inner, [t_end])))
        q, poses = chunk.joint_positions, chunk.base_poses
        self.disturbance = self.disturbance.extended(poses, self.origin_pose,
                                                     chunk.total_attitude_variation)
        contact = robot_collides(self.model, q, poses, polygons, link_geometry)
        self.in_contact = bool(contact[-1])
        if contact.any():
            self.collided.update(p.id for p in polygons if robot_collides(
                self.model, q[contact], poses[contact], [p], link_geometry).any())
        self.t, self.q, self.pose = t_end, q[-1], poses[-1]
        self.qdot = self._interpolate(self.velocities, t_end)

    def base_rate(self) -> np.ndarray:
        """(x0dot, y0dot, theta0dot) now, inertial frame, from the coupling matrix."""
        return self.model.coupling_matrix(self.q, self.pose[2]) @ self.qdot
