"""
kinematics: inverse kinematics of every task trajectory, checked sample by sample.

Subscribes /joint_states (its watchdog) and, from the first one on, /task_trajectory
(trajectory_msgs/JointTrajectory ``x, y, phi, delta`` from the redundancy manager, which
starts a run only once kinematics subscribes); publishes /actuator_trajectory
(JointTrajectory ``theta_1..3, delta``: positions, velocities and accelerations on the same
times) after the checks of :class:`rrr_redundancy.runtime.trajectory_gate.TrajectoryGate`,
/actuator_setpoints (JointState, the setpoint in effect at ``monitor_rate_hz``, for people
and tests), ~/commanded_end (JointState, transient local: the last point of what it sent,
stamped with its time, where the controller holds once that runs out; the manager's
approach moves start there; before anything is sent, one without joints: the controller
holds where it measures), ~/fault (String, transient local: why it holds on implausible
feedback, a second publisher, the clock or a flood, '' when it does not) and /diagnostics;
serves ~/reset (Trigger: clear that fault).

A refused trajectory is not published; the trajectory in effect is replaced by a smooth stop
along its own path (``smooth_stop``, over ``stop_ramp_time``) and the refusal is reported.
The same stop replaces the future when /joint_states falls silent (``state_timeout``) or when
the trajectory in effect is about to run out without a successor while still moving
(``starvation_margin``): the actuators never end a trajectory in motion.

Every /joint_states is judged against the command in effect at its stamp
(:class:`rrr_redundancy.runtime.feedback.FeedbackCheck`): a missing joint, a position that is
not finite, a tracking error over ``tracking_tolerance`` or a frozen encoder latch a fault of
the feedback: the same smooth stop, every trajectory refused, the reason on ~/fault (the
manager then faults and holds the planner) and /diagnostics, until ~/reset clears it, which
it does only while the measurements are fresh and track the command in effect.

Exactly one node may publish /task_trajectory
(:class:`rrr_redundancy.runtime.publishers.SinglePublisher`, read from the ROS graph every
``PUBLISHERS_PERIOD_TICKS`` safety periods): a second one latches a fault the same way,
named on ~/fault, and ~/reset clears it once one node is left.

The watchdog ages and the safety timer run on the steady clock, and every tick compares ROS
time with it (:class:`rrr_redundancy.runtime.clock_guard.ClockGuard`): a jump of ROS time
(forward or back, beyond ``clock_tolerance``) or a standstill (a ``/clock`` that stopped) is
a fault of the clock, latched the same way; after a jump the trajectories in effect move
with the clock (the controller's is the same clock), so that the stop starts where the
actuators are. ~/reset clears it once ROS time runs with the steady clock again.

Each message is first judged by its size and rate, before it is read
(:class:`rrr_redundancy.runtime.input_guard.InputGuard`): one over ``max_message_bytes`` is
refused (a /task_trajectory with a smooth stop, a /joint_states as a bad reading); a
/task_trajectory faster than ``max_trajectory_rate_hz`` (a flood) latches a fault of the
input the same way, which ~/reset clears once a window passed without excess; a
/joint_states faster than ``max_state_rate_hz`` is a bad reading, a fault of the feedback
once anything was sent.
"""

from __future__ import annotations

import dataclasses
import math

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from .common import (COMMANDED_END_QOS, FAULT_QOS, finite_list, ParamNode, run, STREAM_QOS,
                     TRAJECTORY_QOS)
from ..config import config_file
from ..mechanism import Mechanism
from ..runtime.clock_guard import ClockGuard
from ..runtime.feedback import FeedbackCheck, FeedbackLimits
from ..runtime.joint_map import check_joint_names, JointReader
from ..runtime.messages import (joint_state_bytes, joint_state_of, trajectory_bytes,
                                trajectory_samples)
from ..runtime.planner import grid_ceil
from ..runtime.publishers import SinglePublisher
from ..runtime.sending import Sender
from ..runtime.trajectory_gate import JOINT_NAMES, smooth_stop, TrajectoryGate
from ..runtime.watchdog import Watchdog

