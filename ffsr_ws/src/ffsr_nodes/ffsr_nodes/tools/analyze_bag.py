# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
analyze_bag: the comparison table and the figures of a recorded run.

    analyze_bag BAG [--output DIR]

BAG is a rosbag2 folder, ours (bag_recorder) or one ``ros2 bag record`` wrote; messages
are decoded from the definitions stored in it. It needs the map layers and map info,
the published plans (/ffsr/plan) and, for the measured columns and the motion figures,
the simulator's /ffsr/base_disturbance, /ffsr/joint_states and /ffsr/base_odom. With
the planning service's introspection events (/ffsr/plan_path/_service_event) the
table also lists the calls that failed; a call answered NO_MAP and then made again
(run_demo retries while the planner takes new maps in) is one call, its retry's row.
Beside ffsr_core.report's planning columns and the measured disturbance, each plan's
goal error (m) and final base attitude (rad, world) are shown as predicted (the plan's
metrics) and as measured (the simulator's final BaseDisturbance). A plan is named by
planner and branches (``liu_apf A1->B1``).

Writes to DIR (default: ``<BAG>/../analysis``): ``comparison.csv`` (every value of
ffsr_msgs/PathMetrics and of the final BaseDisturbance, plan_id included; SI units,
full precision), ``comparison.md`` (the full table, a glossary under it) and the PNG
figures; prints a table readable at 100 columns (CONSOLE_COLUMNS).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import math
from pathlib import Path
import sys

from ffsr_core import (attitude_change_along_path, integrate_base_motion, load_robot,
                       planar_slice, PlanStatus)
from ffsr_core.cspace import robot_boxes
from ffsr_core.report import (END_COLUMNS, GLOSSARY, glossary, markdown_table, METRIC_COLUMNS,
                              METRIC_KEYS, metric_values, text_table, write_table_csv, yes_no)
from ffsr_nodes import bag_io, qos
from ffsr_nodes.conversions import joint_names, maps_from_grids, maps_from_msgs, to_seconds
from ffsr_nodes.tools import figures
import numpy as np
from rosbags.highlevel import AnyReaderError
from shapely.geometry import Polygon as ShapelyPolygon

REQUEST_RECEIVED, RESPONSE_SENT = 1, 2  # service_msgs/ServiceEventInfo.event_type
# Joints of a recording without map info (its plans' joint names say, else two).
DEFAULT_JOINTS = 2
PLAN_EVENTS = qos.PLAN_PATH + '/_service_event'
NAME_COLUMNS = (('label', 'plan', '{}'), ('status', 'status', '{}'))
# The simulator's measurement of each executed plan (its final BaseDisturbance), after
# the planning columns.
MEASURED_COLUMNS = (
    ('sim_peak_attitude_change', 'sim peak |dth0| [rad]', '{:.4f}'),
    ('sim_final_attitude_change', 'sim final dth0 [rad]', '{:+.4f}'),
    ('sim_total_attitude_variation', 'sim total |dth0| [rad]', '{:.4f}'),
    ('sim_peak_base_displacement', 'sim peak base disp [m]', '{:.4f}'),
    ('sim_collided', 'sim collided', yes_no),
)
# Where each plan ends, predicted (PathMetrics) beside measured (sim_, BaseDisturbance):
# the end effector's distance from the goal point and the base's final attitude.
GOAL_COLUMNS = (END_COLUMNS[0], ('sim_goal_error', 'sim goal err [m]', '{:.1e}'),
                END_COLUMNS[1], ('sim_final_base_theta', 'sim final th0 [rad]', '{:+.5f}'))
# comparison.md: every column; the CSV adds the values no table shows (CSV_KEYS).
COLUMNS = NAME_COLUMNS + METRIC_COLUMNS + MEASURED_COLUMNS + GOAL_COLUMNS
# The printed table: readable at 100 columns; CONSOLE_KEY gives its units.
CONSOLE_COLUMNS = NAME_COLUMNS + (
    ('eva', 'Eva', '{:.3f}'),
    ('joint_length', 'joint', '{:.3f}'),
    ('goal_error', 'err', '{:.1e}'),
    ('sim_goal_error', 'sim err', '{:.1e}'),
    ('sim_final_base_theta', 'sim th0', '{:+.5f}'),
    ('sim_collided', 'sim hit', yes_no),
)
CONSOLE_KEY = ('joint: joint path length, rad; err: end effector to goal point B, m, '
               'predicted;\nsim: as the simulator measured it; th0: final base attitude, rad '
               '(frame world);\nhit: the executed motion collided. Every column and what it '
               'means: comparison.md')
MEASURED_KEYS = ('sim_elapsed', 'sim_peak_attitude_change', 'sim_final_attitude_change',
                 'sim_total_attitude_variation', 'sim_peak_base_displacement', 'sim_collided',
                 'sim_collided_obstacles', 'sim_goal_error', 'sim_final_base_x',
                 'sim_final_base_y', 'sim_final_base_theta')
CSV_KEYS = ('label', 'plan_id', 'planner', 'branch', 'status', *METRIC_KEYS,
            'planning_time_ms', *MEASURED_KEYS)
DESCRIPTIONS = {
    **GLOSSARY,
    'label': 'the plan: planner and inverse-kinematics branches of start A and goal B '
             '(A1->B1: elbow branch 1 at both ends); the CSV has its plan_id too',
    'sim_peak_attitude_change': 'peak |dth0| as the simulator measured it, rad',
    'sim_final_attitude_change': 'final dth0 as the simulator measured it, rad',
    'sim_total_attitude_variation': 'total |dth0| as the simulator measured it, rad',
    'sim_peak_base_displacement': 'peak base displacement as the simulator measured it, m',
    'sim_collided': 'whether the executed motion touched an obstacle (simulator)',
    'sim_goal_error': 'goal err as the simulator measured it, m',
    'sim_final_base_theta': 'final th0 as the simulator measured it, rad (frame world)',
    'replans': 'plans made while it executed, each taking over from the one before '
               '(replanning.csv: their plan ids and hand-over times, s)',
    'bag_contact': 'obstacles touched by the recorded motion (joint states and odometry '
                   'against the obstacles of the moment, by shapely: not the collision code '
                   'of the suite)',
}
# A goal reached with replans (the executive's ReachGoal), measured over the whole motion.
MOTION_COLUMNS = (
    ('label', 'goal', '{}'), ('replans', 'replans', '{}'),
    ('sim_goal_error', 'sim goal err [m]', '{:.1e}'),
    ('sim_peak_attitude_change', 'sim peak |dth0| [rad]', '{:.4f}'),
    ('sim_final_attitude_change', 'sim final dth0 [rad]', '{:+.4f}'),
    ('sim_collided', 'collided', yes_no), ('bag_contact', 'bag contact', '{}'))
MOTION_KEYS = ('label', 'plans', 'replans', 'handovers', 'sim_goal_error',
               'sim_peak_attitude_change', 'sim_final_attitude_change', 'sim_collided',
               'bag_contact')
NAN = float('nan')
# What a bag that cannot be analysed raises.
ANALYSIS_ERRORS = (OSError, ValueError, LookupError, AnyReaderError)


@dataclass
class Recording:
    """What the analysis takes from a bag, each list in bag (receive) order."""

    layers: dict = field(default_factory=dict)         # kind -> latest OccupancyGrid
    cspace: object = None                               # latest CSpaceLayers (n-D, exact)
    map_info: object = None                             # latest MapInfo
    plans: list = field(default_factory=list)          # Plan, first of each plan_id
    calls: list = field(default_factory=list)          # PlanPath responses (retries: the last)
    disturbances: dict = field(default_factory=dict)   # plan_id -> [BaseDisturbance]
    joint_states: list = field(default_factory=list)   # JointState
    odometry: list = field(default_factory=list)       # Odometry
    obstacles: list = field(default_factory=list)      # ObstacleArray

    def final(self, plan_id: str):
        """
        Return the simulator's final, complete disturbance message of a plan, or None.

        (also for a failed call's empty plan_id, which a direct execution shares).
        """
        if not plan_id:
            return None
        return next((m for m in reversed(self.disturbances.get(plan_id, [])) if m.complete),
                    None)


def read_recording(bag: Path) -> Recording:
    """Return the messages of ``bag`` the analysis uses."""
    rec = Recording()
    layer_kinds = {topic: kind for kind, topic in qos.MAP_LAYERS.items()}
    wanted = set(layer_kinds) | {qos.MAP_INFO, qos.MAP_CSPACE, qos.PLAN, PLAN_EVENTS,
                                 qos.BASE_DISTURBANCE, qos.JOINT_STATES, qos.BASE_ODOM,
                                 qos.OBSTACLES}
    requests, answered = {}, []   # (client, sequence number) -> request; (request, response)
    with bag_io.open_reader(bag) as reader:
        connections = [c for c in reader.connections if c.topic in wanted]
        for connection, _, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, connection.msgtype)
            topic = connection.topic
            if topic in layer_kinds:
                rec.layers[layer_kinds[topic]] = msg
            elif topic == qos.MAP_INFO:
                rec.map_info = msg
            elif topic == qos.MAP_CSPACE:
                rec.cspace = msg
            elif topic == qos.PLAN:
                if all(p.plan_id != msg.plan_id for p in rec.plans):
                    rec.plans.append(msg)
            elif topic == PLAN_EVENTS:
                if msg.info.event_type == REQUEST_RECEIVED and len(msg.request):
                    requests[_call(msg.info)] = repr(msg.request[0])
                elif msg.info.event_type == RESPONSE_SENT and len(msg.response):
                    answered.append((requests.get(_call(msg.info)), msg.response[0]))
            elif topic == qos.BASE_DISTURBANCE:
                rec.disturbances.setdefault(msg.plan_id, []).append(msg)
            elif topic == qos.JOINT_STATES:
                rec.joint_states.append(msg)
            elif topic == qos.BASE_ODOM:
                rec.odometry.append(msg)
            elif topic == qos.OBSTACLES:
                rec.obstacles.append(msg)
    rec.calls = [response for k, (request, response) in enumerate(answered)
                 if not _retried(request, response, answered[k + 1:])]
    return rec


