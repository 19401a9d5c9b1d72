# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
ROS messages <-> ffsr_core types, in one place (no science here).

Frames: obstacles, odometry and markers are in the inertial frame ``world``; the
base frame is ``base`` (at the base CoM). Map layers live in joint space: their
header.frame_id is the stable ``joint_space`` (RViz follows one frame; the layers of one
build share their header stamp with their MapInfo, which carries the map_id).
Joint names are ``joint_1`` .. ``joint_n``.
"""

from __future__ import annotations

import array
from dataclasses import replace
import math

from builtin_interfaces.msg import Duration
from ffsr_core import (clearance_map, CouplingNormalisation, CSpaceMaps, from_occupancy_grid,
                       JointGrid, MapOptions, OccupancyLayout, planar_slice, to_occupancy_grid,
                       validate_polygons)
from ffsr_core.cspace import MAX_VERTICES
from ffsr_msgs.action import ReachGoal
from ffsr_msgs.msg import (BaseDisturbance, CSpaceLayers, MapInfo, Obstacle, ObstacleArray,
                           PathMetrics, PlanEndpoint)
from geometry_msgs.msg import Point, Point32, Polygon, Quaternion
from nav_msgs.msg import OccupancyGrid, Odometry
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

WORLD_FRAME = 'world'
BASE_FRAME = 'base'
CSPACE_FRAME = 'joint_space'
# CSpaceMaps attribute carried by each OccupancyGrid layer kind (ffsr_core.cspace.occupancy).
LAYER_ATTRIBUTES = {'coupling': 'coupling', 'obstruction': 'obstructed', 'hybrid': 'hybrid'}


class MessageError(ValueError):
    """A message that cannot be turned into ffsr_core input; the text says why."""


def joint_names(n: int) -> list[str]:
    return [f'joint_{k + 1}' for k in range(n)]


# ------------------------------------------------------------------------ time
def duration_msg(seconds: float) -> Duration:
    sec, nanosec = divmod(int(round(seconds * 1e9)), 1_000_000_000)
    return Duration(sec=sec, nanosec=nanosec)


def to_seconds(duration) -> float:
    """Seconds of a builtin_interfaces Duration or Time."""
    return duration.sec + duration.nanosec * 1e-9


# ------------------------------------------------------------------- obstacles
def obstacle_msgs(polygons) -> list[Obstacle]:
    """Obstacle messages of validated polygons; an obstacle without id gets obstacle_<i>."""
    return [Obstacle(id=p.id if p.id is not None else f'obstacle_{i}',
                     polygon=Polygon(points=[Point32(x=float(x), y=float(y), z=0.0)
                                             for x, y in p.vertices]))
            for i, p in enumerate(polygons)]


def obstacle_array(polygons, stamp) -> ObstacleArray:
    return ObstacleArray(header=Header(stamp=stamp, frame_id=WORLD_FRAME),
                         obstacles=obstacle_msgs(polygons))


def polygons_from_msgs(obstacles, max_vertices: int | None = MAX_VERTICES) -> tuple:
    """
    Return validated ffsr_core Polygons of Obstacle messages (z ignored, empty id = none).

    At most ``max_vertices`` vertices each (ffsr_core's limit by default). Raises
    ffsr_core.PolygonError naming the obstacle's index, id and the reason.
    """
    return validate_polygons([{'id': ob.id or None,
                               'polygon': [[p.x, p.y] for p in ob.polygon.points]}
                              for ob in obstacles], max_vertices)


def polygons_from_array(msg: ObstacleArray, max_vertices: int | None = MAX_VERTICES) -> tuple:
    """polygons_from_msgs of an ObstacleArray, whose frame must be world (or empty)."""
    if msg.header.frame_id not in ('', WORLD_FRAME):
        raise MessageError(f"obstacles must be given in frame '{WORLD_FRAME}', "
                           f"got '{msg.header.frame_id}'")
    return polygons_from_msgs(msg.obstacles, max_vertices)


# ------------------------------------------------------------------------ maps
def occupancy_grid_msgs(maps: CSpaceMaps, header: Header, cut=()) -> dict[str, OccupancyGrid]:
    """
    Return the three layers of ``maps`` as OccupancyGrid messages, by layer kind.

    Two joints: the layers whole; more: their joints-1-2 slice at ``cut``, the angles (n - 2,)
    rad of joints 3..n (ffsr_core.slice_cut; MapInfo.slice_joints says which).
    """
    grids = {}
    for kind, attribute in LAYER_ATTRIBUTES.items():
        layout = to_occupancy_grid(*planar_slice(getattr(maps, attribute), maps.grid, cut), kind)
        msg = OccupancyGrid(header=header)
        msg.info.map_load_time = header.stamp
        msg.info.resolution = layout.resolution
        msg.info.width, msg.info.height = layout.width, layout.height
        msg.info.origin.position.x, msg.info.origin.position.y = layout.origin
        msg.info.origin.orientation.w = 1.0
        msg.data = array.array('b', layout.data.tobytes())
        grids[kind] = msg
    return grids


def map_info_msg(maps: CSpaceMaps, map_id: int, session_id: str, robot: str,
                 header: Header, cut=()) -> MapInfo:
    """Return the MapInfo of ``maps``; ``cut``: where the OccupancyGrid layers slice them."""
    o, grid = maps.options, maps.grid
    return MapInfo(
        header=header, map_id=map_id, session_id=session_id, robot=robot, factor=o.factor,
        scalar=o.scalar,
        coupling_min=maps.normalisation.min, coupling_max=maps.normalisation.max,
        coupling_weight=o.coupling_weight, obstruction_weight=math.inf,
        clearance_weight=o.clearance_weight, clearance_range=o.clearance_range,
        base_mode=o.base_mode, samples_per_cell=str(o.samples_per_cell),
        link_geometry=o.link_geometry, base_pose=list(o.base_pose),
        reference_q=list(o.reference_q or ()), joint_lower=grid.lower.tolist(),
        joint_upper=grid.upper.tolist(), resolution=grid.resolution.tolist(),
        periodic=[bool(p) for p in grid.periodic], slice_joints=[float(v) for v in cut],
        obstructed_cells=int(np.count_nonzero(maps.obstructed)),
        build_time=float(maps.timings.get('total', 0.0)),
        obstacles=obstacle_msgs(maps.polygons))


def samples_policy(text: str):
    """MapInfo.samples_per_cell / the map server's parameter as MapOptions wants it."""
    return int(text) if text.isdigit() else text


def cspace_layers_msg(maps: CSpaceMaps, map_id: int, session_id: str,
                      header: Header) -> CSpaceLayers:
    """Return the layers of ``maps`` (any number of joints) as they are, float32."""
    grid = maps.grid
    return CSpaceLayers(
        header=header, map_id=map_id, session_id=session_id,
        shape=[int(c) for c in grid.shape], joint_lower=[float(v) for v in grid.lower],
        resolution=[float(v) for v in grid.resolution],
        periodic=[bool(p) for p in grid.periodic],
        coupling=array.array('f', maps.coupling.astype(np.float32).tobytes()),
        obstructed=array.array('B', maps.obstructed.astype(np.uint8).tobytes()),
        hybrid=array.array('f', maps.hybrid.astype(np.float32).tobytes()))


def maps_from_msgs(info: MapInfo, layers: CSpaceLayers) -> CSpaceMaps:
    """
    Return CSpaceMaps rebuilt from what the map server published.

    The layers of CSpaceLayers as they are (float32), the options from MapInfo, the clearance
    recomputed from the obstruction layer (ffsr_core.clearance_map). Raises MessageError (or
    ValueError from ffsr_core) when they do not fit together.
    """
    shape = tuple(int(c) for c in layers.shape)
    if not len(layers.joint_lower) == len(layers.resolution) == len(layers.periodic) \
            == len(shape) == len(info.joint_upper):
        raise MessageError(f'the layers describe {len(shape)} joints, with '
                           f'{len(layers.joint_lower)} lower bounds, {len(layers.resolution)} '
                           f'resolutions, {len(layers.periodic)} periodic flags; the map info '
                           f'{len(info.joint_upper)} joints')
    size = math.prod(shape)
    for name in ('coupling', 'obstructed', 'hybrid'):
        if len(getattr(layers, name)) != size:
            raise MessageError(f'{name} holds {len(getattr(layers, name))} values, not the '
                               f'{size} cells of {list(shape)}')
    lower, resolution = np.array(layers.joint_lower), np.array(layers.resolution)
    grid = JointGrid(lower, lower + np.array(shape) * resolution, resolution,
                     np.array(layers.periodic, dtype=bool))
    if grid.shape != shape or not np.allclose(grid.upper, info.joint_upper, rtol=0, atol=1e-9):
        raise MessageError(f'layers of {list(shape)} cells do not span the joint ranges '
                           f'{list(info.joint_lower)}..{list(info.joint_upper)} of the map info')

    def layer(values, dtype):
        return np.frombuffer(values, dtype=dtype).reshape(shape)
    return _maps_on_info(info, grid, layer(layers.coupling, np.float32).astype(float),
                         layer(layers.obstructed, np.uint8).astype(bool),
                         layer(layers.hybrid, np.float32).astype(float))


def maps_from_grids(info: MapInfo, layers: dict[str, OccupancyGrid]) -> CSpaceMaps:
    """
    Return CSpaceMaps rebuilt from the OccupancyGrid layers (two joints), by layer kind.

    As decoded (coupling to 1/100, hybrid to 1/99: for figures of a bag that holds only
    these, not for planning), the rest as maps_from_msgs.
    """
    if len(info.resolution) != 2:
        raise MessageError(f'map info describes {len(info.resolution)} joints; the '
                           'OccupancyGrid layers hold a slice of 2: rebuild the maps from '
                           'the CSpaceLayers (maps_from_msgs)')
    decoded = {}
    for kind, msg in layers.items():
        layout = OccupancyLayout(np.frombuffer(msg.data, dtype=np.int8), msg.info.width,
                                 msg.info.height, info.resolution[0], info.resolution[1],
                                 (info.joint_lower[0], info.joint_lower[1]),
                                 (info.periodic[0], info.periodic[1]))
        decoded[kind] = from_occupancy_grid(layout, kind)
        grid = layout.grid()
    if not np.allclose(grid.upper, info.joint_upper, rtol=0, atol=1e-9):
        raise MessageError(f'layers of {grid.shape} cells do not span the joint ranges '
                           f'{list(info.joint_lower)}..{list(info.joint_upper)} of the map info')
    return _maps_on_info(info, grid, decoded['coupling'], decoded['obstruction'],
                         decoded['hybrid'])


def _maps_on_info(info: MapInfo, grid, coupling, obstructed, hybrid) -> CSpaceMaps:
    """Return CSpaceMaps of decoded layers (grid.shape) with MapInfo's options and obstacles."""
    norm = CouplingNormalisation(info.coupling_min, info.coupling_max, info.factor, info.scalar)
    options = MapOptions(
        factor=info.factor, scalar=info.scalar,
        samples_per_cell=samples_policy(info.samples_per_cell),
        link_geometry=info.link_geometry, base_mode=info.base_mode,
        base_pose=tuple(info.base_pose), reference_q=tuple(info.reference_q) or None,
        coupling_weight=info.coupling_weight, clearance_weight=info.clearance_weight,
        clearance_range=info.clearance_range)
    return CSpaceMaps(grid, coupling, norm.min + coupling * (norm.max - norm.min), norm,
                      obstructed, clearance_map(obstructed, grid), hybrid, options,
                      polygons_from_msgs(info.obstacles), {'total': info.build_time})


def scenario_on_maps(scenario, model, maps: CSpaceMaps):
    """
    ``scenario`` with ``model`` as its robot and the grid, options and obstacles of ``maps``.

    (what ffsr_core.plan needs beside the maps themselves).
    """
    return replace(scenario, robot=model, grid=maps.grid, maps=maps.options,
                   obstacles=maps.polygons)


# --------------------------------------------------------------------- planning
def endpoint_spec(endpoint: PlanEndpoint):
    """
    (start/goal for ffsr_core.plan, IK branch option) of a PlanEndpoint.

    SCENARIO: None (the scenario's own); JOINTS: the angles (ffsr_core checks their
    count and values); POINT: {'point': (x, y)}. The branch is the endpoint's, -1 for
    "best of all branches". Raises MessageError for an unknown kind or a bad point.
    """
    branch = int(endpoint.branch)
    if endpoint.kind == PlanEndpoint.SCENARIO:
        return None, branch
    if endpoint.kind == PlanEndpoint.JOINTS:
        return np.asarray(endpoint.joints, dtype=float), None
    if endpoint.kind == PlanEndpoint.POINT:
        point = (endpoint.point.x, endpoint.point.y)
        if not all(math.isfinite(v) for v in point):
            raise MessageError(f'point {list(point)} is not finite')
        return {'point': point}, branch
    raise MessageError(f'endpoint kind {endpoint.kind} is none of SCENARIO=0, JOINTS=1, POINT=2')


def trajectory_msg(trajectory) -> JointTrajectory:
    """
    Return a JointTrajectory of an ffsr_core Trajectory.

    Positions, velocities, accelerations.
    """
    msg = JointTrajectory(joint_names=joint_names(trajectory.positions.shape[1]))
    msg.points = [JointTrajectoryPoint(positions=q.tolist(), velocities=v.tolist(),
                                       accelerations=a.tolist(), time_from_start=duration_msg(t))
                  for t, q, v, a in zip(trajectory.times, trajectory.positions,
                                        trajectory.velocities, trajectory.accelerations)]
    return msg


def trajectory_samples(msg: JointTrajectory, n: int):
    """
    Return (times (T,), positions (T, n), velocities (T, n)) of a JointTrajectory.

    For an n-joint arm.

    Joint names must be joint_1..joint_n (any order) or empty (in order); missing velocities are
    zeros. Raises MessageError with the reason.
    """
    names = list(msg.joint_names) or joint_names(n)
    if sorted(names) != sorted(joint_names(n)):
        raise MessageError(f'joint names {names} are not {joint_names(n)}')
    order = [names.index(name) for name in joint_names(n)]
    if len(msg.points) < 2:
        raise MessageError(f'needs at least 2 points, got {len(msg.points)}')
    times = np.array([to_seconds(p.time_from_start) for p in msg.points])
    if np.any(np.diff(times) <= 0):
        raise MessageError('time_from_start must increase strictly from point to point')
    try:
        positions = np.array([p.positions for p in msg.points], dtype=float)
        velocities = np.array([p.velocities if len(p.velocities) else np.zeros(n)
                               for p in msg.points], dtype=float)
    except ValueError:
        raise MessageError('every point needs one position (and velocity, if any) per '
                           'joint') from None
    if positions.shape != (len(times), n) or velocities.shape != positions.shape:
        raise MessageError(f'every point needs {n} positions (and velocities, if any)')
    if not (np.all(np.isfinite(positions)) and np.all(np.isfinite(velocities))):
        raise MessageError('positions and velocities must be finite')
    return times - times[0], positions[:, order], velocities[:, order]


def plan_options(request) -> dict:
    """
    plan() options of a PlanPath request's optional fields, each only when the request sets it.

    Options: ffsr_core.PlanOptions and planner options; only what the request sets, so that
    ffsr_core judges exactly what was asked (a weight the planner does not read is INVALID_REQUEST
    there): coupling_weight, length_weight when >= 0; goal_tolerance (m) when > 0;
    goal_base_attitude (rad, frame world) when use_goal_base_attitude. Raises MessageError for a
    non-finite value of a field it reads; start_base_pose (x0, y0 m, theta0 rad, frame world) when
    use_start_base_pose.
    """
    options = {}
    for name, is_set in (('coupling_weight', lambda v: v >= 0),
                         ('length_weight', lambda v: v >= 0),
                         ('goal_tolerance', lambda v: v > 0)):
        value = getattr(request, name)
        if not math.isfinite(value):
            raise MessageError(f'{name} must be finite, got {value}')
        if is_set(value):
            options[name] = value
    if request.use_goal_base_attitude:
        if not math.isfinite(request.goal_base_attitude):
            raise MessageError(f'goal_base_attitude must be finite, got '
                               f'{request.goal_base_attitude}')
        options['goal_base_attitude'] = request.goal_base_attitude
    if request.use_start_base_pose:
        pose = [float(v) for v in request.start_base_pose]
        if not all(map(math.isfinite, pose)):
            raise MessageError(f'start_base_pose must be finite, got {pose}')
        options['start_base_pose'] = pose
    return options


def reach_result_name(code: int) -> str:
    """Return the name of a ReachGoal.Result code (SUCCESSFUL, STOPPED, ...)."""
    return next((k for k in ('SUCCESSFUL', 'PLAN_FAILED', 'COLLIDED', 'STOPPED', 'CANCELED',
                             'PREEMPTED') if getattr(ReachGoal.Result, k) == code), str(code))


def point_msg(xy) -> Point:
    """Return a geometry_msgs/Point (z 0) of a planar point (2,), m."""
    return Point(x=float(xy[0]), y=float(xy[1]), z=0.0)


def metrics_msg(metrics) -> PathMetrics:
    """
    PathMetrics.msg of ffsr_core PathMetrics, field for field.

    (the final_base_pose 3-tuple fills the float64[3] array as it is).
    """
    return PathMetrics(**metrics.as_dict())


# -------------------------------------------------------------------- simulator
def yaw_quaternion(theta: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * theta), w=math.cos(0.5 * theta))


