"""
Bad task trajectories to kinematics, sent from another process (this one).

Kinematics and the mock driver run as their own processes. This process plays the manager:
every 100 ms it publishes a valid /task_trajectory (the start pose, delta 0, 200 samples
from 40 ms ahead), and it injects one bad trajectory at a time, as bytes when the defect
cannot be built as a message. Each time: an ERROR on /diagnostics from kinematics whose
message names the problem, kinematics keeps running, and valid actuator trajectories follow
the bad one. At the end every actuator sample in effect is the inverse kinematics of the
valid pose: nothing injected got through.
"""

import contextlib
import math

from conftest import BROADCASTER, close_session, make_session
import numpy as np
import pytest

DET_HARD = 2e-3
ERROR = b'\x02'             # diagnostic_msgs/DiagnosticStatus.ERROR
MS = 1_000_000
TASK = ('x', 'y', 'phi', 'delta')


def _mechanism():
    from rrr_redundancy.config import config_file
    from rrr_redundancy.mechanism import Mechanism
    return Mechanism.from_yaml(config_file('mechanism.yaml'))


def _start_pose():
    from rrr_redundancy.config import config_file
    from rrr_redundancy.trajectories import load_trajectories
    v = load_trajectories(config_file('trajectories.yaml'), phi=0.0)['t_I'].vertices
    return (float(v[0][0]), float(v[0][1]), 0.0), (float(v[1][0]), float(v[1][1]), 0.0)


def _near_singular(mech, delta=0.0):
    """Return a reachable pose with 0 < sign * det A < DET_HARD / 4 (on a fine grid)."""
    xs, ys = np.meshgrid(np.linspace(0.1, 1.1, 401), np.linspace(0.05, 0.9, 341))
    poses = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    det = mech.det_a(poses, delta)
    start, _ = _start_pose()
    sign = math.copysign(1.0, mech.det_a(start, delta))
    ok = np.isfinite(det) & (sign * det > 0) & (sign * det < DET_HARD / 4)
    assert ok.any(), 'no near-singular pose found'
    return tuple(float(v) for v in poses[np.nonzero(ok)[0][0]])


class Feeder:
    """Publish a valid task trajectory at the start pose every 100 ms (the manager's part)."""

    def __init__(self, node, pose):
        from trajectory_msgs.msg import JointTrajectory

        from rrr_redundancy.nodes.common import TRAJECTORY_QOS
        self.node, self.pose = node, pose
        self.pub = node.create_publisher(JointTrajectory, '/task_trajectory', TRAJECTORY_QOS)
        self.timer = node.create_timer(0.1, self.tick)

    def samples(self, n=200):
        now = self.node.get_clock().now().nanoseconds
        t = (now + 40 * MS) // MS * MS + MS * np.arange(n, dtype=np.int64)
        return t, np.tile([*self.pose, 0.0], (n, 1))

    def tick(self):
        from rrr_redundancy.runtime.messages import trajectory_bytes
        self.pub.publish(trajectory_bytes(TASK, *self.samples()))

    def close(self):
        """Stop publishing."""
        self.node.destroy_timer(self.timer)
        self.node.destroy_publisher(self.pub)


@contextlib.contextmanager
def kinematics_rig(ros_context, group, name, kinematics=None, mock=None, feeder=Feeder,
                   **monitor_options):
    """
    Run the mock driver at the start pose and kinematics, with this process as the manager.

    ``feeder(monitor, start)`` publishes the valid task stream (:class:`Feeder`);
    ``kinematics`` and ``mock`` add the nodes' parameters, ``monitor_options`` the monitor's
    (which records the commands). Yields (session, feeder, the messages on
    /kinematics/fault) once kinematics has sent three actuator trajectories of the stream.
    """
    from std_msgs.msg import String

    from rrr_redundancy.nodes.common import FAULT_QOS
    start, _ = _start_pose()
    session = make_session(ros_context, group, name=name, record_commands=True,
                           **monitor_options)
    faults = []
    session.mon.create_subscription(String, '/kinematics/fault',
                                    lambda m: faults.append(m.data), FAULT_QOS)
    feed = feeder(session.mon, start)
    try:
        group.start('mock_driver', {'initial_pose': list(start), **BROADCASTER, **(mock or {})})
        group.start('kinematics', kinematics or {})
        session.mon.recording = True
        session.spin_until(lambda: len(session.mon.rec.arrivals.get('actuator', [])) >= 3,
                           30.0, 'actuator trajectories from the valid stream')
        yield session, feed, faults
    finally:
        feed.close()
        close_session(session)


@pytest.fixture(scope='module')
def rig(ros_context, process_group):
    """Yield (session, feeder, diagnostics list) of :func:`kinematics_rig`."""
    from diagnostic_msgs.msg import DiagnosticArray
    with kinematics_rig(ros_context, process_group, 'bad_input_monitor',
                        kinematics={'det_hard': DET_HARD}, record_measured=False) as (
                            session, feeder, _):
        diags = []
        session.mon.create_subscription(
            DiagnosticArray, '/diagnostics',
            lambda m: diags.extend((s.name, s.level, s.message) for s in m.status
                                   if s.name == 'kinematics'), 100)
        yield session, feeder, diags


