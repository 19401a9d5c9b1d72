# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""Coupling normalisation, periodic clearance, the hybrid overlay and build_maps."""

from dataclasses import replace

from ffsr_core.cspace.grid import JointGrid
from ffsr_core.cspace.hybrid_map import (build_maps, clearance_map, CouplingNormalisation,
                                         hybrid_layer, MapOptions, normalise_coupling)
from ffsr_core.cspace.obstruction_map import obstruction_map
from ffsr_core.scenario import load_scenario
import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt

OBSTACLE = {'id': 'block', 'polygon': [[0.6, 0.3], [0.9, 0.3], [0.9, 0.6], [0.6, 0.6]]}


def small_scenario(**maps):
    return load_scenario({
        'robot': 'spart_2dof',
        'base': {'pose': [0.0, 0.0, 0.2], 'mode': 'free_floating'},
        'grid': {'resolution': 0.05},
        'obstacles': [OBSTACLE],
        'start': {'joints': [0.3, 0.4]},
        'goal': {'joints': [-1.0, 1.0]},
        'maps': maps,
    })


def test_normalise_coupling_records_min_max_and_handles_inf():
    raw = np.array([[2.0, 4.0], [3.0, np.inf]])
    coupling, norm = normalise_coupling(raw, 'joint_to_base_rotational', 'sigma_max')
    assert norm == CouplingNormalisation(2.0, 4.0, 'joint_to_base_rotational', 'sigma_max')
    np.testing.assert_allclose(coupling, [[0.0, 1.0], [0.5, 1.0]])
    np.testing.assert_allclose(norm.apply([1.0, 3.0, 5.0]), [0.0, 0.5, 1.0])
    flat, _ = normalise_coupling(np.full((2, 2), 7.0), 'joint_to_base_rotational', 'mean')
    assert not flat.any()
    with pytest.raises(ValueError, match='NaN'):
        normalise_coupling(np.array([1.0, np.nan]), 'joint_to_base_rotational', 'mean')
    with pytest.raises(ValueError, match='no finite'):
        normalise_coupling(np.array([np.inf]), 'joint_to_base_rotational', 'mean')


def periodic_distances(obstructed, grid):
    """Brute force: every cell against every obstructed cell, periodic axes wrapped."""
    cells = np.argwhere(np.ones(grid.shape, bool))
    blocked = np.argwhere(obstructed)
    delta = np.abs(cells[:, None, :] - blocked[None, :, :])
    shape = np.asarray(grid.shape)
    delta = np.where(grid.periodic, np.minimum(delta, shape - delta), delta)
    return np.sqrt(np.sum((delta * grid.resolution) ** 2, axis=-1)).min(axis=1).reshape(grid.shape)


@pytest.mark.parametrize('periodic', [(False, True), (True, True), (False, False)])
def test_clearance_is_the_periodic_distance_to_the_nearest_obstructed_cell(periodic):
    lower, upper = [0.0, 0.0], [2 * np.pi, 2 * np.pi]
    grid = JointGrid(lower, upper, [0.3, 0.2], periodic)
    rng = np.random.default_rng(4)
    obstructed = rng.random(grid.shape) < 0.02
    expected = periodic_distances(obstructed, grid)
    np.testing.assert_allclose(clearance_map(obstructed, grid), expected)
    # One obstructed cell on the seam: its neighbour across the seam is one cell away.
    seam = np.zeros(grid.shape, bool)
    seam[5, 0] = True
    clearance = clearance_map(seam, grid)
    expected = grid.resolution[1] if periodic[1] else (grid.shape[1] - 1) * grid.resolution[1]
    assert clearance[5, -1] == pytest.approx(expected)
    assert np.isinf(clearance_map(np.zeros(grid.shape, bool), grid)).all()


