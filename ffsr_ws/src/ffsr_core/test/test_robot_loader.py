# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""Robot presets and YAML validation (RobotConfigError names the bad field)."""

import copy
import math

from ffsr_core import list_presets, load_robot, robot_from_dict, RobotConfigError
import numpy as np
import pytest
import yaml

VALID = {
    'base': {'mass': 100.0, 'inertia': 4.1667, 'joint_offset': [0.25, 0.0], 'size': [0.5, 0.5]},
    'links': [
        {'length': 0.5, 'mass': 10.0, 'inertia': 0.2104, 'com': 0.25, 'width': 0.05},
        {'length': 0.5, 'mass': 10.0, 'inertia': 0.2104, 'com': 0.25, 'width': 0.05},
    ],
    'payload_mass': 0.0,
    'joint_limits': [[0.0, 3.14159265], [0.0, 6.28318531]],
    'periodic': [False, True],
}


def test_presets_are_listed_and_load():
    assert list_presets() == ['ffsr_3link', 'ffsr_default', 'spart_2dof']
    for name in list_presets():
        model = load_robot(name)
        assert model.name == name and model.n_joints == (3 if name == 'ffsr_3link' else 2)


def test_the_three_link_preset_spreads_the_default_arm_over_three_joints():
    """Same base, reach and arm mass as ffsr_default; uniform bars; the 3-D grid of the issue."""
    three, two = load_robot('ffsr_3link'), load_robot('ffsr_default')
    assert three.base == two.base
    assert sum(link.length for link in three.links) == pytest.approx(three.reach) \
        == pytest.approx(two.reach)
    assert sum(link.mass for link in three.links) == pytest.approx(
        sum(link.mass for link in two.links), rel=1e-15)
    for link in three.links:
        assert link.com == link.length / 2
        assert link.inertia == pytest.approx(link.mass * (link.length**2 + link.width**2) / 12,
                                             rel=1e-15)
    np.testing.assert_allclose(three.joint_limits, [[0.0, math.pi], [0.0, 2 * math.pi],
                                                    [0.0, 2 * math.pi]])
    assert list(three.periodic) == [False, True, True]


def test_spart_preset_is_the_public_parameter_set():
    """physics.md section 8 (SPART's DOF2_Data.m)."""
    model = load_robot('spart_2dof')
    assert model.base.mass == 100.0
    assert model.base.inertia == pytest.approx(100.0 * 0.5**2 / 6, rel=1e-15)
    assert model.base.joint_offset == (0.25, 0.0)
    for link in model.links:
        assert (link.length, link.mass, link.com) == (0.5, 10.0, 0.25)
        assert link.inertia == pytest.approx(10.0 * (0.5**2 + 0.05**2) / 12, rel=1e-15)
    assert model.payload_mass == 0.0


def test_default_preset_is_the_papers_configuration_space():
    model = load_robot('ffsr_default')
    np.testing.assert_allclose(model.joint_limits, [[0.0, math.pi], [0.0, 2 * math.pi]])
    assert list(model.periodic) == [False, True]
    # Joint 1 on the centre of the base's top face.
    assert model.base.joint_offset == (0.0, model.base.size[1] / 2)


def test_yaml_file_dict_and_extra_fields(tmp_path):
    data = copy.deepcopy(VALID)
    data['comment'] = 'extra fields are allowed'
    data['links'][0]['colour'] = 'red'
    path = tmp_path / 'arm.yaml'
    path.write_text(yaml.safe_dump(data))
    for source in (path, str(path)):
        model = load_robot(source)
        assert model.name == 'arm'
        np.testing.assert_array_equal(model.joint_limits, VALID['joint_limits'])
    from_dict = load_robot(data)
    assert from_dict.name == 'robot' and from_dict.links == model.links
    assert robot_from_dict({**VALID, 'name': 'named'}).name == 'named'
    minimal = copy.deepcopy(VALID)
    del minimal['payload_mass'], minimal['links'][1]['width']
    model = robot_from_dict(minimal)
    assert model.payload_mass == 0.0 and model.links[1].width == 0.0


def mutated(path, value):
    """
    Return VALID with the field at ``path`` (keys and indices) set to ``value``.

    Or removed when value is ``DELETE``.
    """
    data = copy.deepcopy(VALID)
    target = data
    for key in path[:-1]:
        target = target[key]
    if value is DELETE:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return data


