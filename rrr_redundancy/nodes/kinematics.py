"""
kinematics: inverse kinematics of every pose setpoint with the current delta setpoint.

Subscribes /ee_pose_setpoint and /delta_setpoint; publishes /actuator_setpoints (JointState
theta_1, theta_2, theta_3, delta) after the checks of
:class:`rrr_redundancy.runtime.gates.IkGate`. A refused setpoint publishes nothing (the
driver holds the last safe one) and is reported on /diagnostics.

Exactly one actuator setpoint per pose setpoint, with its stamp, in stamp order: while the
manager streams delta (every tick), a pose setpoint waits for the delta setpoint of its
stamp; otherwise it goes with the latest delta (:class:`rrr_redundancy.runtime.pairing.
SetpointPairing`); after a lag of the manager, delta catches up along the manager's own
delta setpoints within the delta velocity limit, from the last setpoint published
(``delta_behind_*`` on /diagnostics). A delta
setpoint alone publishes nothing: without pose setpoints (the planner is gone) the driver
keeps the last setpoint and nothing is extrapolated.
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from .common import finite_list, ParamNode, run, STREAM_QOS
from ..config import config_file
from ..mechanism import Mechanism
from ..runtime.gates import IkGate, JOINT_NAMES, Watchdog
from ..runtime.messages import joint_state, joint_values, planar_checked, to_ns
from ..runtime.pairing import SetpointPairing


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
        max_dt = self.param('max_step_dt', 0.1, 'cap (s) on the stamp difference in the step '
                            'check: after a gap a far setpoint is refused, not allowed by the '
                            'gap (the pose stream must be faster than 1 / max_step_dt)',
                            1e-3, 10.0)
        self.max_age = self.param('max_stamp_age', 0.5, 'refuse a pose setpoint stamped more '
                                  'than this (s) in the past or in the future', 1e-3, 60.0)
        # the backstops: the manager (state_timeout 0.5 s) and the planner (manager_timeout
        # 0.5 s) hold the motion smoothly (0.2 s ramp) before these trip
        self.state_dog = Watchdog(self.param(
            'state_timeout', 1.0, 'hold (refuse every setpoint) when /joint_states is silent '
            'this long (s)', 1e-3, 60.0))
        self.delta_dog = Watchdog(self.param(
            'delta_timeout', 1.2, 'hold when /delta_setpoint (the redundancy manager, at '
            'least every 0.1 s) is silent this long (s)', 1e-3, 60.0))
        self.pose_dog = Watchdog(0.5)        # reported only: without poses nothing moves
        self.mech = Mechanism.from_yaml(path)
        self.gate = IkGate(self.mech, det_hard, list(zip(lo, hi)), v_max, slack, max_dt)
        self.pub = self.create_publisher(JointState, '/actuator_setpoints', STREAM_QOS)
        self.create_subscription(PoseStamped, '/ee_pose_setpoint', self.on_pose, STREAM_QOS)
        self.create_subscription(JointState, '/delta_setpoint', self.on_delta, STREAM_QOS)
        self.create_subscription(JointState, '/joint_states', self.on_joints, STREAM_QOS)
        self.pairing = SetpointPairing(int(round(self.param(
            'delta_wait', 0.05, 'while the manager streams a moving delta, a pose setpoint '
            'waits up to this long (s) for the delta of its stamp, then goes with the latest',
            0.0, 1.0,
            read_only=True) * 1e9)), max_rate=v_max[3], max_dt=max_dt)
        self.last_error_ns = self.last_log_ns = self.last_refusal_ns = 0
        self.log_refused = 0
        self.received = 0        # pose setpoints
        self.last_pose_stamp = self.last_published_stamp = 0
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
                self.pairing.max_rate = float(p.value[3])
            elif p.name == 'step_slack':
                self.gate.steps.slack = float(p.value)
            elif p.name == 'max_step_dt':
                self.gate.steps.max_dt = self.pairing.max_dt = float(p.value)
            elif p.name == 'max_stamp_age':
                self.max_age = float(p.value)
            elif p.name == 'state_timeout':
                self.state_dog.timeout = float(p.value)
            elif p.name == 'delta_timeout':
                self.delta_dog.timeout = float(p.value)
        return None

    def on_pose(self, msg: PoseStamped):
        """Pair a new pose setpoint with its delta and solve."""
        stamp = to_ns(msg.header.stamp)
        now = self.now_ns()
        self.received += 1
        self.last_pose_stamp = stamp
        if self.pairing.is_stale(stamp):
            self.refuse(f'/ee_pose_setpoint stamp {stamp * 1e-9:.6f} s is not newer than the '
                        f'last one')
            return
        if abs(now - stamp) * 1e-9 > self.max_age:
            self.refuse(f'/ee_pose_setpoint stamp {stamp * 1e-9:.6f} s is '
                        f'{(stamp - now) * 1e-9:+.3f} s from now (max_stamp_age '
                        f'{self.max_age:g} s)')
            return
        pose, why = planar_checked(msg)
        if why:
            self.refuse(f'/ee_pose_setpoint refused: {why}')
            return
        self.pose_dog.feed(now)
        unpaired = self.pairing.without_delta
        self.pairing.on_pose(pose, stamp, lambda pair: self.judge(pair, now))
        if self.pairing.without_delta != unpaired:   # no delta setpoint has come yet
            self.refuse('no /delta_setpoint received yet (the redundancy manager commands '
                        'delta): holding')

    def on_delta(self, msg: JointState):
        """Take a new delta setpoint (solves the pose setpoint waiting for it)."""
        vals = joint_values(msg, ('delta',))
        if vals is None:
            self.refuse(f'/delta_setpoint without "delta": names {list(msg.name)}')
            return
        delta, velocity = vals['delta']
        lo, hi = self.gate.stroke
        if not (math.isfinite(delta) and math.isfinite(velocity) and lo <= delta <= hi):
            self.refuse(f'/delta_setpoint delta = {delta!r} m (velocity {velocity!r} m/s) is '
                        f'non-finite or outside the stroke [{lo}, {hi}] m')
            return
        now = self.now_ns()
        self.delta_dog.feed(now)
        self.pairing.on_delta(delta, velocity, to_ns(msg.header.stamp),
                              lambda pair: self.judge(pair, now))

    def on_joints(self, msg: JointState):
        """Feed the state watchdog (the driver is alive)."""
        self.state_dog.feed(self.now_ns())

    def refuse(self, reason):
        """Count and report a refusal: a log line and ERROR on /diagnostics (throttled)."""
        self.refused += 1
        now = self.now_ns()
        self.last_refusal, self.last_refusal_ns = reason, now
        # throttled whatever the text (values differ every time): a refusal storm must not
        # slow this node down further
        if now - self.last_log_ns >= 200_000_000:
            n, self.log_refused = self.refused - self.log_refused, self.refused
            self.last_log_ns = now
            self.get_logger().error(f'setpoint refused: {reason}' +
                                    (f' ({n} refusals since the last line)' if n > 1 else ''))
        if now - self.last_error_ns >= 100_000_000:
            self.last_error_ns = now
            self.publish_diagnostics(reason)

    def holding(self, now) -> str:
        """Return why every setpoint is refused now (a watchdog), or ''."""
        if self.state_dog.expired(now):
            return f'no /joint_states for {self.state_dog.age(now):.3f} s (state_timeout ' \
                   f'{self.state_dog.timeout:g} s): holding'
        if self.delta_dog.expired(now):
            return f'no /delta_setpoint for {self.delta_dog.age(now):.3f} s (delta_timeout ' \
                   f'{self.delta_dog.timeout:g} s): holding'
        return ''

    def judge(self, pair, now: int) -> bool:
        """Run the gate on a pair (now: ns); publish the actuator setpoint if it passes."""
        why = self.holding(now)
        if why:
            self.refuse(why)
            return False
        res = self.gate.solve(pair.pose, pair.delta, pair.stamp_ns)
        if not res.ok:
            self.refuse(res.reason)
            return False
        self.last = res
        self.min_det = min(self.min_det, abs(res.det_a))
        self.pub.publish(joint_state(JOINT_NAMES, [*res.theta, pair.delta],
                                     [0.0, 0.0, 0.0, pair.delta_velocity], pair.stamp_ns))
        self.published += 1
        self.last_published_stamp = pair.stamp_ns
        return True

    def publish_diagnostics(self, error=None):
        """Publish gamma, |det A|, the predicted errors of the last setpoint, the counters."""
        r = self.last
        now = self.now_ns()
        why = error or self.holding(now) or (
            f'no /ee_pose_setpoint for {self.pose_dog.age(now):.3f} s: the last setpoint is '
            f'kept' if self.published and self.pose_dog.expired(now) else '') or (
            self.last_refusal if now - self.last_refusal_ns < 1_100_000_000 else '')
        if why:
            level, message = DiagnosticStatus.ERROR[0], why
        elif self.last_refusal:
            level, message = DiagnosticStatus.WARN[0], f'last refusal: {self.last_refusal}'
        else:
            level, message = DiagnosticStatus.OK[0], 'ok'
        self.publish_status(level, message, {
            'pose_setpoints': self.received, 'last_pose_stamp_ns': self.last_pose_stamp,
            'published': self.published, 'last_published_stamp_ns': self.last_published_stamp,
            'refused': self.refused,
            'last_refusal': self.last_refusal,
            'delta_behind_m': self.pairing.behind,
            'delta_behind_setpoints': self.pairing.behind_pairs,
            'delta_dropped_setpoints': self.pairing.dropped,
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