TASK_NAMES = ('x', 'y', 'phi', 'delta')
#: period of the checks that send, stop a starved trajectory and trip the watchdog: twice
#: within the default starvation_margin less the stop's lead_time (80 - 30 ms), so that a
#: stop always starts before the trajectory in effect runs out
SAFETY_PERIOD_NS = 25_000_000
#: the publishers of /task_trajectory are read from the graph every this many safety
#: periods (0.2 s; a graph query costs about 0.1 ms)
PUBLISHERS_PERIOD_TICKS = 8


class Kinematics(ParamNode):
    """Task trajectories -> actuator trajectories, with a safety gate."""

    def __init__(self, **kwargs):
        super().__init__('kinematics', **kwargs)
        path = self.param('mechanism_file', '', 'mechanism YAML ("" = the installed '
                          'config/mechanism.yaml)', read_only=True) or \
            config_file('mechanism.yaml')
        det_hard = self.param('det_hard', 2e-3, 'hard lower limit of |det A| (the '
                              'strategies plan at >= 0.005)', 0.0, 1.0, tighten='up')
        lo = self.param('theta_min', [-2 * math.pi] * 3, 'lower limits of theta_1..3 (rad)',
                        validator=finite_list(3), tighten='up')
        hi = self.param('theta_max', [2 * math.pi] * 3, 'upper limits of theta_1..3 (rad)',
                        validator=finite_list(3), tighten='down')
        v_max = self.param('v_max', [20.0, 20.0, 20.0, 3.0], 'velocity limits of theta_1..3 '
                           '(rad/s) and delta (m/s)', validator=finite_list(4),
                           tighten='down')
        a_max = self.param('a_max', [2000.0, 2000.0, 2000.0, 20.0], 'acceleration limits of '
                           'theta_1..3 (rad/s^2) and delta (m/s^2)', validator=finite_list(4),
                           tighten='down')
        self.lead_ns = int(self.param('lead_time', 0.03, 'a stop replaces the future from '
                                      'this long after now (s)', 1e-3, 1.0,
                                      read_only=True) * 1e9)
        min_lead_ns = int(self.param(
            'min_lead_time', 0.025, 'each trajectory published starts at least this long '
            'after now (s): its transport to the controller, so that it arrives before its '
            'first point', 0.0, 0.1) * 1e9)
        self.stop_ramp = self.param('stop_ramp_time', 0.1, 'ramp (s) of the smooth stop after '
                                    'a refusal or a watchdog', 0.0, 10.0)
        self.margin_ns = int(self.param('starvation_margin', 0.08, 'stop when the trajectory '
                                        'in effect ends within this (s) while moving and no '
                                        f'successor came; checked every '
                                        f'{SAFETY_PERIOD_NS // 1_000_000} ms, so keep it at '
                                        f'least that much longer than lead_time', 1e-3,
                                        1.0, tighten='up') * 1e9)
        self.joints = JointReader(self.param(
            'joint_names', list(JOINT_NAMES), "the test bed's names of theta_1, theta_2, "
            'theta_3, delta (in this order) in /joint_states: only a message with all four '
            'and finite positions feeds the state watchdog; once anything was sent, another '
            'is a fault of the feedback', validator=check_joint_names,
            read_only=True))
        self.state_dog = Watchdog(self.param(
            'state_timeout', 1.0, 'stop (and refuse every trajectory) when /joint_states is '
            'silent this long (s)', 1e-3, 60.0, tighten='down'))
        self.feedback = FeedbackCheck(FeedbackLimits(
            self.param('tracking_tolerance', list(FeedbackLimits.tracking), 'the largest '
                       '|measured - commanded| of theta_1..3 (rad) and delta (m): beyond, a '
                       'fault of the feedback', validator=finite_list(4, positive=True),
                       tighten='down'),
            self.param('frozen_time', FeedbackLimits.frozen_time, 'a reading unchanged this '
                       'long (s) while its command moves is a frozen encoder', 0.01, 10.0,
                       tighten='down'),
            self.param('frozen_motion', list(FeedbackLimits.frozen_motion), 'how far the '
                       'command of theta_1..3 (rad) and delta (m) may move over frozen_time '
                       'under an unchanged reading', validator=finite_list(4, positive=True),
                       tighten='down')))
        self.feedback_fault = ''          # why it holds on implausible feedback (latched)
        self.publisher_fault = ''         # why it holds on a second publisher (latched)
        self.clock_fault = ''             # why it holds on a jump of ROS time (latched)
        self.clock_guard = ClockGuard(self.param(
            'clock_tolerance', 0.1, 'ROS time must advance as the steady clock does over '
            'each safety tick within this (s), and never stand still longer: else a fault '
            'of the clock', 0.01, 10.0, read_only=True))
        self.task_guard, self.state_guard = self.input_guards(
            '/task_trajectory', 'a fault of the input, latched until ~/reset (and /joint_'
            'states beyond its rate a fault of the feedback once anything was sent)')
        self.input_fault = ''             # why it holds on a flood of /task_trajectory
        self.task_publishers = None       # SinglePublisher, with the task subscription
        self.ticks = 0
        self.bad_reading = ''             # why the latest /joint_states was refused
        rate = self.param('monitor_rate_hz', 100.0, '/actuator_setpoints rate (Hz)', 1.0,
                          1000.0, read_only=True)
        self.mech = Mechanism.from_yaml(path)
        self.gate = TrajectoryGate(self.mech, det_hard, list(zip(lo, hi)), v_max, a_max)
        self.sender = Sender(min_lead_ns, SAFETY_PERIOD_NS, a_max=self.gate.a_max)
        self.monitor_period = 1.0 / rate
        self.monitor_timer = None         # only while /actuator_setpoints has a subscriber
        self.traj_pub = self.create_publisher(JointTrajectory, 'actuator_trajectory',
                                              TRAJECTORY_QOS)
        self.pub = self.create_publisher(JointState, 'actuator_setpoints', STREAM_QOS)
        self.end_pub = self.create_publisher(JointState, '~/commanded_end', COMMANDED_END_QOS)
        # nothing sent yet: a manager waits for this topic before it forwards between runs
        self.end_pub.publish(joint_state_bytes((), (), stamp_ns=self.now_ns()))
        self.fault_pub = self.create_publisher(String, '~/fault', FAULT_QOS)
        self.fault_pub.publish(String(data=''))
        self.create_service(Trigger, '~/reset', self.on_reset)
        self.task_sub = None              # from the first /joint_states on (on_joints)
        self.create_subscription(JointState, 'joint_states', self.on_joints, STREAM_QOS,
                                 raw=True)      # (its four positions, for the watchdog)
        self.last_error_ns = self.last_log_ns = self.last_refusal_ns = 0
        self.log_refused = 0
        self.received = self.published = self.refused = self.stops = 0
        self.samples_published = 0
        self.last_refusal = ''
        self.stopped = ''                 # why the trajectory in effect is a stop
        self.last = None
        self.min_det = math.inf
        self.last_monitor = None
        self.create_steady_timer(SAFETY_PERIOD_NS * 1e-9, self.on_timer)   # (steady clock)
        self.retry_timer = self.create_timer(1.0, self.on_retry)      # one-shot, when asked
        self.retry_timer.cancel()
        self.create_steady_timer(1.0, self.publish_diagnostics)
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
                self.gate.v_max[:] = p.value
            elif p.name == 'a_max':
                self.gate.a_max[:] = p.value
            elif p.name == 'min_lead_time':
                self.sender.min_lead_ns = int(float(p.value) * 1e9)
            elif p.name == 'stop_ramp_time':
                self.stop_ramp = float(p.value)
            elif p.name == 'starvation_margin':
                self.margin_ns = int(float(p.value) * 1e9)
            elif p.name == 'state_timeout':
                self.state_dog.timeout = float(p.value)
            elif p.name in ('tracking_tolerance', 'frozen_time', 'frozen_motion'):
                field = 'tracking' if p.name == 'tracking_tolerance' else p.name
                self.feedback = FeedbackCheck(dataclasses.replace(self.feedback.limits,
                                                                  **{field: p.value}))
        return None

    def on_task(self, msg: bytes):
        """Solve and check a task trajectory; publish it, or stop."""
        now = self.now_ns()
        self.received += 1
        why = self.task_guard.admit(len(msg), self.steady_ns())
        if why and self.task_guard.last_kind == 'rate' and not self.input_fault:  # a flood
            self.input_fault = why
            self.latched(now, f'fault of the input: {why}')
        why = why or self.holding(now)
        if not why:
            try:
                t, task = trajectory_samples(msg, TASK_NAMES, now)
            except ValueError as exc:
                why = f'/task_trajectory refused: {exc}'
        if not why:
            keep = t > now
            if t[-1] < now + self.sender.min_lead_ns:
                why = f'/task_trajectory ends at {t[-1] * 1e-9:.3f} s, too soon to be sent'
        if not why:
            # every future sample is checked, the join with the trajectory in effect included
            # (nothing in effect yet: with where the robot is measured)
            held = self.joints.last.position if self.joints.last is not None else None
            res = self.gate.check(t[keep], task[keep, :3], task[keep, 3], held=held)
            if res.ok:
                self.last = res
                self.min_det = min(self.min_det, float(abs(res.det_a).min()))
                self.stopped = ''
                self.send(self.now_ns())     # after the check (ms): from the time it is sent
                return
            why = res.reason
        self.refuse(why)
        self.stop(now, why)

    def send(self, now: int, force: bool = False):
        """
        Send the checked trajectory to the controller when it is due (runtime.sending).

        Nothing is sent while nothing subscribes to /actuator_trajectory (the controller is
        not there, or not matched yet): what is due then is sent when it comes.
        """
        if self.traj_pub.get_subscription_count() == 0:
            self.sender.forget()
            return
        out = self.sender.due(self.gate.published, now, force)
        if out is None:
            retry = self.sender.retry_ns
            if retry is not None and retry > now:      # right after an imminent change
                self.retry_timer.timer_period_ns = retry - now
                self.retry_timer.reset()
            return
        self.traj_pub.publish(trajectory_bytes(JOINT_NAMES, out.t_ns, out.q, out.v, out.a))
        self.end_pub.publish(joint_state_bytes(JOINT_NAMES, out.q[-1], out.v[-1],
                                               int(out.t_ns[-1])))
        self.published += 1
        self.samples_published += len(out.t_ns)

    def stop(self, now: int, why: str):
        """Replace the future in effect by a smooth stop along its path (once per episode)."""
        if self.stopped:
            return
        t0 = grid_ceil(now + self.lead_ns, 1_000_000)
        out = smooth_stop(self.gate.published, t0, self.stop_ramp, a_max=self.gate.a_max)
        self.stopped = why
        if out is None:
            return
        t, q = out
        self.gate.published.add(t, q)
        self.send(now, force=True)
        self.stops += 1
        self.get_logger().error(f'smooth stop over {self.stop_ramp:g} s: {why}')

    def on_joints(self, msg: bytes):
        """
        Feed the state watchdog (the driver is alive; back after silence: resend).

        The first one subscribes /task_trajectory: the manager starts a run only once
        kinematics subscribes, and kinematics refuses every trajectory until it has the
        driver's state. Discovery matches each pair of processes on its own, now and then
        seconds apart; a run started before this pair matched would time out settling.
        """
        now = self.now_ns()
        try:
            why = self.state_guard.admit(len(msg), self.steady_ns())
            if why:                       # (unread: too large, or a flood)
                raise ValueError(why)
            r = self.joints.read(joint_state_of(msg), now)
        except ValueError as exc:         # not a state of these actuators: no watchdog food
            self.bad_reading = f'/joint_states refused: {exc}'
            if self.sender.sent.end_ns() is not None:     # commanding: a fault
                self.feedback_failed(now, self.bad_reading)
            else:                         # (a broadcaster before the hardware's first read)
                self.get_logger().error(self.bad_reading, throttle_duration_sec=1.0)
            return
        self.bad_reading = ''
        steady = self.steady_ns()
        if self.state_dog.expired(steady) and self.state_dog.last is not None:
            self.sender.forget()          # the controller may have restarted: it has nothing
        self.state_dog.feed(steady)
        if not self.feedback_fault:
            cmd = self.sender.sent.at(r.stamp_ns)
            why = self.feedback.check(r.stamp_ns, r.position,
                                      None if cmd is None else cmd[1])
            if why:
                self.feedback_failed(now, why)
        if self.task_sub is None:
            self.task_sub = self.create_subscription(JointTrajectory, 'task_trajectory',
                                                     self.on_task, TRAJECTORY_QOS, raw=True)
            self.task_publishers = SinglePublisher(self.task_sub.topic_name)
            self.get_logger().info('/joint_states received: taking /task_trajectory')

    def feedback_failed(self, now: int, why: str):
        """Latch a fault of the feedback: stop, refuse everything, say why (~/fault)."""
        if self.feedback_fault:
            return
        self.feedback_fault = why
        self.latched(now, f'fault of the feedback: {why}')

    def check_publishers(self, now: int) -> str:
        """Latch a fault on a second publisher of /task_trajectory; return the graph's word."""
        if self.task_publishers is None:
            return ''
        why = self.task_publishers.check(self.publishers_of(self.task_publishers.topic),
                                         self.steady_ns())
        if why and not self.publisher_fault:
            self.publisher_fault = why
            self.latched(now, why)
        return why

    def latched_fault(self) -> str:
        """Return the fault kinematics holds on (latched until ~/reset), or ''."""
        return self.publisher_fault or self.input_fault or self.clock_fault or \
            self.feedback_fault

    def check_clock(self, now: int):
        """
        Latch a fault when ROS time jumped or stood still against the steady clock.

        After a jump, what is in effect (checked, and sent to the controller) moves with the
        clock, as the controller's own trajectory does: the stop starts where the actuators
        are, stamped on the new time.
        """
        why = self.clock_guard.check(self.steady_ns(), now)
        jump = self.clock_guard.jump_on_grid()
        if jump:                          # (latched already or not: the clock moved on)
            self.gate.published.shift(jump)
            self.sender.shift(jump)
            self.feedback.clear()
        if why and not self.clock_fault:
            self.clock_fault = why
            self.latched(now, why)

    def latched(self, now: int, why: str):
        """Publish a fault just latched on ~/fault, stop, report."""
        self.fault_pub.publish(String(data=self.latched_fault()))
        self.get_logger().error(f'{why}; /kinematics/reset clears it')
        self.stop(now, why)
        self.publish_diagnostics()

    def on_reset(self, request, response):
        """
        Clear the fault of the feedback, if the measurements are plausible now.

        A reading that tracks the command in effect clears it. One that does not, of a
        robot at rest after the trajectory in effect ended (what kinematics sent did not
        all reach the actuators: dropped, or stopped by the hardware interface), clears it
        too, and so does one at rest when kinematics forgot what it sent (nothing
        subscribed for a while: a hardware interface stopped beyond the lease): kinematics
        then holds where the robot is measured (sent to the controller, and its commanded
        end), so that what follows starts there.
        """
        now = self.now_ns()
        response.success = False
        r = self.joints.last
        cleared = []
        for kind in ('publisher_fault', 'input_fault', 'clock_fault'):
            if not getattr(self, kind):
                continue
            why = self.check_publishers(now) if kind == 'publisher_fault' \
                else self.task_guard.flooding(self.steady_ns()) if kind == 'input_fault' \
                else self.clock_guard.why
            if why:
                if cleared:               # (what was cleared before it)
                    self.fault_pub.publish(String(data=self.latched_fault()))
                response.message = f'cannot reset: {why}'
                return response
            self.get_logger().info(f'reset: cleared ({getattr(self, kind)})')
            setattr(self, kind, '')
            cleared.append({
                'publisher_fault': f'one publisher on {self.task_publishers.topic} left '
                                   f'({self.task_publishers.owner})',
                'input_fault': f'{self.task_guard.topic} within its rate again',
                'clock_fault': 'ROS time runs with the steady clock again'}[kind])
        if cleared:
            self.fault_pub.publish(String(data=self.latched_fault()))
            if not self.feedback_fault:
                response.success, response.message = True, '; '.join(cleared)
                return response
        flooded = self.state_guard.flooding(self.steady_ns())
        if not self.feedback_fault:
            response.success, response.message = True, 'no fault of the feedback to clear'
        elif flooded:
            response.message = f'cannot reset: {flooded}'
        elif self.bad_reading:
            response.message = f'cannot reset: {self.bad_reading}'
        elif r is None or self.state_dog.expired(self.steady_ns()):
            response.message = f'cannot reset: no /joint_states for ' \
                               f'{self.state_dog.age(self.steady_ns()):.3f} s'
        else:
            cmd = self.sender.sent.at(r.stamp_ns)
            self.feedback.clear()
            why = self.feedback.check(r.stamp_ns, r.position, None if cmd is None else cmd[1])
            self.feedback.clear()
            if (why or cmd is None) and self.at_rest(r, now):   # (None: forgotten)
                self.hold_measured(r, now)
                why = ''
            if why:
                response.message = f'cannot reset: {why}'
            else:
                old, self.feedback_fault = self.feedback_fault, ''
                self.fault_pub.publish(String(data=''))
                self.get_logger().info(f'reset: fault of the feedback cleared ({old})')
                response.success = True
                response.message = f'fault of the feedback cleared ({old})'
        return response

    def at_rest(self, r, now: int) -> bool:
        """Whether reading ``r`` is of a robot at rest and the trajectory in effect ended."""
        lim = self.feedback.limits
        rest = np.asarray(lim.frozen_motion) / lim.frozen_time     # rad/s, m/s
        end = self.gate.published.end_ns()
        return bool(np.all(np.isfinite(r.velocity)) and np.all(np.abs(r.velocity) <= rest)
                    and (end is None or end <= now))

    def hold_measured(self, r, now: int):
        """Hold where reading ``r`` says the robot is: send it, and say it is the commanded end."""
        t0 = grid_ceil(now + self.lead_ns, 1_000_000)
        t = t0 + 1_000_000 * np.arange(101, dtype=np.int64)
        self.gate.published.add(t, np.repeat(np.asarray(r.position)[None, :], len(t), axis=0))
        self.sender.forget()
        self.send(now, force=True)
        # the controller holds there whether or not this went out (the robot stands there
        # at rest, and nothing subscribes yet when a controller just came back): said so
        self.end_pub.publish(joint_state_bytes(JOINT_NAMES, r.position, np.zeros(4),
                                               stamp_ns=int(t[-1])))
        at = [round(float(x), 6) for x in r.position]
        self.get_logger().info(f'reset: the robot at rest at {at}, away from what was sent; '
                               f'it holds there')

    def on_retry(self):
        """Send what waited for an imminent change to pass (the sender's ``retry_ns``)."""
        self.retry_timer.cancel()
        self.send(self.now_ns())

    def on_timer(self):
        """
        Send what is due; stop a trajectory about to run out in motion; watch the stream.

        Every ``SAFETY_PERIOD_NS``. The 100 Hz setpoint stream has a timer of its own that
        exists only while something subscribes: a timer at 100 Hz that does nothing costs a
        process about 2 % of a core here (benchmarks/bench_rclpy.py).
        """
        now = self.now_ns()
        self.check_clock(now)
        self.ticks += 1
        if self.ticks % PUBLISHERS_PERIOD_TICKS == 0:
            self.check_publishers(now)
        why = self.holding(now)
        if why:
            self.stop(now, why)
        self.send(now)
        end = self.gate.published.end_ns()
        if end is not None and not self.stopped and end - now < self.margin_ns:
            tt, qq = self.gate.published.window(end - 2_000_000, end + 1)
            if len(qq) >= 2 and (qq[-1] != qq[-2]).any():
                self.stop(now, f'the trajectory in effect ends in {(end - now) * 1e-9:.3f} s '
                               f'in motion and no successor came')
        watched = self.pub.get_subscription_count() > 0     # a stream for people and tests
        if watched and self.monitor_timer is None:
            self.monitor_timer = self.create_timer(self.monitor_period, self.on_monitor)
        elif not watched and self.monitor_timer is not None:
            self.destroy_timer(self.monitor_timer)
            self.monitor_timer = None

    def on_monitor(self):
        """Publish the setpoint in effect (``monitor_rate_hz``, while watched)."""
        now = self.now_ns()
        cur = self.sender.sent.at(now)
        if cur is not None and cur[0] != self.last_monitor:
            self.last_monitor = cur[0]
            self.pub.publish(joint_state_bytes(JOINT_NAMES, cur[1], stamp_ns=cur[0]))

    def refuse(self, reason):
        """Count and report a refusal: a log line and ERROR on /diagnostics (throttled)."""
        self.refused += 1
        now = self.now_ns()
        self.last_refusal, self.last_refusal_ns = reason, now
        if now - self.last_log_ns >= 200_000_000:
            n, self.log_refused = self.refused - self.log_refused, self.refused
            self.last_log_ns = now
            self.get_logger().error(f'trajectory refused: {reason}' +
                                    (f' ({n} refusals since the last line)' if n > 1 else ''))
        if now - self.last_error_ns >= 100_000_000:
            self.last_error_ns = now
            self.publish_diagnostics(reason)

    def holding(self, now) -> str:
        """Return why every trajectory is refused now (a watchdog, a latched fault), or ''."""
        if self.publisher_fault:
            return f'holding on {self.publisher_fault} (/kinematics/reset clears it)'
        if self.input_fault:
            return f'holding on a fault of the input: {self.input_fault} ' \
                   f'(/kinematics/reset clears it)'
        if self.feedback_fault:
            return f'holding on a fault of the feedback: {self.feedback_fault} ' \
                   f'(/kinematics/reset clears it)'
        if self.clock_fault:
            return f'holding on a fault of the clock: {self.clock_fault} ' \
                   f'(/kinematics/reset clears it)'
        steady = self.steady_ns()
        if self.state_dog.expired(steady):
            return f'no /joint_states for {self.state_dog.age(steady):.3f} s (state_timeout ' \
                   f'{self.state_dog.timeout:g} s): holding'
        return ''

    def publish_diagnostics(self, error=None):
        """Publish gamma, |det A|, the predicted errors of the last trajectory, the counters."""
        r = self.last
        now = self.now_ns()
        why = error or self.holding(now) or self.stopped or (
            self.last_refusal if now - self.last_refusal_ns < 1_100_000_000 else '')
        if why:
            level, message = DiagnosticStatus.ERROR[0], why
        elif self.last_refusal:
            level, message = DiagnosticStatus.WARN[0], f'last refusal: {self.last_refusal}'
        elif self.traj_pub.get_subscription_count() == 0:
            level, message = DiagnosticStatus.WARN[0], \
                'nothing subscribes to /actuator_trajectory: no controller takes the commands'
        else:
            level, message = DiagnosticStatus.OK[0], 'ok'
        self.publish_status(level, message, {
            'trajectories_received': self.received, 'trajectories_published': self.published,
            'actuator_subscribers': self.traj_pub.get_subscription_count(),
            'samples_published': self.samples_published, 'refused': self.refused,
            'last_refusal': self.last_refusal, 'stops': self.stops,
            'abs_det_a': float(abs(r.det_a[0])) if r else math.nan,
            'min_abs_det_a': self.min_det,
            'gamma_m': float(r.gamma.reshape(-1)[0]) if r else math.nan,
            'predicted_dxy_m': float(r.dxy.reshape(-1)[0]) if r else math.nan,
            'predicted_dphi_rad': float(r.dphi.reshape(-1)[0]) if r else math.nan,
            'det_hard': self.gate.det_hard, 'feedback_fault': self.feedback_fault,
            'publisher_fault': self.publisher_fault, 'clock_fault': self.clock_fault,
            'input_fault': self.input_fault,
            'refused_unread': f'{self.task_guard.summary()} {self.state_guard.summary()}',
            'task_publisher': self.task_publishers.owner if self.task_publishers else '',
            'task_publisher_duplicates': (self.task_publishers.duplicates
                                          if self.task_publishers else 0),
            'tracking_worst_ratio': ' '.join(f'{x:.3f}' for x in self.feedback.worst)})


def main(args=None):
    """Run the kinematics node."""
    return run(Kinematics, args)


if __name__ == '__main__':
    raise SystemExit(main())
