# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Landmark bounds (planning.landmarks) and resumed searches (planning.dijkstra.resume).

The landmark distances must be the exact cheapest costs over the obstacle-free grid (held
against scipy's Dijkstra on a graph built here), their bound consistent on every edge of the
obstructed, turning base's search; searches steered by them must settle the same costs as
without them, popping far fewer nodes. A search resumed for a further goal must answer as a
search for that goal alone.
"""

from ffsr_core.cspace.hybrid_map import build_maps
from ffsr_core.planning import graph_search, landmarks
from ffsr_core.planning.graph_search import (HYBRID_OPTIMAL, MIN_DISTURBANCE, search_space,
                                             search_tree, SHORTEST)
from ffsr_core.planning.interface import plan
from ffsr_core.problem import attitude_stack, cached, cell_of
from ffsr_core.problem.space import planning_problem
from ffsr_core.scenario import load_scenario
import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra as scipy_dijkstra


@pytest.fixture(scope='module')
def coarse():
    """Return the default scene on a 0.04 rad grid, its problem and A1 -> B1, A2 -> B2 (n,) rad."""
    scenario = load_scenario('default').with_grid(resolution=0.04)
    paths = [plan(scenario, 'shortest', start_branch=b, goal_branch=b,
                  check_motion=False).path for b in (1, 2)]
    return scenario, planning_problem(scenario), [(p[0], p[-1]) for p in paths]


def edge_costs(problem, cost):
    """
    Return every edge (source, target, weight) of the obstacle-free grid under ``cost``.

    The hybrid term priced with the hybrid layer of no obstacle (coupling part only), as arrays.
    """
    grid, space = problem.grid, search_space(problem)
    options = problem.maps.options
    free_hybrid = (options.coupling_weight * problem.maps.coupling.reshape(-1)
                   / (options.coupling_weight + options.clearance_weight))
    coords = np.stack(np.unravel_index(np.arange(grid.size), grid.shape), axis=-1)
    shape = np.asarray(grid.shape)
    sources, targets, weights = [], [], []
    for offset, dq in zip(space.offsets, space.dqs):
        moved = coords + offset
        inside = np.all(grid.periodic | ((moved >= 0) & (moved < shape)), axis=-1)
        moved = np.mod(moved, shape)[inside]
        source = np.flatnonzero(inside)
        target = np.ravel_multi_index(tuple(moved.T), grid.shape)
        length = np.linalg.norm(dq)
        if cost.term == 'hybrid':
            term = 0.5 * (free_hybrid[source] + free_hybrid[target]) * length
        else:
            term = np.abs(0.5 * (space.jac[:, source] + space.jac[:, target]).T @ dq)
        sources.append(source)
        targets.append(target)
        weights.append(cost.length_weight * length + cost.coupling_weight * term)
    return np.concatenate(sources), np.concatenate(targets), np.concatenate(weights)


COUPLED = [HYBRID_OPTIMAL, MIN_DISTURBANCE]


@pytest.mark.parametrize('planner', COUPLED, ids=lambda p: p.name)
def test_the_landmark_distances_are_the_cheapest_costs_over_the_free_grid(coarse, planner):
    _, problem, _ = coarse
    cost = planner.cost
    table = landmarks.landmark_distances(problem, search_space(problem), cost, wait=True)
    assert table.shape == (problem.grid.size, landmarks.landmark_count(problem.grid.size))
    source, target, weight = edge_costs(problem, cost)
    graph = csr_matrix((weight, (source, target)), shape=(problem.grid.size,) * 2)
    # Each landmark is the cell where its column is 0; scipy's search from it agrees.
    marks = np.argmin(table, axis=0)
    assert np.all(table[marks, np.arange(table.shape[1])] == 0.0)
    assert len(set(marks.tolist())) == table.shape[1], 'a landmark was chosen twice'
    np.testing.assert_allclose(table, scipy_dijkstra(graph, indices=marks).T, rtol=1e-12,
                               atol=1e-15)


@pytest.mark.parametrize('planner', COUPLED, ids=lambda p: p.name)
def test_the_landmark_bound_is_consistent_on_every_edge_and_costs_no_more_than_a_path(coarse,
                                                                                      planner):
    _, problem, endpoints = coarse
    cost = planner.cost
    table = landmarks.landmark_distances(problem, search_space(problem), cost, wait=True)
    source, target, weight = edge_costs(problem, cost)
    goal = int(cell_of(problem.grid, endpoints[0][1]))
    bound = np.max(np.abs(table[goal] - table), axis=1)
    assert np.all(bound[source] <= weight + bound[target] + 1e-12)
    # The real search's own edges cost at least these (their hybrid values grow near obstacles).
    if cost.term == 'hybrid':
        assert np.all(search_space(problem).hybrid >= landmarks.cell_values(
            problem, search_space(problem), cost) - 1e-15)
    # Against the real search (obstacles, turning base): what it paid from A1 to every cell it
    # settled is at least the bound towards A1 (costs are symmetric).
    cached(problem.maps, 'search_trees', dict).clear()
    tree = search_tree(problem, attitude_stack(problem), cost, endpoints[0][0],
                       float(problem.base_pose[2]), goal)
    start = int(cell_of(problem.grid, endpoints[0][0]))
    reached = np.flatnonzero(tree.settled)
    assert reached.size > 100
    assert np.all(np.max(np.abs(table[start] - table[reached]), axis=1)
                  <= tree.cost[reached] + 1e-12)
    assert np.max(np.abs(table[start] - table[goal])) > 0.5 * tree.cost[goal], \
        'the bound is too weak to steer a search'


@pytest.mark.parametrize('branch', [0, 1])
@pytest.mark.parametrize('planner, fewer', [(HYBRID_OPTIMAL, 1.5), (MIN_DISTURBANCE, 3)],
                         ids=['hybrid_optimal', 'min_disturbance'])
def test_landmarks_settle_the_same_costs_from_fewer_nodes(coarse, monkeypatch, branch, planner,
                                                          fewer):
    _, problem, endpoints = coarse
    start, goal = endpoints[branch]
    cost, stack = planner.cost, attitude_stack(problem)
    landmarks.landmark_distances(problem, search_space(problem), cost, wait=True)
    goal_cell = int(cell_of(problem.grid, goal))

    def search():
        cached(problem.maps, 'search_trees', dict).clear()
        return search_tree(problem, stack, cost, start, float(problem.base_pose[2]), goal_cell)
    steered = search()
    monkeypatch.setattr(graph_search, 'landmark_distances',
                        lambda problem, space, cost, **_: np.zeros((problem.grid.size, 0)))
    plain = search()
    assert steered.cost[goal_cell] == pytest.approx(plain.cost[goal_cell], rel=1e-12)
    assert np.array_equal(steered.cells_to(goal_cell), plain.cells_to(goal_cell))
    both = steered.settled & plain.settled
    np.testing.assert_allclose(steered.cost[both], plain.cost[both], rtol=1e-12)
    assert steered.settled.sum() < plain.settled.sum() / fewer


def test_a_table_is_kept_across_maps_of_other_obstacles_and_not_made_for_a_length(coarse):
    scenario, problem, _ = coarse
    other = planning_problem(scenario, build_maps(scenario, polygons=()))
    for planner in COUPLED:
        table = landmarks.landmark_distances(problem, search_space(problem), planner.cost,
                                             wait=True)
        assert landmarks.landmark_distances(other, search_space(other), planner.cost) is table
    assert landmarks.landmark_distances(problem, search_space(problem), SHORTEST.cost,
                                        wait=True).shape == (problem.grid.size, 0)


@pytest.mark.parametrize('planner', [SHORTEST, HYBRID_OPTIMAL, MIN_DISTURBANCE],
                         ids=lambda p: p.name)
def test_a_resumed_search_answers_as_a_search_for_that_goal_alone(coarse, planner):
    _, problem, endpoints = coarse
    stack, theta = attitude_stack(problem), float(problem.base_pose[2])
    landmarks.landmark_distances(problem, search_space(problem), planner.cost, wait=True)
    start = endpoints[0][0]
    first, later = (int(cell_of(problem.grid, endpoints[b][1])) for b in (0, 1))
    cached(problem.maps, 'search_trees', dict).clear()
    tree = search_tree(problem, stack, planner.cost, start, theta, first)
    assert not tree.reached(later), 'the first search settled the later goal: nothing to resume'
    resumed = search_tree(problem, stack, planner.cost, start, theta, later)
    assert resumed is tree and tree.reached(later)
    cached(problem.maps, 'search_trees', dict).clear()
    alone = search_tree(problem, stack, planner.cost, start, theta, later)
    assert resumed.cost[later] == pytest.approx(alone.cost[later], rel=1e-12)
    assert np.array_equal(resumed.cells_to(later), alone.cells_to(later))


def test_a_request_with_its_own_weights_starts_no_table(coarse):
    scenario, problem, _ = coarse
    own = graph_search.PathCost('attitude', 0.02, 1.0)
    tables = set(landmarks._TABLES)
    assert plan(scenario, 'min_disturbance', maps=problem.maps, start_branch=1, goal_branch=1,
                length_weight=0.02).succeeded
    assert landmarks.landmark_distances(problem, search_space(problem), own,
                                        start=False).shape == (problem.grid.size, 0)
    assert set(landmarks._TABLES) == tables