def joint_state_msg(q, qdot, stamp) -> JointState:
    return JointState(header=Header(stamp=stamp), name=joint_names(len(q)),
                      position=[float(v) for v in q], velocity=[float(v) for v in qdot])


def odometry_msg(pose, base_rate, stamp) -> Odometry:
    """
    Return base pose (x0, y0, theta0) in world.

    twist (x0dot, y0dot, theta0dot), given in world, expressed in the base frame as
    nav_msgs/Odometry wants it.
    """
    x, y, theta = (float(v) for v in pose)
    vx, vy, w = (float(v) for v in base_rate)
    msg = Odometry(header=Header(stamp=stamp, frame_id=WORLD_FRAME), child_frame_id=BASE_FRAME)
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation = yaw_quaternion(theta)
    c, s = math.cos(theta), math.sin(theta)
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = c * vx + s * vy, -s * vx + c * vy
    msg.twist.twist.angular.z = w
    return msg


def disturbance_msg(plan_id: str, execution, stamp) -> BaseDisturbance:
    """
    Return the measured disturbance of an ffsr_core Execution so far (complete once it is done).

    collided_obstacles: the ids of the obstacles touched; goal_error: the end effector's distance
    from the execution's goal point now, m (NaN without one, as for a trajectory sent directly);
    base_pose: the base pose now (x0, y0 m, theta0 rad, world).
    """
    d = execution.disturbance
    goal_error = execution.goal_error
    return BaseDisturbance(
        header=Header(stamp=stamp), plan_id=plan_id, complete=execution.done,
        elapsed=execution.t, peak_attitude_change=d.peak_attitude_change,
        final_attitude_change=d.final_attitude_change,
        total_attitude_variation=d.total_attitude_variation,
        peak_base_displacement=d.peak_base_displacement, collided=bool(execution.collided),
        collided_obstacles=sorted(str(i) for i in execution.collided),
        goal_error=math.nan if goal_error is None else goal_error,
        base_pose=[float(v) for v in execution.pose])


