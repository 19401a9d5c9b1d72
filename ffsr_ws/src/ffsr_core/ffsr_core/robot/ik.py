# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Inverse kinematics of an end-effector point, every branch within the joint ranges.

Both base modes reduce to a planar serial chain with a fixed origin, so one solver
serves both:

- fixed base: the chain starts at joint 1, p_1 = r0 + R(theta0) b0, with the real link
  lengths l_k;
- free floating (base attitude held at theta0, system CoM r_g fixed by momentum
  conservation): Vafa's virtual manipulator. Writing r_g = (m0 r0 + sum m_i r_i +
  m_L p_e) / M and eliminating r0 gives

      p_e - r_g = (m0 / M) R(theta0) b0 + sum_k V_k u(phi_k),
      V_k = [l_k (m0 + sum_{i<k} m_i) + m_k (l_k - a_k)] / M,

  a chain from the virtual origin r_g + (m0 / M) R(theta0) b0 with constant, positive
  virtual link lengths V_k and the *same* joint angles as the real arm.

Two joints: closed form (law of cosines). Branch 1 is the elbow with sin q2 > 0
(q2 in (0, pi)), branch 2 the one with sin q2 < 0; numbers are stable, so A1 -> B1
pairs the same elbow even when the other branch is out of range. On the workspace
boundary (sin q2 = 0) the two coincide and only branch 1 exists.

