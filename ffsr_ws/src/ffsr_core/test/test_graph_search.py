# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
The graph planners' search kernel: what its two shortcuts may and may not change.

Open cells (graph_search._window) skip the footprint tests of their edges: every search
must come out bit for bit as with no cell open. Further goals (one search per start)
must leave the first goal's search as it was and settle the others at their optimum. A kept
search holds the states it reached, as the kernel left them.
"""

import inspect

from ffsr_core.cspace.hybrid_map import build_maps
from ffsr_core.planning import dijkstra, graph_search
from ffsr_core.planning.graph_search import (HYBRID_OPTIMAL, MIN_DISTURBANCE, search_space,
                                             search_tree, SHORTEST)
from ffsr_core.planning.interface import plan
from ffsr_core.planning.landmarks import landmark_distances
from ffsr_core.problem import attitude_stack, cached, cell_of
from ffsr_core.problem.space import planning_problem
from ffsr_core.scenario import load_scenario
import numpy as np
import pytest


@pytest.fixture(scope='module')
def scenario():
    return load_scenario('default')


@pytest.fixture(scope='module')
def endpoints(scenario):
    """Return the default maps' problem and {branch: (start, goal) joints (n,) rad} of A -> B."""
    paths = {b: plan(scenario, 'shortest', start_branch=b, goal_branch=b,
                     check_motion=False).path for b in (1, 2)}
    return planning_problem(scenario), {b: (p[0], p[-1]) for b, p in paths.items()}


def test_open_cells_change_no_search(scenario, monkeypatch):
    """Every kernel call of two planners, run again with no cell open, gives the same arrays."""
    where = list(inspect.signature(dijkstra.search.py_func).parameters).index('open_cells')
    kernel, calls = dijkstra.search, []
    # The landmark tables' own searches (every cell open, another thread) are made before.
    problem = planning_problem(scenario)
    for planner in (HYBRID_OPTIMAL, MIN_DISTURBANCE):
        landmark_distances(problem, search_space(problem), planner.cost, wait=True)

    def both(*args):
        unreached = [a.copy() for a in args[-4:]]   # the state arrays, filled in place
        result = kernel(*args)
        closed = [*args[:-4], *unreached]
        closed[where] = np.zeros_like(args[where])
        again = kernel(*closed)
        calls.append((args[where].mean(), all(np.array_equal(a, b)
                                              for a, b in zip(args[-4:], unreached))
                      and np.array_equal(result[0], again[0])))
        return result
    monkeypatch.setattr(dijkstra, 'search', both)
    fresh = build_maps(scenario)  # no search kept from before
    for name in ('hybrid_optimal', 'min_disturbance'):
        assert plan(scenario, name, maps=fresh).succeeded, name
    assert calls, 'no search ran'
    assert all(same for _, same in calls)
    # Both kinds of cell occur, so the comparison tested the skip.
    assert all(0.0 < share < 1.0 for share, _ in calls), [share for share, _ in calls]


@pytest.mark.parametrize('in_motion', [False, True], ids=['on the map', 'in motion'])
@pytest.mark.parametrize('planner', [SHORTEST, HYBRID_OPTIMAL, MIN_DISTURBANCE],
                         ids=lambda p: p.name)
def test_a_further_goal_extends_the_search_and_changes_nothing_before(endpoints, in_motion,
                                                                      planner):
    problem, endpoints = endpoints
    stack = attitude_stack(problem, in_motion)
    grid, theta = problem.grid, float(problem.base_pose[2])
    start = endpoints[1][0]
    goal, other = (int(cell_of(grid, endpoints[b][1])) for b in (1, 2))

    def search(goal_cell, others=()):
        cached(problem.maps, 'search_trees', dict).clear()
        return search_tree(problem, stack, planner.cost, start, theta, goal_cell,
                           other_goals=others)
    alone, extended, other_alone = search(goal), search(goal, [other]), search(other)
    assert extended.cost[goal] == alone.cost[goal]
    assert np.array_equal(extended.cells_to(goal), alone.cells_to(goal))
    assert extended.reached(other)
    assert extended.settled.sum() >= alone.settled.sum()
    if not in_motion:
        # One layer: the search is exact, so the other goal's cost is its optimum however
        # the search was steered.
        assert extended.cost[other] == pytest.approx(other_alone.cost[other], rel=1e-12)


def test_shifted_reads_the_neighbour_and_wraps_only_periodic_axes():
    cells = np.random.default_rng(3).random((5, 7)) < 0.5
    for step in [(1, 0), (-2, 1), (0, -3), (2, 2)]:
        moved = graph_search.shifted(cells, step, (False, True))
        for i, j in np.ndindex(cells.shape):
            source = i + step[0]
            expected = 0 <= source < 5 and cells[source, (j + step[1]) % 7]
            assert moved[i, j] == expected, (step, i, j)


def test_a_kept_search_holds_the_states_it_reached_as_left(endpoints, monkeypatch):
    problem, endpoints = endpoints
    landmark_distances(problem, search_space(problem), MIN_DISTURBANCE.cost, wait=True)
    kernel, results = dijkstra.search, []

    def recorded(*args):
        result = kernel(*args)
        results.append([a.copy() for a in args[-4:]])   # the state arrays, filled in place
        return result
    monkeypatch.setattr(dijkstra, 'search', recorded)
    cached(problem.maps, 'search_trees', dict).clear()
    start, goal = endpoints[1][0], int(cell_of(problem.grid, endpoints[1][1]))
    tree = search_tree(problem, attitude_stack(problem), MIN_DISTURBANCE.cost, start,
                       float(problem.base_pose[2]), goal)
    cost, previous, attitude, settled = results[-1]
    assert np.array_equal(tree.cost, cost) and np.array_equal(tree.settled, settled)
    chain = [goal]
    while previous[chain[-1]] >= 0:
        chain.append(int(previous[chain[-1]]))
    assert np.array_equal(tree.cells_to(goal), chain[::-1])
    # 29 B per state reached (index, cost, predecessor, attitude, settled) and the frontier:
    # a steered search reaches a small part of the grid, so it keeps far less than the kernel's
    # arrays over every state.
    assert tree.nbytes <= 29 * int(np.isfinite(cost).sum()) + tree.frontier.nbytes
    dense = sum(a.nbytes for a in (cost, previous, attitude, settled))
    assert tree.nbytes < 0.2 * dense, (tree.nbytes, dense)