def _outline(ns: str, marker_id: int, points, closed: bool, width: float, color, stamp) -> Marker:
    points = [Point(x=float(x), y=float(y), z=0.0) for x, y in points]
    marker = Marker(header=Header(stamp=stamp, frame_id=WORLD_FRAME), ns=ns, id=marker_id,
                    type=Marker.LINE_STRIP, action=Marker.ADD,
                    points=points + points[:1] if closed else points,
                    color=ColorRGBA(r=color[0], g=color[1], b=color[2], a=1.0))
    marker.pose.orientation.w = 1.0
    marker.scale.x = width
    return marker


ROBOT_COLOR = (0.2, 0.5, 0.9)
COLLISION_COLOR = (0.9, 0.1, 0.1)
OBSTACLE_COLOR = (0.5, 0.5, 0.5)


def scene_markers(model, q, pose, polygons, collided: bool, stamp) -> MarkerArray:
    """
    Return RViz markers: the base outline, the arm and every obstacle outline.

    The base and the arm (red while in collision) at joint angles q and base pose; a DELETEALL
    first clears obstacles that disappeared.
    """
    kin = model.forward_kinematics(np.asarray(q, dtype=float), np.asarray(pose, dtype=float))
    color = COLLISION_COLOR if collided else ROBOT_COLOR
    width = max([link.width for link in model.links] + [0.02])
    markers = [Marker(header=Header(stamp=stamp, frame_id=WORLD_FRAME), action=Marker.DELETEALL),
               _outline('base', 0, kin.base_corners, True, 0.03, color, stamp),
               _outline('arm', 0, kin.joint_positions, False, width, color, stamp)]
    markers += [_outline('obstacles', i, p.vertices, True, 0.02, OBSTACLE_COLOR, stamp)
                for i, p in enumerate(polygons)]
    return MarkerArray(markers=markers)
