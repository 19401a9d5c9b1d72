# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Declaring a node's parameters up front, with descriptors, validating changes, and running a node.

(``run``: the suite's main()).

Each node lists its parameters as ``Param`` records; ``NodeParameters`` declares them
all with a ParameterDescriptor (description, FloatingPointRange / IntegerRange for
numbers, the allowed values of a string choice, read_only where a change cannot be
honoured) and registers one on-set callback that rejects, with a reason, a string
outside its choices, an array of the wrong length, or whatever the node's own
``validate`` refuses (it sees the candidate values of every parameter). rclpy itself
enforces the types, ranges and read_only.

Parameters whose defaults come from the scenario (``from_scenario``) and nodes that
read the scenario (``NodeParameters.scenario``) share one loaded Scenario: its YAML is
parsed once at start-up and again only when the ``scenario`` parameter changes.

A start-up override rclpy refuses (``-p simulator:time_scale:=5000.0``: out of range,
wrong type) is a ConfigError, so ``run`` logs one line and exits with code 2.
"""

from __future__ import annotations

from dataclasses import dataclass
import faulthandler
import signal
import sys
import time
from typing import Callable, Optional

from ffsr_core import load_scenario
from ffsr_core.allocator import return_freed_memory
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import (ExternalShutdownException, MultiThreadedExecutor,
                             SingleThreadedExecutor)
from rclpy.signals import SignalHandlerOptions

# How long the executor waits for work before it checks for a stop signal, s: the
# latency of Ctrl-C (the signal handler itself cannot wake rcl's wait).
STOP_POLL = 0.1
# How long a stopping node waits for its running callbacks, s.
CALLBACK_GRACE = 5.0


@dataclass(frozen=True)
class Param:
    name: str
    # The value, a Parameter.Type (declared without a value), or FromScenario: read from
    # the scenario named by the 'scenario' parameter declared before it.
    default: object
    description: str
    # Inclusive numeric range (from, to) of an integer or floating-point parameter.
    range: Optional[tuple] = None  # noqa: A003
    # Allowed values of a string parameter.
    choices: tuple = ()
    # Required length of an array parameter.
    length: Optional[int] = None
    read_only: bool = False

    def descriptor(self, default=None) -> ParameterDescriptor:
        """Return the descriptor; ``default``: the value declared when the default is computed."""
        default = self.default if default is None else default
        constraints = []
        if self.choices:
            constraints.append('one of: ' + ', '.join(self.choices))
        if self.length is not None:
            constraints.append(f'exactly {self.length} values')
        d = ParameterDescriptor(name=self.name, description=self.description,
                                additional_constraints='; '.join(constraints),
                                read_only=self.read_only)
        if self.range is not None:
            lo, hi = self.range
            if isinstance(default, bool) or not isinstance(default, (int, float)):
                raise TypeError(f'parameter {self.name}: a range needs a number')
            if isinstance(default, int):
                d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
            else:
                d.floating_point_range = [FloatingPointRange(
                    from_value=float(lo), to_value=float(hi), step=0.0)]
        return d

    def problem(self, value) -> Optional[str]:
        """Why ``value`` is not acceptable beyond type and range, or None."""
        if self.choices and value not in self.choices:
            return f'{self.name}={value!r} is not one of {", ".join(self.choices)}'
        if self.length is not None and len(value) != self.length:
            return f'{self.name} needs exactly {self.length} values, got {len(value)}'
        return None


Validator = Callable[[dict], Optional[str]]


@dataclass(frozen=True)
class FromScenario:
    """A Param default read from the scenario: ``read(scenario)``."""

    read: Callable


def from_scenario(read: Callable) -> FromScenario:
    """
    Return a Param default read from the scenario the 'scenario' parameter names.

    That parameter is declared before it.

    ``read(scenario)``.
    """
    return FromScenario(read)


class NodeParameters:
    """
    A node's declared parameters; ``values()`` is a name -> value snapshot.

    validate(candidate) sees every parameter's value as it would be after the change
    and returns a reason to reject it, or None. on_change(names) runs after a change
    was accepted and applied.
    """

    def __init__(self, node, params: list[Param], validate: Optional[Validator] = None,
                 on_change: Optional[Callable[[set], None]] = None):
        self._node = node
        self._params = {p.name: p for p in params}
        self._validate = validate
        # Scenario name -> loaded Scenario, for the declaration pass and then until the
        # 'scenario' parameter changes (a change reloads, even to the same file).
        self._scenarios = {}
        declared = {}
        for p in params:
            default = p.default
            if isinstance(default, FromScenario):
                default = default.read(self.scenario(declared['scenario']))
            declared[p.name] = declare(node, p, default).value
        node.add_on_set_parameters_callback(self._on_set)
        if on_change is not None:
            node.add_post_set_parameters_callback(
                lambda changed: on_change({p.name for p in changed}))

    def values(self) -> dict:
        return {name: self._node.get_parameter(name).value for name in self._params}

    def __getitem__(self, name):
        return self._node.get_parameter(name).value

    def scenario(self, name: Optional[str] = None):
        """
        Return the Scenario named ``name`` (default: the 'scenario' parameter's value).

        Loaded once per change of that parameter; ConfigError if it cannot be loaded.
        """
        name = self['scenario'] if name is None else name
        if name not in self._scenarios:
            self._scenarios[name] = scenario_parameter(name)
        return self._scenarios[name]

    def problem(self, candidate: Optional[dict] = None) -> Optional[str]:
        """Why ``candidate`` (default: the current values) is not acceptable, or None."""
        candidate = self.values() if candidate is None else candidate
        for name, value in candidate.items():
            reason = self._params[name].problem(value) if name in self._params else None
            if reason:
                return reason
        return self._validate(candidate) if self._validate else None

    def _on_set(self, changed) -> SetParametersResult:
        if any(p.name == 'scenario' for p in changed):
            self._scenarios = {}
        candidate = self.values()
        candidate.update({p.name: p.value for p in changed})
        reason = self.problem(candidate)
        if reason:
            self._node.get_logger().error(f'parameter change rejected: {reason}')
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)


class ConfigError(Exception):
    """A start-up configuration the node cannot run with (the message says why)."""


def declare(node, param: Param, default=None):
    """
    Declare ``param`` on ``node`` (``default``: the computed default, if any) with its descriptor.

    The declared rclpy Parameter. A value given at start-up that rclpy refuses (out of range, wrong
    type, ...) raises ConfigError naming the parameter.
    """
    default = param.default if default is None else default
    try:
        return node.declare_parameter(param.name, default, param.descriptor(default))
    except ParameterException as err:
        # rclpy's text: 'Invalid parameter value (...) for parameter. Reason: <why>: <name>'
        reason = str(err).removesuffix(f': {param.name}').split('Reason: ', 1)[-1]
        raise ConfigError(f'parameter {param.name} refused: {reason}') from None


def scenario_parameter(name: str):
    """Return the scenario a 'scenario' parameter names; ConfigError if it cannot be loaded."""
    try:
        return load_scenario(name)
    except (ValueError, OSError) as err:
        raise ConfigError(err) from None


class StopSignals:
    """
    SIGINT and SIGTERM as a request to stop (``requested``), never an exception.

    rclpy's own handlers shut the context down from the signal, while callbacks may
    still run (a timer's publish then fails: "publisher's context is invalid"), and a
    second SIGINT (``ros2 launch`` sends one after the terminal's) raises
    KeyboardInterrupt wherever shutdown is, e.g. in ``destroy_node()``. These handlers
    only set a flag; the spin loop checks it, and shutdown runs in order, once. They stay
    installed until shutdown is done, and the signals are ignored from then on
    (``ignore``), so a signal during shutdown or the interpreter's exit is harmless.

    The flag is a plain attribute, not a threading.Event: Python runs a handler between
    two bytecodes of the main thread, so a second signal can arrive inside the first
    handler, and Event.set() would then wait forever for the lock it already holds.
    """

    def __init__(self):
        self.requested = False
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _on_signal(self, signum, frame):
        self.requested = True

    @staticmethod
    def ignore():
        """
        Ignore SIGINT and SIGTERM for the rest of the process.

        Python's exit would restore the default actions of handled signals (a late SIGTERM
        then kills the exiting process: exit code -15), but it keeps SIG_IGN. A signal the C
        handler caught just before SIG_IGN took over is reported by CPython as an
        unraisable "Signal N ignored due to race condition" traceback; it is one more stop
        request after the stop, so that one report is dropped.
        """
        if not isinstance(sys.unraisablehook, _WithoutLateSignalReports):
            sys.unraisablehook = _WithoutLateSignalReports(sys.unraisablehook)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)


class _WithoutLateSignalReports:
    """An unraisable hook that drops CPython's report of a signal caught as SIG_IGN took over."""

    def __init__(self, hook: Callable):
        self.hook = hook

    def __call__(self, report):
        if not (isinstance(report.exc_value, OSError)
                and str(report.exc_value).endswith('ignored due to race condition')):
            self.hook(report)


def _callbacks_ended(executor, timeout: float) -> bool:
    """
    Wait until no callback of ``executor`` runs, at most ``timeout`` s; whether none does.

    rclpy's shutdown() skips its own wait (it tests the flag it has just set), and action
    goals run as tasks its work tracker does not count, so a long callback (a plan, an action
    goal) would go on into a destroyed node. Private rclpy state, read defensively: without
    it there is nothing to wait for.
    """
    deadline = time.monotonic() + timeout
    tracker = getattr(executor, '_work_tracker', None)
    if tracker is not None and not tracker.wait(timeout):
        return False
    while any(task.executing() for task, _, _ in list(getattr(executor, '_tasks', ()))):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def run(make_node: Callable, name: str, threads: int = 1, args=None,
        on_stop: Optional[Callable] = None) -> int:
    """
    init, construct the node, spin until SIGINT / SIGTERM, shut down; the exit code.

    threads > 1 spins a MultiThreadedExecutor. ``on_stop(node)`` runs after a stop
    signal, before the executor stops (e.g. the recorder takes what is still queued, the
    planner stops a plan under way). Shutdown order: the executor stops and running
    callbacks are waited for (at most CALLBACK_GRACE s), then the node is destroyed, then
    the context shut down, so that no callback runs on a destroyed node. A ConfigError
    from the constructor is logged as one line (exit code 2), never a traceback; SIGINT
    and SIGTERM, once or repeated, exit 0; SIGUSR1 prints the Python stack of every
    thread. Large arrays freed go back to the system (ffsr_core.allocator).
    """
    stop = StopSignals()
    # Large arrays freed go back to the system (ffsr_core.allocator: a long-lived planner
    # would otherwise keep tens of MB per query size it has seen).
    return_freed_memory()
    # SIGUSR1 prints every thread's Python stack (from C, so also while a thread is
    # stuck in the middleware): where a node that does not stop is.
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = executor = None
    code = 0
    try:
        node = make_node()
        executor = MultiThreadedExecutor(threads) if threads > 1 else SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.requested:
            executor.spin_once(timeout_sec=STOP_POLL)
        if on_stop is not None:
            on_stop(node)
    except ExternalShutdownException:
        pass
    except ConfigError as err:
        rclpy.logging.get_logger(name).error(f'cannot start: {err}')
        code = 2
    finally:
        if executor is not None:
            executor.shutdown()
            if not _callbacks_ended(executor, CALLBACK_GRACE):
                rclpy.logging.get_logger(name).warning(
                    f'callbacks still running {CALLBACK_GRACE:g} s after the stop; exiting')
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        stop.ignore()  # nothing is left to stop
    return code
