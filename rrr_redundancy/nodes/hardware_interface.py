"""
hardware_interface: the safety gate between /actuator_setpoints and ros2_control on the test bed.

Forwards each accepted /actuator_setpoints message to a forward_command_controller
(``/<controller>/commands``, std_msgs/Float64MultiArray, in the order of the ``joints``
parameter); the measured state comes back on /joint_states (joint_state_broadcaster). The
gate (:class:`rrr_redundancy.runtime.gates.SafetyGate`) forwards nothing until enabled
through ~/enable (std_srvs/SetBool), checks limits and steps, and trips a command and a state
watchdog (fault, disabled until enabled again). Reports on /diagnostics.
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool

from .common import finite_list, ParamNode, run, STREAM_QOS
from ..runtime.gates import JOINT_NAMES, SafetyGate
from ..runtime.messages import joint_values, to_ns


class HardwareInterface(ParamNode):
    """Gate, order and forward actuator setpoints to a forward_command_controller."""

    def __init__(self, **kwargs):
        super().__init__('hardware_interface', **kwargs)
        controller = self.param('controller', 'forward_position_controller',
                                'name of the forward_command_controller', read_only=True)
        self.joints = list(self.param(
            'joints', list(JOINT_NAMES), "hardware joint names, in the controller's order",
            read_only=True, validator=lambda v: None if len(v) == 4 else 'needs 4 names'))
        self.mapping = list(self.param(
            'setpoint_names', list(JOINT_NAMES), 'the /actuator_setpoints name of each of '
            'joints (same order)', read_only=True,
            validator=lambda v: None if len(v) == 4 else 'needs 4 names'))
        lower = self.param('lower', [-2 * math.pi] * 3 + [-0.5], 'position limits, lower',
                           validator=finite_list(4), read_only=True)
        upper = self.param('upper', [2 * math.pi] * 3 + [0.5], 'position limits, upper',
                           validator=finite_list(4), read_only=True)
        v_max = self.param('v_max', [20.0, 20.0, 20.0, 3.0], 'velocity limits',
                           validator=finite_list(4), read_only=True)
        start_err = self.param('max_start_error', [0.02, 0.02, 0.02, 0.002], 'first command '
                               'after enabling: largest distance from the measured position',
                               validator=finite_list(4), read_only=True)
        cmd_to = self.param('command_timeout', 0.1, 'command watchdog (s)', 0.001, 10.0,
                            read_only=True)
        state_to = self.param('state_timeout', 0.1, 'state watchdog (s)', 0.001, 10.0,
                              read_only=True)
        slack = self.param('step_slack', 5e-3, 'stream jitter slack (s)', 0.0, 1.0,
                           read_only=True)
        self.gate = SafetyGate(lower, upper, v_max, cmd_to, state_to, start_err, slack)
        self.pub = self.create_publisher(Float64MultiArray, f'/{controller}/commands', 10)
        self.create_subscription(JointState, '/actuator_setpoints', self.on_setpoint,
                                 STREAM_QOS)
        self.create_subscription(JointState, '/joint_states', self.on_state, STREAM_QOS)
        self.create_service(SetBool, '~/enable', self.on_enable)
        self.create_timer(0.01, self.on_watchdog)
        self.create_timer(1.0, self.publish_diagnostics)
        self.ready = True

    def on_state(self, msg: JointState):
        """Take the measured positions (by hardware joint name)."""
        vals = joint_values(msg, self.joints)
        if vals is not None:
            self.gate.on_state([vals[j][0] for j in self.joints], self.now_ns())

    def on_setpoint(self, msg: JointState):
        """Gate and forward one setpoint."""
        vals = joint_values(msg, self.mapping)
        if vals is None:
            self.gate._refuse(f'setpoint without {self.mapping}: {list(msg.name)}')
            return
        q = [vals[n][0] for n in self.mapping]
        ok, why = self.gate.on_command(q, to_ns(msg.header.stamp), self.now_ns())
        if ok:
            self.pub.publish(Float64MultiArray(data=[float(v) for v in q]))
        elif self.gate.enabled:
            self.get_logger().warning(f'setpoint refused: {why}', throttle_duration_sec=1.0)

    def on_enable(self, request, response):
        """Enable or disable forwarding."""
        ok, text = self.gate.enable(bool(request.data), self.now_ns())
        response.success, response.message = ok, text
        self.get_logger().info(f'enable {request.data}: {response.message}')
        return response

    def on_watchdog(self):
        """Trip the watchdogs."""
        fault = self.gate.check_watchdogs(self.now_ns())
        if fault:
            self.get_logger().error(f'{fault}: disabled')
            self.publish_diagnostics()

    def publish_diagnostics(self):
        """Publish the gate's state."""
        g = self.gate
        level = DiagnosticStatus.ERROR[0] if g.fault else DiagnosticStatus.OK[0]
        now = self.now_ns()
        self.publish_status(level, g.fault or ('enabled' if g.enabled else 'disabled'), {
            'enabled': g.enabled, 'fault': g.fault or '', 'forwarded': g.forwarded,
            'refused': g.refused, 'last_refusal': g.last_refusal,
            'command_age_s': g.command_wd.age(now), 'state_age_s': g.state_wd.age(now)})


def main(args=None):
    """Run the hardware_interface node."""
    return run(HardwareInterface, args)


if __name__ == '__main__':
    raise SystemExit(main())
