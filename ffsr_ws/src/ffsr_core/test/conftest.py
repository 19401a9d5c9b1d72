# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Shared fixtures: the two shipped robot presets and a 3-joint robot with a payload.

And random obstacle changes for the tests of map updates.
"""

import copy

from ffsr_core.cspace.polygons import validate_polygons
from ffsr_core.geometry import rotate, unit
from ffsr_core.robot.loader import load_robot, robot_from_dict
import numpy as np
import pytest

# Deliberately asymmetric so that sign and frame errors show: joint 1 mounted off both
# base axes, CoMs off the link middles, unequal links, a payload at the tip.
THREE_JOINT = {
    'name': 'three_joint_payload',
    'base': {'mass': 150.0, 'inertia': 12.0, 'joint_offset': [0.3, 0.4], 'size': [0.8, 1.0]},
    'links': [
        {'length': 1.0, 'mass': 12.0, 'inertia': 1.1, 'com': 0.4, 'width': 0.08},
        {'length': 0.8, 'mass': 8.0, 'inertia': 0.5, 'com': 0.5, 'width': 0.06},
        {'length': 0.6, 'mass': 5.0, 'inertia': 0.2, 'com': 0.2, 'width': 0.05},
    ],
    'payload_mass': 3.0,
    'joint_limits': [[-3.141592653589793, 3.141592653589793]] * 3,
    'periodic': [True, True, True],
}
ROBOT_NAMES = ('spart_2dof', 'ffsr_default', 'three_joint_payload')


@pytest.fixture(scope='session')
def robot_presets():
    """{name: RobotModel} for both shipped presets and the 3-joint payload robot."""
    robots = {name: load_robot(name) for name in ROBOT_NAMES[:2]}
    robots['three_joint_payload'] = robot_from_dict(THREE_JOINT)
    return robots


@pytest.fixture(params=ROBOT_NAMES)
def robot(request, robot_presets):
    """Each of the robots of ``robot_presets`` in turn."""
    return robot_presets[request.param]


@pytest.fixture
def three_joint_config():
    """
    Return the 3-joint robot's YAML mapping (a fresh copy: tests may edit it).

    A fixture, since test modules cannot import from this conftest by name: ffsr_nodes' tests have
    a conftest too, in the same pytest session.
    """
    return copy.deepcopy(THREE_JOINT)


def _changed_scene(rng, polygons, reach: float, kinds=('move', 'move', 'add', 'remove')) -> list:
    """
    Return ``polygons`` (validated) after one random change of ``kinds``.

    A move translates (by 1 cm to 0.3 m) and turns one obstacle about its first vertex; an
    addition is a random triangle 0.5 to 1.1 ``reach`` m from the origin, with an id or
    without; a removal drops one (the last one is moved instead).
    """
    polygons = list(polygons)
    kind = rng.choice(kinds) if polygons else 'add'
    if kind == 'remove' and len(polygons) > 1:
        del polygons[rng.integers(len(polygons))]
    elif kind == 'add':
        corner = rng.uniform(0.5, 1.1) * reach * unit(rng.uniform(0, 2 * np.pi))
        angles = np.sort(rng.uniform(0, 2 * np.pi, 3))
        vertices = corner + rng.uniform(0.1, 0.5) * unit(angles)
        polygons.append({'id': f'added{rng.integers(1 << 30)}', 'polygon': vertices}
                        if rng.random() < 0.5 else vertices)
    else:
        index = rng.integers(len(polygons))
        old = polygons[index]
        shift = rng.uniform(0.01, 0.3) * unit(rng.uniform(0, 2 * np.pi))
        vertices = (rotate(rng.uniform(-0.2, 0.2), old.vertices - old.vertices[0])
                    + old.vertices[0] + shift)
        polygons[index] = {'id': old.id, 'polygon': vertices}
    return list(validate_polygons(polygons))


@pytest.fixture
def changed_scene():
    """
    Return the function (rng, polygons, reach m[, kinds]) -> polygons after a random change.

    A move, an addition or a removal of an obstacle (the update tests of the maps).
    """
    return _changed_scene
