# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
analyze_bag on a bag of known messages: its table repeats the published numbers.

The bag is written here as the bag recorder writes one (bag_io), from rclpy messages
serialized by rosbags (rclpy's serialize_message pads some messages with trailing
bytes that DDS does not send and rosbags refuses): the map server's layers and map
info for the default scenario on a coarse grid (conversions, the same code the map
server uses), two plans with their planning service events plus one failed call, and
the simulator's steps while each plan runs (joint state, odometry and disturbance).
"""

import csv
import math
import re
import subprocess

from builtin_interfaces.msg import Time
from ffsr_core import build_maps, load_scenario, Trajectory
from ffsr_core.cspace import validate_polygons
from ffsr_msgs.msg import BaseDisturbance, PathMetrics, Plan
from ffsr_msgs.srv import PlanPath, PlanPath_Event
from ffsr_nodes import bag_io, conversions, qos
from ffsr_nodes.processes import find_executable
from ffsr_nodes.tools import analyze_bag
import numpy as np
import pytest
from rosbags.typesys.base import Nodetype
from service_msgs.msg import ServiceEventInfo
from std_msgs.msg import Header

START = 1_700_000_000 * 10**9   # receive time of the first message, ns
STEPS = 40                      # simulator samples per plan
ELAPSED = 0.2                   # trajectory seconds per simulator step (a time scale of 4)
# (plan_id, planner, branches, start q, goal q, metrics, planning time s, final disturbance)
PLANS = [
    ('plan-1', 'shortest', (1, 1), (0.4, 0.5), (2.6, 5.9),
     PathMetrics(eva=0.31, joint_length=2.84, cartesian_length=3.37, min_clearance=0.12,
                 peak_attitude_change=0.0412, final_attitude_change=-0.0131,
                 total_attitude_variation=0.07, peak_base_displacement=0.0563,
                 comprehensive_score=0.4, goal_error=3.2e-8,
                 final_base_pose=[-0.05, 0.02, -0.0131]),
     0.125, {'peak_attitude_change': 0.0415, 'final_attitude_change': -0.0129,
             'peak_base_displacement': 0.0571, 'collided': False, 'goal_error': 4.1e-7,
             'base_pose': [-0.051, 0.021, -0.0129]}),
    ('plan-2', 'hybrid_optimal', (2, 2), (2.2, 4.0), (0.9, 2.1),
     PathMetrics(eva=0.22, joint_length=3.51, cartesian_length=4.02, min_clearance=0.2,
                 peak_attitude_change=0.0217, final_attitude_change=0.0048,
                 total_attitude_variation=0.03, peak_base_displacement=0.0405,
                 comprehensive_score=0.3, goal_error=6.5e-8,
                 final_base_pose=[0.03, -0.01, 0.0248]),
     0.875, {'peak_attitude_change': 0.0222, 'final_attitude_change': 0.0051,
             'peak_base_displacement': 0.0399, 'collided': True, 'goal_error': 2.5e-3,
             'base_pose': [0.031, -0.011, 0.0251]}),
]
FAILED = ('liu_apf', (1, 1), PlanPath.Response.LOCAL_MINIMUM, 0.5)
CLIENT = list(range(16))        # the client's gid in the service events


def to_rosbags(store, typename: str, msg):
    """Return the rosbags message of ``store`` equal to the rclpy message ``msg``."""
    def value(desc, v):
        kind, detail = desc
        if kind == Nodetype.NAME:
            return to_rosbags(store, detail, v)
        if kind == Nodetype.BASE:
            return v
        (item_kind, item), _ = detail
        if item_kind == Nodetype.BASE and item[0] != 'string':
            return np.asarray(v, dtype={'byte': 'uint8', 'char': 'uint8'}.get(item[0], item[0]))
        return [value((item_kind, item), x) for x in v]
    _, fields = store.fielddefs[typename]
    return store.types[typename](**{name: value(desc, getattr(msg, name))
                                    for name, desc in fields})


def type_name(msg) -> str:
    """pkg/msg/Type (or pkg/srv/Type) of an rclpy message."""
    return '/'.join(type(msg).__module__.split('.')[:2] + [type(msg).__name__])


def stamp(ns: int) -> Time:
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def response_event(response, sequence: int, ns: int) -> PlanPath_Event:
    info = ServiceEventInfo(event_type=ServiceEventInfo.RESPONSE_SENT, stamp=stamp(ns),
                            sequence_number=sequence, client_gid=CLIENT)
    return PlanPath_Event(info=info, response=[response])


def request_event(request, sequence: int, ns: int) -> PlanPath_Event:
    info = ServiceEventInfo(event_type=ServiceEventInfo.REQUEST_RECEIVED, stamp=stamp(ns),
                            sequence_number=sequence, client_gid=CLIENT)
    return PlanPath_Event(info=info, request=[request])


def plan_messages(plan_id, planner, branches, q0, q1, metrics, planning_time):
    """(Plan, PlanPath response) of one successful plan: a straight joint path."""
    path = np.linspace(q0, q1, 25)
    trajectory = conversions.trajectory_msg(Trajectory(
        np.linspace(0.0, 6.0, len(path)), path, np.zeros_like(path), np.zeros_like(path)))
    fields = {'plan_id': plan_id, 'planner': planner, 'start_branch': branches[0],
              'goal_branch': branches[1], 'trajectory': trajectory, 'metrics': metrics,
              'planning_time': conversions.duration_msg(planning_time)}
    return Plan(**fields), PlanPath.Response(error_code=0, **fields)


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    """Write the bag; return (bag path, {topic: [(time ns, message)]})."""
    scenario = load_scenario().with_grid(resolution=0.05)
    maps = build_maps(scenario)
    header = Header(stamp=stamp(START), frame_id=conversions.CSPACE_FRAME)
    layers = conversions.occupancy_grid_msgs(maps, header)
    messages = {qos.MAP_LAYERS[kind]: [(START, msg)] for kind, msg in layers.items()}
    info = conversions.map_info_msg(maps, 1, 'a1b2c3d4e5f6', 'ffsr_default', header)
    messages[qos.MAP_INFO] = [(START, info)]
    for topic in (qos.PLAN, analyze_bag.PLAN_EVENTS, qos.BASE_DISTURBANCE, qos.JOINT_STATES,
                  qos.BASE_ODOM):
        messages[topic] = []
    ns = START + 10**9
    # The first call is answered NO_MAP (the planner is still taking the maps in) and made
    # again, as run_demo does: one call, the retry's row.
    first = PlanPath.Request(planner=PLANS[0][1])
    no_map = PlanPath.Response(planner=PLANS[0][1], error_code=PlanPath.Response.NO_MAP)
    messages[analyze_bag.PLAN_EVENTS] += [(ns, request_event(first, 1, ns)),
                                          (ns, response_event(no_map, 1, ns)),
                                          (ns, request_event(first, 2, ns))]
    sequence = 1   # the retry, call 2, is answered with the first plan below
    for i, (plan_id, planner, branches, q0, q1, metrics, ptime, final) in enumerate(PLANS):
        if i == 1:   # a failed call between the two plans
            sequence += 1
            failed = PlanPath.Response(planner=FAILED[0], start_branch=FAILED[1][0],
                                       goal_branch=FAILED[1][1], error_code=FAILED[2],
                                       planning_time=conversions.duration_msg(FAILED[3]))
            messages[analyze_bag.PLAN_EVENTS].append((ns, response_event(failed, sequence, ns)))
        plan, response = plan_messages(plan_id, planner, branches, q0, q1, metrics, ptime)
        sequence += 1
        messages[analyze_bag.PLAN_EVENTS].append((ns, response_event(response, sequence, ns)))
        messages[qos.PLAN].append((ns + 1000, plan))
        # The simulator's steps: joint state, odometry and disturbance stamped alike.
        for k, q in enumerate(np.linspace(q0, q1, STEPS)):
            ns += 50_000_000
            pose = (0.01 * k, -0.002 * k, (-1) ** i * 0.001 * k)
            done = k == STEPS - 1
            messages[qos.JOINT_STATES].append(
                (ns, conversions.joint_state_msg(q, (0, 0), stamp(ns))))
            messages[qos.BASE_ODOM].append(
                (ns, conversions.odometry_msg(pose, (0, 0, 0), stamp(ns))))
            messages[qos.BASE_DISTURBANCE].append((ns, BaseDisturbance(
                header=Header(stamp=stamp(ns)), plan_id=plan_id, complete=done,
                elapsed=ELAPSED * k, **(final if done else {}))))
        ns += 10**9

    bag = tmp_path_factory.mktemp('analysis') / 'bag'
    writer = bag_io.open_writer(bag)
    for topic, items in messages.items():
        msgtype = type_name(items[0][1])
        store = bag_io.typestore(msgtype)
        connection = bag_io.add_connection(writer, topic, msgtype, [])
        for ns, msg in items:
            writer.write(connection, ns,
                         store.serialize_cdr(to_rosbags(store, msgtype, msg), msgtype))
    writer.close()
    return bag, messages


@pytest.fixture(scope='module')
def analysed(recorded, tmp_path_factory):
    """Run the installed analyze_bag command; return (output folder, its stdout)."""
    bag, _ = recorded
    out = tmp_path_factory.mktemp('analysis_out')
    done = subprocess.run([find_executable('ffsr_nodes', 'analyze_bag'), str(bag),
                           '--output', str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return out, done.stdout


def test_table_repeats_the_published_metrics_and_the_measured_disturbance(analysed):
    out, stdout = analysed
    with open(out / 'comparison.csv') as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(analyze_bag.CSV_KEYS)
    assert [(r['label'], r['planner'], r['branch'], r['status']) for r in rows] == [
        ('shortest A1->B1', 'shortest', 'A1->B1', 'NONE'),
        ('liu_apf A1->B1', 'liu_apf', 'A1->B1', 'LOCAL_MINIMUM'),
        ('hybrid_optimal A2->B2', 'hybrid_optimal', 'A2->B2', 'NONE')]
    plans = {p[0]: p for p in PLANS}
    for row in (rows[0], rows[2]):
        _, _, _, _, _, metrics, ptime, final = plans[row['plan_id']]
        # Every PathMetrics value, final_base_pose as three columns.
        for key in ('eva', 'joint_length', 'cartesian_length', 'min_clearance',
                    'peak_attitude_change', 'final_attitude_change', 'total_attitude_variation',
                    'peak_base_displacement', 'comprehensive_score', 'goal_error'):
            assert float(row[key]) == getattr(metrics, key), key
        assert row['collides_in_motion'] == str(metrics.collides_in_motion)
        assert [float(row[k]) for k in ('final_base_x', 'final_base_y', 'final_base_theta')] \
            == list(metrics.final_base_pose)
        assert float(row['planning_time_ms']) == pytest.approx(1e3 * ptime, abs=1e-6)
        # Every value of the final BaseDisturbance.
        for key in ('peak_attitude_change', 'final_attitude_change', 'peak_base_displacement',
                    'goal_error'):
            assert float(row[f'sim_{key}']) == final[key], key
        assert float(row['sim_elapsed']) == ELAPSED * (STEPS - 1)
        assert float(row['sim_total_attitude_variation']) == 0.0   # not set in the fixture
        assert row['sim_collided'] == str(final['collided'])
        assert [float(row[f'sim_final_base_{k}']) for k in 'xy'] + \
            [float(row['sim_final_base_theta'])] == final['base_pose']
    failed = rows[1]
    assert failed['plan_id'] == '-' and failed['sim_collided'] == 'nan'
    for key in ('eva', 'comprehensive_score', 'goal_error', 'final_base_theta',
                'sim_goal_error', 'sim_final_base_theta'):
        assert math.isnan(float(failed[key])), key
    assert float(failed['planning_time_ms']) == pytest.approx(500.0)

    # comparison.md: every column, plans by name, a glossary line per column.
    text = (out / 'comparison.md').read_text()
    table, glossary = text.split('\n\n', 1)
    header = [cell.strip().replace(r'\|', '|')
              for cell in re.split(r'(?<!\\)\|', table.splitlines()[0])[1:-1]]
    assert header == [name for _, name, _ in analyze_bag.COLUMNS]
    assert [line.split('`')[1] for line in glossary.splitlines()[2:]] == header
    assert '| hybrid_optimal A2->B2 ' in table and '+0.0051' in table
    assert '2.5e-03' in table and '+0.02510' in table and '+0.02480' in table
    assert 'plan-1' not in table
    # The printed table: narrow, the same plans and measured values.
    printed = stdout.split('\ntable: ')[0]
    assert analyze_bag.CONSOLE_KEY in printed
    lines = printed.splitlines()
    assert max(map(len, lines)) <= 100
    assert lines[0].split() == ['plan', 'status', 'Eva', 'joint', 'err', 'sim', 'err', 'sim',
                                'th0', 'sim', 'hit']
    assert lines[2].split() == ['shortest', 'A1->B1', 'NONE', '0.310', '2.840', '3.2e-08',
                                '4.1e-07', '-0.01290', 'no']
    assert lines[3].split() == ['liu_apf', 'A1->B1', 'LOCAL_MINIMUM'] + ['-'] * 6
    assert lines[4].split()[-2:] == ['+0.02510', 'yes']


def test_repeated_plans_are_numbered(recorded):
    rec = analyze_bag.read_recording(recorded[0])
    rec.calls = rec.calls[:1] * 3
    assert [r['label'] for r in analyze_bag.table_rows(rec)] == \
        ['shortest A1->B1', 'shortest A1->B1 #2', 'shortest A1->B1 #3']


@pytest.mark.parametrize('name', ['coupling_map', 'obstruction_map', 'hybrid_map_paths',
                                  'robot_snapshots', 'workspace', 'attitude_predicted_measured',
                                  'goal_error', 'joint_angles', 'base_motion'])
def test_figures_are_written(analysed, name):
    out, stdout = analysed
    figure = out / f'{name}.png'
    assert figure.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert figure.stat().st_size > 20_000
    assert str(figure) in stdout


def test_measured_motion_follows_each_plan(recorded):
    """The joint states between a plan's publication and its final message are its own."""
    bag, messages = recorded
    runs = analyze_bag.plan_runs(analyze_bag.read_recording(bag), 2)
    assert [run.label for run in runs] == ['shortest A1->B1', 'hybrid_optimal A2->B2']
    for run, (_, _, _, q0, q1, *_) in zip(runs, PLANS):
        assert run.executed and len(run.t) == STEPS
        np.testing.assert_allclose(run.q[[0, -1]], [q0, q1])
        np.testing.assert_allclose(run.t, ELAPSED * np.arange(STEPS))
        np.testing.assert_allclose(run.base[-1, :2], [0.01 * (STEPS - 1), -0.002 * (STEPS - 1)])


