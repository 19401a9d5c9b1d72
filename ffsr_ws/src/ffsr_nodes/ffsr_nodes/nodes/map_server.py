# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Map server: the coupling, obstruction and hybrid joint-space maps of the current scene.

Subscribes to /ffsr/obstacles (latched) and builds the maps (ffsr_core.build_maps) for
the robot, grid and map options its parameters give (defaults: the scenario's), in a
worker thread, so parameter services and subscriptions keep answering while it builds.
Any number of joints. Publishes, latched and with one header: the layers as built in
ffsr_msgs/CSpaceLayers (/ffsr/map/layers: float32, n-D, what the planner plans on), each
layer as a quantised nav_msgs/OccupancyGrid for RViz and tools
(/ffsr/map/{coupling,obstruction,hybrid}; ffsr_core.cspace.occupancy's layout: for more
than two joints the joints-1-2 slice through the cells of joints 3..n that hold the
scenario's start configuration, MapInfo.slice_joints), and then ffsr_msgs/MapInfo
(/ffsr/map/info) with
the map_id (1, 2, ... per run) and the run's session_id (header.frame_id
``joint_space``, a stable frame for RViz).

Rebuilds when the obstacles or a parameter change; changes arriving during a build
are coalesced into one rebuild. The coupling layer depends on the robot, the grid, the
base attitude and the coupling options only, so a rebuild for new obstacles reuses the
last one (the log line says so). A parameter change that cannot be built (a grid too
large for this machine, an unknown robot, ...) is rejected with the reason and the
previous maps stay published. Nothing is built before the first obstacle message.
"""

from __future__ import annotations

from dataclasses import replace
import threading
import uuid

from ffsr_core import build_maps, load_robot, PolygonError, slice_cut
from ffsr_core.coupling import FACTORS, SCALARS
from ffsr_core.cspace import BASE_MODES, LINK_GEOMETRIES, samples_per_axis
from ffsr_msgs.msg import CSpaceLayers, MapInfo, ObstacleArray
from ffsr_nodes import qos
from ffsr_nodes.conversions import (CSPACE_FRAME, cspace_layers_msg, map_info_msg, MessageError,
                                    occupancy_grid_msgs, polygons_from_array, samples_policy)
from ffsr_nodes.parameters import ConfigError, from_scenario, NodeParameters, Param, run
from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node
from std_msgs.msg import Header

# ffsr_core.cspace.obstruction_map policies: k^n samples for n joints (1, 4, 9 for two, 1, 8,
# 27 for three; map_scenario checks the count against the robot) or conservative.
SAMPLE_POLICIES = ('1', '4', '8', '9', '27', 'conservative')


PARAMS = [
    Param('scenario', 'default', 'Scenario (shipped name or YAML path) whose robot, grid, '
          'base and maps options are the defaults of the other parameters.', read_only=True),
    Param('robot', from_scenario(lambda s: s.robot.name),
          "Robot preset name or YAML path (default: the scenario's)."),
    Param('resolution', from_scenario(lambda s: float(s.resolution)),
          'Requested joint-grid cell size, rad (the cells tile each joint range exactly).',
          range=(1e-6, 1.0)),
    Param('factor', from_scenario(lambda s: s.maps.factor), 'Coupling factor of the coupling '
          'layer.', choices=FACTORS),
    Param('scalar', from_scenario(lambda s: s.maps.scalar), "How the factor's singular-value "
          'range becomes one value.', choices=SCALARS),
    Param('coupling_weight', from_scenario(lambda s: s.maps.coupling_weight),
          'Weight of the normalised coupling in the hybrid layer (not both weights 0).',
          range=(0.0, 1000.0)),
    Param('clearance_weight', from_scenario(lambda s: s.maps.clearance_weight),
          'Weight of the obstacle closeness term in the hybrid layer.', range=(0.0, 1000.0)),
    Param('clearance_range', from_scenario(lambda s: s.maps.clearance_range),
          'Clearance at which the closeness term reaches 0, rad.', range=(1e-3, 10.0)),
    Param('samples_per_cell', from_scenario(lambda s: str(s.maps.samples_per_cell)),
          'Obstruction sampling: configurations per cell tested (a string), or conservative '
          '(no configuration inside a free cell collides).', choices=SAMPLE_POLICIES),
    Param('link_geometry', from_scenario(lambda s: s.maps.link_geometry),
          'Link bodies in the obstruction map: rectangle (their width) or segment.',
          choices=LINK_GEOMETRIES),
    Param('base_mode', from_scenario(lambda s: s.base_mode), 'Base in the obstruction map: '
          'fixed, or free_floating (CoM kept, attitude held).', choices=BASE_MODES),
    Param('base_pose', from_scenario(lambda s: [float(v) for v in s.base_pose]),
          'Base CoM x, y (m) and attitude (rad) at the start configuration.', length=3),
]


def map_scenario(scenario, values: dict):
    """
    ``scenario`` with the parameters' robot, grid, base and map options.

    ``scenario``: the one the 'scenario' parameter names. Raises ValueError (GridError,
    ScenarioError ...) or OSError with the reason.
    """
    if values['robot'] != scenario.robot.name:
        scenario = replace(scenario, robot=load_robot(values['robot']))
    scenario = scenario.with_grid(values['resolution']).with_base(
        values['base_pose'], values['base_mode'])
    scenario = scenario.with_maps(
        factor=values['factor'], scalar=values['scalar'],
        samples_per_cell=samples_policy(values['samples_per_cell']),
        link_geometry=values['link_geometry'], coupling_weight=values['coupling_weight'],
        clearance_weight=values['clearance_weight'], clearance_range=values['clearance_range'])
    samples_per_axis(scenario.maps.samples_per_cell, scenario.robot.n_joints)
    scenario.reference_configuration()
    return scenario


class MapServer(Node):

    def __init__(self):
        super().__init__('map_server')
        self.params = NodeParameters(self, PARAMS, self._check, self._on_change)
        self.layer_publishers = {kind: self.create_publisher(OccupancyGrid, topic, qos.LATCHED)
                                 for kind, topic in qos.MAP_LAYERS.items()}
        self.info_publisher = self.create_publisher(MapInfo, qos.MAP_INFO, qos.LATCHED)
        self.cspace_publisher = self.create_publisher(CSpaceLayers, qos.MAP_CSPACE, qos.LATCHED)
        self.map_id = 0
        # Map ids count from 1 in every run; the session id tells runs apart.
        self.session_id = uuid.uuid4().hex[:12]
        self.polygons = None
        # The last maps built: build_maps reuses their coupling layer when it can.
        self.maps = None
        self.pending = False
        self.reason = ''
        self.stopping = False
        self.wake = threading.Condition()
        problem = self.params.problem()
        if problem:
            self.get_logger().error(f'cannot build maps with these parameters: {problem}; '
                                    'set valid ones to get maps')
        self.create_subscription(ObstacleArray, qos.OBSTACLES, self._on_obstacles, qos.LATCHED)
        self.worker = threading.Thread(target=self._work, name='map_builder', daemon=True)
        self.worker.start()
        self.get_logger().info(f'waiting for obstacles on {qos.OBSTACLES}')

    def _check(self, values: dict):
        try:
            map_scenario(self.params.scenario(values['scenario']), values)
        except (ValueError, OSError, ConfigError) as err:
            return str(err)
        return None

    def _on_change(self, names: set):
        self._request(f'parameters {", ".join(sorted(names))} changed')

    def _on_obstacles(self, msg: ObstacleArray):
        try:
            polygons = polygons_from_array(msg)
        except (PolygonError, MessageError) as err:
            self.get_logger().error(f'ignoring obstacles, keeping the previous maps: {err}')
            return
        with self.wake:
            self.polygons = polygons
        self._request(f'{len(polygons)} obstacles received')

    def _request(self, reason: str):
        with self.wake:
            if self.polygons is None:
                return
            self.pending = True
            self.reason = reason
            self.wake.notify()

    def _work(self):
        while True:
            with self.wake:
                self.wake.wait_for(lambda: self.pending or self.stopping)
                if self.stopping:
                    return
                self.pending = False
                polygons, reason = self.polygons, self.reason
            try:
                self._build(polygons, reason)
            except Exception as err:  # a bug must not end the rebuilds: log it and go on
                if self.stopping:
                    return  # shut down mid-build: the publishers are gone
                self.get_logger().error(f'map build failed ({reason}), keeping the previous '
                                        f'maps: {err!r}')

    def _build(self, polygons, reason: str):
        try:
            values = self.params.values()
            scenario = map_scenario(self.params.scenario(values['scenario']), values)
            previous = self.maps
            maps = build_maps(scenario, polygons, previous=previous)
            cut = slice_cut(maps.grid, scenario.reference_configuration())
            reused = previous is not None and maps.coupling_raw is previous.coupling_raw
            self.maps = maps
        except (ValueError, OSError, ConfigError) as err:
            self.get_logger().error(f'map build failed ({reason}), keeping the previous '
                                    f'maps: {err}')
            return
        if self.stopping:
            return
        self.map_id += 1
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id=CSPACE_FRAME)
        self.cspace_publisher.publish(cspace_layers_msg(maps, self.map_id, self.session_id,
                                                        header))
        for kind, msg in occupancy_grid_msgs(maps, header, cut).items():
            self.layer_publishers[kind].publish(msg)
        info = map_info_msg(maps, self.map_id, self.session_id, self.params['robot'], header,
                            cut)
        self.info_publisher.publish(info)
        t = maps.timings
        grid = maps.grid
        sliced = (f' (OccupancyGrid layers: joints 1-2 at joints 3..{grid.n_joints} = '
                  f'{[round(float(v), 4) for v in cut]} rad)' if len(cut) else '')
        self.get_logger().info(
            f'maps #{self.map_id} ({reason}): session {self.session_id}, '
            f'{"x".join(map(str, grid.shape))} cells of '
            f'{"x".join(f"{r:.4f}" for r in grid.resolution)} rad{sliced}, robot '
            f'{info.robot}, {len(polygons)} obstacles, {info.obstructed_cells} obstructed cells '
            f'({100.0 * info.obstructed_cells / grid.size:.1f} %), {maps.options.factor}/'
            f'{maps.options.scalar}, base {maps.options.base_mode}; built in {t["total"]:.3f} s '
            f'(coupling {t["coupling"]:.3f}{" reused" if reused else ""}, '
            f'obstruction {t["obstruction"]:.3f}, clearance '
            f'{t["clearance"]:.3f}, hybrid {t["hybrid"]:.3f})')

    def destroy_node(self):
        with self.wake:
            self.stopping = True
            self.wake.notify()
        self.worker.join(timeout=5.0)
        super().destroy_node()


def main(args=None) -> int:
    return run(MapServer, 'map_server', args=args)


if __name__ == '__main__':
    raise SystemExit(main())