def _with(feeder, change, names=TASK, cut=None):
    """Publish a valid trajectory changed by ``change(t, v) -> (t, v, bytes or None)``."""
    from rrr_redundancy.runtime.messages import trajectory_bytes
    t, v = feeder.samples()
    data = None
    if change is not None:
        t, v, data = change(t, v)
    if data is None:
        data = trajectory_bytes(names, t, v)
    feeder.pub.publish(data if cut is None else data[:cut])


def _set(i, j, value):
    def change(t, v):
        v = v.copy()
        v[i, j] = value
        return t, v, None
    return change


def _pose_at(i, pose):
    def change(t, v):
        v = v.copy()
        v[i:, :3] = pose
        return t, v, None
    return change


def _times(t, v):
    t = t.copy()
    t[50] = t[49]
    return t, v, None


def _old(t, v):
    return t - 2_000_000_000, v, None


def _ragged(t, v):
    from rclpy.serialization import serialize_message
    from rrr_redundancy.runtime.messages import joint_trajectory
    msg = joint_trajectory(TASK, t, v)
    msg.points[7].positions = [0.5, 0.3]
    return t, v, serialize_message(msg)


def _ten_megabytes(feeder):
    """Publish a valid trajectory of 190 000 samples (190 s at the start pose): 10.6 MB."""
    from rrr_redundancy.runtime.messages import trajectory_bytes
    feeder.pub.publish(trajectory_bytes(TASK, *feeder.samples(190_000)))


CASES = {
    'nan_pose': (['points[10].positions', 'not finite'], lambda f, m: _with(
        f, _set(10, 0, math.nan))),
    'outside_workspace': (['unreachable'], lambda f, m: _with(f, _pose_at(10, (1.6, 0.3, 0.0)))),
    'near_type_2': (['det A', 'hard limit'], lambda f, m: _with(f, _pose_at(
        10, _near_singular(m)))),
    'jump': (['velocity'], lambda f, m: _with(f, _pose_at(10, _start_pose()[1]))),
    'delta_outside_stroke': (['outside the stroke'], lambda f, m: _with(f, _set(10, 3, 1.0))),
    'delta_nan': (['points[10].positions', 'not finite'], lambda f, m: _with(
        f, _set(10, 3, math.nan))),
    'no_delta': (['lack', 'delta'], lambda f, m: _with(
        f, None, names=('x', 'y', 'phi', 'delta_1'))),
    'times_not_increasing': (['is not after'], lambda f, m: _with(f, _times)),
    'in_the_past': (['too soon to be sent'], lambda f, m: _with(f, _old)),
    'ragged_points': (['points[7].positions has 2 values'], lambda f, m: _with(f, _ragged)),
    'not_cdr': (['not little-endian CDR'], lambda f, m: f.pub.publish(b'\x01\x02\x03\x04xy')),
    'cut_short': (['points has 200 entries for'], lambda f, m: _with(f, None, cut=200)),
    'ten_megabytes': (['/task_trajectory: a message of 10640064 bytes, over the 1048576 bytes '
                       'taken'], lambda f, m: _ten_megabytes(f)),
}


def _expect_error(session, diags, words, inject):
    """Inject, then wait for a kinematics ERROR naming ``words`` and valid trajectories."""
    n_diag = len(diags)
    arrivals = session.mon.rec.arrivals.setdefault('actuator', [])
    t0 = session.mon.get_clock().now().nanoseconds
    inject()
    session.spin_until(lambda: any(level == ERROR and all(w in msg for w in words)
                                   for _, level, msg in diags[n_diag:]), 5.0,
                       f'an ERROR naming {words}')
    session.spin_until(lambda: any(a[0] > t0 + 150 * MS for a in arrivals), 5.0,
                       'valid trajectories after the bad one')
    session.check()


@pytest.mark.parametrize('case', list(CASES))
def test_bad_input_is_refused_with_a_reason(rig, case):
    session, feeder, diags = rig
    words, inject = CASES[case]
    _expect_error(session, diags, words, lambda: inject(feeder, _mechanism()))


def test_nothing_injected_got_through(rig):
    """After all the cases: every actuator sample in effect is the IK of the valid pose."""
    session, feeder, _ = rig
    session.spin_for(0.3)
    t, q = session.mon.rec.commands.t_ns, session.mon.rec.commands.values
    assert len(t) > 1000
    mech = _mechanism()
    theta, ok = mech.inverse_kinematics(feeder.pose, 0.0)
    assert ok.all()
    d = np.abs(np.remainder(q[:, :3] - theta + math.pi, 2 * math.pi) - math.pi)
    assert d.max() <= 1e-9 and np.all(q[:, 3] == 0.0)
    session.check()