def _call(info) -> tuple:
    """Return the identity of a service call in its events: (client gid, sequence number)."""
    return bytes(np.asarray(info.client_gid, dtype=np.uint8)), int(info.sequence_number)


def _retried(request, response, later) -> bool:
    """Return whether a NO_MAP answer's request was made again later (its retry counts)."""
    return response.error_code == PlanStatus.NO_MAP and request is not None and \
        any(again == request for again, _ in later)


def branch_label(start: int, goal: int) -> str:
    """A<start>->B<goal> (ffsr_core's branch numbers: 1, 2, ...; 0 = joints, -1 = none)."""
    name = {0: 'joints', -1: '?'}
    return f'{name.get(start, f"A{start}")}->{name.get(goal, f"B{goal}")}'


def _row(plan_id: str, result, status: str, final) -> dict:
    """
    One table row (CSV_KEYS; the label is set by table_rows).

    ``result`` is a Plan or a PlanPath response (same field names), ``final`` the plan's final
    BaseDisturbance or None.
    """
    branch = branch_label(result.start_branch, result.goal_branch)
    row = {'label': f'{result.planner} {branch}', 'plan_id': plan_id or '-',
           'planner': result.planner, 'branch': branch, 'status': status,
           **metric_values(result.metrics if status == PlanStatus.NONE.name else None),
           'planning_time_ms': 1e3 * to_seconds(result.planning_time)}
    if final is None:
        return {**row, **dict.fromkeys(MEASURED_KEYS, NAN)}
    x, y, theta = (float(v) for v in final.base_pose)
    return {**row, 'sim_elapsed': final.elapsed,
            'sim_peak_attitude_change': final.peak_attitude_change,
            'sim_final_attitude_change': final.final_attitude_change,
            'sim_total_attitude_variation': final.total_attitude_variation,
            'sim_peak_base_displacement': final.peak_base_displacement,
            'sim_collided': bool(final.collided),
            'sim_collided_obstacles': ' '.join(final.collided_obstacles),
            'sim_goal_error': final.goal_error, 'sim_final_base_x': x, 'sim_final_base_y': y,
            'sim_final_base_theta': theta}


