# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Coupling factors (joint <-> base) and the coupling map over a joint grid.

docs/physics.md section 3. J_bm (3 x n, see RobotModel.coupling_matrix) splits into
J_bv (2 x n, joint rates to base CoM velocity, m/rad) and J_bw (1 x n, joint rates to
base attitude rate, rad/rad). The four factors, following Xu:

- ``joint_to_base_translational``: J_bv. Its min(2, n) singular values are the ones of
  its rank-min(2, n) part (a 2 x n matrix has at most two nonzero ones, so for n > 2
  the n - 2 structural zeros are not counted: sigma_min is the smaller of the two).
  They do not depend on theta0: J_bv(theta0) = R(theta0) J_bv(0).
- ``joint_to_base_rotational``: J_bw; its single singular value is |J_bw| (q only).
- ``base_to_joint_translational`` and ``base_to_joint_rotational``: the pseudo-inverses
  J_bv^+ and J_bw^+, whose singular values are the reciprocals of the forward ones.
  Where the forward factor has a zero singular value (arm aligned so that no joint
  rate moves the base in some direction) the reciprocal is infinite: this module takes
  that limit (1 / 0 = inf) rather than the pseudo-inverse's jump back to a finite
  value exactly at the singular configuration, because the blow-up is the physics the
  factor describes. Clip (``clip``) or log-scale (``log``) them before normalising.

Scalars (how a factor's k singular values become one map value): ``sigma_max`` (the
largest output per unit input rate, the worst case; the default), ``sigma_min`` (the
smallest of the k counted singular values: the smallest output per unit rate among rates
in the factor's row space; rates in its null space, which exists whenever the factor has
more columns than rows, give no output at all, so it is not the best case),
``mean`` = (sigma_min + sigma_max) / 2 and ``frobenius`` = sqrt(sum sigma^2), the
Frobenius norm: the RMS output over uniformly distributed unit input-rate directions
times sqrt(number of columns) (sqrt(n) for the joint->base factors, sqrt(2) or 1 for
J_bv^+ and J_bw^+, whose inputs are base rates). The rotational factors have a single
singular value (|J_bw| for a 1 x n row, 1 / |J_bw| for its inverse), so all four scalars
give the same map for them; the scalar matters only for the translational factors.
Xu's exact formulas were not available to us (physics.md), so factor and scalar are
options everywhere.

Default: ``joint_to_base_rotational`` with ``sigma_max``. The attitude is what a free
floater cannot restore without fuel or reaction wheels (its base position is fixed by
the system CoM and returns when the arm does; the attitude is path-dependent and does
not), and |J_bw| is what shapes the hot and cold zones of the source paper's maps.

