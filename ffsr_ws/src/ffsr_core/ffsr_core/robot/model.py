"""Planar free-floating robot: kinematics, momentum and the coupling matrix.

Equations follow Umetani & Yoshida's Generalized Jacobian Matrix (see
docs/physics.md, sections 1-2). Everything is vectorised over leading axes:
``q`` has shape ``(..., n)`` and a base pose ``(..., 3)`` = (x0, y0, theta0) in the
inertial frame (base CoM position in m, attitude in rad); results keep the leading
axes. The payload is a point mass at the end effector, riding on the last link.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def perp(a: np.ndarray) -> np.ndarray:
    """z x a for planar vectors ``a`` of shape (..., 2)."""
    return np.stack((-a[..., 1], a[..., 0]), axis=-1)


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Scalar planar cross product a_x b_y - a_y b_x over the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def unit(phi: np.ndarray) -> np.ndarray:
    """(cos phi, sin phi), shape (..., 2)."""
    return np.stack((np.cos(phi), np.sin(phi)), axis=-1)


def rotate(theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(theta) v for angles (...) and vectors (..., 2) (broadcast)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack((c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]), axis=-1)


@dataclass(frozen=True)
class Base:
    """The satellite base: a rigid rectangle.

    mass in kg, inertia about its CoM in kg m^2, joint_offset = joint 1's mount in the
    base frame (origin at the base CoM) in m, size = (width along base x, height along
    base y) in m.
    """

    mass: float
    inertia: float
    joint_offset: tuple[float, float]
    size: tuple[float, float]


@dataclass(frozen=True)
class Link:
    """One arm link after a revolute joint.

    length, com (CoM distance from its joint along the link) and width in m; mass in kg;
    inertia about its CoM in kg m^2.
    """

    length: float
    mass: float
    inertia: float
    com: float
    width: float = 0.0


@dataclass(frozen=True)
class Kinematics:
    """Positions of one or many configurations, inertial frame, m.

    joint_positions: (..., n + 1, 2): joints 1..n, then the end effector.
    link_coms: (..., n, 2); link_angles: absolute angles phi_i (..., n), rad;
    base_corners: (..., 4, 2), counter-clockwise; base_pose: (..., 3).
    """

    joint_positions: np.ndarray
    link_coms: np.ndarray
    link_angles: np.ndarray
    base_corners: np.ndarray
    base_pose: np.ndarray

    @property
    def end_effector(self) -> np.ndarray:
        return self.joint_positions[..., -1, :]


@dataclass(frozen=True)
class RobotModel:
    """A planar free-floating robot with ``n`` revolute joints.

    Joint angles are relative: link i's absolute angle is theta0 + q_1 + ... + q_i.
    joint_limits (n, 2) in rad; periodic (n,) marks full-turn joints.
    """

    base: Base
    links: tuple[Link, ...]
    payload_mass: float = 0.0
    joint_limits: np.ndarray = field(default=None)
    periodic: np.ndarray = field(default=None)
    name: str = "robot"

    def __post_init__(self):
        n = len(self.links)
        limits = (np.tile([-np.pi, np.pi], (n, 1)) if self.joint_limits is None
                  else np.asarray(self.joint_limits, dtype=float).reshape(n, 2))
        periodic = (np.zeros(n, bool) if self.periodic is None
                    else np.asarray(self.periodic, dtype=bool).reshape(n))
        object.__setattr__(self, "joint_limits", limits)
        object.__setattr__(self, "periodic", periodic)
        object.__setattr__(self, "links", tuple(self.links))
        # Cached arrays for the vectorised formulas.
        object.__setattr__(self, "_l", np.array([k.length for k in self.links]))
        object.__setattr__(self, "_a", np.array([k.com for k in self.links]))
        object.__setattr__(self, "_m", np.array([k.mass for k in self.links]))
        object.__setattr__(self, "_I", np.array([k.inertia for k in self.links]))
        object.__setattr__(self, "_b0", np.asarray(self.base.joint_offset, dtype=float))

    # ------------------------------------------------------------------ basics
    @property
    def n_joints(self) -> int:
        return len(self.links)

    @property
    def total_mass(self) -> float:
        """M = m0 + sum m_i + m_L, kg."""
        return float(self.base.mass + self._m.sum() + self.payload_mass)

    @property
    def reach(self) -> float:
        """Sum of link lengths, m."""
        return float(self._l.sum())

    def scaled(self, factor: float) -> "RobotModel":
        """The same robot with every mass and inertia multiplied by ``factor``."""
        base = Base(self.base.mass * factor, self.base.inertia * factor,
                    self.base.joint_offset, self.base.size)
        links = tuple(Link(k.length, k.mass * factor, k.inertia * factor, k.com, k.width)
                      for k in self.links)
        return RobotModel(base, links, self.payload_mass * factor, self.joint_limits,
                          self.periodic, self.name)

    # ------------------------------------------------------------- kinematics
    def _relative_positions(self, q: np.ndarray, theta0: np.ndarray):
        """Joint and CoM positions relative to the base CoM r0.

        Returns (phi (..., n), joints (..., n+1, 2), coms (..., n, 2)).
        """
        q = np.asarray(q, dtype=float)
        theta0 = np.asarray(theta0, dtype=float)
        shape = np.broadcast_shapes(q.shape[:-1], theta0.shape)
        q = np.broadcast_to(q, shape + q.shape[-1:])
        theta0 = np.broadcast_to(theta0, shape)
        phi = theta0[..., None] + np.cumsum(q, axis=-1)
        u = unit(phi)
        p1 = np.broadcast_to(rotate(theta0, self._b0)[..., None, :], shape + (1, 2))
        steps = np.cumsum(self._l[:, None] * u, axis=-2)
        joints = np.concatenate((p1, p1 + steps), axis=-2)
        coms = joints[..., :-1, :] + self._a[:, None] * u
        return phi, joints, coms

    def forward_kinematics(self, q, base_pose=(0.0, 0.0, 0.0)) -> Kinematics:
        """Joint, end-effector, link-CoM and base-corner positions, inertial frame.

        q: (..., n) rad; base_pose: (..., 3) (x0, y0, theta0), broadcast against q.
        """
        q = np.asarray(q, dtype=float)
        pose = np.asarray(base_pose, dtype=float)
        shape = np.broadcast_shapes(q.shape[:-1], pose.shape[:-1])
        q = np.broadcast_to(q, shape + q.shape[-1:])
        pose = np.broadcast_to(pose, shape + (3,))
        r0 = pose[..., None, :2]
        phi, joints, coms = self._relative_positions(q, pose[..., 2])
        hx, hy = 0.5 * self.base.size[0], 0.5 * self.base.size[1]
        corners_b = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        corners = rotate(pose[..., 2, None], corners_b) + r0
        return Kinematics(joints + r0, coms + r0, phi, corners, np.array(pose))

    def system_com(self, q, base_pose=(0.0, 0.0, 0.0)) -> np.ndarray:
        """System centre of mass r_g, (..., 2), m."""
        pose = np.asarray(base_pose, dtype=float)
        return pose[..., :2] + self.com_offset(q, pose[..., 2])

    def com_offset(self, q, theta0=0.0) -> np.ndarray:
        """c = r_g - r0, the system CoM relative to the base CoM, (..., 2), m."""
        _, joints, coms = self._relative_positions(q, theta0)
        moment = np.einsum("i,...ik->...k", self._m, coms) + self.payload_mass * joints[..., -1, :]
        return moment / self.total_mass

    def base_position_for_com(self, q, theta0, com) -> np.ndarray:
        """Base CoM position that keeps the system CoM at ``com``, (..., 2), m.

        Linear momentum conservation from rest fixes r_g, so the base position is a
        holonomic function of (q, theta0): r0 = r_g - c(q, theta0).
        """
        return np.asarray(com, dtype=float) - self.com_offset(q, theta0)

    # ---------------------------------------------------------------- momentum
    def _bodies(self, q, theta0):
        """Moving bodies relative to r0: positions (..., B, 2), masses (B,),
        inertias (B,), and the mask (B, n) of joints each body moves with.

        Bodies are the n links plus the payload (a point mass on link n).
        """
        phi, joints, coms = self._relative_positions(q, theta0)
        n = self.n_joints
        pos = np.concatenate((coms, joints[..., -1:, :]), axis=-2)
        masses = np.append(self._m, self.payload_mass)
        inertias = np.append(self._I, 0.0)
        moves = np.tril(np.ones((n + 1, n), dtype=bool))
        moves[n] = True
        return joints, pos, masses, inertias, moves

    def momentum_matrices(self, q, theta0=0.0):
        """H_b (..., 3, 3) and H_bm (..., 3, n) with [P; L] = H_b [v0; w0] + H_bm qdot.

        P is the linear momentum (kg m/s) and L the angular momentum about the base CoM
        (kg m^2/s), inertial frame.
        """
        joints, pos, m, inertia, moves = self._bodies(q, theta0)
        M = self.total_mass
        c = np.einsum("b,...bk->...k", m, pos) / M
        h_w = self.base.inertia + np.sum(inertia + m * np.sum(pos**2, axis=-1), axis=-1)
        shape = c.shape[:-1]
        h_b = np.zeros(shape + (3, 3))
        h_b[..., 0, 0] = h_b[..., 1, 1] = M
        h_b[..., 0, 2] = h_b[..., 2, 0] = -M * c[..., 1]
        h_b[..., 1, 2] = h_b[..., 2, 1] = M * c[..., 0]
        h_b[..., 2, 2] = h_w
        # d[..., b, j, :] = r_b - p_j for the bodies that joint j moves.
        d = pos[..., :, None, :] - joints[..., None, :-1, :]
        weight = m[:, None] * moves
        lin = np.einsum("bj,...bjk->...jk", weight, perp(d))
        ang = np.einsum("bj,...bj->...j", weight, np.einsum("...bk,...bjk->...bj", pos, d))
        ang = ang + (inertia[:, None] * moves).sum(axis=0)
        h_bm = np.concatenate((np.swapaxes(lin, -1, -2), ang[..., None, :]), axis=-2)
        return h_b, h_bm

    def coupling_matrix(self, q, theta0=0.0) -> np.ndarray:
        """J_bm (..., 3, n): joint rates (rad/s) to base (x0dot, y0dot, theta0dot).

        Base CoM velocity in the inertial frame (m/s) and attitude rate (rad/s) under
        zero linear and angular momentum: [v0; w0] = J_bm qdot = -H_b^-1 H_bm qdot.
        Solved in closed form through the Schur complement of H_b's mass block
        (H_w - M |c|^2 is the system's inertia about its CoM, always positive).
        """
        h_b, h_bm = self.momentum_matrices(q, theta0)
        M = self.total_mass
        c = np.stack((h_b[..., 2, 1], -h_b[..., 2, 0]), axis=-1) / M
        lin, ang = h_bm[..., :2, :], h_bm[..., 2, :]
        inertia_about_com = h_b[..., 2, 2] - M * np.sum(c**2, axis=-1)
        j_bw = (c[..., 0, None] * lin[..., 1, :] - c[..., 1, None] * lin[..., 0, :] - ang) \
            / inertia_about_com[..., None]
        j_bv = -perp(c)[..., :, None] * j_bw[..., None, :] - lin / M
        return np.concatenate((j_bv, j_bw[..., None, :]), axis=-2)

    def manipulator_jacobian(self, q, theta0=0.0) -> np.ndarray:
        """J_m (..., 3, n): end-effector (xdot, ydot, omega) from joint rates with the
        base held still."""
        _, joints, _ = self._relative_positions(q, theta0)
        lin = perp(joints[..., -1:, :] - joints[..., :-1, :])
        ones = np.ones(lin.shape[:-1] + (1,))
        return np.swapaxes(np.concatenate((lin, ones), axis=-1), -1, -2)

    def generalized_jacobian(self, q, theta0=0.0) -> np.ndarray:
        """J* (..., 3, n): end-effector (xdot, ydot, omega) from joint rates of the
        free-floating robot, J* = J_m + J_b J_bm (inertial frame, m/s and rad/s)."""
        _, joints, _ = self._relative_positions(q, theta0)
        pe = joints[..., -1, :]
        j_bm = self.coupling_matrix(q, theta0)
        j_m = self.manipulator_jacobian(q, theta0)
        # J_b [v0; w0] = [v0 + w0 perp(pe - r0); w0]
        base_term = j_bm.copy()
        base_term[..., :2, :] += perp(pe)[..., :, None] * j_bm[..., 2:3, :]
        return j_m + base_term
