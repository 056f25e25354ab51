"""
ROS time that jumps or stops, with ``use_sim_time``: kinematics holds, on the steady clock.

Kinematics and the mock driver run as processes with ``use_sim_time``; a thread of this
process is their ``/clock`` (200 Hz: the system time plus an offset, or stopped), and this
process plays the manager (the valid task trajectory at the start pose every 100 ms, stamped
on that clock). A jump of 10 s forward, then back, and a ``/clock`` that stops: each time
kinematics latches a fault of the clock on /kinematics/fault (a watchdog in ROS time would
be blind for the length of the jump, and its timer would not fire without /clock), publishes
nothing more while the robot stands still (measured at the mock), refuses its reset while
ROS time still stands, and takes it once ROS time runs again; then the valid stream, on the
new time, goes through. Then the hardware interface, a process on the same clock in ``/hw``
(this process its broadcaster and its JTC), active: a jump and a ``/clock`` that stops each
deactivate it with the fault of the clock; activate is refused while ROS time stands and
accepted once it runs. Every wait is on an event, bounded.
"""

import re
import signal
import threading
import time

import numpy as np
import pytest
from test_nodes_bad_input import Feeder, kinematics_rig

MS = 1_000_000
SIM = {'use_sim_time': True}


class SimClock:
    """/clock from its own thread every 5 ms: the system time plus ``offset_ns``, or none."""

    def __init__(self, node):
        from rosgraph_msgs.msg import Clock
        self.msg = Clock
        self.pub = node.create_publisher(Clock, '/clock', 10)
        self.offset_ns = 0
        self.running = True
        self.last = time.time_ns()
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def now_ns(self) -> int:
        return self.last

    def _run(self):
        while not self.done.wait(0.005):
            if self.running:
                self.last = time.time_ns() + self.offset_ns
                msg = self.msg()
                msg.clock.sec, msg.clock.nanosec = divmod(self.last, 1_000_000_000)
                self.pub.publish(msg)

    def close(self):
        self.done.set()
        self.thread.join(2.0)


class SimFeeder(Feeder):
    """The manager's valid stream, stamped on its own simulated clock (:class:`SimClock`)."""

    def __init__(self, node, pose):
        self.clock = SimClock(node)
        super().__init__(node, pose)

    def samples(self, n=200):
        t = (self.clock.now_ns() + 40 * MS) // MS * MS + MS * np.arange(n, dtype=np.int64)
        return t, np.tile([*self.pose, 0.0], (n, 1))

    def close(self):
        """Stop publishing, and stop the clock."""
        super().close()
        self.clock.close()


@pytest.fixture(scope='module')
def rig(ros_context, process_group):
    """Start kinematics and the mock on sim time; yield (session, faults, clock)."""
    with kinematics_rig(ros_context, process_group, 'clock_monitor', kinematics=SIM,
                        mock=SIM, feeder=SimFeeder) as (session, feeder, faults):
        yield session, faults, feeder.clock


def _fault(session, faults, pattern):
    """Wait for a fault on /kinematics/fault matching ``pattern``; return it."""
    session.spin_until(lambda: faults and re.match(pattern, faults[-1]), 5.0,
                       f'a fault matching {pattern!r}')
    return faults[-1]


def _nothing_published(session, measured_still=True):
    """Kinematics publishes nothing for 1 s of valid trajectories; the robot stands still."""
    arrivals = session.mon.rec.arrivals['actuator']
    session.spin_for(0.3)                # the stop, published with the fault, arrives
    n, m = len(arrivals), len(session.mon.rec.measured)
    session.spin_for(1.0)
    assert len(arrivals) == n, 'kinematics published during a fault of the clock'
    if measured_still:
        still = np.array(session.mon.rec.measured[m:])[:, 1:]
        assert len(still) >= 10 and np.ptp(still, axis=0).max() <= 1e-9


def _reset_and_flow(session, faults):
    """Reset kinematics (asked again while ROS time is not sound yet); the stream flows."""
    ok, msg = session.trigger_until_done('/kinematics/reset')
    assert ok and msg == 'ROS time runs with the steady clock again', msg
    session.spin_until(lambda: faults[-1] == '', 5.0, 'the fault cleared on /kinematics/fault')
    arrivals = session.mon.rec.arrivals['actuator']
    n = len(arrivals)
    session.spin_until(lambda: len(arrivals) >= n + 3, 5.0, 'the valid stream again')


