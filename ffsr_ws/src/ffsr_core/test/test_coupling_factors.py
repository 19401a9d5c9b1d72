# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""Coupling factors and maps against numpy's SVD (docs/physics.md section 3, invariant 7)."""

from ffsr_core.coupling import (coupling_factor, coupling_map, DEFAULT_CLIP, FACTORS, SCALARS,
                                singular_value_range, singular_values)
from ffsr_core.cspace.grid import JointGrid
from ffsr_core.robot.kernels import cell_coupling_rows
from ffsr_core.robot.loader import robot_from_dict
import numpy as np
import pytest


def configurations(model, count=40, seed=0):
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (count, model.n_joints))


def forward_blocks(model, q, theta0=0.0):
    """Return {'translational': J_bv (..., 2, n), 'rotational': J_bw (..., 1, n)}."""
    j_bm = model.coupling_matrix(q, theta0)
    return {'translational': j_bm[..., :2, :], 'rotational': j_bm[..., 2:, :]}


def svd_values(matrices):
    """Ascending singular values (..., min(rows, cols)) by numpy's batched SVD."""
    return np.linalg.svd(matrices, compute_uv=False)[..., ::-1]


def test_compiled_rows_of_one_configuration_solve_the_momentum_equations(robot):
    """
    cell_coupling_rows (compiled, one configuration) gives J_bm = -H_b^-1 H_bm, any attitude.

    Against numpy's solve of the momentum matrices (their own, numpy, sums), and against
    RobotModel.coupling_matrix, which is made of it for batches.
    """
    qs = configurations(robot, count=20, seed=6)
    links, constants = robot.kernel_parameters()
    bx, by = robot.base.joint_offset
    n = robot.n_joints
    for q, theta0 in zip(qs, np.linspace(-3.0, 3.0, len(qs))):
        phi = theta0 + np.cumsum(q)
        rows = np.empty((3, n))
        cell_coupling_rows(links, constants, np.cos(phi), np.sin(phi),
                           np.cos(theta0) * bx - np.sin(theta0) * by,
                           np.sin(theta0) * bx + np.cos(theta0) * by,
                           np.empty(n), np.empty(n), rows[0], rows[1], rows[2])
        h_b, h_bm = robot.momentum_matrices(q, theta0)
        expected = -np.linalg.solve(h_b, h_bm)
        np.testing.assert_allclose(rows, expected, rtol=1e-10, atol=1e-13 * np.abs(expected).max())
        np.testing.assert_array_equal(rows, robot.coupling_matrix(q, theta0))


def test_forward_singular_values_match_svd(robot):
    q = configurations(robot)
    for kind, block in forward_blocks(robot, q).items():
        expected = svd_values(block)
        got = singular_values(robot, q, f'joint_to_base_{kind}')
        assert got.shape == expected.shape
        np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-15)


def test_base_to_joint_singular_values_are_reciprocals_and_match_the_pseudo_inverse(robot):
    """
    Invariant 7, against the SVD of numpy's pseudo-inverse.

    (these random configurations are away from the singular set).
    """
    q = configurations(robot, seed=1)
    for kind, block in forward_blocks(robot, q).items():
        forward = singular_values(robot, q, f'joint_to_base_{kind}')
        inverse = singular_values(robot, q, f'base_to_joint_{kind}')
        np.testing.assert_allclose(inverse, 1.0 / forward[..., ::-1], rtol=1e-14)
        np.testing.assert_allclose(inverse, svd_values(np.linalg.pinv(block)), rtol=1e-9)
        low, high = singular_value_range(robot, q, f'base_to_joint_{kind}')
        np.testing.assert_allclose(low * forward[..., -1], 1.0, rtol=1e-14)
        np.testing.assert_allclose(high * forward[..., 0], 1.0, rtol=1e-14)


def test_rotational_factor_is_the_norm_of_the_attitude_row(robot):
    q = configurations(robot, seed=2)
    norm = np.linalg.norm(robot.attitude_jacobian(q), axis=-1)
    for scalar in SCALARS:
        np.testing.assert_allclose(coupling_factor(robot, q, scalar=scalar), norm, rtol=1e-14)


