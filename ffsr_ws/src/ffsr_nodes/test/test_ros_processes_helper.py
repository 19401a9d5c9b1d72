"""The process helper of conftest.py / ros_processes.py never hangs.

Plain Python children (no ROS), so these take about a second.
"""

import os
import sys
import textwrap
import time

import pytest

from ros_processes import ProcessFailed


def _script(tmp_path, name, body):
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return path


def test_environment_is_isolated_and_local(ros_launcher, ros_domain_id, tmp_path):
    child = ros_launcher.run_script(_script(tmp_path, 'env.py', """
        import os
        for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'RMW_IMPLEMENTATION',
                  'ROS_LOCALHOST_ONLY', 'ROS_LOG_DIR'):
            print(k, '=', os.environ.get(k))
        """), timeout=30)
    assert child.returncode == 0
    text = child.log_text()
    assert f'ROS_DOMAIN_ID = {ros_domain_id}' in text
    assert 'ROS_AUTOMATIC_DISCOVERY_RANGE = LOCALHOST' in text
    assert 'RMW_IMPLEMENTATION = rmw_fastrtps_cpp' in text
    assert 'ROS_LOCALHOST_ONLY = None' in text
    assert str(tmp_path) in text  # ROS_LOG_DIR under the test's tmp_path
    assert os.environ['ROS_DOMAIN_ID'] == str(ros_domain_id)


def test_stop_escalates_when_sigint_is_ignored(ros_launcher, tmp_path):
    stubborn = ros_launcher.start_script(_script(tmp_path, 'stubborn.py', """
        import signal, time
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        print('READY', flush=True)
        time.sleep(600)
        """))
    stubborn.wait_for_log('READY', timeout=20)
    t0 = time.monotonic()
    rc = stubborn.stop(timeout=0.5, term_timeout=2)
    assert time.monotonic() - t0 < 10
    assert stubborn.stop_signal == 'SIGTERM'
    assert rc != 0 and not stubborn.running


def test_wait_for_log_fails_fast_on_early_exit(ros_launcher, tmp_path):
    crash = ros_launcher.start_script(_script(tmp_path, 'crash.py', """
        import sys
        print('something went wrong', flush=True)
        sys.exit(7)
        """))
    with pytest.raises(ProcessFailed, match=r'exited with code 7[\s\S]*something went wrong'):
        crash.wait_for_log('READY', timeout=30)


def test_wait_times_out_and_stops(ros_launcher, tmp_path):
    sleeper = ros_launcher.start_script(_script(tmp_path, 'sleeper.py', """
        import time
        time.sleep(600)
        """))
    with pytest.raises(ProcessFailed, match='still running after 0.5 s'):
        sleeper.wait(timeout=0.5)
    assert not sleeper.running


def test_in_process_node_calls_a_child_process(ros_launcher, ros_node):
    """ros_node (rclpy in the test process) joins the session's domain: it reaches
    a service that a child process offers."""
    from pathlib import Path

    from ffsr_msgs.srv import SetObstacles
    from ros_processes import spin_until

    here = Path(__file__).resolve().parent
    server = ros_launcher.start_script(here / 'interfaces_server.py',
                                       '--service', '/ffsr_test/in_process', '--lifetime', '60')
    server.wait_for_log('^READY ', timeout=30)
    client = ros_node.create_client(SetObstacles, '/ffsr_test/in_process')
    assert spin_until(ros_node, client.service_is_ready, timeout=20), ros_launcher.report()
    future = client.call_async(SetObstacles.Request())
    assert spin_until(ros_node, future.done, timeout=10), ros_launcher.report()
    reply = future.result()
    assert reply.success
    assert reply.message == 'obstacles=0 vertices=0 ids= frame= area=0.000000'


def test_parameter_values_are_written_as_ros_args_yaml():
    from ros_processes import _param_text

    assert _param_text(True) == 'true'
    assert _param_text(3) == '3'
    assert _param_text(0.25) == '0.25'
    assert _param_text('true') == '"true"'            # stays a string
    assert _param_text('/a: b, c') == '"/a: b, c"'
    assert _param_text(['/x', 'y']) == '["/x", "y"]'
    assert _param_text([1.0, 2.5]) == '[1.0, 2.5]'