How it is computed: compiled (numba), one configuration at a time, with no temporaries
per configuration: J_bm's rows by cell_coupling_rows, then the singular
values in closed form on the 2 x 2 Gram matrix (no SVD). On a grid the links' absolute
angles come by angle addition from per-axis cosine and sine tables, so a cell costs no
trig; :func:`singular_values` does the same arithmetic on single configurations, so a
map's cell and its configuration's value are equal to the bit. Tests hold both to
numpy's SVD of the stacked J_bm (model.coupling_matrix) to 1e-12.
"""

from __future__ import annotations

import math

from ffsr_core.robot.kernels import cell_coupling_rows
from numba import njit
import numpy as np

FACTORS = (
    'joint_to_base_translational',
    'joint_to_base_rotational',
    'base_to_joint_translational',
    'base_to_joint_rotational',
)
SCALARS = ('sigma_max', 'sigma_min', 'mean', 'frobenius')
DEFAULT_FACTOR = 'joint_to_base_rotational'
DEFAULT_SCALAR = 'sigma_max'
# Ceiling for the base->joint factors, in the factor's units (rad/m for the
# translational one, rad/rad for the rotational one). On the paper grid the presets'
# base->joint translational sigma_max has a median of 40-90 rad/m and exceeds 1e3 only
# in the 1-4 % of cells next to the singular set, so 1e3 cuts that band and nothing
# else; the rotational inverse stays below ~10 rad/rad and is never clipped.
DEFAULT_CLIP = 1e3


def _check_name(value: str, valid: tuple[str, ...], what: str) -> None:
    if value not in valid:
        raise ValueError(f"unknown coupling {what} {value!r}; valid: {', '.join(valid)}")


def _value_count(factor: str, n_joints: int) -> int:
    """Return k, how many singular values the factor counts: 1 or min(2, n)."""
    return 1 if factor.endswith('rotational') else min(2, n_joints)


@njit(cache=True, inline='always')
def _cell_singular_values(jx, jy, jw, translational, count):
    """
    Return (sigma_min, sigma_max) of the forward factor at one configuration.

    jx, jy, jw (n,): the rows of J_bm. count: k, the singular values counted (equal
    returned values when 1). Rotational: |J_bw|. Translational (the 2 x n J_bv):
    sigma_max^2 is the larger eigenvalue of the 2 x 2 Gram matrix J J^T; sigma_min comes
    from sigma_min sigma_max = sqrt(det J J^T), with the determinant written as the sum
    of squared 2 x 2 minors (Cauchy-Binet): no cancellation in the sum, so sigma_min and
    its reciprocal stay accurate next to the singular set.
    """
    n = jx.shape[0]
    if not translational:
        total = 0.0
        for j in range(n):
            total += jw[j] * jw[j]
        norm = math.sqrt(total)
        return norm, norm
    a = b = c = 0.0
    for j in range(n):
        a += jx[j] * jx[j]
        b += jx[j] * jy[j]
        c += jy[j] * jy[j]
    sigma_max = math.sqrt(0.5 * (a + c) + math.hypot(0.5 * (a - c), b))
    if count == 1:
        return sigma_max, sigma_max
    det = 0.0
    for i in range(n):
        for j in range(i + 1, n):
            minor = jx[i] * jy[j] - jx[j] * jy[i]
            det += minor * minor
    return (math.sqrt(det) / sigma_max if sigma_max > 0.0 else 0.0), sigma_max


@njit(cache=True, inline='always')
def _add_joint_angle(cos_phi, sin_phi, k, cos_q, sin_q):
    """Set entry k + 1 of cos_phi, sin_phi to phi_k + q (angle addition, no trig)."""
    cos_phi[k + 1] = cos_phi[k] * cos_q - sin_phi[k] * sin_q
    sin_phi[k + 1] = sin_phi[k] * cos_q + cos_phi[k] * sin_q


@njit(cache=True, inline='always')
def _grid_pass(links, constants, cos_axes, sin_axes, shape, p1x, p1y, translational, out, n):
    """Fill out as _grid_singular_values does, for n joints (a constant where it can be)."""
    index = np.zeros(n, np.int64)  # of the leading axes; index[n - 1] stays 0
    cos_phi, sin_phi = np.ones(n + 1), np.zeros(n + 1)  # entry 0: phi_0 = 0, then phi_1..n
    cos_link, sin_link = cos_phi[1:], sin_phi[1:]  # views, made once (not per cell)
    px, py, jx, jy, jw = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    cell = 0
    while cell < out.shape[0]:
        for k in range(n - 1):
            _add_joint_angle(cos_phi, sin_phi, k, cos_axes[k, index[k]], sin_axes[k, index[k]])
        for i in range(shape[n - 1]):
            _add_joint_angle(cos_phi, sin_phi, n - 1, cos_axes[n - 1, i], sin_axes[n - 1, i])
            cell_coupling_rows(links, constants, cos_link, sin_link, p1x, p1y, px, py,
                               jx, jy, jw)
            out[cell, 0], out[cell, -1] = _cell_singular_values(jx, jy, jw, translational,
                                                                out.shape[1])
            cell += 1
        k = n - 2  # step the leading axes' index like an odometer
        while k > 0 and index[k] == shape[k] - 1:
            index[k] = 0
            k -= 1
        index[max(k, 0)] += 1


@njit(cache=True)
def _grid_singular_values(links, constants, cos_axes, sin_axes, shape, p1x, p1y,
                          translational, out):
    """
    Fill out (cells, k) with the forward singular values at every cell of a joint grid.

    Cells in C order of ``shape`` (n,). cos_axes, sin_axes (n, max(shape)): per axis the
    cosine and sine of its cell-centre angles, axis 0's with theta0 added (phi_1 = theta0
    + q_1). (p1x, p1y): joint 1 relative to the base CoM, m. The links' absolute angles
    phi_k = phi_{k-1} + q_k come by angle addition (no trig per cell): the leading
    joints' once per run of the last axis, the last joint's per cell.
    """
    n = shape.shape[0]
    # The same pass with n a constant for the usual joint counts: the compiler then
    # unrolls the per-joint loops and keeps the per-cell scratch in registers (3x faster).
    if n == 2:
        _grid_pass(links, constants, cos_axes, sin_axes, shape, p1x, p1y, translational, out, 2)
    elif n == 3:
        _grid_pass(links, constants, cos_axes, sin_axes, shape, p1x, p1y, translational, out, 3)
    else:
        _grid_pass(links, constants, cos_axes, sin_axes, shape, p1x, p1y, translational, out, n)


@njit(cache=True)
def _configuration_singular_values(links, constants, cos_q, sin_q, p1x, p1y, translational,
                                   out):
    """
    Fill out (m, k) with the forward singular values at m configurations.

    cos_q, sin_q (m, n): cosine and sine of each joint angle, joint 1's with theta0
    added; p1x, p1y (m,): joint 1 relative to the base CoM, m. The arithmetic of
    _grid_singular_values, so a grid cell and the same configuration give the same bits.
    """
    n = cos_q.shape[1]
    cos_phi, sin_phi = np.ones(n + 1), np.zeros(n + 1)
    cos_link, sin_link = cos_phi[1:], sin_phi[1:]
    px, py, jx, jy, jw = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for cell in range(out.shape[0]):
        for k in range(n):
            _add_joint_angle(cos_phi, sin_phi, k, cos_q[cell, k], sin_q[cell, k])
        cell_coupling_rows(links, constants, cos_link, sin_link, p1x[cell], p1y[cell], px, py,
                           jx, jy, jw)
        out[cell, 0], out[cell, -1] = _cell_singular_values(jx, jy, jw, translational,
                                                            out.shape[1])


def _joint_one(model, theta0):
    """Return joint 1 relative to the base CoM, R(theta0) b0: (x, y), m, shapes of theta0."""
    b0x, b0y = model.base.joint_offset
    c0, s0 = np.cos(theta0), np.sin(theta0)
    return c0 * b0x - s0 * b0y, s0 * b0x + c0 * b0y


def _oriented(values: np.ndarray, factor: str) -> np.ndarray:
    """Return forward singular values (..., k) as the factor's: reciprocals for base->joint."""
    if factor.startswith('base_to_joint'):
        with np.errstate(divide='ignore'):
            return 1.0 / values[..., ::-1]
    return values


