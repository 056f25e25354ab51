"""
Bad input to kinematics, sent from another process (this one).

Kinematics and the mock driver run as their own processes. This process plays the planner
and the manager: it streams a valid pose and delta setpoint pair at 100 Hz (same stamps),
and injects one bad message at a time. Each time: an ERROR on
/diagnostics from kinematics whose message names the problem, the stream goes on (valid
setpoints after the bad one are published), kinematics keeps running, and the whole
/actuator_setpoints stream passes the audit (finite, in limits, steps within the velocity
limits, IK of a reachable pose with |det A| above the hard limit).
"""

import math

from conftest import close_session, make_session
import numpy as np
import pytest

DET_HARD = 2e-3
ERROR = b'\x02'             # diagnostic_msgs/DiagnosticStatus.ERROR
V_MAX = [20.0, 20.0, 20.0, 3.0]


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
    """Stream valid pose + delta setpoints from the test process at 100 Hz."""

    def __init__(self, node, pose, delta=0.0):
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import JointState

        from rrr_redundancy.nodes.common import STREAM_QOS
        self.node, self.pose, self.delta = node, pose, delta
        self.pose_pub = node.create_publisher(PoseStamped, '/ee_pose_setpoint', STREAM_QOS)
        self.delta_pub = node.create_publisher(JointState, '/delta_setpoint', STREAM_QOS)
        self.sent = {}                       # stamp -> valid pose
        self.last_stamp = 0
        self.timer = node.create_timer(0.01, self.tick)

    def tick(self):
        from rrr_redundancy.runtime.messages import joint_state, pose_stamped
        stamp = self.node.get_clock().now().nanoseconds
        self.last_stamp = stamp
        self.sent[stamp] = self.pose
        self.pose_pub.publish(pose_stamped(self.pose, stamp))
        self.delta_pub.publish(joint_state(('delta',), [self.delta], [0.0], stamp))


@pytest.fixture(scope='module')
def rig(ros_context, process_group):
    """Start kinematics and the mock driver; yield (session, feeder, diagnostics list)."""
    from diagnostic_msgs.msg import DiagnosticArray
    start, _ = _start_pose()
    g = process_group
    g.start('mock_driver', {'initial_pose': list(start), 'rate_hz': 200.0})
    g.start('kinematics', {'det_hard': DET_HARD})
    session = make_session(ros_context, g, name='bad_input_monitor', record_measured=False,
                           record_commands=True)
    diags = []
    session.mon.create_subscription(
        DiagnosticArray, '/diagnostics',
        lambda m: diags.extend((s.name, s.level, s.message) for s in m.status
                               if s.name == 'kinematics'), 100)
    feeder = Feeder(session.mon, start)
    session.mon.recording = True
    try:
        session.spin_until(lambda: len(session.mon.rec.commands) >= 20, 30.0,
                           'actuator setpoints from the valid stream')
        yield session, feeder, diags
    finally:
        close_session(session)


def _publish_pose(feeder, pose, stamp=None, frame='base', z=0.0, quat=None):
    from rrr_redundancy.runtime.messages import pose_stamped
    msg = pose_stamped((0.0, 0.0, 0.0), feeder.node.get_clock().now().nanoseconds
                       if stamp is None else stamp)
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y = pose[0], pose[1]
    msg.pose.position.z = z
    if quat is None:
        msg.pose.orientation.z, msg.pose.orientation.w = math.sin(pose[2] / 2), \
            math.cos(pose[2] / 2)
    else:
        (msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z,
         msg.pose.orientation.w) = quat
    feeder.pose_pub.publish(msg)


def _publish_delta(feeder, value, name='delta'):
    from rrr_redundancy.runtime.messages import joint_state
    feeder.delta_pub.publish(joint_state((name,), [value], [0.0], feeder.last_stamp))


def _expect_error(session, diags, words, inject):
    """Inject, then wait for a kinematics ERROR naming ``words`` and for the stream to go on."""
    n_diag, n_cmd = len(diags), len(session.mon.rec.commands)
    t0 = session.mon.get_clock().now().nanoseconds
    inject()
    session.spin_until(lambda: any(level == ERROR and all(w in msg for w in words)
                                   for _, level, msg in diags[n_diag:]), 5.0,
                       f'an ERROR naming {words}')
    session.spin_until(lambda: any(c[0] > t0 + 50_000_000
                                   for c in session.mon.rec.commands[n_cmd:]), 5.0,
                       'valid setpoints after the bad one')
    session.check()


CASES = {
    'nan_pose': (['non-finite'], lambda f, m: _publish_pose(f, (math.nan, 0.3, 0.0))),
    'inf_orientation': (['non-finite'], lambda f, m: _publish_pose(
        f, (0.5, 0.3, 0.0), quat=(0.0, 0.0, math.inf, 1.0))),
    'outside_workspace': (['unreachable'], lambda f, m: _publish_pose(f, (1.6, 0.3, 0.0))),
    'near_type_2': (['det A', 'hard limit'], lambda f, m: _publish_pose(f, _near_singular(m))),
    'jump': (['step of actuator'], lambda f, m: _publish_pose(f, _start_pose()[1])),
    'wrong_frame': (["frame_id 'map'"], lambda f, m: _publish_pose(f, f.pose, frame='map')),
    'not_planar': (['planar'], lambda f, m: _publish_pose(f, f.pose, z=0.05)),
    'tilted': (['rotation about z'], lambda f, m: _publish_pose(
        f, f.pose, quat=(0.1, 0.0, 0.0, math.sqrt(0.99)))),
    'stale_stamp': (['not newer'], lambda f, m: _publish_pose(
        f, f.pose, stamp=f.last_stamp - 5_000_000)),
    'future_stamp': (['from now'], lambda f, m: _publish_pose(
        f, f.pose, stamp=f.node.get_clock().now().nanoseconds + 2_000_000_000)),
    'delta_outside_stroke': (['/delta_setpoint', 'outside the stroke'],
                             lambda f, m: _publish_delta(f, 1.0)),
    'delta_nan': (['/delta_setpoint', 'non-finite'], lambda f, m: _publish_delta(f, math.nan)),
    'delta_unnamed': (['without "delta"'], lambda f, m: _publish_delta(f, 0.0, 'theta_1')),
}


@pytest.mark.parametrize('case', list(CASES))
def test_bad_input_is_refused_with_a_reason(rig, case):
    session, feeder, diags = rig
    words, inject = CASES[case]
    mech = _mechanism()
    _expect_error(session, diags, words, lambda: inject(feeder, mech))


def test_nothing_unsafe_was_commanded(rig):
    """After all the cases: every actuator setpoint passes the audit; kinematics is alive."""
    from rrr_redundancy.runtime.audit import audit_commands
    session, feeder, _ = rig
    session.spin_for(0.3)
    cmds = list(session.mon.rec.commands)
    assert len(cmds) > 100
    mech = _mechanism()
    bad = audit_commands(cmds, mech, DET_HARD, [(-2 * math.pi, 2 * math.pi)] * 3, V_MAX,
                         5e-3, 0.1, poses=feeder.sent)
    assert bad == []
    # every command is the valid pose (none of the injected ones got through)
    assert all(c[0] in feeder.sent for c in cmds)
    session.check()
