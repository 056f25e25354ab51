"""
hardware_interface as its own process, towards a JTC and a forward_command_controller.

The lifecycle (configure checks the joint map; nothing goes until active; activate needs
fresh joint states; deactivate stops smoothly), the joint map, the checks, the state
watchdog (which deactivates) and the smooth stop.

This process plays kinematics (/actuator_trajectory), the joint_state_broadcaster
(/joint_states, the hardware's names) and the controllers. Every wait is on an event (a
message, or a counter in the node's diagnostics), bounded.
"""

import signal
import time

from conftest import close_session, make_session
import numpy as np
import pytest
from test_nodes_floods import Flood

JOINTS = ['j_delta', 'j_1', 'j_2', 'j_3']                 # the controller's names and order
SOURCES = ['delta', 'theta_1', 'theta_2', 'theta_3']      # their /actuator_trajectory names
SUITE = ('theta_1', 'theta_2', 'theta_3', 'delta')
Q0 = np.array([0.1, 0.2, 0.3, 0.01])                      # suite order
MS = 1_000_000


@pytest.fixture(scope='module')
def bridge(ros_context, process_group):
    """Start hardware_interface (JTC and FCC); yield (session, publishers, received)."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory

    from rrr_redundancy.nodes.common import STREAM_QOS, TRAJECTORY_QOS
    from rrr_redundancy.runtime.messages import as_arrays
    common = {'joints': JOINTS, 'trajectory_names': SOURCES, 'state_timeout': 0.5}
    process_group.start('hardware_interface', {'controller': 'test_jtc', **common})
    process_group.start('hardware_interface', {
        'controller_type': 'forward_command_controller', 'controller': 'test_fcc',
        'rate_hz': 200.0, **common}, extra=('-r', '__node:=hardware_interface_fcc'),
        name='hardware_interface_fcc')
    session = make_session(ros_context, process_group)
    node = session.mon
    got = {'jtc': [], 'fcc': []}
    node.create_subscription(JointTrajectory, '/test_jtc/joint_trajectory',
                             lambda m: got['jtc'].append(as_arrays(m)), TRAJECTORY_QOS,
                             raw=True)
    node.create_subscription(Float64MultiArray, '/test_fcc/commands',
                             lambda m: got['fcc'].append(list(m.data)), 100)
    pubs = {'state': node.create_publisher(JointState, '/joint_states', STREAM_QOS),
            'traj': node.create_publisher(JointTrajectory, '/actuator_trajectory',
                                          TRAJECTORY_QOS)}
    pubs['timer'] = node.create_timer(0.01, lambda: _state(pubs, Q0) if pubs.get('live', True)
                                      else None)
    try:
        for name in ('hardware_interface', 'hardware_interface_fcc'):   # (unconfigured)
            assert session.lifecycle(name, 'configure', timeout=30.0), name
        session.spin_until(lambda: pubs['traj'].get_subscription_count() >= 2, 30.0,
                           'hardware_interface')
        yield session, pubs, got
    finally:
        close_session(session)


def _state(pubs, q):
    """Publish joint states by the hardware's names, in another order, with an extra joint."""
    from rrr_redundancy.runtime.messages import joint_state
    by_name = dict(zip(SUITE, q))
    names = ['j_3', 'j_1', 'passive', 'j_delta', 'j_2']
    vals = [by_name[SOURCES[JOINTS.index(n)]] if n in JOINTS else 0.0 for n in names]
    pubs['state'].publish(joint_state(names, vals))


def _send(session, pubs, t0_ns, q0=Q0, rate=(1.0, 0.0, 0.0, 0.1), n=100):
    """Publish a ramp as kinematics would (suite names); return its times and positions."""
    from rrr_redundancy.runtime.messages import trajectory_bytes
    t = t0_ns + MS * np.arange(n, dtype=np.int64)
    q = q0 + np.outer((t - t0_ns) * 1e-9, rate)
    pubs['traj'].publish(trajectory_bytes(SUITE, t, q, np.tile(rate, (n, 1))))
    return t, q


def _now(session):
    return session.mon.get_clock().now().nanoseconds


def _diag_after(session, name, key, value_pred, what):
    session.mon.diagnostics.pop(name, None)
    session.spin_until(lambda: value_pred(session.diagnostics(name).get(key, '')), 5.0, what)


def test_nothing_goes_until_active(bridge):
    session, pubs, got = bridge
    _send(session, pubs, _now(session) + 30 * MS)
    _diag_after(session, 'hardware_interface', 'refused', lambda v: v not in ('', '0'),
                'the refusal of a disabled gate')
    assert session.diagnostics('hardware_interface')['last_refusal'] == 'disabled'
    assert got['jtc'] == []


