"""
Floods on kinematics' inputs, sent from another process (this one).

Kinematics and the mock driver run as their own processes; this process plays the manager
(the valid task trajectory at the start pose every 100 ms, as in test_nodes_bad_input.py)
and floods, from the manager's own publisher or as a second broadcaster:

* /task_trajectory at 10 and 100 times the manager's rate (100 and 1000 valid trajectories
  a second, from a thread): kinematics refuses the flood unread
  (:class:`rrr_redundancy.runtime.input_guard.InputGuard`) and latches a fault of the input:
  the reason on /kinematics/fault and /diagnostics, every trajectory refused, the robot
  still (measured at the mock); its reset is refused while the flood lasts and accepted
  after it, and the valid stream goes through again;
* /joint_states at 10 times the broadcaster's rate (1 kHz, the fastest a
  joint_state_broadcaster is run at): read, no fault; at 100 times (as fast as this process
  publishes): refused unread, a fault of the feedback naming the rate, which the reset
  refuses to clear while the flood lasts and clears after it;
* /ee_trajectory at 100 times the planner's rate, to a manager of its own namespace: it
  faults and refuses its reset while the flood lasts.

A 10 MB task trajectory is a case of test_nodes_bad_input.py. What the floods cost in CPU is
measured by benchmarks/bench_floods.py, not here.
"""

import signal
import threading
import time

import numpy as np
import pytest
from test_nodes_bad_input import _mechanism, _start_pose, kinematics_rig, TASK

MS = 1_000_000


@pytest.fixture(scope='module')
def rig(ros_context, process_group):
    """Start kinematics and the mock driver; yield (session, feeder, /kinematics/fault)."""
    with kinematics_rig(ros_context, process_group, 'floods_monitor') as rigged:
        yield rigged


class Flood:
    """Call ``publish(i)`` at ``rate_hz`` (0: as fast as it goes) from a thread, until stopped."""

    def __init__(self, publish, rate_hz):
        self.publish, self.rate_hz = publish, rate_hz
        self.sent = 0
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        t0 = time.monotonic()
        while not self.done.is_set():
            self.publish(self.sent)
            self.sent += 1
            if self.rate_hz:
                time.sleep(max(0.0, t0 + self.sent / self.rate_hz - time.monotonic()))

    def stop(self):
        """Stop publishing (and wait for the thread)."""
        self.done.set()
        self.thread.join(5.0)


def _refused_over_the_rate(session, topic):
    """Return kinematics' count of ``topic`` refused unread over the rate (its diagnostics)."""
    unread = session.diagnostics('kinematics').get('refused_unread', '')
    counts = dict(kv.split('=') for kv in unread.split())
    return int(counts[topic].split('/')[1]) if topic in counts else 0


def _stands_still_while_refused(session, arrivals):
    """Assert that kinematics publishes nothing and the robot stands still for 0.5 s."""
    n, m = len(arrivals), len(session.mon.rec.measured)
    session.spin_for(0.5)                  # five valid trajectories from the manager
    assert len(arrivals) == n, 'kinematics published while it holds on the flood'
    still = np.array(session.mon.rec.measured[m:])[:, 1:]
    assert len(still) >= 10 and np.ptp(still, axis=0).max() <= 1e-9


@pytest.mark.parametrize('factor', [10, 100])
def test_a_flood_of_task_trajectories_holds_kinematics_until_it_stopped(rig, factor):
    from rrr_redundancy.runtime.messages import trajectory_bytes
    session, feeder, faults = rig
    arrivals = session.mon.rec.arrivals['actuator']
    before = _refused_over_the_rate(session, '/task_trajectory')
    data = [None]

    def publish(i):
        if i % 20 == 0:                    # (fresh enough to be sent: 200 ms from 40 ms on)
            data[0] = trajectory_bytes(TASK, *feeder.samples())
        feeder.pub.publish(data[0])
    flood = Flood(publish, 10 * factor)
    try:
        session.spin_until(lambda: faults and faults[-1].startswith('/task_trajectory: '),
                           5.0, 'the fault of the input')
        assert faults[-1].endswith(' s, over the 25 per 0.5 s taken (50 a second)'), faults
        ok, msg = session.trigger('/kinematics/reset')            # while it floods
        assert not ok and msg.startswith('cannot reset: still flooded: /task_trajectory: ')
        session.spin_until(lambda: _refused_over_the_rate(session, '/task_trajectory') >
                           before, 3.0, 'the flood counted as refused unread')
        assert session.diagnostics('kinematics')['input_fault'] == faults[-1]
    finally:
        flood.stop()
    session.spin_for(0.3)                  # (the stop, published with the fault, arrives)
    _stands_still_while_refused(session, arrivals)

    ok, msg = session.trigger_until_done('/kinematics/reset')
    assert ok and msg == '/task_trajectory within its rate again', msg
    session.spin_until(lambda: faults[-1] == '', 5.0, 'the fault cleared on /kinematics/fault')
    n = len(arrivals)
    session.spin_until(lambda: len(arrivals) >= n + 3, 5.0, 'the valid stream again')
    session.check()