Other joint counts (for more than two, each elbow pattern holds a one-parameter family
of solutions): damped least squares (dq = J^T (J J^T + lambda^2 I)^-1 e, non-periodic
joints projected into range every step) runs from fixed seeds, three per elbow-sign
pattern of (sin q_2, ..., sin q_n). A branch is one elbow pattern, numbered in
itertools.product((+, -), repeat=n-1) order from 1 (all positive), which for two
joints is the closed form's numbering; its solution is the first converged seed's.
"""

from __future__ import annotations

from itertools import product

from ffsr_core.geometry import LIMIT_TOLERANCE, rotate, snap_to_ranges, unit
from ffsr_core.robot.model import BASE_MODES, FIXED, FREE_FLOATING, RobotModel
from numba import njit
import numpy as np

# Points closer than this to the workspace boundary still count as reachable, m.
REACH_TOLERANCE = 1e-9
# Convergence of the numerical solver: end-effector error relative to the reach.
POSITION_TOLERANCE = 1e-9


def virtual_chain(model: RobotModel, base_pose, mode: str, com=None):
    """
    Origin (2,) in m and link lengths (n,) in m of the chain whose end is p_e.

    base_pose: (x0, y0, theta0); only theta0 is used in free-floating mode, where
    ``com`` (the fixed system CoM r_g, m) places the virtual origin.
    """
    x0, y0, theta0 = np.asarray(base_pose, dtype=float)
    mount = np.asarray(model.base.joint_offset, dtype=float)
    length = np.array([link.length for link in model.links])
    if mode == FIXED:
        return np.array([x0, y0]) + rotate(theta0, mount), length
    if mode != FREE_FLOATING:
        raise ValueError(f'unknown base mode {mode!r}; expected one of {BASE_MODES}')
    if com is None:
        raise ValueError('free-floating inverse kinematics needs the system CoM')
    mass = np.array([link.mass for link in model.links])
    com_distance = np.array([link.com for link in model.links])
    m_total = model.total_mass
    mass_before = model.base.mass + np.concatenate(([0.0], np.cumsum(mass)[:-1]))
    lengths = (length * mass_before + mass * (length - com_distance)) / m_total
    origin = np.asarray(com, dtype=float) + model.base.mass / m_total * rotate(theta0, mount)
    return origin, lengths


def chain_end(origin, lengths, theta0, q) -> np.ndarray:
    """End point (..., 2) of the planar chain for joint angles q (..., n), m."""
    phi = theta0 + np.cumsum(q, axis=-1)
    return origin + np.einsum('k,...kd->...d', lengths, unit(phi))


def wrap_to_limits(model: RobotModel, q, tolerance: float = LIMIT_TOLERANCE):
    """
    (q', inside): every joint angle (..., n) as its representative in the joint ranges.

    And whether the configuration has one (geometry.snap_to_ranges, the grid's rule): periodic
    joints wrapped into [lower, lower + 2 pi); a non-periodic joint within ``tolerance`` of a limit
    snapped onto it, beyond by more outside.
    """
    return snap_to_ranges(q, model.joint_limits[:, 0], model.joint_limits[:, 1],
                          model.periodic, tolerance)


def within_limits(model: RobotModel, q, tolerance: float = LIMIT_TOLERANCE) -> np.ndarray:
    """
    Whether each configuration (..., n) lies in the joint ranges.

    Up to whole turns and ``tolerance`` (periodic joints always).
    """
    return wrap_to_limits(model, q, tolerance)[1]


def _two_link_branches(origin, lengths, theta0, point) -> dict[int, np.ndarray]:
    """Closed-form elbow solutions {1: sin q2 >= 0, 2: sin q2 < 0}; {} if out of reach."""
    d = np.asarray(point, dtype=float) - origin
    l1, l2 = lengths
    cos_q2 = (d @ d - l1**2 - l2**2) / (2.0 * l1 * l2)
    slack = REACH_TOLERANCE * (l1 + l2) / (l1 * l2)
    if abs(cos_q2) > 1.0 + slack:
        return {}
    cos_q2 = np.clip(cos_q2, -1.0, 1.0)
    sin_q2 = np.sqrt(1.0 - cos_q2**2)
    branches = {}
    for number, s in ((1, sin_q2), (2, -sin_q2)):
        if number == 2 and sin_q2 == 0.0:
            break  # boundary of the workspace: both elbows coincide
        q2 = np.arctan2(s, cos_q2)
        q1 = np.arctan2(d[1], d[0]) - np.arctan2(l2 * s, l1 + l2 * cos_q2) - theta0
        branches[number] = np.array([q1, q2])
    return branches


@njit(cache=True)
def _damped_least_squares(q, origin, lengths, theta0, target, lower, upper, bounded, damping,
                          iterations):
    """
    Run ``iterations`` steps dq = J^T (J J^T + damping^2 I)^-1 e from each seed q (S, n), in place.

    e the chain end's error to ``target`` (2,), J = d(chain end)/dq (2, n): column j sums
    perp(L_k u(phi_k)) over k >= j; the bounded joints clipped into [lower, upper] every step.
    One seed at a time, compiled: a seed's steps are 2 x n algebra, which numpy calls per step
    would take a hundred times longer to run.
    """
    count, n = q.shape
    x, y = np.empty(n), np.empty(n)   # L_k u(phi_k)
    for s in range(count):
        for _ in range(iterations):
            phi = theta0
            end_x, end_y = origin[0], origin[1]
            for k in range(n):
                phi += q[s, k]
                x[k], y[k] = lengths[k] * np.cos(phi), lengths[k] * np.sin(phi)
                end_x += x[k]
                end_y += y[k]
            e_x, e_y = target[0] - end_x, target[1] - end_y
            # Columns of J: tails of perp(L_k u(phi_k)) = (-y_k, x_k).
            a = b = d = 0.0
            tail_x = tail_y = 0.0
            for k in range(n - 1, -1, -1):
                tail_x -= y[k]
                tail_y += x[k]
                x[k], y[k] = tail_x, tail_y   # now column k of J
                a += tail_x * tail_x
                b += tail_x * tail_y
                d += tail_y * tail_y
            a += damping * damping
            d += damping * damping
            det = a * d - b * b
            w_x, w_y = (d * e_x - b * e_y) / det, (a * e_y - b * e_x) / det
            for k in range(n):
                q[s, k] += x[k] * w_x + y[k] * w_y
                if bounded[k]:
                    q[s, k] = min(max(q[s, k], lower[k]), upper[k])
    return q


def _elbow_patterns(n_joints: int) -> list[tuple[float, ...]]:
    """Sign patterns of (sin q_2, ..., sin q_n) in branch order (+ before -)."""
    return list(product((1.0, -1.0), repeat=n_joints - 1))


def _ik_seeds(model: RobotModel) -> np.ndarray:
    """
    Seeds (S, n) per elbow pattern: +-pi/2 on joints 2..n.

    With joint 1 at the middle of its range, then at its quarter points. Deterministic:
    reproducible branches.
    """
    lo, hi = model.joint_limits[0]
    first = lo + (hi - lo) * np.array([0.5, 0.25, 0.75])
    return np.array([np.concatenate(([f], 0.5 * np.pi * np.array(p)))
                     for p in _elbow_patterns(model.n_joints) for f in first])


def _numerical_branches(model, origin, lengths, theta0, point,
                        damping: float = 1e-2, iterations: int = 200) -> dict[int, np.ndarray]:
    """
    Damped least squares from every seed (_damped_least_squares).

    Per elbow pattern the first converged solution in seed order, numbered by the pattern's index +
    1.
    """
    target = np.asarray(point, dtype=float)
    q = _damped_least_squares(_ik_seeds(model), np.asarray(origin, dtype=float),
                              np.asarray(lengths, dtype=float), float(theta0), target,
                              model.joint_limits[:, 0].copy(), model.joint_limits[:, 1].copy(),
                              ~np.asarray(model.periodic, dtype=bool), float(damping),
                              int(iterations))
    error = np.linalg.norm(target - chain_end(origin, lengths, theta0, q), axis=-1)
    patterns = _elbow_patterns(model.n_joints)
    branches: dict[int, np.ndarray] = {}
    for solution in q[error < POSITION_TOLERANCE * max(1.0, lengths.sum())]:
        pattern = tuple(np.where(np.sin(solution[1:]) >= 0.0, 1.0, -1.0))
        branches.setdefault(patterns.index(pattern) + 1, solution)
    return dict(sorted(branches.items()))


def ik_branches(model: RobotModel, point, base_pose=(0.0, 0.0, 0.0),
                mode: str = FREE_FLOATING, com=None) -> dict[int, np.ndarray]:
    """
    Every IK branch of an end-effector point that lies in the joint ranges.

    point: (2,) inertial frame, m. base_pose: (x0, y0, theta0) (fixed mode: the base;
    free-floating: only the held attitude theta0). com: the system CoM r_g (2,) for
    free-floating mode. Returns {branch number: q (n,) rad} in branch order, angles wrapped
    into [lower, lower + 2 pi), a joint within LIMIT_TOLERANCE of a limit snapped onto it (so
    every branch lies in JointGrid.contains); empty when the point is unreachable within the
    ranges. Numbering: see the module docstring.
    """
    theta0 = float(np.asarray(base_pose, dtype=float)[2])
    origin, lengths = virtual_chain(model, base_pose, mode, com)
    if model.n_joints == 2:
        candidates = _two_link_branches(origin, lengths, theta0, point)
    else:
        candidates = _numerical_branches(model, origin, lengths, theta0, point)
    wrapped = {b: wrap_to_limits(model, q) for b, q in candidates.items()}
    return {b: q for b, (q, inside) in wrapped.items() if inside}
