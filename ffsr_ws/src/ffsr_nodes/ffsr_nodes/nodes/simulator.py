# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Free-floating simulator: executes joint trajectories and measures the base's motion.

Takes trajectories from the /ffsr/execute action (ffsr_msgs/action/ExecutePlan: a Plan
as the goal, feedback on the progress, joints and disturbance so far, the measured
disturbance as the result, cancel), /ffsr/plan (ffsr_msgs/Plan, the planner's latched
plans; one published before the simulator started is not executed) and
/ffsr/execute_trajectory (trajectory_msgs/JointTrajectory, plan_id ""). Whatever arrives
preempts the execution under way (an action goal ends PREEMPTED): no queue builds up
behind a slow trajectory. A plan published with execute false is left to its client. A
goal whose plan continues another (Plan.continues_plan_id: a replan) hands over instead:
the running plan goes on to the plan's handover_time, then the new one takes over in the
same step, without a stop; it must start at that state (ffsr_core.HANDOVER_TOLERANCE),
or, when that plan stopped (cancelled) exactly there, it starts at once. Its disturbance
goes on from that plan's (Execution.continue_from), so its BaseDisturbance describes the
whole motion since the first plan's start.

Each starts at its first point from rest, zero momentum, with the base at the start
state it was planned from: a Plan's ``start_base_pose`` (one source of truth for maps,
planner, metrics and simulator); a trajectory sent directly, which carries none, starts
where the maps' free-floating convention puts the base at its first point (MapInfo's
base mode, base_pose and reference_q, as the planner would; the scenario's until the
first MapInfo), so nothing of the simulator's own can disagree with them. It is run
by ffsr_core.Execution: the joints follow the trajectory's points, linearly in between
(as ffsr_core's offline prediction assumes); the base motion from momentum conservation
is integrated once per trajectory, as it arrives (ffsr_core.integrate_base_motion,
exact line integrals along the straight pieces), and each step samples it at every
trajectory point on the way; a Plan's ``goal_point`` is where the end effector is
measured against (BaseDisturbance.goal_error).

At ``publish_rate`` (wall clock) while executing, ``time_scale`` trajectory seconds per
second (1: real time), it publishes sensor_msgs/JointState (/ffsr/joint_states),
nav_msgs/Odometry world -> base (/ffsr/base_odom: base CoM pose, twist in the base
frame), ffsr_msgs/BaseDisturbance (/ffsr/base_disturbance: running values with the
base pose and the end effector's distance from the plan's goal point, then one with
complete=true: the executed final values) and visualization_msgs/MarkerArray
(/ffsr/markers: base, arm and obstacles, world frame). The robot is checked against
the obstacles of /ffsr/obstacles at every step with the base where it actually is
(ffsr_core.robot_collides); the polygons are validated once, as each obstacle message
arrives.

The robot it executes is the one the maps were built for: MapInfo.robot (/ffsr/map/info,
latched), loaded when a MapInfo names another robot than the one it has (its URDF is
republished); the ``robot`` parameter only serves until the first MapInfo arrives, and
a disagreement is logged as a warning; any number of joints (a robot of another joint count
idles at MapInfo.reference_q until a trajectory comes). An execution under way keeps its robot.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import threading
import time

from ffsr_core import Execution, HANDOVER_TOLERANCE, load_robot, robot_urdf
from ffsr_core.cspace import base_poses, LINK_GEOMETRIES
from ffsr_msgs.action import ExecutePlan
from ffsr_msgs.msg import BaseDisturbance, MapInfo, ObstacleArray, Plan
from ffsr_nodes import qos
from ffsr_nodes.conversions import (disturbance_msg, joint_state_msg, MessageError, odometry_msg,
                                    polygons_from_array, scene_markers, trajectory_samples)
from ffsr_nodes.parameters import ConfigError, from_scenario, NodeParameters, Param, run
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

# Executor threads: the steps and messages in one, action goals waiting in the others.
THREADS = 3
# How often a goal being executed checks for a cancel request, s.
CANCEL_POLL = 0.05
R = ExecutePlan.Result

PARAMS = [
    Param('scenario', 'default', 'Scenario (shipped name or YAML path) giving the robot and the '
          "base's start convention until the first MapInfo.", read_only=True),
    Param('robot', from_scenario(lambda s: s.robot.name),
          "Robot preset name or YAML path (default: the scenario's), executed until the first "
          'MapInfo names the robot the maps were built for.', read_only=True),
    Param('time_scale', 1.0, 'Trajectory seconds executed per wall-clock second (1: real '
          'time, 20: twenty times faster).', range=(0.01, 1000.0)),
    Param('publish_rate', 50.0, 'Rate of the simulation steps and of the joint state, '
          'odometry, disturbance and marker messages while executing, Hz.',
          range=(1.0, 1000.0)),
    Param('link_geometry', 'rectangle', 'Link bodies in the collision check: rectangle (their '
          'width) or segment.', choices=LINK_GEOMETRIES),
]


@dataclass
class _Run:
    """
    One execution: its plan_id, ffsr_core Execution, the action goal if it came as one.

    outcome (an ExecutePlan.Result code) and text are set once, when it ends, and
    ``ended`` is set then. successor: (the _Run of a replan, its hand-over time s) while
    one waits to take over from this one.
    """

    plan_id: str
    execution: Execution
    goal_handle: object = None
    outcome: int | None = None
    text: str = ''
    ended: threading.Event = field(default_factory=threading.Event)
    successor: tuple | None = None

    @property
    def label(self) -> str:
        return self.plan_id or 'a direct trajectory'


class Simulator(Node):

    def __init__(self):
        super().__init__('simulator')
        self.params = NodeParameters(self, PARAMS, on_change=self._on_change)
        problem = self.params.problem()
        if problem:
            raise ConfigError(problem)
        try:
            self.model = load_robot(self.params['robot'])
            self.robot = self.params['robot']   # the name or path self.model was loaded from
            scenario = self.params.scenario()
            q0 = scenario.reference_configuration()
        except (ValueError, OSError) as err:
            raise ConfigError(err) from None
        # Where the maps put the base (mode, base pose, the configuration it holds at): the
        # start of trajectories sent directly; MapInfo's from the first one on.
        self.convention = (scenario.base_mode, np.asarray(scenario.base_pose, dtype=float), q0)
        self.started_at = self.get_clock().now()
        self.polygons = ()
        # The _Run under way (None: idle). Its base motion was integrated as it arrived,
        # outside the steps; the lock keeps steps, arrivals and cancels apart.
        self.run = None
        self.last_run = None   # the _Run that ended last (a replan may continue it)
        self.lock = threading.Lock()
        # Set when the node stops (main's on_stop): an action goal under way ends CANCELED.
        self.stopping = threading.Event()
        self.last_step = time.monotonic()
        self.q, self.pose = q0, self.direct_start(q0)
        # The robot's URDF, latched: robot_state_publisher and RViz's RobotModel take it,
        # with /ffsr/joint_states (joint_1..joint_n) and the odometry's world -> base.
        self.description_publisher = self.create_publisher(String, qos.ROBOT_DESCRIPTION,
                                                           qos.LATCHED)
        self.description_publisher.publish(String(data=robot_urdf(self.model)))
        self.joint_publisher = self.create_publisher(JointState, qos.JOINT_STATES, qos.STREAM)
        self.odom_publisher = self.create_publisher(Odometry, qos.BASE_ODOM, qos.STREAM)
        self.marker_publisher = self.create_publisher(MarkerArray, qos.MARKERS, qos.STREAM)
        self.disturbance_publisher = self.create_publisher(BaseDisturbance, qos.BASE_DISTURBANCE,
                                                           qos.DISTURBANCE)
        self.create_subscription(ObstacleArray, qos.OBSTACLES, self._on_obstacles, qos.LATCHED)
        self.create_subscription(MapInfo, qos.MAP_INFO, self._on_map_info, qos.LATCHED)
        self.create_subscription(Plan, qos.PLAN, self._on_plan, qos.PLANS)
        self.create_subscription(JointTrajectory, qos.EXECUTE_TRAJECTORY, self._on_direct,
                                 qos.RELIABLE)
        self.timer = self.create_timer(1.0 / self.params['publish_rate'], self._step)
        self.action = ActionServer(self, ExecutePlan, qos.EXECUTE, self._execute_goal,
                                   cancel_callback=lambda _: CancelResponse.ACCEPT,
                                   callback_group=ReentrantCallbackGroup())
        self.get_logger().info(
            f'robot {self.params["robot"]}, direct trajectories start where the maps put the '
            '(free) base, plans from their start_base_pose; time scale '
            f'{self.params["time_scale"]:g}; executing trajectories from {qos.PLAN}, '
            f'{qos.EXECUTE_TRAJECTORY} and goals of {qos.EXECUTE} (each preempts the one '
            'running)')

    def _on_change(self, names: set):
        if 'publish_rate' in names:
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(1.0 / self.params['publish_rate'], self._step)

    def direct_start(self, q0) -> np.ndarray:
        """Return the base pose (3,) at a direct trajectory's first point q0 (n,) rad."""
        mode, pose, reference = self.convention
        return np.array(base_poses(self.model, q0, mode, pose, reference), dtype=float)

    def _on_map_info(self, msg: MapInfo):
        """Execute the robot the maps (and so the plans) were built for, from their convention."""
        convention = (msg.base_mode, np.asarray(msg.base_pose, dtype=float),
                      np.asarray(msg.reference_q, dtype=float) if len(msg.reference_q) else None)
        if msg.robot == self.robot:
            self.convention = convention
            return
        try:
            model = load_robot(msg.robot)
        except (ValueError, OSError) as err:
            self.get_logger().error(f'maps #{msg.map_id} name robot {msg.robot!r}, which '
                                    f'cannot be loaded ({err}); still executing {self.robot}')
            return
        line = (f'executing robot {msg.robot} from now on, the robot of maps #{msg.map_id} '
                f'(session {msg.session_id}; the robot parameter says {self.params["robot"]})')
        # (rclpy refuses one call site logging at two severities.)
        if msg.robot != self.params['robot']:
            self.get_logger().warning(line)
        else:
            self.get_logger().info(line)
        with self.lock:
            if model.n_joints != len(self.q):
                # Another joint count: idle at the maps' start configuration.
                self.q = np.array(msg.reference_q, dtype=float) \
                    if len(msg.reference_q) == model.n_joints else model.joint_limits.mean(axis=1)
            self.model, self.robot, self.convention = model, msg.robot, convention
        self.description_publisher.publish(String(data=robot_urdf(model)))

    def _on_obstacles(self, msg: ObstacleArray):
        try:
            self.polygons = polygons_from_array(msg)
        except ValueError as err:
            self.get_logger().error(f'ignoring obstacles: {err}')
            return
        if self.run is None:
            self._publish_markers(False)

    def _on_plan(self, msg: Plan):
        if not msg.execute:
            self.get_logger().info(f'not executing {msg.plan_id} from {qos.PLAN}: its client '
                                   f'executes it (through {qos.EXECUTE})')
            return
        if Time.from_msg(msg.header.stamp) < self.started_at:
            self.get_logger().info(f'not executing {msg.plan_id}: planned before this simulator '
                                   'started')
            return
        self._execute_message(msg.plan_id, msg.trajectory, msg.start_base_pose,
                              (msg.goal_point.x, msg.goal_point.y))

    def _on_direct(self, msg: JointTrajectory):
        # A bare trajectory carries no start state or goal: the maps' convention, no goal.
        self._execute_message('', msg, None, None)

    def _execute_message(self, plan_id: str, msg: JointTrajectory, base_pose, goal_point):
        try:
            execution = self._execution(msg, base_pose, goal_point)
        except MessageError as err:
            self.get_logger().error(f'not executing {plan_id or "a direct trajectory"}: {err}')
            return
        self._start(_Run(plan_id, execution))

    def _execution(self, msg: JointTrajectory, base_pose, goal_point) -> Execution:
        """
        Return the Execution of a trajectory message (its base motion integrated now).

        From ``base_pose`` (3,), or with None where the maps put the base at its first point
        (direct_start).
        """
        samples = trajectory_samples(msg, self.model.n_joints)
        if goal_point is not None and not all(map(math.isfinite, goal_point)):
            goal_point = None
        start = self.direct_start(samples[1][0]) if base_pose is None else base_pose
        return Execution(self.model, *samples, np.array(start, dtype=float), goal_point)

    def _start(self, run: _Run):
        """Make ``run`` the execution under way; the one it replaces ends PREEMPTED."""
        with self.lock:
            previous = self.run
            if previous is not None:
                self._end(previous, R.PREEMPTED, f'preempted by {run.label}')
            self.run, self.last_step = run, time.monotonic()
        ex = run.execution
        self.get_logger().info(
            f'executing {run.label}: {len(ex.times)} points, {ex.duration:.2f} s, from base '
            f'pose {np.round(ex.start_pose, 5).tolist()}'
            + (f' (preempting {previous.label})' if previous is not None else ''))

    def _end(self, run: _Run, outcome: int, text: str):
        """End ``run`` (under the lock) with an ExecutePlan.Result code, and its successor."""
        if self.run is run:
            self.run = None
            self.last_run = run
        elif self.run is not None and self.run.successor and self.run.successor[0] is run:
            self.run.successor = None
        run.outcome, run.text = outcome, text
        run.ended.set()
        if run.successor is not None:
            successor, run.successor = run.successor[0], None
            self._end(successor, outcome, f'{run.label}, which it was to continue, ended '
                      f'before the hand-over ({text})')
        if outcome in (R.PREEMPTED, R.CANCELED):
            self.get_logger().info(f'stopped {run.label} at {run.execution.t:.2f} s: {text}')

    def _execute_goal(self, goal_handle):
        """Execute an accepted ExecutePlan goal; its final state says how it ended."""
        plan = goal_handle.request.plan

        def refuse(what: str, why: str):
            self.get_logger().error(f'refusing the {what} {plan.plan_id!r}: {why}')
            goal_handle.abort()
            return R(error_code=R.INVALID_GOAL, error_string=why,
                     disturbance=BaseDisturbance(plan_id=plan.plan_id))
        try:
            execution = self._execution(plan.trajectory, plan.start_base_pose,
                                        (plan.goal_point.x, plan.goal_point.y))
        except MessageError as err:
            return refuse('goal', str(err))
        run = _Run(plan.plan_id, execution, goal_handle)
        if plan.continues_plan_id:
            problem = self._hand_over(run, plan.continues_plan_id, plan.handover_time)
            if problem:
                return refuse('replan', problem)
        else:
            self._start(run)
        while not run.ended.wait(CANCEL_POLL):
            stopping = self.stopping.is_set()
            if goal_handle.is_cancel_requested or stopping:
                with self.lock:
                    if not run.ended.is_set():
                        self._end(run, R.CANCELED, 'the simulator is shutting down'
                                  if stopping else 'cancelled')
        result = R(error_code=run.outcome, error_string=run.text, disturbance=disturbance_msg(
            run.plan_id, run.execution, self.get_clock().now().to_msg()),
            positions=[float(v) for v in run.execution.q])
        if run.outcome == R.SUCCESSFUL:
            goal_handle.succeed()
        elif run.outcome == R.CANCELED and goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:   # failures, preemption, and a goal ended by the node's own stop
            goal_handle.abort()
        return result

    def _hand_over(self, run: _Run, plan_id: str, at: float) -> str:
        """
        Make ``run`` take over from plan ``plan_id`` at its trajectory time ``at`` (s).

        While that plan runs (it goes on to ``at`` first), or at once when it is the last one
        and stopped exactly there. Return why not ('' when it will).
        """
        with self.lock:
            current, last = self.run, self.last_run
            running = current is not None and current.plan_id == plan_id
            if running:
                previous = current.execution
                if not previous.t <= at <= previous.duration:
                    return (f'{plan_id} is at {previous.t:.3f} s of {previous.duration:.3f} s, '
                            f'the hand-over time {at:.3f} s is past or beyond it')
            elif current is None and last is not None and last.plan_id == plan_id:
                previous = last.execution
                if abs(previous.t - at) > 1e-9:
                    return (f'{plan_id} stopped at {previous.t:.3f} s, not at the hand-over '
                            f'time {at:.3f} s')
            else:
                busy = 'nothing' if current is None else current.label
                return f'{plan_id} is neither executing nor the last plan stopped ({busy} is)'
            error = run.execution.handover_error(previous, at)
            if error > HANDOVER_TOLERANCE:
                return (f"it starts {error:.3g} from {plan_id}'s state at {at:.3f} s (more "
                        f'than {HANDOVER_TOLERANCE:g})')
            if running:
                if current.successor is not None:
                    self._end(current.successor[0], R.PREEMPTED, f'replaced by {run.label}')
                current.successor = (run, at)
            else:
                run.execution.continue_from(previous)
                self.run, self.last_step = run, time.monotonic()
        self.get_logger().info(f'{run.label} continues {plan_id} from {at:.3f} s')
        return ''

    def _step(self):
        with self.lock:
            run = self.run
            if run is None:
                return
            now = time.monotonic()
            ex = run.execution
            target = ex.t + (now - self.last_step) * self.params['time_scale']
            self.last_step = now
            if run.successor is not None and target >= run.successor[1]:
                (successor, at), run.successor = run.successor, None
                ex.advance(at, self.polygons, self.params['link_geometry'])
                self._end(run, R.PREEMPTED, f'handed over to {successor.label} at {at:.3f} s')
                successor.execution.continue_from(ex)
                self.run, run, ex, target = successor, successor, successor.execution, target - at
            ex.advance(target, self.polygons, self.params['link_geometry'])
            self.q, self.pose = ex.q, ex.pose
            stamp = self.get_clock().now().to_msg()
            self.joint_publisher.publish(joint_state_msg(ex.q, ex.qdot, stamp))
            self.odom_publisher.publish(odometry_msg(ex.pose, ex.base_rate(), stamp))
            self._publish_markers(ex.in_contact)
            d = disturbance_msg(run.plan_id, ex, stamp)
            self.disturbance_publisher.publish(d)
            if run.goal_handle is not None:
                run.goal_handle.publish_feedback(ExecutePlan.Feedback(
                    progress=ex.t / ex.duration if ex.duration > 0 else 1.0,
                    positions=[float(v) for v in ex.q], disturbance=d))
            if not ex.done:
                return
            self._end(run, R.COLLIDED if d.collided else R.SUCCESSFUL,
                      'touched ' + ', '.join(d.collided_obstacles) if d.collided else '')
        goal = ('' if ex.goal_error is None else
                f'end effector {ex.goal_error:.2e} m from the goal point, ')
        self.get_logger().info(
            f'executed {run.label}: {goal}final attitude '
            f'{ex.pose[2]:+.5f} rad, attitude change peak {d.peak_attitude_change:.5f} rad, '
            f'final {d.final_attitude_change:.5f} rad, total variation '
            f'{d.total_attitude_variation:.5f} rad, base displacement peak '
            f'{d.peak_base_displacement:.5f} m, '
            + (f'COLLIDED with {", ".join(d.collided_obstacles)}' if d.collided
               else 'no collision'))

    def _publish_markers(self, in_contact: bool):
        self.marker_publisher.publish(scene_markers(
            self.model, self.q, self.pose, self.polygons, in_contact,
            self.get_clock().now().to_msg()))


def main(args=None) -> int:
    return run(Simulator, 'simulator', threads=THREADS, args=args,
               on_stop=lambda node: node.stopping.set())


if __name__ == '__main__':
    raise SystemExit(main())
