"""
hardware_interface: the safety gate between /actuator_trajectory and ros2_control on the bed.

A managed (lifecycle) node. Subscribes /actuator_trajectory (trajectory_msgs/JointTrajectory
from kinematics, raw) and /joint_states (joint_state_broadcaster, by the hardware's joint
names). Each trajectory accepted by
:class:`rrr_redundancy.runtime.hardware_gate.HardwareGate` goes to the controller
``controller``:

* ``controller_type: joint_trajectory_controller`` (default): forwarded as it is, with the
  hardware's joint names, to ``/<controller>/joint_trajectory``; the JTC interpolates it;
* ``controller_type: forward_command_controller``: the trajectories in effect are sampled
  here at ``rate_hz`` and each sample goes to ``/<controller>/commands``
  (std_msgs/Float64MultiArray, in the order of ``joints``).

Its lifecycle (``ros2 lifecycle set /hardware_interface <transition>``):

* **configure** checks the parameters and the joint map (``joints`` and
  ``trajectory_names``: each of the suite's four actuators once; limits ordered) and
  creates the subscriptions, the publisher and the timers;
* **activate** needs fresh joint states and a subscriber on the controller's command topic
  (the controller is active); the first trajectory then has to start at the measured
  positions (``max_start_error``). Activate before the first start: what kinematics sends
  meanwhile is refused here, and the suite does not learn that the controller holds
  elsewhere (docs/reliability.md, known limits);
* **deactivate** stops forwarding, after a smooth stop of what was sent (a hold);
* **cleanup** and **shutdown** remove everything configure made.

Only while active does anything reach the controller. The gate checks limits, the start,
the joins and the age of a trajectory (``max_command_age``); its state watchdog stops what
was sent and deactivates the node (activate again to go on); a trajectory that runs out in
motion is stopped smoothly. Exactly one node may publish /actuator_trajectory
(:class:`rrr_redundancy.runtime.publishers.SinglePublisher`, read from the ROS graph every
0.2 s while active): a second one is a fault that stops and deactivates the same way, and
activate is refused while it is there. The watchdog and its timer run on the steady
clock, and each tick compares ROS time with it
(:class:`rrr_redundancy.runtime.clock_guard.ClockGuard`): a jump or a standstill of ROS
time is a fault that stops and deactivates the same way (activate is refused until ROS time
runs with the steady clock again). Each /actuator_trajectory and /joint_states is first
judged by its size and its rate, unread
(:class:`rrr_redundancy.runtime.input_guard.InputGuard`): one too large is refused; an
/actuator_trajectory faster than ``max_trajectory_rate_hz`` (a flood) is a fault that
stops and deactivates the same way (activate is refused until a window passed without
excess); a /joint_states faster than ``max_state_rate_hz`` is not read. Reports on
/diagnostics.
"""

from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
from rclpy.duration import Duration
from rclpy.lifecycle import TransitionCallbackReturn
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from .common import finite_list, ManagedParamNode, run, STREAM_QOS, TRAJECTORY_QOS
from ..runtime.clock_guard import ClockGuard
from ..runtime.hardware_gate import HardwareGate
from ..runtime.joint_map import check_joint_names, JointReader
from ..runtime.jtc import TrajectoryArrays
from ..runtime.messages import as_arrays, joint_state_of, trajectory_bytes
from ..runtime.publishers import SinglePublisher
from ..runtime.trajectory_gate import JOINT_NAMES

CONTROLLER_TYPES = ('joint_trajectory_controller', 'forward_command_controller')
#: while active, the publishers of /actuator_trajectory are read from the graph every this
#: many watchdog ticks (10 ms each)
PUBLISHERS_PERIOD_TICKS = 20