def test_scalars(robot):
    q = configurations(robot, seed=3)
    values = svd_values(forward_blocks(robot, q)['translational'])
    expected = {'sigma_max': values[:, -1], 'sigma_min': values[:, 0],
                'mean': 0.5 * (values[:, 0] + values[:, -1]),
                'frobenius': np.linalg.norm(forward_blocks(robot, q)['translational'],
                                            axis=(-2, -1))}
    for scalar, value in expected.items():
        np.testing.assert_allclose(
            coupling_factor(robot, q, 'joint_to_base_translational', scalar), value, rtol=1e-10)


def test_factors_do_not_depend_on_the_base_attitude(robot):
    q = configurations(robot, seed=4)
    for factor in FACTORS:
        reference = singular_values(robot, q, factor, theta0=0.0)
        np.testing.assert_allclose(singular_values(robot, q, factor, theta0=1.3), reference,
                                   rtol=1e-12)


def test_single_joint_robot_has_one_translational_singular_value():
    one = robot_from_dict({'base': {'mass': 100.0, 'inertia': 4.0, 'joint_offset': [0.25, 0.0],
                                    'size': [0.5, 0.5]},
                           'links': [{'length': 0.5, 'mass': 10.0, 'inertia': 0.2, 'com': 0.25}],
                           'joint_limits': [[-3.0, 3.0]], 'periodic': [False]})
    q = np.linspace(-3.0, 3.0, 7)[:, None]
    values = singular_values(one, q, 'joint_to_base_translational')
    assert values.shape == (7, 1)
    np.testing.assert_allclose(values[:, 0], np.linalg.norm(one.coupling_matrix(q)[:, :2, 0],
                                                            axis=-1), rtol=1e-14)


def test_inverse_factor_is_infinite_at_the_singular_set_and_clipped(robot_presets):
    """
    spart_2dof stretched along the base x axis (its mount direction).

    Every lever arm is along x, so J_bv has rank 1 exactly and its inverse factor blows up.
    """
    spart = robot_presets['spart_2dof']
    stretched = np.zeros((1, 2))
    low, high = singular_value_range(spart, stretched, 'joint_to_base_translational')
    assert low[0] == 0.0 and high[0] > 1e-2
    assert singular_value_range(spart, stretched, 'base_to_joint_translational')[1][0] == np.inf
    factor = 'base_to_joint_translational'
    assert coupling_factor(spart, stretched, factor)[0] == DEFAULT_CLIP
    assert coupling_factor(spart, stretched, factor, clip=None)[0] == np.inf
    assert coupling_factor(spart, stretched, factor, clip=50.0)[0] == 50.0


def test_clip_percentile_and_log_scaling(robot):
    q = configurations(robot, count=200, seed=5)
    factor = 'base_to_joint_translational'
    raw = coupling_factor(robot, q, factor, clip=None)
    capped = coupling_factor(robot, q, factor, clip_percentile=90)
    ceiling = np.percentile(raw, 90)
    np.testing.assert_allclose(capped, np.minimum(raw, ceiling), rtol=1e-15)
    # With a ceiling C the log map of sigma_max(J+) is minus that of sigma_min(J),
    # both clamped to [-log C, log C].
    clip = 30.0
    inverse = coupling_factor(robot, q, factor, 'sigma_max', clip=clip, log=True)
    forward = coupling_factor(robot, q, 'joint_to_base_translational', 'sigma_min',
                              clip=clip, log=True)
    np.testing.assert_allclose(inverse, -forward, rtol=1e-12, atol=1e-15)
    assert inverse.max() <= np.log10(clip) + 1e-15


def test_coupling_map_matches_pointwise_values_in_grid_order(robot):
    axes = [np.linspace(-3.0, 3.0, 5 + 2 * k) + 0.1 * k for k in range(robot.n_joints)]
    grid = np.stack(np.meshgrid(*axes, indexing='ij'), axis=-1)
    for factor in FACTORS:
        expected = coupling_factor(robot, grid, factor, 'mean')
        # Axes of unequal lengths: every step of the leading axes shows in the order.
        got = coupling_map(robot, axes, factor, 'mean')
        assert got.shape == tuple(a.size for a in axes)
        np.testing.assert_allclose(got, expected, rtol=1e-14)


def test_coupling_map_on_the_paper_grid(robot_presets):
    model = robot_presets['ffsr_default']
    axes = (np.arange(315) * 0.01 + 0.005, np.arange(629) * 0.01 + 0.005)
    values = coupling_map(model, axes)
    assert values.shape == (315, 629)
    assert np.all(np.isfinite(values)) and values.min() > 0.0
    # A map worth drawing: clear hot and cold zones.
    assert values.max() > 1.5 * values.min()


