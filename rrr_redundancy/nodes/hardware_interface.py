"""
hardware_interface: the safety gate between /actuator_trajectory and ros2_control on the bed.

Subscribes /actuator_trajectory (trajectory_msgs/JointTrajectory from kinematics, raw) and
/joint_states (joint_state_broadcaster, by the hardware's joint names). Each trajectory
accepted by :class:`rrr_redundancy.runtime.hardware_gate.HardwareGate` goes to the
controller ``controller``:

* ``controller_type: joint_trajectory_controller`` (default): forwarded as it is, with the
  hardware's joint names, to ``/<controller>/joint_trajectory``; the JTC interpolates it;
* ``controller_type: forward_command_controller``: the trajectories in effect are sampled
  here at ``rate_hz`` and each sample goes to ``/<controller>/commands``
  (std_msgs/Float64MultiArray, in the order of ``joints``).

The gate forwards nothing until enabled through ~/enable (std_srvs/SetBool), checks
limits, the start and the joins, trips a state watchdog (fault, disabled until enabled
again), and stops smoothly a trajectory that runs out in motion. Reports on /diagnostics.
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory

from .common import finite_list, ParamNode, run, STREAM_QOS, TRAJECTORY_QOS
from ..runtime.hardware_gate import HardwareGate
from ..runtime.jtc import TrajectoryArrays
from ..runtime.messages import as_arrays, joint_state_of, joint_values, trajectory_bytes
from ..runtime.trajectory_gate import JOINT_NAMES

CONTROLLER_TYPES = ('joint_trajectory_controller', 'forward_command_controller')


def _four_names(v):
    return None if len(v) == 4 and len(set(v)) == 4 else f'needs 4 distinct names, got {v}'


class HardwareInterface(ParamNode):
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
                                      validator=_four_names))
        self.sources = list(self.param('trajectory_names', list(JOINT_NAMES), 'the '
                                       '/actuator_trajectory name of each of joints (same '
                                       'order)', read_only=True, validator=_four_names))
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
        rate = self.param('rate_hz', 1000.0, 'forward_command_controller: command rate (Hz)',
                          1.0, 10000.0, read_only=True)
        # everything here is in the order of ``joints`` (trajectory_names[i] is joints[i])
        self.gate = HardwareGate(lower, upper, v_max, state_to, start_err,
                                 starvation_margin=margin, names=self.joints)
        if self.kind == CONTROLLER_TYPES[0]:
            self.pub = self.create_publisher(JointTrajectory,
                                             f'/{controller}/joint_trajectory', TRAJECTORY_QOS)
        else:
            self.pub = self.create_publisher(Float64MultiArray, f'/{controller}/commands', 10)
            self.create_timer(1.0 / rate, self.on_command_tick)
        self.create_subscription(JointTrajectory, '/actuator_trajectory', self.on_trajectory,
                                 TRAJECTORY_QOS, raw=True)
        self.create_subscription(JointState, '/joint_states', self.on_state, STREAM_QOS,
                                 raw=True)
        self.create_service(SetBool, '~/enable', self.on_enable)
        self.create_timer(0.01, self.on_watchdog)
        self.create_timer(1.0, self.publish_diagnostics)
        self.ready = True

    def on_state(self, msg: bytes):
        """Take the measured positions (by hardware joint name) from the JointState's bytes."""
        try:
            vals = joint_values(joint_state_of(msg), self.joints)
        except ValueError as exc:
            self.get_logger().error(f'/joint_states: {exc}', throttle_duration_sec=1.0)
            return
        if vals is not None:
            self.gate.on_state([vals[j][0] for j in self.joints], self.now_ns())

    def on_trajectory(self, msg: bytes):
        """Gate one trajectory; forward it to a JTC."""
        now = self.now_ns()
        try:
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

    def on_enable(self, request, response):
        """Enable or disable forwarding (disabling stops what was sent, smoothly)."""
        now = self.now_ns()
        if not request.data and self.gate.enabled:
            self.stop(self.gate.stop_now(now), 'disabled')
        ok, text = self.gate.enable(bool(request.data), now)
        response.success, response.message = ok, text
        self.get_logger().info(f'enable {request.data}: {response.message}')
        return response

    def on_watchdog(self):
        """Trip the state watchdog; stop a trajectory that runs out in motion."""
        now = self.now_ns()
        fault = self.gate.check_watchdogs(now)
        if fault:
            self.get_logger().error(f'{fault}: disabled')
            self.stop(self.gate.stop_now(now), fault)
            self.publish_diagnostics()
        stop = self.gate.starving(now)
        if stop is not None:
            self.stop(stop, 'the trajectory in effect ran out in motion')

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
        self.publish_status(level, g.fault or ('enabled' if g.enabled else 'disabled'), {
            'enabled': g.enabled, 'fault': g.fault or '', 'controller_type': self.kind,
            'forwarded': g.forwarded, 'refused': g.refused, 'last_refusal': g.last_refusal,
            'stops': g.stops, 'state_age_s': g.state_wd.age(now),
            'trajectory_left_s': (end - now) * 1e-9 if end is not None else math.nan,
            'in_effect': bool(end is not None and end > now and
                              np.isfinite(g.effect.values).all())})


def main(args=None):
    """Run the hardware_interface node."""
    return run(HardwareInterface, args)


if __name__ == '__main__':
    raise SystemExit(main())