class HardwareInterface(ManagedParamNode):
    """Gate actuator trajectories and hand them to a JTC or a forward_command_controller."""

    def __init__(self, **kwargs):
        super().__init__('hardware_interface', **kwargs)
        self.kind = self.param('controller_type', CONTROLLER_TYPES[0], 'the controller: '
                               + ' or '.join(CONTROLLER_TYPES), read_only=True,
                               validator=lambda v: None if v in CONTROLLER_TYPES else
                               f'must be one of {list(CONTROLLER_TYPES)}')
        controller = self.param('controller', '', 'name of the controller ("" = '
                                'joint_trajectory_controller or forward_position_controller)',
                                read_only=True) or (
            'joint_trajectory_controller' if self.kind == CONTROLLER_TYPES[0]
            else 'forward_position_controller')
        self.joints = list(self.param('joints', list(JOINT_NAMES), 'hardware joint names, in '
                                      "the controller's order", read_only=True,
                                      validator=check_joint_names))
        self.sources = list(self.param('trajectory_names', list(JOINT_NAMES), 'the '
                                       '/actuator_trajectory name of each of joints (same '
                                       'order)', read_only=True, validator=check_joint_names))
        lower = self.param('lower', [-2 * math.pi] * 3 + [-0.5], 'position limits, lower',
                           validator=finite_list(4), read_only=True)
        upper = self.param('upper', [2 * math.pi] * 3 + [0.5], 'position limits, upper',
                           validator=finite_list(4), read_only=True)
        v_max = self.param('v_max', [20.0, 20.0, 20.0, 3.0], 'velocity limits (rad/s, m/s)',
                           validator=finite_list(4), read_only=True)
        start_err = self.param('max_start_error', [0.02, 0.02, 0.02, 0.002], 'first '
                               'trajectory after enabling: largest distance of its first '
                               'point from the measured positions', validator=finite_list(4),
                               read_only=True)
        state_to = self.param('state_timeout', 0.1, 'state watchdog (s)', 0.001, 10.0,
                              read_only=True)
        margin = self.param('starvation_margin', 0.02, 'stop smoothly when the trajectory in '
                            'effect ends within this (s) in motion (kinematics keeps at least '
                            'its min_lead_time ahead)', 0.001, 1.0, read_only=True)
        max_age = self.param('max_command_age', 0.05, 'refuse a trajectory whose first point '
                             'is this far in the past at its arrival (s; kinematics sends '
                             'them at least its min_lead_time ahead)', 0.001, 1.0,
                             read_only=True)
        self.clock_guard = ClockGuard(self.param(
            'clock_tolerance', 0.1, 'ROS time must advance as the steady clock does over each '
            'watchdog tick (10 ms) within this (s), and never stand still longer: else a '
            'fault that stops and deactivates', 0.01, 10.0, read_only=True))
        rate = self.param('rate_hz', 1000.0, 'forward_command_controller: command rate (Hz)',
                          1.0, 10000.0, read_only=True)
        self.traj_guard, self.state_guard = self.input_guards(
            '/actuator_trajectory', 'a fault that stops and deactivates; activate is refused '
            'while it lasts')
        self.controller, self.rate = controller, rate
        self.limits = (lower, upper, v_max, start_err, state_to, margin, max_age)
        self.gate = None                   # from configure on
        self.pub = None
        self.made = []                     # what configure created, for cleanup
        self.ready = True

    # ------------------------------------------------------------------ lifecycle

    def configuration_error(self):
        """Return why the parameters do not make a joint map and a gate, or None."""
        lower, upper, v_max, start_err, _, _, _ = self.limits
        if sorted(self.sources) != sorted(JOINT_NAMES):
            return (f'trajectory_names {self.sources} must name each of '
                    f'{list(JOINT_NAMES)} once')
        for name, lo, hi in zip(self.joints, lower, upper):
            if not lo < hi:
                return f'joint {name}: lower {lo:g} is not below upper {hi:g}'
        for what, vals in (('v_max', v_max), ('max_start_error', start_err)):
            if min(vals) <= 0.0:
                return f'{what} {list(vals)} must be positive'
        return None

    def on_configure(self, state):
        """Check the parameters and the joint map; create the topics and the timers."""
        why = self.configuration_error()
        if why:
            self.get_logger().error(f'configure refused: {why}')
            return TransitionCallbackReturn.FAILURE
        lower, upper, v_max, start_err, state_to, margin, max_age = self.limits
        self.reader = JointReader(self.joints)
        # everything here is in the order of ``joints`` (trajectory_names[i] is joints[i])
        self.gate = HardwareGate(lower, upper, v_max, state_to, start_err,
                                 starvation_margin=margin, names=self.joints,
                                 max_age=max_age)
        made = self.made
        if self.kind == CONTROLLER_TYPES[0]:
            self.pub = self.create_publisher(JointTrajectory,
                                             f'{self.controller}/joint_trajectory',
                                             TRAJECTORY_QOS)
        else:
            self.pub = self.create_publisher(Float64MultiArray,
                                             f'{self.controller}/commands', 10)
            made.append(self.create_timer(1.0 / self.rate, self.on_command_tick))
        made.append(self.pub)
        sub = self.create_subscription(JointTrajectory, 'actuator_trajectory',
                                       self.on_trajectory, TRAJECTORY_QOS, raw=True)
        made.append(sub)
        self.traj_publishers = SinglePublisher(sub.topic_name)
        self.ticks = 0
        made.append(self.create_subscription(JointState, 'joint_states', self.on_state,
                                             STREAM_QOS, raw=True))
        made.append(self.create_steady_timer(0.01, self.on_watchdog))
        made.append(self.create_steady_timer(1.0, self.publish_diagnostics))
        self.get_logger().info(f'configured: {self.kind} {self.controller}, joints '
                               f'{self.joints} <- {self.sources}')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        """Forward from now on: needs fresh joint states and the controller's subscriber."""
        if self.pub.get_subscription_count() == 0:
            self.get_logger().error(f'activate refused: nothing subscribes to '
                                    f'{self.pub.topic_name} (is the controller active?)')
            return TransitionCallbackReturn.FAILURE
        why = self.publishers_fault() or self.clock_guard.why or \
            self.traj_guard.flooding(self.steady_ns())
        ok, text = self.gate.enable(True, self.steady_ns()) if not why else \
            (False, f'refused: {why}')
        if not ok:
            self.get_logger().error(f'activate {text}')
            return TransitionCallbackReturn.FAILURE
        self.get_logger().info('activated: forwarding to the controller')
        self.publish_diagnostics()
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state):
        """Stop forwarding, with a smooth stop of what was sent (a hold)."""
        if self.gate.enabled:
            self.stop(self.gate.stop_now(self.now_ns()), 'deactivated')
        self.gate.enable(False, self.now_ns())
        self.publish_diagnostics()
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state):
        """Remove what configure made."""
        self._unmake()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        """Stop what was sent if forwarding, and remove what configure made."""
        if self.gate is not None and self.gate.enabled:
            self.stop(self.gate.stop_now(self.now_ns()), 'shutdown')
            self.finish_stop()
        self._unmake()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        """After a transition raised: stop what was sent, remove everything, unconfigured."""
        self.get_logger().error('a lifecycle transition failed: stopping and cleaning up')
        if self.gate is not None and self.gate.enabled:
            self.stop(self.gate.stop_now(self.now_ns()), 'error')
            self.finish_stop()
        self._unmake()
        return TransitionCallbackReturn.SUCCESS

    def finish_stop(self, timeout: float = 1.0):
        """
        Before the node goes away: see that the stop reaches the controller.

        A JTC has it as one trajectory once acknowledged; a forward_command_controller is
        fed its samples here, at ``rate_hz``, until the stop ends (at most ``timeout``).
        """
        if self.kind == CONTROLLER_TYPES[0]:
            self.pub.wait_for_all_acked(Duration(seconds=timeout))
            return
        end = self.gate.effect.end_ns()
        deadline = time.monotonic() + timeout
        while end is not None and self.now_ns() <= end and time.monotonic() < deadline:
            self.on_command_tick()
            time.sleep(1.0 / self.rate)

    def _unmake(self):
        for entity in self.made:
            kind = type(entity).__name__
            if kind == 'Timer':
                self.destroy_timer(entity)
            elif kind == 'Subscription':
                self.destroy_subscription(entity)
            else:
                self.destroy_publisher(entity)
        self.made, self.pub, self.gate = [], None, None

    def publishers_fault(self) -> str:
        """Return why the publishers of /actuator_trajectory are a fault now, or ''."""
        return self.traj_publishers.check(self.publishers_of(self.traj_publishers.topic),
                                          self.steady_ns())

    def on_state(self, msg: bytes):
        """Take the measured positions (by hardware joint name) from the JointState's bytes."""
        now = self.now_ns()
        try:
            why = self.state_guard.admit(len(msg), self.steady_ns())
            if why:                        # (unread: too large, or a flood)
                raise ValueError(why)
            r = self.reader.read(joint_state_of(msg), now)
        except ValueError as exc:          # a joint missing, or a position not finite
            self.get_logger().error(f'/joint_states refused: {exc}', throttle_duration_sec=1.0)
            return
        self.gate.on_state(r.position.tolist(), self.steady_ns())   # (its watchdog's time)

    def on_trajectory(self, msg: bytes):
        """Gate one trajectory; forward it to a JTC."""
        now = self.now_ns()
        guard = self.traj_guard.admit(len(msg), self.steady_ns())
        if guard and self.traj_guard.last_kind == 'rate' and self.gate.enabled:   # a flood
            self.gate.fail(f'a flood: {guard}')
            self.fault_and_deactivate(self.gate.fault, now)
        try:
            if guard:                           # (unread: too large, or a flood)
                raise ValueError(guard)
            traj = as_arrays(msg)
            missing = [n for n in self.sources if n not in traj.joint_names]
            if missing:
                raise ValueError(f'joint_names {list(traj.joint_names)} lack {missing}')
            cols = [list(traj.joint_names).index(n) for n in self.sources]
        except ValueError as exc:
            ok, why = self.gate._refuse(f'/actuator_trajectory refused: {exc}')
        else:
            def pick(a):
                return None if a is None else a[:, cols]
            traj = TrajectoryArrays(self.joints, traj.stamp_ns, traj.time_from_start_ns,
                                    pick(traj.positions), pick(traj.velocities),
                                    pick(traj.accelerations))
            ok, why = self.gate.check(traj, now)
        if not ok:
            if self.gate.enabled:
                self.get_logger().warning(f'trajectory refused: {why}',
                                          throttle_duration_sec=1.0)
            return
        if self.kind == CONTROLLER_TYPES[0]:
            self.forward((traj.stamp_ns or now) + traj.time_from_start_ns, traj.positions,
                         traj.velocities, traj.accelerations)

    def forward(self, t_ns, q, v=None, a=None):
        """Send samples (joints order) to the JTC."""
        self.pub.publish(trajectory_bytes(self.joints, t_ns, q, v, a))

    def on_command_tick(self):
        """forward_command_controller: the sample in effect now."""
        q = self.gate.command_at(self.now_ns())
        if q is not None:
            self.pub.publish(Float64MultiArray(data=[float(v) for v in q]))

    def on_watchdog(self):
        """
        Check the clock, the state watchdog and the publishers; stop a starved trajectory.

        On the steady clock. A jump of ROS time moves the trajectories in effect with it
        (the controller's clock jumped alike), so that the stop starts where the joints are.
        """
        now = self.now_ns()
        fault = None
        clock = self.clock_guard.check(self.steady_ns(), now)
        if clock and self.gate.enabled:
            self.gate.shift(self.clock_guard.jump_on_grid())
            fault = f'a fault of the clock: {clock}'
            self.gate.fail(fault)
        fault = fault or self.gate.check_watchdogs(self.steady_ns())
        self.ticks += 1
        if not fault and self.gate.enabled and self.ticks % PUBLISHERS_PERIOD_TICKS == 0:
            fault = self.publishers_fault()
            if fault:
                self.gate.fail(fault)
        if fault:
            self.fault_and_deactivate(fault, now)
        stop = self.gate.starving(now)
        if stop is not None:
            self.stop(stop, 'the trajectory in effect ran out in motion')

    def fault_and_deactivate(self, fault: str, now: int):
        """After the gate's ``fault`` (latched): stop what was sent, deactivate, report."""
        self.get_logger().error(f'{fault}: deactivating')
        self.stop(self.gate.stop_now(now), fault)
        self.trigger_deactivate()           # activate again to go on
        self.publish_diagnostics()

    def stop(self, stop, why: str):
        """Send a smooth stop to the JTC (a forward_command_controller samples it here)."""
        if stop is None:
            return
        if self.kind == CONTROLLER_TYPES[0]:
            self.forward(*stop)
        self.get_logger().error(f'{why}: smooth stop')

    def publish_diagnostics(self):
        """Publish the gate's state."""
        g = self.gate
        level = DiagnosticStatus.ERROR[0] if g.fault else DiagnosticStatus.OK[0]
        now = self.now_ns()
        end = g.effect.end_ns()
        self.publish_status(level, g.fault or ('active' if g.enabled else 'inactive'), {
            'enabled': g.enabled, 'fault': g.fault or '', 'controller_type': self.kind,
            'forwarded': g.forwarded, 'refused': g.refused, 'last_refusal': g.last_refusal,
            'stops': g.stops, 'state_age_s': g.state_wd.age(self.steady_ns()),
            'refused_unread': f'{self.traj_guard.summary()} {self.state_guard.summary()}',
            'trajectory_publisher': self.traj_publishers.owner or '',
            'trajectory_publisher_duplicates': self.traj_publishers.duplicates,
            'trajectory_left_s': (end - now) * 1e-9 if end is not None else math.nan,
            'in_effect': bool(end is not None and end > now and
                              np.isfinite(g.effect.values).all())})


def main(args=None):
    """Run the hardware_interface node."""
    return run(HardwareInterface, args)


if __name__ == '__main__':
    raise SystemExit(main())
