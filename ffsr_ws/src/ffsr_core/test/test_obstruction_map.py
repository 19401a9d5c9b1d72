# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Obstruction map.

contact at the limit, periodic seam, equality with the per-sample brute force
(collision.robot_collides), and the conservative policy's guarantee.
"""

import sys

from ffsr_core.cspace.collision import base_poses, robot_boxes, robot_collides
from ffsr_core.cspace.grid import JointGrid
from ffsr_core.cspace.obstruction_map import displacement_bounds, obstruction_map, sample_offsets
from ffsr_core.cspace.polygons import validate_polygons
from ffsr_core.geometry import perp, unit
from ffsr_core.scenario import load_scenario
import numpy as np
import pytest

# The module, not the function of the same name that ffsr_core.cspace exports.
OBSTRUCTION = sys.modules['ffsr_core.cspace.obstruction_map']

MODES = ('fixed', 'free_floating')
POSE = (0.1, -0.2, 0.3)      # base pose at the reference configuration
REFERENCE = (1.2, 2.0)       # the "start" configuration where POSE holds


def random_scene(rng, reach: float, count: int = 4):
    """Random triangles around the robot plus one non-convex polygon (an arrow)."""
    polygons = []
    for _ in range(count):
        centre = rng.uniform(-reach, reach, 2)
        size = rng.uniform(0.15, 0.6)
        angles = np.sort(rng.uniform(0, 2 * np.pi, 3))
        polygons.append(centre + size * unit(angles))
    arrow = np.array([[0, 0], [1, 0], [1, 1], [0.5, 0.3], [0, 1]], float) * rng.uniform(0.3, 0.7)
    polygons.append(arrow + rng.uniform(-reach, reach, 2))
    return polygons


def cells_to_check(obstructed: np.ndarray, rng, count: int = 1200) -> np.ndarray:
    """
    Random cells plus every cell on the boundary of the obstructed set, (k, n) indices.

    The boundary is where a wrong sample or bound would show.
    """
    edge = np.zeros_like(obstructed)
    for axis in range(obstructed.ndim):
        edge |= obstructed != np.roll(obstructed, 1, axis=axis)
    chosen = np.argwhere(edge)
    random = np.stack([rng.integers(0, c, count) for c in obstructed.shape], axis=-1)
    return np.unique(np.concatenate((chosen, random)), axis=0)


def brute_force(model, polygons, grid, cells, samples, mode, geometry='rectangle'):
    """Per-sample reference: a cell is obstructed when robot_collides at any sample."""
    q = grid.angle_of(cells)[:, None, :] + sample_offsets(grid, samples)
    poses = base_poses(model, q, mode, POSE, REFERENCE)
    return robot_collides(model, q, poses, polygons, geometry).any(axis=-1)


def test_sample_offsets_are_the_documented_lattice():
    grid = JointGrid(resolution=0.3)
    r1, r2 = grid.resolution

    def lattice(fractions):
        return {(round(a * r1, 12), round(b * r2, 12)) for a in fractions for b in fractions}

    assert {tuple(np.round(o, 12)) for o in sample_offsets(grid, 9)} == lattice((-1 / 3, 0, 1 / 3))
    assert {tuple(np.round(o, 12)) for o in sample_offsets(grid, 4)} == lattice((-0.25, 0.25))
    assert sample_offsets(grid, 1).tolist() == [[0.0, 0.0]]
    for bad in (2, 3, 8, 0, True, 'dense'):
        with pytest.raises(ValueError, match='samples_per_cell'):
            sample_offsets(grid, bad)


def body_geometry(model, q, mode):
    """
    Independent of the library.

    base corners, and link 2's tip, direction and half width, from the model's own kinematics.
    """
    pose = np.array(POSE)
    if mode == 'free_floating':
        com = model.system_com(np.array(REFERENCE), pose)
        pose = np.append(model.base_position_for_com(q, pose[2], com), pose[2])
    kin = model.forward_kinematics(q, pose)
    half_width = 0.5 * model.links[-1].width
    return kin.base_corners, kin.end_effector, unit(kin.link_angles[-1]), half_width


@pytest.mark.parametrize('mode', MODES)
def test_just_touching_is_obstructed_and_just_clear_is_free(robot_presets, mode):
    model = robot_presets['ffsr_default']
    grid = JointGrid.for_robot(model, 0.05)
    q = grid.angle_of([20, 30])
    corners, tip, along, half_width = body_geometry(model, q, mode)
    across = perp(along)
    outward = corners[0] - corners[2]
    outward /= np.linalg.norm(outward)
    for gap, expected in ((-1e-9, True), (1e-9, False)):
        # A wedge whose apex sits on the middle of link 2's end face, and one on a base corner.
        wedge = tip + gap * along + np.array([[0, 0], [0.3, 0.2], [0.3, -0.2]]) @ [along, across]
        corner = corners[0] + gap * outward \
            + np.array([[0, 0], [0.3, 0.2], [0.3, -0.2]]) @ [outward, perp(outward)]
        for polygon in (wedge, corner):
            found = obstruction_map(model, [polygon], grid, 1, mode, POSE, REFERENCE)
            assert found[20, 30] is np.bool_(expected), (gap, polygon)
            poses = base_poses(model, q, mode, POSE, REFERENCE)
            assert robot_collides(model, q, poses, [polygon]) == expected
    # A link of width 0.1 reaches 0.05 sideways of its centre line: rectangle vs segment.
    side = tip - 0.1 * along + (half_width - 1e-9) * across
    sliver = side + np.array([[0, 0], [0.05, 0.3], [-0.05, 0.3]]) @ np.array([along, across])
    assert obstruction_map(model, [sliver], grid, 1, mode, POSE, REFERENCE)[20, 30]
    assert not obstruction_map(model, [sliver], grid, 1, mode, POSE, REFERENCE, 'segment')[20, 30]


@pytest.mark.parametrize('mode', MODES)
@pytest.mark.parametrize('seed', [0, 1, 2])
def test_nine_sample_map_equals_the_per_sample_brute_force(robot_presets, mode, seed):
    model = robot_presets['ffsr_default']
    rng = np.random.default_rng(seed)
    polygons = random_scene(rng, 3.2)
    grid = JointGrid.for_robot(model, 0.05)
    geometry = 'segment' if seed == 2 else 'rectangle'
    found = obstruction_map(model, polygons, grid, 9, mode, POSE, REFERENCE, geometry)
    assert 0 < found.sum() < found.size
    cells = cells_to_check(found, rng)
    expected = brute_force(model, polygons, grid, cells, 9, mode, geometry)
    np.testing.assert_array_equal(found[tuple(cells.T)], expected)


@pytest.mark.parametrize('samples', [1, 4])
def test_one_and_four_samples_equal_the_brute_force(robot_presets, samples):
    model = robot_presets['spart_2dof']
    rng = np.random.default_rng(10 + samples)
    grid = JointGrid.for_robot(model, 0.06)
    polygons = random_scene(rng, 1.1)
    found = obstruction_map(model, polygons, grid, samples, 'free_floating', POSE, REFERENCE)
    cells = cells_to_check(found, rng, 600)
    expected = brute_force(model, polygons, grid, cells, samples, 'free_floating')
    np.testing.assert_array_equal(found[tuple(cells.T)], expected)


def test_three_joints_equal_the_brute_force(robot_presets):
    model = robot_presets['three_joint_payload']
    rng = np.random.default_rng(7)
    grid = JointGrid.for_robot(model, 0.3)
    polygons = random_scene(rng, 2.2, 3)
    found = obstruction_map(model, polygons, grid, 1, 'free_floating', POSE, REFERENCE + (0.5,))
    assert 0 < found.sum() < found.size
    cells = cells_to_check(found, rng, 400)[::3]
    q = grid.angle_of(cells)
    poses = base_poses(model, q, 'free_floating', POSE, REFERENCE + (0.5,))
    expected = robot_collides(model, q, poses, polygons)
    np.testing.assert_array_equal(found[tuple(cells.T)], expected)


def test_obstruction_wraps_at_the_periodic_seam(robot_presets):
    model = robot_presets['ffsr_default']
    grid = JointGrid.for_robot(model, 0.02)
    # The stretched arm (q2 = 0, the seam of joint 2) pointing straight up touches it.
    kin = model.forward_kinematics(np.array([np.pi / 2, 0.0]), np.zeros(3))
    tip = kin.end_effector
    polygon = tip + np.array([[-0.05, -0.02], [0.05, -0.02], [0.0, 0.1]])
    found = obstruction_map(model, [polygon], grid, 9, 'fixed', (0.0, 0.0, 0.0))
    column = grid.index_of([np.pi / 2, 0.0])[0]
    last = grid.shape[1] - 1
    assert found[column, 0] and found[column, last]
    cells = np.array([[i, j] for i in range(column - 8, column + 9)
                      for j in (0, 1, 2, last - 2, last - 1, last)])
    q = grid.angle_of(cells)[:, None, :] + sample_offsets(grid, 9)
    expected = robot_collides(model, q, np.zeros(3), [polygon]).any(axis=-1)
    np.testing.assert_array_equal(found[tuple(cells.T)], expected)


@pytest.mark.parametrize('mode', MODES)
def test_displacement_bounds_hold_for_every_body_point(robot_presets, mode):
    model = robot_presets['three_joint_payload']
    bounds = displacement_bounds(model, mode)
    rng = np.random.default_rng(3)
    q = rng.uniform(-np.pi, np.pi, (2000, 3))
    dq = rng.normal(size=(2000, 3)) * 1e-6

    def corners(x):
        poses = base_poses(model, x, mode, POSE, REFERENCE + (0.0,))
        return robot_boxes(model, x, poses).corners()
    moved = np.linalg.norm(corners(q + dq) - corners(q), axis=-1).max(axis=-1)  # (2000, B)
    assert np.all(moved <= np.abs(dq) @ bounds.T * (1 + 1e-6))


@pytest.mark.parametrize('mode, geometry', [('fixed', 'rectangle'), ('free_floating', 'rectangle'),
                                            ('free_floating', 'segment')])
def test_conservative_contains_nine_and_its_free_cells_never_collide(robot_presets, mode,
                                                                     geometry):
    model = robot_presets['ffsr_default']
    rng = np.random.default_rng(5)
    polygons = random_scene(rng, 3.2)
    grid = JointGrid.for_robot(model, 0.05)
    nine = obstruction_map(model, polygons, grid, 9, mode, POSE, REFERENCE, geometry)
    safe = obstruction_map(model, polygons, grid, 'conservative', mode, POSE, REFERENCE, geometry)
    assert np.all(safe >= nine)
    assert safe.sum() < 1.5 * nine.sum()  # a bound, not a blanket
    # Dense random configurations in free cells, mostly those next to obstructed ones.
    cells = cells_to_check(safe, rng, 300)
    cells = cells[~safe[tuple(cells.T)]]
    offsets = rng.random((len(cells), 40, 2)) - 0.5
    offsets[:, :4] = [[-0.5, -0.5], [-0.5, 0.5], [0.5, -0.5], [0.5, 0.5]]  # the cell's corners too
    q = grid.angle_of(cells)[:, None, :] + offsets * grid.resolution
    poses = base_poses(model, q, mode, POSE, REFERENCE)
    assert not robot_collides(model, q, poses, polygons, geometry).any()


def test_conservative_catches_a_thin_obstacle_that_nine_samples_miss(robot_presets):
    model = robot_presets['ffsr_default']
    grid = JointGrid.for_robot(model, 0.05)
    cell = grid.index_of([0.8, 0.3])
    centre = grid.angle_of(cell)
    # Midway between sample configurations (samples sit at 0 and +-res/3 from the centre),
    # a needle on link 2 where no sample's link passes (nearly aligned links: every
    # sample shifts link 2 sideways there).
    q_between = centre + grid.resolution / 6
    kin = model.forward_kinematics(q_between, np.zeros(3))
    point = kin.joint_positions[1] + 0.5 * unit(kin.link_angles[1])
    needle = point + 1e-4 * np.array([[-1.0, -1.0], [1.0, -1.0], [0.0, 1.0]])
    samples = centre + sample_offsets(grid, 9)
    args = ('fixed', (0.0, 0.0, 0.0), None, 'segment')
    assert robot_collides(model, q_between, np.zeros(3), [needle], 'segment')
    assert not robot_collides(model, samples, np.zeros(3), [needle], 'segment').any()
    assert not obstruction_map(model, [needle], grid, 9, *args)[tuple(cell)]
    assert obstruction_map(model, [needle], grid, 'conservative', *args)[tuple(cell)]


def test_no_obstacles_and_bad_arguments(robot_presets):
    model = robot_presets['spart_2dof']
    grid = JointGrid.for_robot(model, 0.1)
    assert not obstruction_map(model, [], grid).any()
    with pytest.raises(ValueError, match='base_mode'):
        obstruction_map(model, [[[0, 0], [1, 0], [0, 1]]], grid, base_mode='floating')
    with pytest.raises(ValueError, match='link_geometry'):
        obstruction_map(model, [[[0, 0], [1, 0], [0, 1]]], grid, link_geometry='capsule')
    with pytest.raises(ValueError, match='grid has 3 joints'):
        obstruction_map(model, [], JointGrid([0, 0, 0], [1, 1, 1], 0.1))


@pytest.mark.parametrize('samples', (1, 'conservative'))
@pytest.mark.parametrize('mode', ('free_floating', 'fixed'))
def test_obstacles_out_of_reach_change_no_cell(samples, mode):
    """
    Far obstacles are dropped before the costly work (obstruction_map._within_reach).

    The map with 400 of them far away is the map without them, and one just inside the reach still
    counts.
    """
    scenario = load_scenario('default').with_grid(resolution=0.04).with_base(mode=mode)
    base = scenario.maps
    model = scenario.robot
    far = [[[x, y], [x + 0.05, y], [x, y + 0.05]] for x in np.linspace(-12, 12, 20)
           for y in (8.0, 9.0, -8.0, -9.0) for _ in range(5)]
    args = (scenario.grid, samples, mode, base.base_pose, scenario.reference_configuration())
    plain = obstruction_map(model, scenario.obstacles, *args)
    crowded = obstruction_map(model, list(scenario.obstacles) + far, *args)
    np.testing.assert_array_equal(plain, crowded)
    near = [[-2.6, 1.0], [-2.5, 1.0], [-2.6, 1.1]]   # within the stretched arm's reach
    assert obstruction_map(model, list(scenario.obstacles) + [near], *args).sum() > plain.sum()


@pytest.mark.parametrize('name, mode, samples, seed', [
    ('spart_2dof', 'free_floating', 'conservative', 0), ('spart_2dof', 'fixed', 9, 1),
    ('ffsr_default', 'free_floating', 9, 2), ('ffsr_default', 'fixed', 'conservative', 3),
    ('ffsr_default', 'free_floating', 1, 4),
    ('three_joint_payload', 'free_floating', 'conservative', 5)])
def test_an_update_after_obstacle_changes_equals_a_fresh_map(
        robot_presets, changed_scene, monkeypatch, name, mode, samples, seed):
    """
    Random moves, additions and removals: each update is the fresh map, cell for cell.

    Both periodic and bounded joints (spart_2dof: both periodic, ffsr_default: joint 2, the
    3-joint robot: all), both base modes and both policies; and each update decides only
    a part of the grid (the cells the changed obstacles can reach).
    """
    model = robot_presets[name]
    grid = JointGrid.for_robot(model, 0.04 if model.n_joints == 2 else 0.15)
    rng = np.random.default_rng(seed)
    polygons = []
    for _ in range(4):
        polygons = changed_scene(rng, polygons, model.reach, ['add'])
    args = (grid, samples, mode, POSE, (*REFERENCE, 0.5)[:model.n_joints])
    decided = []

    def spy(*args, **kwargs):
        within = args[5] if len(args) > 5 else kwargs.get('within')
        if within is not None:
            decided.append(within.mean())
        return contacts(*args, **kwargs)
    contacts = OBSTRUCTION._grown_contacts
    monkeypatch.setattr(OBSTRUCTION, '_grown_contacts', spy)
    before, differ = obstruction_map(model, polygons, *args), 0
    for _ in range(10):
        changed = changed_scene(rng, polygons, model.reach)
        fresh = obstruction_map(model, changed, *args)
        updated = obstruction_map(model, changed, *args, previous=(before, polygons))
        np.testing.assert_array_equal(updated, fresh)
        differ += not np.array_equal(fresh, before)
        polygons, before = changed, updated
    assert differ >= 5  # most changes change cells: the comparison can fail
    assert decided and min(decided) < 0.75  # an update decides a part of the grid


def test_an_update_without_changes_copies_and_checks_its_shape(robot_presets):
    model = robot_presets['spart_2dof']
    grid = JointGrid.for_robot(model, 0.1)
    polygons = validate_polygons(random_scene(np.random.default_rng(7), model.reach))
    before = obstruction_map(model, polygons, grid)
    again = obstruction_map(model, list(polygons), grid, previous=(before, polygons))
    assert again is not before
    np.testing.assert_array_equal(again, before)
    with pytest.raises(ValueError, match='previous cells of shape'):
        obstruction_map(model, polygons, grid, previous=(before[1:], polygons))