def status_name(code: int) -> str:
    """Return PlanPath error code -> its constant's name."""
    try:
        return PlanStatus(code).name
    except ValueError:
        return f'error {code}'


def table_rows(rec: Recording) -> list[dict]:
    """
    Return a row per planning call (from the service events) or, without them, per published plan.

    With the simulator's final disturbance of that plan. A label that repeats (the same planner and
    branches again) gets its ordinal: ``shortest A1->B1 #2``.
    """
    if rec.calls:
        rows = [_row(r.plan_id, r, status_name(r.error_code), rec.final(r.plan_id))
                for r in rec.calls]
    else:
        rows = [_row(p.plan_id, p, PlanStatus.NONE.name, rec.final(p.plan_id))
                for p in rec.plans]
    seen: dict[str, int] = {}
    for row in rows:
        seen[row['label']] = n = seen.get(row['label'], 0) + 1
        if n > 1:
            row['label'] += f' #{n}'
    return rows


def _yaw(orientation) -> float:
    q = orientation
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _stamp(msg) -> float:
    return to_seconds(msg.header.stamp)


def recorded_states(rec: Recording, start: float, end: float, n: int):
    """
    (stamps (M,) s, q (M, n) rad, base pose (M, 3)) the bag holds between stamps start and end.

    Each joint state stamped within [start, end] (joints ordered joint_1..joint_n by name) with
    the odometry nearest in time among those stamped within it (the simulator stamps the two of
    one step alike); None without either.
    """
    states = [m for m in rec.joint_states if start <= _stamp(m) <= end]
    odometry = [m for m in rec.odometry if start <= _stamp(m) <= end]
    if not states or not odometry:
        return None
    order = [list(states[0].name).index(name) for name in joint_names(n)] \
        if len(states[0].name) else list(range(n))
    state_t = np.array([_stamp(m) for m in states])
    q = np.array([np.asarray(m.position)[order] for m in states])
    odom_t = np.array([_stamp(m) for m in odometry])
    poses = np.array([(m.pose.pose.position.x, m.pose.pose.position.y,
                       _yaw(m.pose.pose.orientation)) for m in odometry])
    nearest = np.abs(state_t[:, None] - odom_t[None, :]).argmin(axis=1)
    return state_t, q, poses[nearest]