@pytest.mark.parametrize('jump_s, way', [(10.0, 'forward'), (-10.0, 'back')])
def test_a_jump_of_ros_time_holds_kinematics_until_reset(rig, jump_s, way):
    session, faults, clock = rig
    clock.offset_ns += int(jump_s * 1e9)
    why = _fault(session, faults, f'ROS time jumped {way} by ([0-9.]+) s against the steady')
    size = float(re.search(r'by ([0-9.]+) s', why).group(1))
    assert abs(size - abs(jump_s)) < 0.05, why
    _nothing_published(session)
    _reset_and_flow(session, faults)
    session.check()


def test_a_clock_that_stops_holds_kinematics_until_it_runs_again(rig):
    session, faults, clock = rig
    clock.running = False
    _fault(session, faults, r'ROS time stood still for [0-9.]+ s while the steady clock ran')
    _nothing_published(session, measured_still=False)   # (the mock's time stands too)
    ok, msg = session.trigger('/kinematics/reset')
    assert not ok and msg.startswith('cannot reset: ROS time stood still for '), msg
    clock.running = True                 # on from the system time: a jump forward
    _reset_and_flow(session, faults)
    session.check()


@pytest.fixture(scope='module')
def hardware(rig, process_group):
    """
    Run the hardware interface on the same sim time, in ``/hw``, active; yield its status.

    This process is its joint_state_broadcaster (``/hw/joint_states`` at 100 Hz, stamped on
    the sim clock) and its JTC (a subscriber of ``/hw/test_jtc/joint_trajectory``).
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    from rrr_redundancy.nodes.common import STREAM_QOS, TRAJECTORY_QOS
    from rrr_redundancy.runtime.messages import joint_state_bytes, status_values
    from rrr_redundancy.runtime.trajectory_gate import JOINT_NAMES
    session, _, clock = rig
    node = session.mon
    status = {}
    made = [node.create_subscription(DiagnosticArray, '/hw/diagnostics', lambda m: status.update(
                {s.name: status_values(s) for s in m.status}), 50),
            node.create_subscription(JointTrajectory, '/hw/test_jtc/joint_trajectory',
                                     lambda m: None, TRAJECTORY_QOS, raw=True)]
    pub = node.create_publisher(JointState, '/hw/joint_states', STREAM_QOS)
    timer = node.create_timer(0.01, lambda: pub.publish(joint_state_bytes(
        JOINT_NAMES, [0.1, 0.2, 0.3, 0.0], stamp_ns=clock.now_ns())))
    process_group.start('hardware_interface', {'controller': 'test_jtc', **SIM},
                        extra=('-r', '__ns:=/hw'), name='clock_hardware_interface')
    try:
        assert session.lifecycle('hw/hardware_interface', 'configure', timeout=30.0)
        _activate(session)
        yield session, clock, status
    finally:
        process_group.kill('clock_hardware_interface', signal.SIGINT)   # (its segments go)
        node.destroy_timer(timer)
        node.destroy_publisher(pub)
        for sub in made:
            node.destroy_subscription(sub)


def _activate(session, timeout=10.0):
    """Activate the hardware interface, asking again every 0.2 s while it refuses."""
    deadline = time.monotonic() + timeout
    while not session.lifecycle('hw/hardware_interface', 'activate'):
        assert time.monotonic() < deadline, 'activate refused'
        session.spin_for(0.2)


def _deactivated_on(session, status, pattern):
    """Wait for the hardware interface's status: inactive on a fault matching ``pattern``."""
    session.spin_until(lambda: status.get('hardware_interface', {}).get('enabled') == 'False'
                       and re.match(pattern, status['hardware_interface'].get('fault', '')),
                       5.0, f'the hardware interface deactivated on {pattern!r}')


def test_a_jump_of_ros_time_deactivates_the_hardware_interface(hardware):
    session, clock, status = hardware
    clock.offset_ns += 10_000_000_000
    _deactivated_on(session, status, r'a fault of the clock: ROS time jumped forward by '
                                     r'[0-9.]+ s against the steady clock')
    why = status['hardware_interface']['fault']
    assert abs(float(re.search(r'by ([0-9.]+) s', why).group(1)) - 10.0) < 0.05, why
    _activate(session)                   # (ROS time runs with the steady clock again)
    session.check()


def test_a_clock_that_stops_deactivates_the_hardware_interface_until_it_runs(hardware):
    session, clock, status = hardware
    clock.running = False
    _deactivated_on(session, status, r'a fault of the clock: ROS time stood still for ')
    assert not session.lifecycle('hw/hardware_interface', 'activate')
    clock.running = True
    _activate(session)
    session.check()