def scipy_clearance(obstructed, grid):
    """Return scipy's Euclidean distance transform of the map wrap-padded by half a turn."""
    pad = [(c // 2 + 1,) * 2 if p else (0, 0) for c, p in zip(grid.shape, grid.periodic)]
    distance = distance_transform_edt(np.pad(~obstructed, pad, mode='wrap'),
                                      sampling=grid.resolution)
    return distance[tuple(slice(lo, lo + c) for (lo, _), c in zip(pad, grid.shape))]


def test_clearance_equals_scipys_distance_transform_to_the_bit():
    """Random maps of 2 and 3 joints, unequal cell sizes, any periodic axes; the paper grid."""
    rng = np.random.default_rng(7)
    for trial in range(40):
        joints = 2 if trial < 32 else 3
        periodic = tuple(bool(p) for p in rng.random(joints) < 0.6)
        cells = rng.uniform(0.03, 0.3, joints) if joints == 2 else rng.uniform(0.2, 0.4, joints)
        grid = JointGrid([0.0] * joints, [2 * np.pi] * joints, cells, periodic)
        obstructed = rng.random(grid.shape) < rng.choice([0.002, 0.02, 0.2, 0.6])
        if obstructed.any():
            np.testing.assert_array_equal(clearance_map(obstructed, grid),
                                          scipy_clearance(obstructed, grid))
    maps = build_maps(load_scenario('default'))
    np.testing.assert_array_equal(maps.clearance, scipy_clearance(maps.obstructed, maps.grid))


def test_hybrid_layer_weights_and_forbids_obstructed_cells():
    coupling = np.array([[0.0, 0.5], [1.0, 0.2]])
    obstructed = np.array([[False, False], [False, True]])
    clearance = np.array([[0.1, 1.0], [0.25, 0.0]])
    options = MapOptions(coupling_weight=1.0, clearance_weight=3.0, clearance_range=0.5)
    hybrid = hybrid_layer(coupling, obstructed, clearance, options)
    assert hybrid[1, 1] == np.inf
    expected = [(0.0 + 3 * 0.8) / 4, 0.5 / 4, (1.0 + 3 * 0.5) / 4]
    np.testing.assert_allclose(hybrid[~obstructed], expected)
    only_coupling = hybrid_layer(coupling, obstructed, clearance, MapOptions())
    np.testing.assert_allclose(only_coupling[~obstructed], coupling[~obstructed])


def test_build_maps_from_a_scenario():
    scenario = small_scenario(clearance_weight=1.0, clearance_range=0.4)
    maps = build_maps(scenario)
    grid = scenario.grid
    for layer in (maps.coupling, maps.coupling_raw, maps.obstructed, maps.clearance, maps.hybrid):
        assert layer.shape == grid.shape
    assert maps.options.reference_q == (0.3, 0.4)
    assert set(maps.timings) == {'coupling', 'obstruction', 'clearance', 'hybrid', 'total'}
    # The rotational coupling: |J_bw|, the row the model's coupling matrix gives.
    q = grid.cell_centres()
    j_bw = scenario.robot.coupling_matrix(q, 0.2)[..., 2, :]
    raw = np.linalg.norm(j_bw, axis=-1)
    np.testing.assert_allclose(maps.coupling_raw, raw, rtol=1e-10)
    low, high = raw.min(), raw.max()
    np.testing.assert_allclose(maps.coupling, (raw - low) / (high - low), atol=1e-12)
    assert (maps.normalisation.min, maps.normalisation.max) == pytest.approx((low, high))
    expected = obstruction_map(scenario.robot, scenario.obstacles, grid, 9, 'free_floating',
                               (0.0, 0.0, 0.2), (0.3, 0.4))
    np.testing.assert_array_equal(maps.obstructed, expected)
    assert 0 < expected.sum() < expected.size
    np.testing.assert_array_equal(np.isfinite(maps.hybrid), maps.free)
    assert maps.hybrid[maps.free].min() >= 0 and maps.hybrid[maps.free].max() <= 1
    # Only the obstacles change: the coupling layer is reused, the rest follows them.
    moved = scenario.with_obstacles([[[-0.9, 0.3], [-0.6, 0.3], [-0.6, 0.6]]])
    again = build_maps(moved, previous=maps)
    assert again.coupling_raw is maps.coupling_raw and again.coupling is maps.coupling
    assert again.normalisation == maps.normalisation
    assert not np.array_equal(again.obstructed, maps.obstructed)


def test_build_maps_reuses_the_coupling_layer_only_when_its_inputs_are_equal():
    scenario = small_scenario()
    maps = build_maps(scenario)
    unchanged = [scenario.with_obstacles([]),
                 scenario.with_base((0.5, -0.3, 0.2), 'fixed'),
                 scenario.with_maps(samples_per_cell=1, clearance_weight=2.0),
                 small_scenario()]  # the robot loaded again: another object, equal values
    for other in unchanged:
        assert build_maps(other, previous=maps).coupling_raw is maps.coupling_raw
    changed = [scenario.with_base((0.0, 0.0, 0.3)), scenario.with_grid(0.04),
               scenario.with_maps(factor='joint_to_base_translational'),
               scenario.with_maps(scalar='sigma_min'), scenario.with_maps(coupling_clip=2.0),
               scenario.with_maps(coupling_log=True),
               scenario.with_maps(coupling_clip_percentile=90.0),
               replace(scenario, robot=replace(scenario.robot, payload_mass=1.0))]
    for other in changed:
        again = build_maps(other, previous=maps)
        assert again.coupling_raw is not maps.coupling_raw
        np.testing.assert_array_equal(again.coupling_raw, build_maps(other).coupling_raw)


@pytest.mark.parametrize('samples, mode', [('conservative', 'free_floating'), (9, 'fixed')])
def test_build_maps_updates_the_obstruction_after_obstacle_changes(changed_scene, samples, mode):
    """
    Each rebuild with previous maps equals a fresh build, every layer; it names them.

    Only when what the obstruction depends on is equal (else: a fresh build, no predecessor).
    """
    scenario = small_scenario(samples_per_cell=samples).with_base(mode=mode)
    maps, rng, differ = build_maps(scenario), np.random.default_rng(3), 0
    for _ in range(8):
        changed = scenario.with_obstacles(changed_scene(rng, maps.polygons, 1.0))
        updated, fresh = build_maps(changed, previous=maps), build_maps(changed)
        assert updated.predecessor is maps and fresh.predecessor is None
        for name in ('obstructed', 'clearance', 'hybrid', 'coupling'):
            np.testing.assert_array_equal(getattr(updated, name), getattr(fresh, name))
        differ += not np.array_equal(fresh.obstructed, maps.obstructed)
        maps = updated
    assert differ >= 4
    for other in (changed.with_base((0.1, 0.0, 0.0)), changed.with_maps(samples_per_cell=1),
                  changed.with_maps(link_geometry='segment'),
                  replace(changed, robot=replace(changed.robot, payload_mass=2.0))):
        again = build_maps(other, previous=maps)
        assert again.predecessor is None
        np.testing.assert_array_equal(again.obstructed, build_maps(other).obstructed)


def test_build_maps_from_a_model(robot_presets):
    model = robot_presets['spart_2dof']
    grid = JointGrid.for_robot(model, 0.1)
    options = MapOptions(samples_per_cell='conservative', base_mode='fixed',
                         factor='joint_to_base_translational', scalar='mean')
    maps = build_maps(model, [OBSTACLE], grid, options)
    assert maps.grid is grid and maps.normalisation.factor == 'joint_to_base_translational'
    np.testing.assert_array_equal(
        maps.obstructed, obstruction_map(model, [OBSTACLE], grid, 'conservative', 'fixed'))
    assert maps.polygons[0].id == 'block'
    assert not build_maps(model).obstructed.any()


def test_the_default_scenario_builds_with_its_start_free():
    scenario = load_scenario('default')
    maps = build_maps(scenario)
    start = np.asarray(maps.options.reference_q)
    np.testing.assert_allclose(start, scenario.reference_configuration())
    assert maps.free[tuple(scenario.grid.index_of(start))]
    assert maps.grid.shape == scenario.grid.shape


@pytest.mark.parametrize('field, value', [
    ('factor', 'joint_to_base'), ('scalar', 'max'), ('samples_per_cell', 0),
    ('samples_per_cell', 'dense'), ('samples_per_cell', True), ('link_geometry', 'capsule'),
    ('base_mode', 'floating'), ('base_pose', (0.0, 0.0)), ('base_pose', (0.0, np.nan, 0.0)),
    ('coupling_weight', -1.0), ('clearance_weight', np.inf), ('clearance_range', 0.0),
    ('coupling_clip', 0.0), ('coupling_clip_percentile', 101), ('coupling_log', 'yes'),
    ('reference_q', (0.0, np.nan)),
])
def test_bad_map_options_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        MapOptions(**{field: value})


def test_weights_must_not_both_be_zero():
    with pytest.raises(ValueError, match='both be 0'):
        MapOptions(coupling_weight=0.0, clearance_weight=0.0)


def test_default_samples_are_three_per_axis_for_any_joint_count(robot_presets):
    """The default samples_per_cell is 3 per axis: 27 for three joints, 9 for two."""
    from ffsr_core.cspace.polygons import validate_polygons
    model = robot_presets['three_joint_payload']
    grid = JointGrid.for_robot(model, 0.9)
    block = validate_polygons([[[1.2, -0.4], [2.0, -0.4], [2.0, 0.6], [1.2, 0.6]]])
    fixed = MapOptions(base_mode='fixed')
    maps = build_maps(model, block, grid, fixed)
    explicit = build_maps(model, block, grid, MapOptions(base_mode='fixed', samples_per_cell=27))
    assert maps.options.samples_per_cell == 27
    assert 0 < maps.obstructed.sum() < maps.obstructed.size
    np.testing.assert_array_equal(maps.obstructed, explicit.obstructed)
    np.testing.assert_array_equal(obstruction_map(model, block, grid, base_mode='fixed'),
                                  explicit.obstructed)
    with pytest.raises(ValueError, match=r'\[1, 8, 27\].*3 joints'):
        build_maps(model, block, grid, MapOptions(base_mode='fixed', samples_per_cell=9))
    two = robot_presets['spart_2dof']
    grid2 = JointGrid.for_robot(two, 0.2)
    assert build_maps(two, [OBSTACLE], grid2, MapOptions()).options.samples_per_cell == 9
    np.testing.assert_array_equal(
        build_maps(two, [OBSTACLE], grid2, MapOptions()).obstructed,
        build_maps(two, [OBSTACLE], grid2, MapOptions(samples_per_cell=9)).obstructed)


def test_paper_grid_maps_agree_with_a_straightforward_computation():
    """
    build_maps on the default scene against numpy's SVD of every cell's J_bm and the formulas.

    The coupling layer to 1e-12 (relative for the raw values, absolute for the normalised
    ones), the obstruction cells identical to obstruction_map's, the hybrid layer infinite on
    exactly those cells and equal elsewhere to 1e-12; with the base turned off zero and the
    clearance weighted, so both terms of the overlay count.
    """
    scenario = load_scenario('default').with_base((0.1, -0.2, 0.3))
    scenario = scenario.with_maps(factor='joint_to_base_translational', scalar='mean',
                                  clearance_weight=0.5)
    maps = build_maps(scenario)
    grid, options = scenario.grid, maps.options
    assert grid.shape == (314, 628)
    j_bv = scenario.robot.coupling_matrix(grid.cell_centres(), options.base_pose[2])[..., :2, :]
    values = np.linalg.svd(j_bv, compute_uv=False)
    raw = 0.5 * (values[..., 0] + values[..., 1])
    np.testing.assert_allclose(maps.coupling_raw, raw, rtol=1e-12, atol=0)
    coupling = (raw - raw.min()) / (raw.max() - raw.min())
    np.testing.assert_allclose(maps.coupling, coupling, rtol=0, atol=1e-12)
    obstructed = obstruction_map(scenario.robot, scenario.obstacles, grid,
                                 options.samples_per_cell, options.base_mode, options.base_pose,
                                 options.reference_q, options.link_geometry)
    np.testing.assert_array_equal(maps.obstructed, obstructed)
    assert 0 < obstructed.sum() < obstructed.size
    closeness = np.maximum(0.0, 1.0 - maps.clearance / options.clearance_range)
    hybrid = (coupling + 0.5 * closeness) / 1.5
    np.testing.assert_array_equal(np.isinf(maps.hybrid), obstructed)
    np.testing.assert_allclose(maps.hybrid[~obstructed], hybrid[~obstructed], rtol=0, atol=1e-12)
    # From its own coupling and clearance layers the overlay is the numpy formula to the bit.
    closeness = np.maximum(0.0, 1.0 - maps.clearance / options.clearance_range)
    np.testing.assert_array_equal(
        maps.hybrid, np.where(obstructed, np.inf, (maps.coupling + 0.5 * closeness) / 1.5))