def test_periodic_paths_break_at_the_seam():
    lower, upper = np.array([0.0, 0.0]), np.array([math.pi, 2 * math.pi])
    path = np.array([[1.0, 6.0], [1.1, 6.2], [1.2, 6.4], [1.3, 6.6]])
    line = analyze_bag.figures.periodic_segments(path, lower, upper, (False, True))
    assert np.isnan(line[2]).all() and len(line) == 5
    np.testing.assert_allclose(line[3], [1.2, 6.4 - 2 * math.pi])


def test_the_bag_contact_check_finds_what_touches_and_only_that():
    scenario = load_scenario()
    robot = scenario.robot
    q = np.linspace([1.6, 1.0], [0.4, 1.3], 30)
    poses = np.zeros((len(q), 3))
    tips = robot.forward_kinematics(q, poses).end_effector
    on_the_way = [tips[20] + d for d in ((-0.05, -0.05), (0.05, -0.05), (0.05, 0.05))]
    far = [[5.0, 5.0], [5.5, 5.0], [5.0, 5.5]]
    rec = analyze_bag.Recording()
    for k, (qk, pose) in enumerate(zip(q, poses)):
        ns = START + k * 50_000_000
        rec.joint_states.append(conversions.joint_state_msg(qk, (0, 0), stamp(ns)))
        rec.odometry.append(conversions.odometry_msg(pose, (0, 0, 0), stamp(ns)))
    scene = validate_polygons([{'id': 'far', 'polygon': far}])
    crossing = validate_polygons([{'id': 'far', 'polygon': far},
                                  {'id': 'debris', 'polygon': on_the_way}])
    end = (START + len(q) * 50_000_000) * 1e-9
    rec.obstacles = [conversions.obstacle_array(scene, stamp(START))]
    assert analyze_bag.bag_contacts(rec, robot, START * 1e-9, end) == []
    # The debris arrives before the arm gets there: touched; after it passed: not.
    rec.obstacles.append(conversions.obstacle_array(crossing, stamp(START + 10 * 50_000_000)))
    assert analyze_bag.bag_contacts(rec, robot, START * 1e-9, end) == ['debris']
    rec.obstacles[-1] = conversions.obstacle_array(crossing, stamp(START + 25 * 50_000_000))
    assert analyze_bag.bag_contacts(rec, robot, START * 1e-9, end) == []