@pytest.mark.parametrize('name', ['ffsr_default', 'spart_2dof', 'three_joint_payload'])
def test_coupling_map_agrees_with_the_svd_of_every_cell(robot_presets, name):
    """
    Every factor and scalar on a whole grid against numpy's SVD of the stacked J_bm.

    The 2-joint robots on the paper grid (0.01 rad cells), the 3-joint one on 0.1 rad cells,
    at a base attitude off zero. A backward-stable computation of the singular values is
    accurate to rounding relative to the largest one, so a sigma_min next to the singular set
    (1e-8 of sigma_max in some cells) is compared with that absolute tolerance; everything else
    to 1e-12 relative, the base->joint factors with the default ceiling as the maps use them.
    """
    model = robot_presets[name]
    grid = JointGrid.for_robot(model, 0.01 if model.n_joints == 2 else 0.1)
    theta0 = 0.4
    blocks = forward_blocks(model, grid.cell_centres(), theta0)
    svd = {kind: svd_values(block) for kind, block in blocks.items()}
    for kind, values in svd.items():
        low, high = values[..., 0], values[..., -1]
        got_low = coupling_map(model, grid.axes, f'joint_to_base_{kind}', 'sigma_min', theta0)
        got_high = coupling_map(model, grid.axes, f'joint_to_base_{kind}', 'sigma_max', theta0)
        np.testing.assert_allclose(got_high, high, rtol=1e-12, atol=0)
        np.testing.assert_allclose(got_low, low, rtol=0, atol=1e-12 * high.max())
        frobenius = np.linalg.norm(blocks[kind], axis=(-2, -1))
        np.testing.assert_allclose(
            coupling_map(model, grid.axes, f'joint_to_base_{kind}', 'frobenius', theta0),
            frobenius, rtol=1e-12, atol=0)
        with np.errstate(divide='ignore'):
            inverse = 1.0 / values[..., ::-1]
        expected = {'sigma_max': inverse[..., -1], 'sigma_min': inverse[..., 0],
                    'mean': 0.5 * (inverse[..., 0] + inverse[..., -1]),
                    'frobenius': np.sqrt(np.sum(inverse * inverse, axis=-1))}
        for scalar, value in expected.items():
            got = coupling_map(model, grid.axes, f'base_to_joint_{kind}', scalar, theta0)
            np.testing.assert_allclose(got, np.minimum(value, DEFAULT_CLIP), rtol=1e-12, atol=0,
                                       err_msg=f'{kind} {scalar}')


def test_unknown_names_list_the_valid_ones(robot):
    q = configurations(robot, count=2)
    with pytest.raises(ValueError, match='joint_to_base_rotational'):
        coupling_factor(robot, q, 'rotational')
    with pytest.raises(ValueError, match='sigma_max, sigma_min, mean, frobenius'):
        coupling_factor(robot, q, scalar='max')
    with pytest.raises(ValueError, match='one axis per joint'):
        coupling_map(robot, [np.zeros(3)] * (robot.n_joints + 1))


def test_frobenius_is_the_rms_gain_times_sqrt_of_the_input_count(robot):
    """
    ``frobenius`` = sqrt(sum sigma^2) = RMS gain times sqrt(n), as documented.

    The RMS of |J u| over an orthonormal set of unit input rates (the isotropic RMS) times sqrt(n)
    for the n joints; and the rotational factor's scalars all give |J_bw| (one singular value).
    """
    q = configurations(robot, seed=7)
    j_bv = forward_blocks(robot, q)['translational']                # (N, 2, n)
    n = robot.n_joints
    rms = np.sqrt(np.mean(np.sum(j_bv * j_bv, axis=-2), axis=-1))   # over u = e_1..e_n
    np.testing.assert_allclose(
        coupling_factor(robot, q, 'joint_to_base_translational', 'frobenius'),
        rms * np.sqrt(n), rtol=1e-10)
    j_bw = np.linalg.norm(robot.attitude_jacobian(q), axis=-1)
    for scalar in ('sigma_max', 'sigma_min', 'mean', 'frobenius'):
        np.testing.assert_allclose(
            coupling_factor(robot, q, 'joint_to_base_rotational', scalar), j_bw, rtol=1e-10)