def test_the_jtc_gets_the_trajectory_in_its_names_and_order(bridge):
    session, pubs, got = bridge
    assert session.lifecycle('hardware_interface', 'activate')
    t, q = _send(session, pubs, _now(session) + 30 * MS)
    session.spin_until(lambda: got['jtc'], 5.0, 'the forwarded trajectory')
    fwd = got['jtc'][-1]
    assert fwd.joint_names == tuple(JOINTS)
    assert fwd.stamp_ns == t[0] and np.array_equal(fwd.time_from_start_ns, t - t[0])
    order = [SUITE.index(s) for s in SOURCES]
    assert np.array_equal(fwd.positions, q[:, order])


def test_a_trajectory_that_does_not_continue_is_refused(bridge):
    session, pubs, got = bridge
    _send(session, pubs, _now(session) + 30 * MS, q0=Q0 + [0.3, 0, 0, 0])
    _diag_after(session, 'hardware_interface', 'last_refusal',
                lambda v: 'does not continue' in v, 'the refusal of a jump')
    j = JOINTS.index('j_1')
    assert all(abs(t.positions[0, j] - (Q0[0] + 0.3)) > 0.1 for t in got['jtc'])


def test_a_trajectory_running_out_in_motion_is_stopped_smoothly(bridge):
    session, pubs, got = bridge
    # a trajectory that continues the one in effect where it is now, and ends in motion
    n = len(got['jtc'])
    now = _now(session)
    t0 = (now + 20 * MS) // MS * MS
    fwd = got['jtc'][-1]
    k = min(int((t0 - fwd.stamp_ns) // MS), fwd.n_points - 1)
    order = [SOURCES.index(s) for s in SUITE]
    _send(session, pubs, t0, q0=fwd.positions[k][order], n=60)
    session.spin_until(lambda: len(got['jtc']) >= n + 2, 5.0, 'the trajectory and its stop')
    stop = got['jtc'][n + 1]
    assert np.allclose(stop.velocities[-1], 0.0)
    assert np.all(np.diff(stop.positions[:, JOINTS.index('j_1')]) >= 0.0)   # its own path


def test_the_state_watchdog_deactivates_until_activated_again(bridge):
    session, pubs, got = bridge
    pubs['live'] = False
    try:
        _diag_after(session, 'hardware_interface', 'fault',
                    lambda v: v.startswith('state watchdog'), 'the state watchdog')
        n = len(got['jtc'])
        _send(session, pubs, _now(session) + 30 * MS)
        _diag_after(session, 'hardware_interface', 'last_refusal',
                    lambda v: v.startswith('state watchdog'), 'the refusal after the fault')
        assert len(got['jtc']) == n
        assert not session.lifecycle('hardware_interface', 'activate')   # states stale
    finally:
        pubs['live'] = True
    session.spin_for(0.05)
    assert session.lifecycle('hardware_interface', 'activate')


def test_a_forward_command_controller_gets_the_samples_in_effect(bridge):
    session, pubs, got = bridge
    assert session.lifecycle('hardware_interface_fcc', 'activate')
    got['fcc'].clear()
    t, q = _send(session, pubs, _now(session) + 30 * MS, n=300)
    session.spin_until(lambda: len(got['fcc']) >= 20, 5.0, 'sampled commands')
    order = [SUITE.index(s) for s in SOURCES]
    cmds = np.array(got['fcc'])
    assert cmds.shape[1] == 4
    # every command is one of the trajectory's samples, in the controller's order
    expected = q[:, order]
    assert all(np.min(np.max(np.abs(expected - c), axis=1)) < 1e-12 for c in cmds[-10:])


def test_deactivate_stops_what_was_sent_smoothly_and_forwards_nothing(bridge):
    session, pubs, got = bridge
    order = [SOURCES.index(s) for s in SUITE]
    if session.diagnostics('hardware_interface').get('enabled') != 'True':
        assert session.lifecycle('hardware_interface', 'activate')    # (run on its own)
    _diag_after(session, 'hardware_interface', 'enabled', lambda v: v == 'True', 'active')
    n = len(got['jtc'])
    # from where the trajectory in effect left the joints (the last one forwarded, at rest
    # at its end, or the measured Q0 when none was since the activation)
    q0 = got['jtc'][-1].positions[-1][order] if got['jtc'] else Q0
    _send(session, pubs, _now(session) + 30 * MS, q0=q0, n=400)       # in motion, 0.4 s
    session.spin_until(lambda: len(got['jtc']) > n, 5.0, 'the trajectory')
    assert session.lifecycle('hardware_interface', 'deactivate')
    session.spin_until(lambda: len(got['jtc']) > n + 1, 5.0, 'the stop')
    stop = got['jtc'][n + 1]
    assert np.allclose(stop.velocities[-1], 0.0)
    assert np.all(np.diff(stop.positions[:, JOINTS.index('j_1')]) >= 0.0)   # its own path
    m = len(got['jtc'])
    _send(session, pubs, _now(session) + 30 * MS, q0=stop.positions[-1][order])
    _diag_after(session, 'hardware_interface', 'last_refusal', lambda v: v == 'disabled',
                'the refusal while inactive')
    assert len(got['jtc']) == m
    assert session.lifecycle('hardware_interface', 'activate')


def test_a_second_publisher_deactivates_until_it_left(bridge, process_group):
    """A stray process on /actuator_trajectory: stop, deactivate, no activate while there."""
    session, pubs, got = bridge
    if session.diagnostics('hardware_interface').get('enabled') != 'True':
        assert session.lifecycle('hardware_interface', 'activate')
    _diag_after(session, 'hardware_interface', 'trajectory_publisher',
                lambda v: v == '/test_monitor', 'the one publisher, this process')
    stray = 'stray_kinematics'      # a trajectory planner, its output remapped there
    process_group.start('trajectory_planner', {}, name=stray, extra=(
        '-r', f'__node:={stray}', '-r', 'ee_trajectory:=actuator_trajectory'))
    session.spin_until(lambda: f'/{stray}' in session.diagnostics('hardware_interface').get(
        'fault', ''), 30.0, 'the fault naming the second publisher')
    diag = session.diagnostics('hardware_interface')
    assert diag['fault'].startswith(f'a second publisher on /actuator_trajectory: /{stray} ')
    assert diag['enabled'] == 'False'
    n = len(got['jtc'])
    _send(session, pubs, _now(session) + 30 * MS, q0=_held(got))
    _diag_after(session, 'hardware_interface', 'refused', lambda v: int(v or 0) > int(
        diag['refused']), 'the refusal while the stray is there')
    assert len(got['jtc']) == n
    assert not session.lifecycle('hardware_interface', 'activate')
    process_group.kill(stray, signal.SIGINT)          # it leaves the graph as it exits
    deadline = time.monotonic() + 10.0
    while not session.lifecycle('hardware_interface', 'activate'):
        assert time.monotonic() < deadline, 'activate refused after the stray left'
        session.spin_for(0.2)


def test_a_flood_deactivates_until_it_stopped(bridge):
    """/actuator_trajectory at 100 times kinematics' rate: deactivated, no activate meanwhile."""
    from rrr_redundancy.runtime.messages import trajectory_bytes
    session, pubs, got = bridge
    if session.diagnostics('hardware_interface').get('enabled') != 'True':
        assert session.lifecycle('hardware_interface', 'activate')
    t = _now(session) + 30 * MS + MS * np.arange(100, dtype=np.int64)
    data = trajectory_bytes(SUITE, t, np.tile(_held(got), (100, 1)))
    flood = Flood(lambda i: pubs['traj'].publish(data), 1000.0)   # 1000 a second
    try:
        session.spin_until(lambda: session.diagnostics('hardware_interface').get(
            'fault', '').startswith('a flood: /actuator_trajectory: '), 5.0, 'the fault')
        diag = session.diagnostics('hardware_interface')
        assert diag['fault'].endswith('over the 25 per 0.5 s taken (50 a second)')
        assert diag['enabled'] == 'False'
        assert not session.lifecycle('hardware_interface', 'activate')   # while it floods
    finally:
        flood.stop()
    deadline = time.monotonic() + 10.0
    while not session.lifecycle('hardware_interface', 'activate'):   # once it stopped
        assert time.monotonic() < deadline, 'activate refused after the flood'
        session.spin_for(0.2)


def _held(got):
    """Return where the last trajectory forwarded left the joints (suite order), or Q0."""
    order = [SOURCES.index(s) for s in SUITE]
    return got['jtc'][-1].positions[-1][order] if got['jtc'] else Q0


def test_configure_refuses_a_joint_map_without_each_actuator(ros_context, process_group,
                                                             bridge):
    session = bridge[0]
    process_group.start('hardware_interface', {
        'joints': JOINTS, 'trajectory_names': ['delta', 'theta_1', 'theta_2', 'rail'],
        'controller': 'test_bad'}, extra=('-r', '__node:=hardware_interface_bad'),
        name='hardware_interface_bad')
    assert not session.lifecycle('hardware_interface_bad', 'configure', timeout=30.0)
    session.spin_until(lambda: 'configure refused: trajectory_names' in
                       process_group.tail(200), 5.0, 'the reason')
    # a transition that does not exist in its state is refused, and the node lives on
    # (rclpy 7.1 would let it raise out of the service and end the process)
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    req = ChangeState.Request()
    req.transition.id = Transition.TRANSITION_DEACTIVATE
    res = session.call(session.mon.lifecycle_client('hardware_interface_bad'), req, 10.0,
                       'change_state')
    assert not res.success
    session.spin_for(0.5)                      # (check_alive: every process still runs)
    process_group.check_alive()
    # stopped as a launch would (SIGINT): a SIGKILLed process leaves its shm segment, which
    # this process still maps, so no cleanup could remove it
    assert process_group.kill('hardware_interface_bad', signal.SIGINT, timeout=10.0) == 0