def singular_values(model, q, factor: str = DEFAULT_FACTOR, theta0=0.0) -> np.ndarray:
    """
    Return the factor's min(rows, n) singular values, ascending, shape (..., k).

    q: (..., n) joint angles, rad; theta0: base attitude (...), rad. k = 1 for the
    rotational factors, min(2, n) for the translational ones. Units: m/rad (J_bv),
    rad/rad (J_bw) and their reciprocals for the base->joint factors (inf where the
    forward value is 0). Closed forms on the Gram matrix, compiled, per configuration
    (the kernels of :func:`coupling_map`, so a map's cell equals its configuration's value).
    """
    _check_name(factor, FACTORS, 'factor')
    q = np.asarray(q, dtype=float)
    batch, n = np.broadcast_shapes(q.shape[:-1], np.shape(theta0)), q.shape[-1]
    q = np.broadcast_to(q, batch + (n,)).reshape(-1, n)
    theta0 = np.broadcast_to(np.asarray(theta0, dtype=float), batch).reshape(-1)
    phi = np.concatenate((q[:, :1] + theta0[:, None], q[:, 1:]), axis=1)
    p1x, p1y = _joint_one(model, theta0)
    values = np.empty((q.shape[0], _value_count(factor, n)))
    _configuration_singular_values(*model.kernel_parameters(), np.cos(phi), np.sin(phi),
                                   p1x, p1y, factor.endswith('translational'), values)
    return _oriented(values.reshape(batch + values.shape[-1:]), factor)


def singular_value_range(model, q, factor: str = DEFAULT_FACTOR, theta0=0.0):
    """
    (sigma_min, sigma_max) of a coupling factor, each shape (...) for q (..., n).

    The smallest and largest of its min(rows, n) singular values (equal, |J_bw| or its reciprocal,
    for the rotational factors).

    For a unit input rate in the factor's row space the output magnitude lies in this
    range; a rate with a component in the null space (any factor with more columns than
    rows, e.g. the 1 x n J_bw) gives less, down to 0. See the module docstring for the
    rank convention and units.
    """
    values = singular_values(model, q, factor, theta0)
    return values[..., 0], values[..., -1]


