"""
kinematics: inverse kinematics of every pose setpoint with the current delta setpoint.

Subscribes /ee_pose_setpoint and /delta_setpoint; publishes /actuator_setpoints (JointState
theta_1, theta_2, theta_3, delta) after the checks of
:class:`rrr_redundancy.runtime.gates.IkGate`. A refused setpoint publishes nothing (the
driver holds the last safe one) and is reported on /diagnostics.

Which input publishes (at most two setpoints per planner tick): while the pose moves, every
pose setpoint (with the latest delta), and a delta setpoint stamped exactly like the latest
pose setpoint (the manager's delta for that tick, in continuous strategies). While the pose
is held (two equal pose setpoints in a row, e.g. a reconfiguration), every delta setpoint
(with its own stamp: the delta is what moves), and a pose setpoint only as a keep-alive when
no delta setpoint came for 50 ms; a delta setpoint that arrives before the pose setpoint of
its stamp waits for it (so a command never carries a held pose under a newer pose's stamp).
Stamps never decrease (the larger of the input stamp and the last one).
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from .common import finite_list, ParamNode, run, STREAM_QOS
from ..config import config_file
from ..mechanism import Mechanism
from ..runtime.gates import IkGate, JOINT_NAMES
from ..runtime.messages import joint_state, joint_values, planar, to_ns

HELD_KEEPALIVE_NS = 50_000_000


class Kinematics(ParamNode):
    """Pose setpoint + delta setpoint -> actuator setpoints, with a safety gate."""

    def __init__(self, **kwargs):
        super().__init__('kinematics', **kwargs)
        path = self.param('mechanism_file', '', 'mechanism YAML ("" = the installed '
                          'config/mechanism.yaml)', read_only=True) or \
            config_file('mechanism.yaml')
        det_hard = self.param('det_hard', 2e-3, 'hard lower limit of |det A| (the '
                              'strategies plan at >= 0.005)', 0.0, 1.0)
        lo = self.param('theta_min', [-2 * math.pi] * 3, 'lower limits of theta_1..3 (rad)',
                        validator=finite_list(3))
        hi = self.param('theta_max', [2 * math.pi] * 3, 'upper limits of theta_1..3 (rad)',
                        validator=finite_list(3))
        v_max = self.param('v_max', [20.0, 20.0, 20.0, 3.0], 'velocity limits of theta_1..3 '
                           '(rad/s) and delta (m/s)', validator=finite_list(4))
        slack = self.param('step_slack', 5e-3, 'time (s) added to the stamp difference in '
                           'the step check (stream jitter)', 0.0, 1.0)
        self.mech = Mechanism.from_yaml(path)
        self.gate = IkGate(self.mech, det_hard, list(zip(lo, hi)), v_max, slack)
        self.pub = self.create_publisher(JointState, '/actuator_setpoints', STREAM_QOS)
        self.create_subscription(PoseStamped, '/ee_pose_setpoint', self.on_pose, STREAM_QOS)
        self.create_subscription(JointState, '/delta_setpoint', self.on_delta, STREAM_QOS)
        self.pose = None
        self.pose_stamp = None
        self.pose_held = False
        self.delta_stamp = 0
        self.stamp = 0
        self.delta = None
        self.published_delta = None
        self.delta_vel = 0.0
        self.published = 0
        self.refused = 0
        self.last_refusal = ''
        self.last = None
        self.min_det = math.inf
        self.create_timer(1.0, self.publish_diagnostics)
        self.ready = True

    def apply_parameters(self, params):
        """Apply new limits at run time."""
        for p in params:
            if p.name == 'det_hard':
                self.gate.det_hard = float(p.value)
            elif p.name == 'theta_min':
                self.gate.theta_limits[:, 0] = p.value
            elif p.name == 'theta_max':
                self.gate.theta_limits[:, 1] = p.value
            elif p.name == 'v_max':
                self.gate.steps.v_max[:] = p.value
            elif p.name == 'step_slack':
                self.gate.steps.slack = float(p.value)
        return None

    def on_pose(self, msg: PoseStamped):
        """Solve for a new pose setpoint."""
        pose = planar(msg.pose)
        self.pose_held = pose == self.pose
        self.pose = pose
        self.pose_stamp = to_ns(msg.header.stamp)
        if self.pose_held and self.pose_stamp - self.delta_stamp < HELD_KEEPALIVE_NS and \
                self.delta_stamp != self.pose_stamp:
            return                  # held pose: the delta stream drives (keep-alive if silent)
        self.solve(self.pose_stamp)

    def on_delta(self, msg: JointState):
        """Take a new delta setpoint."""
        vals = joint_values(msg, ('delta',))
        if vals is None:
            self.refuse(f'/delta_setpoint without "delta": names {list(msg.name)}')
            return
        self.delta, self.delta_vel = vals['delta']
        self.delta_stamp = to_ns(msg.header.stamp)
        if self.pose is None:
            return
        if self.pose_held and self.delta_stamp <= self.pose_stamp:
            self.solve(self.delta_stamp)
        elif self.delta_stamp == self.pose_stamp:
            self.solve(self.pose_stamp)
        # else: the delta of a pose setpoint not received yet; on_pose publishes it with that
        # pose (never the held pose under a newer pose's stamp)

    def refuse(self, reason):
        """Count and report a refusal (throttled log)."""
        self.refused += 1
        if reason != self.last_refusal:
            self.get_logger().warning(f'setpoint refused: {reason}')
        self.last_refusal = reason

    def solve(self, stamp):
        """Run the gate and publish the actuator setpoint with this stamp."""
        if self.pose is None or self.delta is None:
            return
        stamp = max(stamp, self.stamp)
        res = self.gate.solve(self.pose, self.delta, stamp)
        if not res.ok:
            self.refuse(res.reason)
            return
        self.last = res
        self.min_det = min(self.min_det, abs(res.det_a))
        self.pub.publish(joint_state(JOINT_NAMES, [*res.theta, self.delta],
                                     [0.0, 0.0, 0.0, self.delta_vel], stamp))
        self.stamp = stamp
        self.published_delta = self.delta
        self.published += 1

    def publish_diagnostics(self):
        """Publish gamma, |det A|, the predicted errors of the last setpoint, the counters."""
        r = self.last
        level = DiagnosticStatus.OK[0] if not self.last_refusal else DiagnosticStatus.WARN[0]
        self.publish_status(level, self.last_refusal or 'ok', {
            'published': self.published, 'refused': self.refused,
            'last_refusal': self.last_refusal,
            'abs_det_a': abs(r.det_a) if r else math.nan,
            'min_abs_det_a': self.min_det,
            'gamma_m': r.gamma if r else math.nan,
            'predicted_dxy_m': r.dxy if r else math.nan,
            'predicted_dphi_rad': r.dphi if r else math.nan,
            'det_hard': self.gate.det_hard})


def main(args=None):
    """Run the kinematics node."""
    return run(Kinematics, args)


if __name__ == '__main__':
    raise SystemExit(main())