DELETE = object()
BAD_FIELDS = [
    (('base',), DELETE, 'base: missing required field'),
    (('base', 'mass'), DELETE, 'base.mass: missing required field'),
    (('base', 'mass'), 0.0, 'base.mass: must be > 0, got 0'),
    (('base', 'inertia'), -1.0, 'base.inertia: must be > 0, got -1'),
    (('base', 'joint_offset'), [0.25], 'base.joint_offset: must be a list of 2 numbers'),
    (('base', 'joint_offset'), [math.inf, 0.0], 'base.joint_offset[0]: must be finite'),
    (('base', 'size'), [0.5, 0.0], 'base.size[1]: must be > 0, got 0'),
    (('base',), [1, 2], 'base: must be a mapping'),
    (('links',), [], 'links: must be a non-empty list'),
    (('links', 0), 3.0, 'links[0]: must be a mapping'),
    (('links', 1, 'mass'), -2, 'links[1].mass: must be >= 0, got -2'),
    (('links', 0, 'mass'), 'ten', "links[0].mass: must be a number, got 'ten'"),
    (('links', 0, 'mass'), True, 'links[0].mass: must be a number, got True'),
    (('links', 0, 'mass'), math.nan, 'links[0].mass: must be finite, got nan'),
    (('links', 0, 'inertia'), 0.0, 'links[0].inertia: must be > 0, got 0'),
    (('links', 1, 'length'), 0.0, 'links[1].length: must be > 0, got 0'),
    (('links', 1, 'length'), DELETE, 'links[1].length: missing required field'),
    (('links', 0, 'com'), 0.6, 'links[0].com: must lie in [0, length = 0.5], got 0.6'),
    (('links', 0, 'com'), -0.1, 'links[0].com: must be >= 0, got -0.1'),
    (('links', 1, 'width'), -0.01, 'links[1].width: must be >= 0'),
    (('payload_mass',), -1.0, 'payload_mass: must be >= 0, got -1'),
    (('joint_limits',), [[0.0, 1.0]], 'joint_limits: must be a list of 2 [lower, upper] pairs'),
    (('joint_limits',), DELETE, 'joint_limits: missing required field'),
    (('joint_limits', 0), [0.0], 'joint_limits[0]: must be a [lower, upper] pair'),
    (('joint_limits', 1), [1.0, 1.0], 'joint_limits[1]: lower must be < upper, got [1, 1]'),
    (('joint_limits', 1, 0), 'low', 'joint_limits[1][0]: must be a number'),
    (('periodic',), [True], 'periodic: must be a list of 2 booleans'),
    (('periodic', 0), 'yes', "periodic[0]: must be true or false, got 'yes'"),
    (('periodic', 0), True, "periodic[0]: a periodic joint's limits must span one full turn"),
    (('name',), '', 'name: must be a non-empty string'),
]


@pytest.mark.parametrize('path, value, message', BAD_FIELDS,
                         ids=[m.split(':')[0] + f'={v!r}'[:12] for _, v, m in BAD_FIELDS])
def test_bad_field_is_named(path, value, message):
    with pytest.raises(RobotConfigError) as error:
        robot_from_dict(mutated(path, value))
    assert str(error.value).startswith(message)
    assert isinstance(error.value, ValueError)


def test_not_a_mapping():
    with pytest.raises(RobotConfigError, match='^robot: must be a mapping'):
        robot_from_dict([1, 2])


def test_unknown_preset_lists_the_known_ones():
    with pytest.raises(RobotConfigError,
                       match="unknown robot preset 'spart'.*ffsr_3link, ffsr_default, spart_2dof"):
        load_robot('spart')


def test_file_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_robot(tmp_path / 'missing.yaml')
    broken = tmp_path / 'broken.yaml'
    broken.write_text('base: [1, 2\n')
    with pytest.raises(RobotConfigError, match='broken.yaml: invalid YAML'):
        load_robot(broken)
    empty = tmp_path / 'empty.yaml'
    empty.write_text('')
    with pytest.raises(RobotConfigError, match='^robot: must be a mapping'):
        load_robot(empty)