def _scalar_from_singular_values(values: np.ndarray, scalar: str) -> np.ndarray:
    if scalar == 'sigma_max':
        return values[..., -1]
    if scalar == 'sigma_min':
        return values[..., 0]
    if scalar == 'mean':
        return 0.5 * (values[..., 0] + values[..., -1])
    return np.sqrt(np.sum(values * values, axis=-1))


def _finish(values: np.ndarray, clip, clip_percentile, log: bool) -> np.ndarray:
    """
    Apply the ceiling and the optional log10 scaling to raw factor values.

    The ceiling is absolute and/or a percentile of the finite values.
    """
    ceiling = np.inf if clip is None else float(clip)
    if clip_percentile is not None:
        finite = values[np.isfinite(values)]
        if finite.size:
            ceiling = min(ceiling, float(np.percentile(finite, clip_percentile)))
    values = np.minimum(values, ceiling)
    if log:
        # Floor at 1 / ceiling so that the log map of a base->joint factor is exactly
        # minus the log map of its forward twin (sigma_max <-> 1 / sigma_min).
        with np.errstate(divide='ignore'):
            values = np.log10(np.maximum(values, 1.0 / ceiling))
    return values


def coupling_factor(model, q, factor: str = DEFAULT_FACTOR, scalar: str = DEFAULT_SCALAR,
                    theta0=0.0, clip=DEFAULT_CLIP, clip_percentile=None,
                    log: bool = False) -> np.ndarray:
    """
    One scalar coupling value per configuration, shape (...) for q (..., n).

    factor: one of FACTORS; scalar: one of SCALARS (module docstring). clip: ceiling
    on the value (None: none), which only bites for the base->joint factors where they
    blow up; clip_percentile: also cap at this percentile (0-100) of the finite values
    of the batch. log: return log10 of the value, floored at 1 / ceiling (-inf for a
    zero value when there is no ceiling). theta0 does not change any factor (the
    translational singular values are rotation invariant); it is accepted so callers
    can pass the base pose they have.
    """
    _check_name(scalar, SCALARS, 'scalar')
    values = _scalar_from_singular_values(singular_values(model, q, factor, theta0), scalar)
    return _finish(values, clip, clip_percentile, log)


def coupling_map(model, axes, factor: str = DEFAULT_FACTOR, scalar: str = DEFAULT_SCALAR,
                 theta0=0.0, clip=DEFAULT_CLIP, clip_percentile=None,
                 log: bool = False) -> np.ndarray:
    """
    Return the coupling factor sampled on a joint grid, shape (len(axes[0]), ..., len(axes[n-1])).

    axes: n 1-D arrays of cell-centre angles (rad), axis k for joint k; the map's
    element [i, j, ...] is the value at (axes[0][i], axes[1][j], ...). One compiled pass
    over the cells (J_bm and its singular values per cell, no temporaries per cell;
    module docstring); the values equal :func:`coupling_factor` at the cell centres to
    the bit. Clipping, percentile and log scaling are applied to the whole map (see
    :func:`coupling_factor`).
    """
    _check_name(factor, FACTORS, 'factor')
    _check_name(scalar, SCALARS, 'scalar')
    axes = [np.asarray(a, dtype=float).reshape(-1) for a in axes]
    n = model.n_joints
    if len(axes) != n:
        raise ValueError(f'coupling_map needs one axis per joint: {n} axes, got {len(axes)}')
    shape = np.array([a.size for a in axes], dtype=np.int64)
    cos_axes, sin_axes = np.zeros((2, n, max(shape.max(initial=0), 1)))
    for k, angles in enumerate(axes):
        phi = angles + theta0 if k == 0 else angles
        cos_axes[k, :angles.size], sin_axes[k, :angles.size] = np.cos(phi), np.sin(phi)
    values = np.empty((int(np.prod(shape)), _value_count(factor, n)))
    _grid_singular_values(*model.kernel_parameters(), cos_axes, sin_axes, shape,
                          *map(float, _joint_one(model, float(theta0))),
                          factor.endswith('translational'), values)
    values = _scalar_from_singular_values(_oriented(values, factor), scalar)
    return _finish(values.reshape(tuple(shape.tolist())), clip, clip_percentile, log)
