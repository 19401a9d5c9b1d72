"""Start ROS 2 programs as separate OS processes from a test, and stop them reliably.

Used through the fixtures of ``conftest.py`` beside this file (``ros_launcher``,
``ros_domain_id``, ``ros_context``); importable on its own as ``ros_processes``
(conftest puts this folder on ``sys.path``).

Every process started here:

- runs with the test environment of :func:`ros_test_env`: the current environment
  (so the venv and ``ffsr_ws/install`` that ``scripts/run_tests.sh`` sourced),
  plus an isolated ``ROS_DOMAIN_ID`` for the test session,
  ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (DDS traffic stays on loopback),
  ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``, unbuffered output, ``ROS_LOG_DIR`` and
  ``FFSR_OUTPUT_DIR`` in the test's temporary folder;
- writes stdout and stderr, interleaved, to one log file (``proc.log_path``);
- has no stdin, its own process group, and dies with the test process
  (``PR_SET_PDEATHSIG``) if that is killed;
- is stopped like Ctrl-C in a terminal: SIGINT to its process group, then SIGTERM,
  then SIGKILL, each after a timeout. Nothing here waits without a timeout.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import json
import os
import random
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterable, Mapping, Sequence

__all__ = [
    'ProcessFailed',
    'RosProcess',
    'ProcessLauncher',
    'allocate_domain_id',
    'ros_test_env',
    'find_executable',
    'check_ros_env',
    'spin_until',
]

# ffsr_ws/src/ffsr_nodes/test/ros_processes.py -> ffsr_ws
WS_DIR = Path(__file__).resolve().parents[3]

# ROS 2's safe domain ids on Linux are 0..101 and 215..232 (others map to ports in the
# ephemeral range); 0, the default, is left to the user.
DOMAIN_ID_RANGE = range(1, 102)
_DOMAIN_LOCK_DIR = Path(tempfile.gettempdir()) / 'ffsr-ros-domain-locks'
_PR_SET_PDEATHSIG = 1


class ProcessFailed(AssertionError):
    """A started process exited early, or did not print what was awaited in time.

    An AssertionError, so that pytest reports it as a test failure; the message
    ends with the tail of the process's log.
    """


# --------------------------------------------------------------------------------
# environment
# --------------------------------------------------------------------------------

def allocate_domain_id(preferred: int | None = None) -> tuple[int, object]:
    """Pick a ROS_DOMAIN_ID no other ffsr test session on this machine holds.

    Returns ``(domain_id, lock)``; keep ``lock`` (an open file holding an flock)
    alive for as long as the id is in use. ``FFSR_TEST_ROS_DOMAIN_ID`` or
    ``preferred`` forces an id (no lock is then taken).
    """
    forced = preferred if preferred is not None else os.environ.get('FFSR_TEST_ROS_DOMAIN_ID')
    if forced not in (None, ''):
        return int(forced), None
    _DOMAIN_LOCK_DIR.mkdir(parents=True, exist_ok=True)
    ids = list(DOMAIN_ID_RANGE)
    random.Random(os.getpid() ^ time.time_ns()).shuffle(ids)
    for domain_id in ids:
        f = open(_DOMAIN_LOCK_DIR / f'{domain_id}.lock', 'w')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            f.close()
            if e.errno in (errno.EAGAIN, errno.EACCES):
                continue
            raise
        f.write(f'{os.getpid()}\n')
        f.flush()
        return domain_id, f
    raise RuntimeError(f'every ROS_DOMAIN_ID in {DOMAIN_ID_RANGE} is held by another test session')


def ros_test_env(domain_id: int, run_dir: str | os.PathLike | None = None,
                 extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment for a ROS process of a test (see the module docstring)."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_LOCALHOST_ONLY', None)          # deprecated; conflicts with the above
    env.pop('ROS_STATIC_PEERS', None)
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env['PYTHONUNBUFFERED'] = '1'
    env['PYTHONDONTWRITEBYTECODE'] = '1'
    env['RCUTILS_COLORIZED_OUTPUT'] = '0'
    env['RCUTILS_LOGGING_BUFFERED_STREAM'] = '0'
    env.setdefault('RCUTILS_CONSOLE_OUTPUT_FORMAT', '[{severity}] [{name}]: {message}')
    if run_dir is not None:
        run_dir = Path(run_dir)
        env['ROS_LOG_DIR'] = str(run_dir / 'ros_log')
        env['FFSR_OUTPUT_DIR'] = str(run_dir / 'output')
    # Matplotlib must never try to open a window in a test.
    env['MPLBACKEND'] = 'Agg'
    if extra:
        env.update({k: str(v) for k, v in extra.items()})
    return env


def check_ros_env() -> None:
    """Raise a RuntimeError naming the fix when the built workspace is not sourced."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if not any(Path(p, 'share', 'ffsr_msgs', 'package.xml').exists() for p in prefixes):
        raise RuntimeError(
            'ffsr_msgs is not on AMENT_PREFIX_PATH: run the tests through '
            'scripts/run_tests.sh (or `source scripts/env.sh` after scripts/setup.sh)')