def test_a_three_joint_recording_draws_its_maps_as_the_published_slice(tmp_path):
    """
    Maps of three joints come from the CSpaceLayers (exact), their figures from the slice.

    The slice MapInfo.slice_joints names (joints 1-2 at the start configuration's joint-3 cell);
    without CSpaceLayers there are no map figures (the OccupancyGrids hold only that slice).
    """
    from ffsr_core import slice_cut
    from ffsr_nodes.tools import figures
    scenario = load_scenario('three_link').with_grid(resolution=0.2)
    maps = build_maps(scenario)
    cut = slice_cut(maps.grid, scenario.reference_configuration())
    header = Header(stamp=stamp(START), frame_id=conversions.CSPACE_FRAME)
    info = conversions.map_info_msg(maps, 1, 'a1b2c3d4e5f6', 'ffsr_3link', header, cut)
    cspace = conversions.cspace_layers_msg(maps, 1, 'a1b2c3d4e5f6', header)
    plan, _ = plan_messages('plan-1', 'shortest', (1, 1), (2.4, 0.2, 0.2), (0.6, 0.8, 1.3),
                            PathMetrics(), 0.1)
    rec = analyze_bag.Recording(map_info=info, cspace=cspace, plans=[plan])
    got = analyze_bag.recorded_maps(rec)
    assert got.grid == maps.grid and got.grid.n_joints == 3
    np.testing.assert_array_equal(got.obstructed, maps.obstructed)
    written = analyze_bag.make_figures(rec, tmp_path)
    assert {p.name for p in written} >= {'obstruction_map.png', 'hybrid_map_paths.png',
                                         'joint_angles.png', 'workspace.png'}
    assert all(p.stat().st_size > 0 for p in written)
    k = int((cut[0] - maps.grid.lower[2]) // maps.grid.resolution[2])
    layer = figures.Layer(maps.obstructed[:, :, k], maps.grid.lower[:2], maps.grid.upper[:2],
                          tuple(cut))
    assert f'joint 3 = {cut[0]:.2f} rad' in layer.note
    grids = conversions.occupancy_grid_msgs(maps, header, cut)
    sliced = analyze_bag.Recording(map_info=info, layers=grids, plans=[plan])
    assert analyze_bag.recorded_maps(sliced) is None
    assert [p.name for p in analyze_bag.make_figures(sliced, tmp_path)] == [
        'joint_angles.png', 'base_motion.png']
