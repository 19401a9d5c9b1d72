# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""Scenarios: the shipped default, paths, inline robots, validation naming the field."""

import copy
import functools

from ffsr_core.scenario import load_scenario, Scenario, ScenarioError, Target
import numpy as np
import pytest
import yaml

TRIANGLE = [[0.6, 0.3], [0.9, 0.3], [0.6, 0.6]]
BASE = {
    'name': 'test',
    'robot': 'spart_2dof',
    'base': {'pose': [0.1, 0.0, 0.0], 'mode': 'fixed'},
    'grid': {'resolution': 0.1},
    'obstacles': [{'id': 't', 'polygon': TRIANGLE}],
    'start': {'joints': [0.3, 0.4]},
    'goal': {'point': [0.2, 0.6], 'branch': 2},
    'maps': {'samples_per_cell': 'conservative', 'clearance_weight': 0.5},
    'planners': {'hybrid_apf': {'k_c': 2.0}},
}


def variant(path: str, value):
    """Return BASE with the entry at the dotted ``path`` replaced (None: removed)."""
    data = copy.deepcopy(BASE)
    *parents, last = path.split('.')
    target = functools.reduce(dict.__getitem__, parents, data)
    if value is None:
        del target[last]
    else:
        target[last] = value
    return data


def test_the_default_scenario_ships_and_loads():
    scenario = load_scenario('default')
    assert isinstance(scenario, Scenario) and scenario.name == 'default'
    assert scenario.robot.name == 'ffsr_default' and scenario.robot.n_joints == 2
    assert len(scenario.obstacles) >= 1 and all(p.id for p in scenario.obstacles)
    assert scenario.grid.n_joints == 2 and scenario.base_mode in ('fixed', 'free_floating')
    assert load_scenario().name == 'default'


def test_a_mapping_loads_with_every_section():
    scenario = load_scenario(BASE)
    assert scenario.name == 'test' and scenario.robot.name == 'spart_2dof'
    assert scenario.obstacles[0].id == 't'
    assert scenario.start == Target(joints=(0.3, 0.4))
    assert scenario.goal == Target(point=(0.2, 0.6), branch=2)
    assert scenario.base_pose == (0.1, 0.0, 0.0) and scenario.base_mode == 'fixed'
    assert scenario.maps.samples_per_cell == 'conservative'
    assert scenario.maps.clearance_weight == 0.5
    assert scenario.grid.shape == (63, 63) and scenario.resolution == 0.1
    assert scenario.extra == {'planners': {'hybrid_apf': {'k_c': 2.0}}}
    np.testing.assert_array_equal(scenario.reference_configuration(), [0.3, 0.4])


def test_point_start_resolves_by_inverse_kinematics_at_the_base_pose():
    scenario = load_scenario(variant('start', {'point': [0.3, 0.7], 'branch': 2}))
    q = scenario.reference_configuration()
    tip = scenario.robot.forward_kinematics(q, np.array(scenario.base_pose)).end_effector
    np.testing.assert_allclose(tip, [0.3, 0.7], atol=1e-9)
    assert np.sin(q[1]) < 0  # branch 2: the other elbow
    with pytest.raises(ScenarioError, match='start.point: unreachable'):
        load_scenario(variant('start', {'point': [5.0, 5.0]})).reference_configuration()


def test_relative_robot_paths_resolve_against_the_scenario_folder(tmp_path, monkeypatch):
    folder = tmp_path / 'scenes'
    (folder / 'robots').mkdir(parents=True)
    link = {'length': 0.4, 'mass': 5.0, 'inertia': 0.07, 'com': 0.2, 'width': 0.04}
    base = {'mass': 50.0, 'inertia': 2.0, 'joint_offset': [0.2, 0.0], 'size': [0.4, 0.4]}
    robot = {'base': base, 'links': [link, link], 'joint_limits': [[-np.pi, np.pi]] * 2,
             'periodic': [True, True]}
    (folder / 'robots' / 'small.yaml').write_text(yaml.safe_dump(robot))
    (folder / 'scene.yaml').write_text(yaml.safe_dump(variant('robot', 'robots/small.yaml')))
    monkeypatch.chdir(tmp_path)  # elsewhere than the scenario
    scenario = load_scenario(str(folder / 'scene.yaml'))
    assert scenario.robot.name == 'small' and scenario.robot.links[0].length == 0.4
    assert scenario.source == folder / 'scene.yaml'
    inline = load_scenario(variant('robot', robot))
    assert inline.robot.links[0].mass == 5.0
    (folder / 'bad.yaml').write_text('robot: [unclosed')
    with pytest.raises(ScenarioError, match='invalid YAML'):
        load_scenario(str(folder / 'bad.yaml'))