def find_executable(package: str, executable: str) -> Path:
    """``<prefix>/lib/<package>/<executable>``, what ``ros2 run package executable`` starts.

    Looks in AMENT_PREFIX_PATH, then in ffsr_ws/install.
    """
    prefixes = [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(WS_DIR / 'install' / package)
    for prefix in prefixes:
        path = prefix / 'lib' / package / executable
        if path.is_file() and os.access(path, os.X_OK):
            return path
    raise FileNotFoundError(
        f'no executable {executable!r} of package {package!r} (looked for lib/{package}/{executable} '
        f'in AMENT_PREFIX_PATH and {WS_DIR / "install"}); is it an entry point in setup.py and '
        f'was the workspace built (scripts/setup.sh)?')


# --------------------------------------------------------------------------------
# one process
# --------------------------------------------------------------------------------

def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except Exception:  # pragma: no cover - best effort
        pass


class RosProcess:
    """One started program. Create it through :class:`ProcessLauncher`."""

    def __init__(self, cmd: Sequence[str], name: str, log_path: Path, env: Mapping[str, str],
                 cwd: str | os.PathLike | None = None, die_with_parent: bool = True):
        self.cmd = [str(c) for c in cmd]
        self.name = name
        self.log_path = Path(log_path)
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log_file = open(self.log_path, 'wb')
        self._log_file.write(f'$ {shlex.join(self.cmd)}\n'.encode())
        self._log_file.flush()
        self.started_at = time.monotonic()
        self.stop_signal: str | None = None  # how stop() ended it: SIGINT, SIGTERM or SIGKILL
        self.popen = subprocess.Popen(
            self.cmd, stdin=subprocess.DEVNULL, stdout=self._log_file, stderr=subprocess.STDOUT,
            env=dict(env), cwd=cwd, start_new_session=True,
            preexec_fn=_die_with_parent if die_with_parent else None)
        self.pid = self.popen.pid

    # state -------------------------------------------------------------------
    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    @property
    def running(self) -> bool:
        return self.popen.poll() is None

    def __repr__(self) -> str:
        state = 'running' if self.running else f'exited {self.returncode}'
        return f'<RosProcess {self.name} pid={self.pid} {state}>'

    # log -----------------------------------------------------------------------
    def log_text(self) -> str:
        """Everything the process printed so far (stdout and stderr)."""
        try:
            return self.log_path.read_text(errors='replace')
        except FileNotFoundError:
            return ''

    def log_tail(self, lines: int = 40) -> str:
        return '\n'.join(self.log_text().splitlines()[-lines:])

    def _fail(self, what: str) -> ProcessFailed:
        return ProcessFailed(
            f'{self.name} (pid {self.pid}): {what}\n--- last lines of {self.log_path} ---\n'
            f'{self.log_tail()}\n---')

    def wait_for_log(self, pattern: str | re.Pattern, timeout: float = 30.0,
                     flags: int = re.MULTILINE) -> re.Match:
        """Wait until the log matches ``pattern`` (``re.search``); return the match.

        Raises :class:`ProcessFailed` if the process exits first or ``timeout``
        seconds pass.
        """
        rx = re.compile(pattern, flags) if isinstance(pattern, str) else pattern
        deadline = time.monotonic() + timeout
        while True:
            m = rx.search(self.log_text())
            if m:
                return m
            if not self.running:
                # one last read: the line may have been written just before exiting
                m = rx.search(self.log_text())
                if m:
                    return m
                raise self._fail(f'exited with code {self.returncode} before printing '
                                 f'{rx.pattern!r}')
            if time.monotonic() > deadline:
                raise self._fail(f'did not print {rx.pattern!r} within {timeout:g} s')
            time.sleep(0.05)

    def wait(self, timeout: float = 60.0) -> int:
        """Wait for the process to exit by itself; return its exit code.

        Raises :class:`ProcessFailed` (the process is then stopped) after ``timeout``.
        """
        try:
            return self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.stop()
            raise self._fail(f'still running after {timeout:g} s (stopped it)') from None

    # stop ----------------------------------------------------------------------
    def _signal_group(self, sig: int) -> None:
        try:
            os.killpg(self.pid, sig)
        except (ProcessLookupError, PermissionError):
            # the leader may be gone while the group lingers, or vice versa
            try:
                self.popen.send_signal(sig)
            except ProcessLookupError:
                pass

    def stop(self, timeout: float = 10.0, term_timeout: float = 5.0) -> int:
        """Stop the process (and its process group); return its exit code.

        SIGINT (what Ctrl-C sends; rclpy shuts down cleanly on it), then SIGTERM
        after ``timeout`` s, then SIGKILL after ``term_timeout`` s more.
        Idempotent: a process that already exited just has its group cleaned up.
        """
        for sig, wait_s in ((signal.SIGINT, timeout), (signal.SIGTERM, term_timeout),
                            (signal.SIGKILL, 5.0)):
            if not self.running:
                break
            self._signal_group(sig)
            self.stop_signal = signal.Signals(sig).name
            try:
                self.popen.wait(timeout=wait_s)
            except subprocess.TimeoutExpired:
                continue
        # children left in the group (e.g. nodes a launcher started) go too
        try:
            os.killpg(self.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        if not self._log_file.closed:
            self._log_file.close()
        rc = self.popen.poll()
        return rc if rc is not None else -signal.SIGKILL

    def __enter__(self) -> 'RosProcess':
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


# --------------------------------------------------------------------------------
# many processes
# --------------------------------------------------------------------------------

class ProcessLauncher:
    """Starts processes with one ROS domain and log folder; stops them all at the end.

    The ``ros_launcher`` fixture gives one per test, with ``log_dir`` in the test's
    ``tmp_path`` and the session's ``ROS_DOMAIN_ID``.
    """

    def __init__(self, domain_id: int, log_dir: str | os.PathLike,
                 env: Mapping[str, str] | None = None):
        self.domain_id = int(domain_id)
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.extra_env = dict(env or {})
        self.processes: list[RosProcess] = []

    def env(self, extra: Mapping[str, str] | None = None) -> dict[str, str]:
        merged = dict(self.extra_env)
        merged.update(extra or {})
        return ros_test_env(self.domain_id, self.log_dir, merged)

    def _log_path(self, name: str) -> Path:
        safe = re.sub(r'[^A-Za-z0-9_.-]+', '_', name) or 'process'
        path = self.log_dir / f'{safe}.log'
        n = 1
        while path.exists():
            n += 1
            path = self.log_dir / f'{safe}-{n}.log'
        return path

    def start(self, cmd: Sequence[str | os.PathLike], name: str | None = None,
              env: Mapping[str, str] | None = None, cwd: str | os.PathLike | None = None,
              die_with_parent: bool = True) -> RosProcess:
        """Start any command (argv list) with the ROS test environment."""
        cmd = [str(c) for c in cmd]
        name = name or Path(cmd[0]).name
        proc = RosProcess(cmd, name, self._log_path(name), self.env(env), cwd=cwd,
                          die_with_parent=die_with_parent)
        self.processes.append(proc)
        return proc

    def start_script(self, script: str | os.PathLike, *args: str, name: str | None = None,
                     env: Mapping[str, str] | None = None, **kw) -> RosProcess:
        """Run a Python file with this interpreter (the venv's): ``python -u script args``."""
        script = Path(script)
        if not script.is_file():
            raise FileNotFoundError(script)
        return self.start([sys.executable, '-u', str(script), *args],
                          name=name or script.stem, env=env, **kw)

    def start_executable(self, package: str, executable: str, *args: str,
                         params_file: str | os.PathLike | None = None,
                         params: Mapping[str, object] | None = None,
                         remaps: Mapping[str, str] | None = None,
                         ros_args: Iterable[str] = (),
                         name: str | None = None, env: Mapping[str, str] | None = None,
                         **kw) -> RosProcess:
        """Start an installed executable like ``ros2 run package executable args --ros-args ...``.

        ``params`` become ``-p name:=value`` (bools lower-case, strings quoted,
        lists as YAML flow sequences),
        ``remaps`` ``-r from:=to``.
        """
        path = find_executable(package, executable)
        argv: list[str] = [str(path), *args]
        ros: list[str] = []
        if params_file is not None:
            ros += ['--params-file', str(params_file)]
        for key, value in (params or {}).items():
            ros += ['-p', f'{key}:={_param_text(value)}']
        for src, dst in (remaps or {}).items():
            ros += ['-r', f'{src}:={dst}']
        ros += list(ros_args)
        if ros:
            argv += ['--ros-args', *ros]
        return self.start(argv, name=name or executable, env=env, **kw)

    def run_script(self, script: str | os.PathLike, *args: str, timeout: float = 60.0,
                   **kw) -> RosProcess:
        """Start a script and wait (at most ``timeout`` s) for it to exit; return it."""
        proc = self.start_script(script, *args, **kw)
        proc.wait(timeout=timeout)
        return proc

    def stop_all(self, timeout: float = 10.0) -> None:
        """Stop every process, the last started first (clients before servers)."""
        for proc in reversed(self.processes):
            proc.stop(timeout=timeout)

    def report(self, lines: int = 30) -> str:
        """The tail of every process's log, for a failure message."""
        parts = []
        for proc in self.processes:
            state = 'running' if proc.running else f'exit code {proc.returncode}'
            parts.append(f'===== {proc.name} (pid {proc.pid}, {state}, '
                         f'stopped by {proc.stop_signal or "-"}) {proc.log_path}\n'
                         f'{proc.log_tail(lines)}')
        return '\n'.join(parts)

    def __enter__(self) -> 'ProcessLauncher':
        return self

    def __exit__(self, *exc) -> None:
        self.stop_all()


def _param_text(value: object) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_param_text(v) for v in value) + ']'
    if isinstance(value, str):
        # a YAML double-quoted scalar, so that it stays a string ("true", "1.0",
        # paths with ':' or ',' ...)
        return json.dumps(value)
    return repr(value)


# --------------------------------------------------------------------------------
# in-process helper
# --------------------------------------------------------------------------------

def spin_until(node, predicate, timeout: float = 10.0, step: float = 0.05, executor=None) -> bool:
    """Spin ``node`` (rclpy) until ``predicate()`` is true or ``timeout`` s pass.

    Returns the last value of ``predicate()``; never blocks longer than ``timeout``.
    """
    own = executor is None
    if own:
        # imported here: the rest of this module needs no ROS
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
    try:
        deadline = time.monotonic() + timeout
        while True:
            if predicate():
                return True
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return bool(predicate())
            executor.spin_once(timeout_sec=min(step, remaining))
    finally:
        if own:
            executor.remove_node(node)
            executor.shutdown(timeout_sec=1.0)
