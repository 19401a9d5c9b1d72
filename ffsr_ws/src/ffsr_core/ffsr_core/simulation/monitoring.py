# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
The rest of an execution under way: where it takes the robot, and what it would touch.

What an executive monitoring an execution needs when the obstacles change: the robot's
motion from its state now (joints and base pose, as the executor reports them) along the
trajectory's remaining points, and the first contact of that motion with the new
obstacles. The joints follow the points linearly, as the simulator does; the base
follows by momentum conservation from the state now (integrate_base_motion, the exact
line integrals of J_bw . dq: the motion depends on the path, not on its timing, so a
trajectory executed faster or slower than real time forecasts the same). Nothing is
predicted about the obstacles: each obstacle set is checked as it is given.
"""

from __future__ import annotations

from dataclasses import dataclass

from ffsr_core.cspace import robot_collides
from ffsr_core.dynamics import integrate_base_motion
import numpy as np

# Largest joint step (rad) between two configurations a contact check tests: half a cell
# of the paper's 0.01 rad grid, the planners' own check step there.
CHECK_STEP = 0.005


@dataclass(frozen=True)
class Contact:
    """
    The first contact of a forecast motion with obstacles.

    time: trajectory time (s) of the first configuration found touching; obstacles: the ids
    touched there; positions (n,) rad and base_pose (3,) (x0, y0 m, theta0 rad, inertial
    frame) at that time.
    """

    time: float
    obstacles: tuple
    positions: np.ndarray
    base_pose: np.ndarray


class Forecast:
    """
    The motion of the rest of a trajectory from the state the robot is in now.

    model: RobotModel; times (T,) s, strictly increasing, and positions (T, n) rad: the
    trajectory being executed (straight joint pieces between points); t: the trajectory
    time reached (s, within the trajectory); base_pose (3,): the base pose then (x0, y0 m,
    theta0 rad, inertial frame). The joints at t are the trajectory's (interpolated), which
    is where an executor following it is; the system CoM is the one of that state.
    """

    def __init__(self, model, times, positions, t: float, base_pose):
        times = np.asarray(times, dtype=float)
        positions = np.asarray(positions, dtype=float)
        self.model, self.t, self.end = model, float(t), float(times[-1])
        if not times[0] <= self.t <= self.end:
            raise ValueError(f'trajectory time {self.t:g} s lies outside the trajectory '
                             f'[{times[0]:g}, {self.end:g}] s')
        later = times > self.t
        q_now = np.array([np.interp(self.t, times, positions[:, k])
                          for k in range(positions.shape[1])])
        self.times = np.concatenate(([self.t], times[later]))
        self.positions = np.vstack((q_now, positions[later]))
        if len(self.times) < 2:   # at the end already: a motion that stays
            self.times = np.array([self.t, self.t + 1.0])
            self.positions = np.vstack((q_now, q_now))
        self.motion = integrate_base_motion(model, (self.times, self.positions),
                                            np.asarray(base_pose, dtype=float).reshape(3))

    def state_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Return the joints (n,) rad and base pose (3,) at trajectory time t (s), t >= now."""
        t = float(np.clip(t, self.t, self.end))
        sample = self.motion.sample(np.array([t]))
        return sample.joint_positions[0], sample.base_poses[0]

    def check_times(self, until: float | None = None) -> np.ndarray:
        """
        Return the trajectory times (M,) s a contact check tests, from now to ``until``.

        (None: the end.) Every point, and enough times between two points that the joints move
        at most CHECK_STEP between tests.
        """
        end = self.end if until is None else min(float(until), self.end)
        steps = np.max(np.abs(np.diff(self.positions, axis=0)), axis=1)
        pieces = np.maximum(1, np.ceil(steps / CHECK_STEP).astype(np.int64))
        fractions = [np.arange(m) / m for m in pieces]
        starts, spans = self.times[:-1], np.diff(self.times)
        times = np.concatenate([a + f * d for a, f, d in zip(starts, fractions, spans)]
                               + [self.times[-1:]])
        return times[times <= end]

    def first_contact(self, polygons, link_geometry: str = 'rectangle',
                      until: float | None = None) -> Contact | None:
        """
        Return the first Contact with ``polygons`` (validated, inertial frame) from now on.

        Up to trajectory time ``until`` (s; None: the end), links as ``link_geometry``
        (cspace.LINK_GEOMETRIES); None when the motion touches none of them.
        """
        if not polygons:
            return None
        sample = self.motion.sample(self.check_times(until))
        q, poses = sample.joint_positions, sample.base_poses
        touching = np.flatnonzero(robot_collides(self.model, q, poses, polygons, link_geometry))
        if not touching.size:
            return None
        i = int(touching[0])
        ids = tuple(p.id for p in polygons
                    if robot_collides(self.model, q[i], poses[i], [p], link_geometry))
        return Contact(float(sample.times[i]), ids, q[i], poses[i])