@pytest.mark.parametrize('path, value, field', [
    ('robot', None, 'robot: is required'),
    ('start', None, 'start: is required'),
    ('robot', 'no_such_robot', 'robot: unknown robot preset'),
    ('robot', 'missing/robot.yaml', 'robot: '),
    ('robot', {'base': {}}, 'robot: base'),
    ('start', {'joints': [0.1, 0.2, 0.3]}, 'start.joints: must be a list of 2'),
    ('start', {'joints': [0.1, np.nan]}, 'start.joints: must be finite'),
    ('start', {'joints': [0.1]}, 'start.joints'),
    ('goal', {'point': [0.1]}, 'goal.point: must be a list of 2'),
    ('goal', {'point': [np.inf, 0.0]}, 'goal.point: must be finite'),
    ('goal', {'point': [0.1, 0.2], 'branch': 0}, 'goal.branch'),
    ('goal', {'point': [0.1, 0.2], 'joints': [0, 0]}, 'goal: give exactly one'),
    ('goal', {'pose': [0.1, 0.2]}, 'goal: unknown keys'),
    ('goal', [0.1, 0.2], 'goal: must be a mapping'),
    ('obstacles', [{'id': 'a', 'polygon': TRIANGLE}, {'id': 'a', 'polygon': TRIANGLE}],
     "obstacles\\[1\\] \\(id 'a'\\): id repeats"),
    ('obstacles', [{'id': 'z', 'polygon': [[0, 0], [1, 1], [2, 2]]}],
     "obstacles\\[0\\] \\(id 'z'\\): zero area"),
    ('grid.resolution', -0.1, 'grid: .*positive'),
    ('grid.resolution', 1e-7, 'grid: .*coarser'),
    ('grid.step', 0.1, 'grid: unknown keys'),
    ('base.mode', 'floating', 'base.mode'),
    ('base.pose', [0.0, 0.0], 'base.pose'),
    ('maps.factor', 'nonsense', 'maps: factor'),
    ('maps.samples', 9, 'maps: unknown keys'),
    ('maps.base_mode', 'fixed', 'maps: unknown keys'),
])
def test_invalid_scenarios_name_the_field(path, value, field):
    with pytest.raises(ScenarioError, match=field):
        load_scenario(variant(path, value))


def test_unknown_name_and_joints_outside_the_ranges():
    with pytest.raises(ScenarioError, match="unknown scenario 'nope'.*default"):
        load_scenario('nope')
    data = variant('robot', 'ffsr_default')
    data['start'] = {'joints': [-0.5, 1.0]}  # joint 1 of ffsr_default is limited to [0, pi]
    with pytest.raises(ScenarioError, match='start.joints: .* outside the joint ranges'):
        load_scenario(data)


