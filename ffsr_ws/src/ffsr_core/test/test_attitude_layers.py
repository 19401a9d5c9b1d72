# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Attitude layers built together equal the layers built one by one.

cspace.obstruction_layers (the AttitudeStack's builder) against one conservative
obstruction_map per layer, what the stack built before: the default scene on the paper
grid, a scene of many small obstacles within reach, the fallback for decisions too close
to call, and the stack's batch building. Updates after obstacle changes against fresh
layers, and the stack of updated maps against a fresh stack. A layer's smallest clearance along
a path from a window about it against the distance transform of the whole layer.
"""

from dataclasses import replace
import sys

from ffsr_core import build_maps, load_scenario, planning_problem, prepare_planners
from ffsr_core.cspace.hybrid_map import clearance_map
from ffsr_core.cspace.obstruction_map import obstruction_layers, obstruction_map
from ffsr_core.problem import attitude_stack, ATTITUDE_WINDOW, interpolate, PlanningProblem
import numpy as np
import pytest

# The module, not the function of the same name that ffsr_core.cspace exports.
OBSTRUCTION = sys.modules['ffsr_core.cspace.obstruction_map']
WIDTH = 0.01  # rad, the stack's default layer width


def many_triangles(count: int = 400, size: float = 0.03) -> list:
    """Return ``count`` triangles of ``size`` m in two patches beside the base, within reach."""
    xs = np.linspace(1.8, 3.2, 20, endpoint=False)
    ys = np.linspace(0.2, 1.4, -(-count // 40), endpoint=False)
    corners = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    corners = np.concatenate((corners, corners * [-1.0, 1.0]))[:count]
    return [[[x, y], [x + size, y], [x, y + size]] for x, y in corners]


SCENES = {
    'default': lambda s: s,
    'many': lambda s: s.with_grid(resolution=0.02).with_obstacles(
        [*s.obstacles, *many_triangles()]),
}


def problem_of(scene: str):
    scenario = SCENES[scene](load_scenario('default'))
    return planning_problem(scenario, build_maps(scenario))


def one_by_one(problem, attitudes, width: float = WIDTH) -> np.ndarray:
    """Return the layers (L, *grid.shape) obstructed, one obstruction_map each (the old way)."""
    model, reference = problem.model, problem.reference_q
    return np.stack([obstruction_map(
        model, problem.maps.polygons, problem.grid, 'conservative', 'free_floating',
        (*model.base_position_for_com(reference, theta, problem.system_com), theta), reference,
        problem.maps.options.link_geometry, attitude_halfwidth=0.5 * width)
        for theta in attitudes])


def together(problem, attitudes, width: float = WIDTH) -> np.ndarray:
    return obstruction_layers(problem.model, problem.maps.polygons, problem.grid,
                              problem.base_pose, problem.reference_q,
                              problem.maps.options.link_geometry, attitudes,
                              attitude_halfwidth=0.5 * width)


@pytest.mark.parametrize('scene', SCENES)
def test_layers_built_together_equal_the_layers_one_by_one(scene):
    problem = problem_of(scene)
    theta = float(problem.base_pose[2])
    # Out of order and beyond the planners' first window, so that the order and the
    # widest turns are exercised too.
    attitudes = theta + WIDTH * np.array([3, -25, 0, 25, -1, 1, -12, 12, 40, -7])
    expected = one_by_one(problem, attitudes)
    np.testing.assert_array_equal(together(problem, attitudes), expected)
    # Something to compare: layers that obstruct a real part of the grid, and differ.
    assert 0.01 < expected.mean() < 0.5
    assert len({layer.tobytes() for layer in expected}) == len(attitudes)


def test_layers_do_not_depend_on_how_the_blocks_are_split_over_threads(monkeypatch):
    """One chunk of blocks per level, or many run on the thread pool: the same cells."""
    problem = problem_of('many')
    attitudes = float(problem.base_pose[2]) + WIDTH * np.arange(-6, 7)
    kernel, chunks = OBSTRUCTION._layer_kernel, []

    def spy(*args):
        chunks.append(len(args[12]) - 1)  # the parents of this chunk
        return kernel(*args)
    monkeypatch.setattr(OBSTRUCTION, '_layer_kernel', spy)
    monkeypatch.setattr(OBSTRUCTION, 'LAYER_THREADS', 1)
    alone = together(problem, attitudes)
    single = len(chunks)  # one per level and body
    monkeypatch.setattr(OBSTRUCTION, 'LAYER_THREADS', 2)
    monkeypatch.setattr(OBSTRUCTION, 'CHUNKS_PER_THREAD', 8)
    np.testing.assert_array_equal(together(problem, attitudes), alone)
    assert len(chunks) - single > 2 * single  # really split
    np.testing.assert_array_equal(alone, one_by_one(problem, attitudes))


def test_preparing_the_planners_builds_their_first_layers_in_one_call(monkeypatch):
    """The potential fields' layer and the graph planners' window: one call, not two."""
    problem = problem_of('default')
    calls = []

    def spy(*args, **kwargs):
        calls.append(len(args[6]))
        return obstruction_layers(*args, **kwargs)
    monkeypatch.setattr(sys.modules['ffsr_core.problem.attitude'], 'obstruction_layers', spy)
    prepare_planners(problem)
    window = attitude_stack(problem).layers_within(ATTITUDE_WINDOW)
    assert calls == [2 * window + 1]


def test_a_layer_with_a_decision_too_close_to_call_is_built_one_by_one(monkeypatch):
    """
    A tolerance of 5 mm leaves many decisions to the per-layer map: still the same cells.

    The spy shows that those layers went through obstruction_map, and that the others did
    not.
    """
    problem = problem_of('many')
    attitudes = float(problem.base_pose[2]) + WIDTH * np.arange(-4, 5)
    expected = one_by_one(problem, attitudes)
    calls = []

    def spy(*args, **kwargs):
        calls.append(args[5][2])
        return obstruction_map(*args, **kwargs)
    monkeypatch.setattr(OBSTRUCTION, 'obstruction_map', spy)
    monkeypatch.setattr(OBSTRUCTION, 'LAYER_TOLERANCE', 5e-3)
    np.testing.assert_array_equal(together(problem, attitudes), expected)
    assert calls and set(calls) <= set(attitudes)
    monkeypatch.setattr(OBSTRUCTION, 'LAYER_TOLERANCE', 1e-9)
    calls.clear()
    np.testing.assert_array_equal(together(problem, attitudes), expected)
    assert not calls


def test_no_layers_no_obstacles_and_a_bad_halfwidth():
    problem = problem_of('default')
    grid = problem.grid
    assert together(problem, []).shape == (0, *grid.shape)
    empty = obstruction_layers(problem.model, [], grid, problem.base_pose, problem.reference_q,
                               attitudes=[0.0, 0.1])
    assert empty.shape == (2, *grid.shape) and not empty.any()
    with pytest.raises(ValueError, match='attitude_halfwidth'):
        together(problem, [0.0], width=-0.01)


def test_the_stack_builds_a_window_in_one_call_and_keeps_its_layers(monkeypatch):
    problem = problem_of('default')
    stack = attitude_stack(problem)
    calls = []

    def spy(*args, **kwargs):
        calls.append(len(args[6]))
        return obstruction_layers(*args, **kwargs)
    monkeypatch.setattr(sys.modules['ffsr_core.problem.attitude'], 'obstruction_layers', spy)
    first, layers = stack.free_layers(-3, 3)
    assert (first, layers.shape, calls) == (-3, (7, problem.grid.size), [7])
    expected = ~one_by_one(problem, [stack.attitude(k) for k in range(-3, 4)])
    np.testing.assert_array_equal(layers, expected.reshape(7, -1))
    np.testing.assert_array_equal(stack.free(2), expected[5])
    assert calls == [7]  # kept
    stack.free_layers(-4, 3)  # only the missing layer is built
    np.testing.assert_array_equal(stack.free(-4), ~one_by_one(problem, [stack.attitude(-4)])[0])
    assert calls == [7, 1]


def test_layers_updated_after_obstacle_changes_equal_fresh_layers(changed_scene, monkeypatch):
    """
    Random moves, additions and removals: each update is the fresh stack, cell for cell.

    Also with a tolerance of 5 mm, so that some layers go through obstruction_layer's
    update (one layer updated by itself).
    """
    scenario = load_scenario('default').with_grid(resolution=0.02)
    problem = planning_problem(scenario, build_maps(scenario))
    attitudes = float(problem.base_pose[2]) + WIDTH * np.array([2, -9, 0, 9, -1, 1, -4, 4])
    polygons, rng = problem.maps.polygons, np.random.default_rng(11)
    args = (problem.model, problem.grid, problem.base_pose, problem.reference_q, 'rectangle')

    def layers(obstacles, **kwargs):
        return obstruction_layers(*args[:1], obstacles, *args[1:], attitudes,
                                  attitude_halfwidth=0.5 * WIDTH, **kwargs)
    before, differ = layers(polygons), 0
    for step in range(8):
        if step == 6:
            monkeypatch.setattr(OBSTRUCTION, 'LAYER_TOLERANCE', 5e-3)
        changed = changed_scene(rng, polygons, 3.0)
        fresh = layers(changed)
        np.testing.assert_array_equal(layers(changed, previous=(before, polygons)), fresh)
        differ += not np.array_equal(fresh, before)
        polygons, before = changed, fresh
    assert differ >= 5


def test_the_stack_of_updated_maps_updates_its_predecessors_layers(monkeypatch):
    scenario = load_scenario('default').with_grid(resolution=0.02)
    maps = build_maps(scenario)
    attitude_stack(planning_problem(scenario, maps)).free_layers(-3, 3)
    first, *rest = scenario.obstacles
    moved = scenario.with_obstacles([{'id': first.id, 'polygon': first.vertices + [0.05, 0.0]},
                                     *rest])
    updated = build_maps(moved, previous=maps)
    assert updated.predecessor is maps
    calls = []

    def spy(*args, **kwargs):
        calls.append((len(args[6]), kwargs.get('previous') is not None))
        return obstruction_layers(*args, **kwargs)
    monkeypatch.setattr(sys.modules['ffsr_core.problem.attitude'], 'obstruction_layers', spy)
    stack = attitude_stack(planning_problem(moved, updated))
    first, layers = stack.free_layers(-4, 3)  # 7 layers the predecessor has, 1 it lacks
    assert calls == [(7, True), (1, False)]
    fresh = attitude_stack(planning_problem(moved, build_maps(moved)))
    np.testing.assert_array_equal(layers, fresh.free_layers(-4, 3)[1])
    assert not np.array_equal(layers, attitude_stack(planning_problem(
        scenario, maps)).free_layers(-4, 3)[1])
    # The next maps: updated from the stack just made, unless the problem's robot differs
    # (a heavier payload moves the free-floating base otherwise).
    heavier = replace(moved.robot, payload_mass=moved.robot.payload_mass + 50.0)
    for model, updates in ((heavier, False), (moved.robot, True)):
        calls.clear()
        later = build_maps(scenario, previous=updated)
        attitude_stack(PlanningProblem(model, later)).free_layers(0, 1)
        assert calls == [(2, updates)]


def full_min_clearance(stack, k, points) -> float:
    """Return the smallest clearance at ``points`` from the transform of layer k's whole grid."""
    grid = stack.problem.grid
    field = clearance_map(~stack.free(k), grid)
    return float(np.min(interpolate(grid, field[None], points)))


def probe_paths(grid, rng, count: int) -> list:
    """Random straight paths (50, n): short and long, some across a periodic axis' seam."""
    paths = []
    for i in range(count):
        start = grid.lower + rng.random(grid.n_joints) * (grid.upper - grid.lower)
        end = start + rng.normal(size=grid.n_joints) * (0.2 if i % 2 else 1.5)
        path = start + np.linspace(0.0, 1.0, 50)[:, None] * (end - start)
        paths.append(np.where(grid.periodic, path, np.clip(path, grid.lower, grid.upper)))
    return paths


@pytest.mark.parametrize('scenario_name', ['default', 'three_link'])
def test_min_clearance_from_a_window_equals_the_whole_layers(scenario_name):
    scenario = load_scenario(scenario_name)
    if scenario_name == 'default':
        scenario = scenario.with_grid(resolution=0.02)
    stack = attitude_stack(planning_problem(scenario))
    grid = stack.problem.grid
    rng = np.random.default_rng(7)
    for path in probe_paths(grid, rng, 16):
        k = int(rng.integers(-3, 4))
        assert stack.min_clearance(k, path) == pytest.approx(
            full_min_clearance(stack, k, path), rel=1e-12, abs=1e-12)
    # A point in an obstructed cell: zero; the seam of a periodic joint crossed on the way.
    blocked = grid.angle_of(np.argwhere(~stack.free(0))[0])
    assert stack.min_clearance(0, blocked[None]) == pytest.approx(0.0, abs=1e-12)
    axis = int(np.flatnonzero(grid.periodic)[0])
    seam = np.tile(grid.angle_of(np.array(grid.shape) // 2), (40, 1))
    seam[:, axis] = grid.upper[axis] - 0.3 + np.linspace(0.0, 0.6, 40)
    assert stack.min_clearance(0, seam) == pytest.approx(full_min_clearance(stack, 0, seam),
                                                         rel=1e-12)
    # A layer whose clearance is built (the potential fields') answers from it (float32).
    stack.clearance(0)
    assert stack.min_clearance(0, seam) == pytest.approx(full_min_clearance(stack, 0, seam),
                                                         rel=1e-6)


def test_min_clearance_without_obstacles_is_infinite():
    scenario = load_scenario('default').with_grid(resolution=0.02).with_obstacles([])
    stack = attitude_stack(planning_problem(scenario))
    path = probe_paths(stack.problem.grid, np.random.default_rng(1), 1)[0]
    assert stack.min_clearance(2, path) == np.inf