def measured_motion(rec: Recording, plan_id: str, n: int):
    """
    (t (M,) s, q (M, n) rad, base pose (M, 3)) of the simulator's execution of a plan, or None.

    The joint states stamped within the span of the plan's disturbance messages are its own
    (recorded_states), and t is the trajectory time (BaseDisturbance.elapsed) at their stamps,
    whatever the simulator's time scale.
    """
    updates = rec.disturbances.get(plan_id, [])
    stamps = np.array([_stamp(m) for m in updates])
    recorded = recorded_states(rec, stamps[0], stamps[-1], n) if len(stamps) else None
    if recorded is None:
        return None
    state_t, q, poses = recorded
    return np.interp(state_t, stamps, [m.elapsed for m in updates]), q, poses


def replan_chains(rec: Recording) -> list[list]:
    """
    Return the goals reached with replans: per chain its Plans, the first, then each replan.

    A replan names the plan it continues (Plan.continues_plan_id); of two continuing one plan
    (a hand-over refused, then a plan from where the robot stopped) the later counts.
    """
    successor = {p.continues_plan_id: p for p in rec.plans if p.continues_plan_id}
    chains = []
    for p in rec.plans:
        if p.continues_plan_id or p.plan_id not in successor:
            continue
        chain = [p]
        while chain[-1].plan_id in successor:
            chain.append(successor[chain[-1].plan_id])
        chains.append(chain)
    return chains


def planned_tip(robot, plan) -> np.ndarray:
    """Return the end-effector path (T, 2) m of a Plan executed from its start state."""
    times = np.array([to_seconds(p.time_from_start) for p in plan.trajectory.points])
    path = np.array([p.positions for p in plan.trajectory.points], dtype=float)
    motion = integrate_base_motion(robot, (times, path), plan.start_base_pose)
    return robot.forward_kinematics(motion.joint_positions, motion.base_poses).end_effector


def bag_contacts(rec: Recording, robot, start: float, end: float) -> list[str]:
    """
    Return the ids of the obstacles the robot touched between stamps start and end (s).

    From the bag's own record of the motion, independently of the simulator's and planners'
    collision code: each joint state with the odometry nearest in time (recorded_states), the
    robot's bodies (ffsr_core.robot_boxes) against the obstacles last published before it, by
    shapely.
    """
    recorded = recorded_states(rec, start, end, robot.n_joints)
    if recorded is None or not rec.obstacles:
        return []
    state_t, q, poses = recorded
    corners = robot_boxes(robot, q, poses).corners()
    # The obstacles in force at each state: the last scene published before it, each scene's
    # shapes made once.
    scene_t = np.array([_stamp(m) for m in rec.obstacles])
    in_force = np.maximum(np.searchsorted(scene_t, state_t, side='right') - 1, 0)
    shapes = {k: [(o.id, ShapelyPolygon([(p.x, p.y) for p in o.polygon.points]))
                  for o in rec.obstacles[k].obstacles] for k in set(in_force.tolist())}
    touched = set()
    for bodies_corners, k in zip(corners, in_force):
        bodies = [ShapelyPolygon(c) for c in bodies_corners]
        touched.update(name for name, shape in shapes[k]
                       if any(body.intersects(shape) for body in bodies))
    return sorted(touched)