def _joint_state(stamp_ns):
    """Return the mock's state at rest at the start pose, as a second broadcaster says it."""
    from rrr_redundancy.runtime.messages import joint_state_bytes
    from rrr_redundancy.runtime.trajectory_gate import JOINT_NAMES
    theta, ok = _mechanism().inverse_kinematics(_start_pose()[0], 0.0)
    assert ok.all()
    return joint_state_bytes(JOINT_NAMES, [*np.asarray(theta).reshape(3), 0.0],
                             stamp_ns=stamp_ns)


def test_joint_states_ten_times_as_fast_are_read(rig):
    from sensor_msgs.msg import JointState

    from rrr_redundancy.nodes.common import STREAM_QOS
    session, _, faults = rig
    pub = session.mon.create_publisher(JointState, '/joint_states', STREAM_QOS)
    try:
        data = _joint_state(0)            # (stamp 0: taken at its receipt)
        session.spin_until(lambda: pub.get_subscription_count() >= 1, 10.0, 'kinematics')
        before = session.diagnostics('kinematics')['refused_unread']
        flood = Flood(lambda i: pub.publish(data), 1000.0)
        try:
            session.spin_for(1.0)
        finally:
            flood.stop()
        session.spin_for(1.1)              # (a fresh diagnostics)
        diag = session.diagnostics('kinematics')
        assert diag['refused_unread'] == before and not diag['feedback_fault'], diag
        assert not faults or faults[-1] == ''
    finally:
        session.mon.destroy_publisher(pub)
    session.check()


def test_joint_states_a_hundred_times_as_fast_are_a_fault_of_the_feedback(rig):
    from sensor_msgs.msg import JointState

    from rrr_redundancy.nodes.common import STREAM_QOS
    session, _, faults = rig
    arrivals = session.mon.rec.arrivals['actuator']
    pub = session.mon.create_publisher(JointState, '/joint_states', STREAM_QOS)
    try:
        data = _joint_state(0)
        session.spin_until(lambda: pub.get_subscription_count() >= 1, 10.0, 'kinematics')
        flood = Flood(lambda i: pub.publish(data), 0.0)
        try:
            session.spin_until(lambda: faults and faults[-1], 5.0, 'the fault of the feedback')
            assert faults[-1].startswith('/joint_states refused: /joint_states: ') and \
                faults[-1].endswith('over the 1000 per 0.5 s taken (2000 a second)'), faults
            ok, msg = session.trigger('/kinematics/reset')        # while it floods
            assert not ok and msg.startswith('cannot reset: still flooded: /joint_states: ')
        finally:
            flood.stop()
    finally:
        session.mon.destroy_publisher(pub)
    session.spin_for(0.3)
    _stands_still_while_refused(session, arrivals)
    ok, msg = session.trigger_until_done('/kinematics/reset')
    assert ok and msg.startswith('fault of the feedback cleared (/joint_states refused'), msg
    session.spin_until(lambda: faults[-1] == '', 5.0, 'the fault cleared on /kinematics/fault')
    n = len(arrivals)
    session.spin_until(lambda: len(arrivals) >= n + 3, 5.0, 'the valid stream again')
    session.check()


def test_a_flood_of_ee_trajectories_is_a_fault_of_the_manager(rig, process_group):
    """
    /ee_trajectory at 100 times the planner's rate: a fault of the manager, no reset meanwhile.

    The manager refuses it unread, faults, and refuses its reset while the flood lasts.

    The manager runs in its own namespace (``/flood``), apart from the kinematics of the
    other tests; this process plays the planner.
    """
    from std_msgs.msg import String
    from trajectory_msgs.msg import JointTrajectory

    from rrr_redundancy.nodes.common import LATCHED_QOS, TRAJECTORY_QOS
    from rrr_redundancy.runtime.messages import trajectory_bytes
    session = rig[0]
    states = []
    node = session.mon
    sub = node.create_subscription(String, '/flood/redundancy_manager/state',
                                   lambda m: states.append(m.data), LATCHED_QOS)
    pub = node.create_publisher(JointTrajectory, '/flood/ee_trajectory', TRAJECTORY_QOS)
    try:
        process_group.start('redundancy_manager', {}, extra=('-r', '__ns:=/flood'),
                            name='flood_manager')
        session.spin_until(lambda: states and pub.get_subscription_count() >= 1, 30.0,
                           'the manager in /flood')
        assert not states[-1].startswith('fault'), states[-1]
        now = node.get_clock().now().nanoseconds
        t = (now + 100 * MS) // MS * MS + MS * np.arange(200, dtype=np.int64)
        pose = _start_pose()[0]
        data = trajectory_bytes(('x', 'y', 'phi', 'motion_time'), t,
                                np.tile([*pose, 0.0], (200, 1)))
        flood = Flood(lambda i: pub.publish(data), 1000.0)
        try:
            session.spin_until(lambda: states[-1].startswith(
                'fault /ee_trajectory refused: /ee_trajectory: '), 5.0, "the manager's fault")
            assert 'over the 25 per 0.5 s taken (50 a second)' in states[-1], states[-1]
            ok, msg = session.trigger('/flood/redundancy_manager/reset')   # while it floods
            assert not ok and msg.startswith('cannot reset: still flooded: /ee_trajectory: ')
        finally:
            flood.stop()
    finally:
        node.destroy_publisher(pub)
        node.destroy_subscription(sub)
        process_group.kill('flood_manager', signal.SIGINT)   # (its segments removed)
    session.check()