def test_modified_copies():
    scenario = load_scenario(BASE)
    other = scenario.with_obstacles([{'id': 'u', 'polygon': TRIANGLE}, TRIANGLE])
    assert [p.id for p in other.obstacles] == ['u', None] and scenario.obstacles[0].id == 't'
    finer = scenario.with_grid(0.05)
    assert finer.grid.shape == (126, 126) and finer.resolution == 0.05
    shifted = scenario.with_grid(ranges=[[0, 2 * np.pi], [-np.pi, np.pi]])
    assert shifted.grid.lower.tolist() == [0.0, -np.pi]
    moved = scenario.with_base(pose=(0.0, 1.0, 0.5), mode='free_floating')
    assert moved.base_pose == (0.0, 1.0, 0.5) and moved.maps.samples_per_cell == 'conservative'
    assert scenario.with_maps(samples_per_cell=4).maps.samples_per_cell == 4
    with pytest.raises(ValueError, match='factor'):
        scenario.with_maps(factor='x')
    swapped = scenario.with_targets(start={'joints': [1.0, 1.0]}, goal=Target(joints=(0.0, 0.0)))
    assert swapped.start.joints == (1.0, 1.0) and swapped.goal.joints == (0.0, 0.0)
    with pytest.raises(ScenarioError, match='start.joints'):
        scenario.with_targets(start={'joints': [1.0]})


def test_the_module_docstring_example_loads():
    """
    The YAML example of scenario.py's docstring loads.

    (its placeholder sections, ``maps: {factor: ..., ...}`` and ``planners: {...}``, left out).
    """
    import ffsr_core.scenario as module
    doc = module.__doc__
    block = doc.split('::\n', 1)[1].split('\n\n', 1)[0]
    data = yaml.safe_load(block)
    assert data['grid']['ranges'][1][1] == pytest.approx(2 * np.pi, abs=1e-12)
    for placeholder in ('maps', 'planners'):
        data.pop(placeholder)
    scenario = load_scenario(data)
    assert scenario.grid.shape == (314, 628)
    assert scenario.maps.samples_per_cell == 9


def test_a_three_joint_scenario_defaults_to_27_samples(three_joint_config):
    data = variant('robot', three_joint_config)
    data['start'] = {'joints': [0.3, 0.4, 0.5]}
    data['goal'] = {'joints': [0.5, 0.4, 0.3]}
    data['grid'] = {'resolution': 0.5}
    del data['maps']['samples_per_cell']
    assert load_scenario(data).maps.samples_per_cell == 27
    data['maps']['samples_per_cell'] = 9
    with pytest.raises(ScenarioError, match=r'maps.*\[1, 8, 27\]'):
        load_scenario(data)


def test_the_three_link_scenario_holds_what_its_comments_claim():
    """
    three_link.yaml: ffsr_3link on 63 x 126 x 126 cells; A1, A2, B1, B2 free, with clearance.

    Both straight joint-space lines A1-B1 and A2-B2 cross obstructed cells (checked on dense
    samples, independently of the planners' segment test); B's branches 1 and 2 stay in the
    joint ranges for final base attitudes up to 0.25 rad.
    """
    from ffsr_core import planning_problem
    from ffsr_core.planning.interface import endpoint_branches
    scenario = load_scenario('three_link')
    assert scenario.robot.name == 'ffsr_3link' and scenario.grid.shape == (63, 126, 126)
    assert scenario.maps.samples_per_cell == 'conservative'
    problem = planning_problem(scenario)
    grid, obstructed = problem.grid, problem.maps.obstructed
    starts = endpoint_branches(problem, scenario.start, 'start')
    goals = endpoint_branches(problem, scenario.goal, 'goal')
    assert {1, 2} <= set(starts) and {1, 2} <= set(goals)
    clearance = problem.maps.clearance
    for b in (1, 2):
        assert clearance[tuple(grid.index_of(starts[b]))] >= 0.13
        assert clearance[tuple(grid.index_of(goals[b]))] >= 0.4
        step = grid.wrap(goals[b]) - grid.wrap(starts[b])
        step = np.where(grid.periodic, (step + np.pi) % (2 * np.pi) - np.pi, step)
        line = starts[b] + np.linspace(0.0, 1.0, 2001)[:, None] * step
        hit = obstructed[tuple(grid.index_of(grid.wrap(line)).T)]
        assert 0.1 < hit.mean() < 0.9, (b, hit.mean())
    for theta in (0.1, 0.2, 0.25):
        assert {1, 2} <= set(endpoint_branches(problem, scenario.goal, 'goal', theta=theta))