def motion_rows(rec: Recording, robot) -> list[dict]:
    """
    Return a row per goal reached with replans (MOTION_KEYS).

    The measured values are the last plan's final BaseDisturbance, which covers the whole
    motion (its disturbance goes on from its predecessors'); ``bag_contact`` is bag_contacts
    over the span of the chain's execution.
    """
    rows = []
    for chain in replan_chains(rec):
        first, last = chain[0], chain[-1]
        final = rec.final(last.plan_id)
        stamps = [_stamp(m) for p in chain for m in rec.disturbances.get(p.plan_id, [])]
        contacts = bag_contacts(rec, robot, min(stamps), max(stamps)) if stamps else []
        rows.append({
            'label': f'{first.planner} {branch_label(first.start_branch, last.goal_branch)}',
            'plans': ' '.join(p.plan_id for p in chain), 'replans': len(chain) - 1,
            'handovers': ' '.join(f'{p.handover_time:.2f}' for p in chain[1:]),
            'sim_goal_error': NAN if final is None else final.goal_error,
            'sim_peak_attitude_change': NAN if final is None else final.peak_attitude_change,
            'sim_final_attitude_change': NAN if final is None else final.final_attitude_change,
            'sim_collided': None if final is None else bool(final.collided),
            'bag_contact': ' '.join(contacts) or 'none'})
    return rows


def plan_runs(rec: Recording, n: int, robot=None) -> list[figures.Run]:
    """
    Return a figures.Run per published plan.

    In order, with what the simulator measured, the goal point and (given the ffsr_core RobotModel
    ``robot``) the attitude ffsr_core predicts along the trajectory from the plan's start state.
    """
    runs = []
    for p in rec.plans:
        path = np.array([point.positions for point in p.trajectory.points], dtype=float)
        predicted = None if robot is None or len(path) == 0 else attitude_change_along_path(
            robot, path, p.start_base_pose[2])
        runs.append(figures.Run(f'{p.planner} {branch_label(p.start_branch, p.goal_branch)}',
                                path, *(measured_motion(rec, p.plan_id, n) or (None,) * 3),
                                predicted_attitude=predicted,
                                goal=np.array([p.goal_point.x, p.goal_point.y])))
    return runs


def recorded_maps(rec: Recording):
    """
    Return the recorded maps (ffsr_core CSpaceMaps), or None without a complete map.

    The CSpaceLayers as built (any number of joints) when the bag holds those of the last
    MapInfo, else the OccupancyGrid layers of a 2-joint map (quantised: for figures only).
    """
    info, cspace = rec.map_info, rec.cspace
    if info is None:
        return None
    if cspace is not None and (cspace.session_id, cspace.map_id) == (info.session_id,
                                                                     info.map_id):
        return maps_from_msgs(info, cspace)
    if len(info.resolution) == 2 and set(rec.layers) == set(qos.MAP_LAYERS):
        return maps_from_grids(info, rec.layers)
    return None


def recorded_joints(rec: Recording) -> int:
    """Return the joint count of the recording: its map info's, else its plans', else 2."""
    if rec.map_info is not None:
        return len(rec.map_info.resolution)
    return next((len(p.trajectory.joint_names) for p in rec.plans), DEFAULT_JOINTS)


