"""hardware_interface as its own process: enable gate, joint order, limits, command watchdog."""

import time

from conftest import close_session, make_session
import pytest

JOINTS = ['delta', 'theta_1', 'theta_2', 'theta_3']      # the controller's order (reordered)


@pytest.fixture(scope='module')
def bridge(ros_context, process_group):
    """Start hardware_interface; yield (session, publishers, received commands)."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from std_srvs.srv import SetBool

    from rrr_redundancy.nodes.common import STREAM_QOS
    process_group.start('hardware_interface', {
        'controller': 'test_controller', 'joints': JOINTS, 'setpoint_names': JOINTS,
        'command_timeout': 0.3, 'state_timeout': 2.0})
    session = make_session(ros_context, process_group)
    node = session.mon
    got = []
    node.create_subscription(Float64MultiArray, '/test_controller/commands',
                             lambda m: got.append(list(m.data)), 10)
    pubs = {'state': node.create_publisher(JointState, '/joint_states', STREAM_QOS),
            'cmd': node.create_publisher(JointState, '/actuator_setpoints', STREAM_QOS),
            'enable': node.create_client(SetBool, '/hardware_interface/enable')}
    try:
        session.spin_until(lambda: pubs['enable'].service_is_ready() and
                           pubs['cmd'].get_subscription_count() > 0 and
                           pubs['state'].get_subscription_count() > 0, 30.0,
                           'hardware_interface')
        yield session, pubs, got
    finally:
        close_session(session)


def _state(pubs, q):
    from rrr_redundancy.runtime.messages import joint_state
    pubs['state'].publish(joint_state(['theta_1', 'theta_2', 'theta_3', 'delta'], q))


def _cmd(pubs, q, stamp_ns):
    from rrr_redundancy.runtime.messages import joint_state
    pubs['cmd'].publish(joint_state(['theta_1', 'theta_2', 'theta_3', 'delta'], q,
                                    stamp_ns=stamp_ns))


def _enable(session, pubs, flag):
    from std_srvs.srv import SetBool
    res = session.call(pubs['enable'], SetBool.Request(data=flag), 10.0, 'enable')
    return res.success, res.message


def _quiet(session, got, quiet=0.3, timeout=5.0):
    """Spin until no command arrived for ``quiet`` seconds (a backlog has drained)."""
    deadline = time.monotonic() + timeout
    n, since = len(got), time.monotonic()
    while time.monotonic() < deadline and time.monotonic() - since < quiet:
        session.spin_for(0.02)
        if len(got) != n:
            n, since = len(got), time.monotonic()


def test_gate_order_and_watchdog(bridge):
    session, pubs, got = bridge
    q = [0.1, 0.2, 0.3, 0.01]
    for _ in range(20):                      # disabled: nothing forwarded
        _state(pubs, q)
        _cmd(pubs, q, time.time_ns())
        session.spin_for(0.01)
    assert got == []
    _state(pubs, q)
    ok, msg = _enable(session, pubs, True)
    assert ok, msg
    for i in range(30):
        _state(pubs, q)
        q2 = [0.1, 0.2, 0.3, 0.01 + 1e-4 * i]
        _cmd(pubs, q2, time.time_ns())
        session.spin_for(0.01)
    session.spin_until(lambda: len(got) >= 20, 5.0, 'forwarded commands')
    # reordered: the controller's joint order (delta first)
    assert got[-1][1:] == [0.1, 0.2, 0.3] and abs(got[-1][0] - 0.01) < 0.01
    _quiet(session, got)
    n = len(got)
    _cmd(pubs, [0.1, 0.2, 0.3, 0.4], time.time_ns())        # a 0.4 m jump: refused
    session.spin_for(0.1)
    assert len(got) == n
    # silence: the command watchdog trips, latches, and nothing more is forwarded
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        _state(pubs, q)
        session.spin_for(0.02)
        if session.diagnostics('hardware_interface').get('fault', '').startswith('command'):
            break
    assert session.diagnostics('hardware_interface').get('fault', '').startswith(
        'command watchdog'), session.diagnostics('hardware_interface')
    _quiet(session, got)
    n = len(got)
    _cmd(pubs, q, time.time_ns())
    session.spin_for(0.2)
    assert len(got) == n
    _state(pubs, q)
    ok, msg = _enable(session, pubs, True)       # re-enabling clears the fault
    assert ok, msg
