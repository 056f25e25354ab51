"""
Publishers the middleware cannot match with kinematics' input, each its own process.

Kinematics and the mock driver run as processes; this process plays the manager (the valid
task trajectory at the start pose every 100 ms, as in test_nodes_bad_input.py). A stray
process (test/stray_publisher.py) then publishes on /joint_states, best effort where
kinematics subscribes reliable, or with another message type. Nothing it sends can arrive,
so the danger is a feedback that silently is not the one meant: kinematics reports the
publisher on /diagnostics (a WARN naming the topic and the policy, and
``incompatible_publishers`` in its values from then on), and goes on with the mock's
readings: its valid stream keeps flowing, without a fault. Every wait is bounded.
"""

from pathlib import Path
import subprocess
import sys

import pytest
from test_nodes_bad_input import kinematics_rig

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope='module')
def rig(ros_context, process_group):
    """Start kinematics and the mock driver; yield the session with the valid stream."""
    with kinematics_rig(ros_context, process_group, 'odd_publishers_monitor') as (session, _, _):
        yield session, process_group


def _stray(group, *args):
    """Start test/stray_publisher.py with ``args`` as a process; return it once ready."""
    proc = subprocess.Popen([sys.executable, str(HERE / 'stray_publisher.py'), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, env=group.env, text=True,
                            start_new_session=True)
    line = proc.stdout.readline()
    assert line == 'ready\n', line + proc.stdout.read()
    return proc


def _stop(proc):
    proc.terminate()
    try:
        proc.wait(10.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(5.0)


@pytest.mark.parametrize('args, words', [
    (('/joint_states', 'sensor_msgs/msg/JointState', '--best-effort'),
     'a publisher of /joint_states offers a QoS this subscription cannot take (RELIABILITY'),
    (('/joint_states', 'std_msgs/msg/String'),
     '/stray_publisher publishes /joint_states as std_msgs/msg/String, not '
     'sensor_msgs/msg/JointState'),
], ids=['best_effort', 'wrong_type'])
def test_an_unmatched_publisher_is_reported_and_the_suite_goes_on(rig, args, words):
    session, group = rig
    arrivals = session.mon.rec.arrivals['actuator']
    proc = _stray(group, *args)
    try:
        session.spin_until(lambda: words in session.diagnostics('kinematics').get(
            'incompatible_publishers', ''), 15.0, f'kinematics to report {words!r}')
        n = len(arrivals)
        session.spin_until(lambda: len(arrivals) >= n + 5, 5.0, 'the valid stream going on')
        diag = session.diagnostics('kinematics')
        assert diag['feedback_fault'] == '' and diag['publisher_fault'] == ''
    finally:
        _stop(proc)
    session.check()