def make_figures(rec: Recording, out: Path) -> list[Path]:
    """
    Every figure the recording allows.

    The map and robot figures need the map info and layers (skipped with a warning without
    them). Maps of more than two joints are drawn as MapInfo.slice_joints says the
    OccupancyGrid layers are cut (joints 1-2 through the start configuration's cell), with the
    paths projected onto joints 1-2.
    """
    maps = recorded_maps(rec)
    if maps is None:
        print(f'analyze_bag: no complete map ({qos.MAP_INFO} with {qos.MAP_CSPACE} or, for 2 '
              f'joints, {", ".join(qos.MAP_LAYERS.values())}) in the bag: no map or robot '
              'figures', file=sys.stderr)
        runs = plan_runs(rec, recorded_joints(rec))
        return [figures.joint_figure(runs, out / 'joint_angles.png'),
                figures.base_figure(runs, out / 'base_motion.png')]
    robot = load_robot(rec.map_info.robot)
    grid = maps.grid
    runs = plan_runs(rec, grid.n_joints, robot)
    # (A bag of a map server before MapInfo.slice_joints holds 2-joint maps, never cut.)
    cut = tuple(getattr(rec.map_info, 'slice_joints', ()))

    def layer(values):
        plane, plane_grid = planar_slice(values, grid, cut)
        return figures.Layer(plane, plane_grid.lower, plane_grid.upper, cut)
    obstacles = [np.asarray(p.vertices) for p in maps.polygons]
    ends = figures.branch_endpoints(runs)
    by_id = {p.plan_id: run for p, run in zip(rec.plans, runs)}
    replanned = [figures.replanning_figure(
        robot, layer(maps.obstructed), [by_id[p.plan_id] for p in chain],
        [p.handover_time for p in chain[1:]], [planned_tip(robot, p) for p in chain],
        grid.periodic, obstacles,
        out / ('replanned_paths.png' if k == 0 else f'replanned_paths_{k + 1}.png'))
        for k, chain in enumerate(replan_chains(rec))]
    return replanned + [
        figures.coupling_figure(layer(maps.coupling_raw), out / 'coupling_map.png',
                                f'{maps.options.factor}, {maps.options.scalar}', endpoints=ends),
        figures.obstruction_figure(layer(maps.obstructed), out / 'obstruction_map.png',
                                   endpoints=ends),
        figures.hybrid_figure(layer(maps.hybrid), runs, grid.periodic,
                              out / 'hybrid_map_paths.png'),
        figures.snapshot_figure(robot, runs, obstacles, out / 'robot_snapshots.png'),
        figures.workspace_figure(robot, runs, obstacles, out / 'workspace.png'),
        figures.attitude_figure(runs, out / 'attitude_predicted_measured.png'),
        figures.goal_error_figure(robot, runs, out / 'goal_error.png'),
        figures.joint_figure(runs, out / 'joint_angles.png'),
        figures.base_figure(runs, out / 'base_motion.png'),
    ]


@dataclass(frozen=True)
class Analysis:
    """
    What analyze wrote.

    The table rows (CSV_KEYS), the console table (with its key lines), the files.
    """

    rows: list
    table: str
    csv: Path
    markdown: Path
    figures: list
    motions: list = field(default_factory=list)   # motion_rows: goals reached with replans


def analyze(bag: Path, output: Path) -> Analysis:
    """Read ``bag``, write the table (CSV, Markdown) and the figures into ``output``."""
    rec = read_recording(bag)
    output.mkdir(parents=True, exist_ok=True)
    rows = table_rows(rec)
    motions = motion_rows(rec, load_robot(rec.map_info.robot)) if rec.map_info else []
    write_table_csv(rows, output / 'comparison.csv', CSV_KEYS)
    replanned = ''
    if motions:
        write_table_csv(motions, output / 'replanning.csv', MOTION_KEYS)
        replanned = (f'\n\nGoals reached with replans (one row per goal; measured over the '
                     f'whole motion):\n\n{markdown_table(motions, MOTION_COLUMNS)}\n\n'
                     f'{glossary(MOTION_COLUMNS, DESCRIPTIONS)}')
    (output / 'comparison.md').write_text(
        f'{markdown_table(rows, COLUMNS)}\n\nColumns (attitudes: the base angle theta0 in '
        f'frame world, rad):\n\n{glossary(COLUMNS, DESCRIPTIONS)}{replanned}\n')
    table = f'{text_table(rows, CONSOLE_COLUMNS, left=2)}\n\n{CONSOLE_KEY}'
    if motions:
        table += ('\n\nGoals reached with replans (measured over the whole motion):\n\n'
                  + text_table(motions, MOTION_COLUMNS, left=2))
    return Analysis(rows, table, output / 'comparison.csv', output / 'comparison.md',
                    make_figures(rec, output), motions)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='analyze_bag', description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', type=Path, help='rosbag2 folder')
    parser.add_argument('--output', type=Path, help='output folder (default: <bag>/../analysis)')
    args = parser.parse_args(argv)
    output = args.output or args.bag.resolve().parent / 'analysis'
    try:
        result = analyze(args.bag, output)
    except ANALYSIS_ERRORS as err:
        print(f'analyze_bag: {args.bag}: {err}', file=sys.stderr)
        return 1
    print(result.table)
    print(f'table: {result.csv}, {result.markdown}')
    print('figures: ' + ', '.join(str(p) for p in result.figures))
    return 0


if __name__ == '__main__':
    sys.exit(main())
