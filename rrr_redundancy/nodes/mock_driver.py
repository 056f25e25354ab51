"""
mock_driver: the embedded stand-in for the hardware (four simulated actuators).

Subscribes /actuator_setpoints; publishes /joint_states (measured, quantized positions and
velocities, stamped with the measurement time), /ee_pose_measured (local FK of the measured
positions from the previous pose; stamped with the stamp of the actuator setpoint the
actuators realize, or with the measurement time while they slew toward one),
/mechanism_markers and /diagnostics. Faults by parameters: fault_drop_commands,
fault_command_delay, fault_stuck_joint. The model is :class:`rrr_redundancy.runtime.mock.
MockActuators`.
"""

from __future__ import annotations

import collections
import math

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Point, PoseStamped
import numpy as np
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from .common import finite_list, ParamNode, run, STREAM_QOS
from ..config import config_file
from ..mechanism import Mechanism
from ..runtime.gates import JOINT_NAMES
from ..runtime.messages import from_ns, joint_state, joint_values, pose_stamped, to_ns
from ..runtime.mock import (follow_pose, mechanism_points, MockActuators, nearest_assembly,
                            RESOLUTION, singularity_colour)


class MockDriver(ParamNode):
    """Simulated actuators with limits, quantization and injectable faults."""

    def __init__(self, **kwargs):
        super().__init__('mock_driver', **kwargs)
        path = self.param('mechanism_file', '', 'mechanism YAML ("" = installed default)',
                          read_only=True) or config_file('mechanism.yaml')
        rate = self.param('rate_hz', 250.0, 'simulation and /joint_states rate (Hz)',
                          1.0, 5000.0, read_only=True)
        self.start_at_first = self.param(
            'start_at_first_command', True, 'put the actuators at the first command received '
            '(the robot stands at the start pose); false: at initial_pose', read_only=True)
        pose0 = self.param('initial_pose', [0.6, 0.34641016151377546, 0.0], 'pose (x m, y m, '
                           'phi rad) the actuators start at (IK), unless '
                           'start_at_first_command', validator=finite_list(3), read_only=True)
        delta0 = self.param('initial_delta', 0.0, 'delta (m) at start', -1.0, 1.0,
                            read_only=True)
        v_max = self.param('v_max', [20.0, 20.0, 20.0, 3.0], 'velocity limits (rad/s, m/s)',
                           validator=finite_list(4), read_only=True)
        a_max = self.param('a_max_delta', 15.0, 'acceleration limit of delta (m/s^2)',
                           0.01, 1000.0, read_only=True)
        lower = self.param('lower', [-2 * math.pi] * 3 + [-0.5], 'position limits, lower',
                           validator=finite_list(4), read_only=True)
        upper = self.param('upper', [2 * math.pi] * 3 + [0.5], 'position limits, upper',
                           validator=finite_list(4), read_only=True)
        res = self.param('resolution', list(RESOLUTION), 'quantization of the measured '
                         'positions (rad, m)', validator=finite_list(4), read_only=True)
        slack = self.param('step_slack', 5e-3, 'stream jitter slack (s)', 0.0, 1.0,
                           read_only=True)
        self.markers_rate = self.param('markers_rate_hz', 20.0, '/mechanism_markers rate '
                                       '(Hz), 0 = off', 0.0, 100.0, read_only=True)
        self.param('fault_drop_commands', False, 'ignore every command')
        self.param('fault_command_delay', 0.0, 'apply commands this late (s)', 0.0, 10.0)
        self.param('fault_stuck_joint', '', 'freeze this actuator ("" = none)',
                   validator=lambda v: None if v in ('',) + JOINT_NAMES else
                   f'must be "" or one of {list(JOINT_NAMES)}')
        self.mech = Mechanism.from_yaml(path)
        theta0, ok = self.mech.inverse_kinematics(pose0, delta0)
        if not ok.all():
            raise ValueError(f'initial_pose {pose0} is unreachable at delta {delta0}')
        self.act = MockActuators([*theta0, delta0], lower, upper, v_max, a_max, res, slack)
        self.dt = 1.0 / rate
        self.pose = tuple(pose0)
        self.q_pose = self.act.measured()      # actuator positions of self.pose
        self.fk_failures = 0
        self.last_stamp = None
        self.latencies = collections.deque(maxlen=20000)
        self.unique_stamps = 0
        self.js_pub = self.create_publisher(JointState, '/joint_states', STREAM_QOS)
        self.pose_pub = self.create_publisher(PoseStamped, '/ee_pose_measured', STREAM_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, '/mechanism_markers', 1)
        self.create_subscription(JointState, '/actuator_setpoints', self.on_command, STREAM_QOS)
        self.create_timer(self.dt, self.on_tick)
        if self.markers_rate > 0.0:
            self.create_timer(1.0 / self.markers_rate, self.publish_markers)
        self.create_timer(1.0, self.publish_diagnostics)
        self.create_service(Trigger, '~/reset_statistics', self.on_reset)
        self.apply_parameters([self.get_parameter(n) for n in (
            'fault_drop_commands', 'fault_command_delay', 'fault_stuck_joint')])
        self.ready = True

    def apply_parameters(self, params):
        """Apply the fault parameters."""
        for p in params:
            if p.name == 'fault_drop_commands':
                self.act.drop = bool(p.value)
            elif p.name == 'fault_command_delay':
                self.act.delay = float(p.value)
            elif p.name == 'fault_stuck_joint':
                self.act.set_stuck(p.value)
        return None

    def on_reset(self, request, response):
        """Reset the latency statistics and counters."""
        self.latencies.clear()
        self.unique_stamps = 0
        self.act.received = 0
        response.success, response.message = True, 'statistics reset'
        return response

    def on_command(self, msg: JointState):
        """Queue an actuator setpoint."""
        vals = joint_values(msg, JOINT_NAMES)
        if vals is None:
            self.get_logger().warning(f'/actuator_setpoints needs {JOINT_NAMES}, got '
                                      f'{list(msg.name)}', throttle_duration_sec=5.0)
            return
        q = [vals[n][0] for n in JOINT_NAMES]
        if not all(math.isfinite(v) for v in q):
            return
        if self.start_at_first:
            self.start_at_first = False
            pose = self.assembly_of(q)
            if pose is not None:
                self.pose = pose
            self.act.reset(q)
            self.q_pose = self.act.measured()
            self.get_logger().info(f'actuators start at the first command {q}')
        now = self.now_ns()
        stamp = to_ns(msg.header.stamp)
        if stamp != self.last_stamp:             # latency of the first command per stamp
            self.last_stamp = stamp
            self.latencies.append((now - stamp) * 1e-6)
            self.unique_stamps += 1
        self.act.on_command(stamp, q, vals['delta'][1], now)

    def on_tick(self):
        """Simulate one period and publish the measurements."""
        now = self.now_ns()
        self.act.step(self.dt, now)
        q = self.act.measured()
        self.js_pub.publish(joint_state(JOINT_NAMES, q, self.act.vel, now))
        moved = bool(np.any(q != self.q_pose))
        pose = follow_pose(self.mech, self.q_pose, q, self.pose) if moved else self.pose
        if pose is None:
            pose = self.fk_fallback(q)
            if pose is None:
                self.fk_failures += 1       # no assembly (inconsistent while slewing)
                return
        self.pose = tuple(float(v) for v in pose)
        self.q_pose = q.copy()
        stamp = self.act.applied_stamp if self.act.at_command else now
        self.pose_pub.publish(pose_stamped(self.pose, stamp))

    def assembly_of(self, q):
        """
        Return the pose of the actuator positions q nearest the current pose estimate.

        Among the assembly modes whose IK in the mechanism's working mode gives q back
        (several can), the one nearest ``self.pose``; None if there is none.
        """
        def gives_q_back(m):
            theta, ok = self.mech.inverse_kinematics(m, float(q[3]))
            return ok.all() and max(abs(math.remainder(a - b, 2 * math.pi))
                                    for a, b in zip(theta, q[:3])) <= 1e-6
        return nearest_assembly(self.mech, q, self.pose, gives_q_back)

    def fk_fallback(self, q):
        """Return the assembly mode nearest the previous pose on its side of the loci, or None."""
        # the assembly mode of the robot: the side of the type-2 loci where it was
        sign = math.copysign(1.0, self.mech.det_a(self.pose, float(self.q_pose[3])))
        return nearest_assembly(self.mech, q, self.pose,
                                lambda m: self.mech.det_a(m, float(q[3])) * sign > 0.0)

    def publish_markers(self):
        """Publish links, platform, rail and carriage, coloured by closeness to type 2."""
        q = self.act.measured()
        g, m, p = mechanism_points(self.mech, q[:3], float(q[3]), self.pose)
        det = self.mech.det_a(self.pose, float(q[3]))
        r, gg, b = singularity_colour(abs(det) if math.isfinite(det) else math.nan)
        stamp = from_ns(self.now_ns())
        arr = MarkerArray()

        def marker(mid, kind, ns, scale, colour):
            mk = Marker()
            mk.header.frame_id = 'base'
            mk.header.stamp = stamp
            mk.ns, mk.id, mk.type, mk.action = ns, mid, kind, Marker.ADD
            mk.pose.orientation.w = 1.0
            mk.scale.x = mk.scale.y = mk.scale.z = scale
            mk.color.r, mk.color.g, mk.color.b = colour
            mk.color.a = 1.0
            arr.markers.append(mk)
            return mk

        links = marker(0, Marker.LINE_LIST, 'links', 0.01, (r, gg, b))
        for i in range(3):
            links.points += [Point(x=g[i][0], y=g[i][1]), Point(x=m[i][0], y=m[i][1]),
                             Point(x=m[i][0], y=m[i][1]), Point(x=p[i][0], y=p[i][1])]
        plat = marker(1, Marker.LINE_STRIP, 'platform', 0.01, (r, gg, b))
        plat.points = [Point(x=p[i % 3][0], y=p[i % 3][1]) for i in range(4)]
        rail = marker(2, Marker.LINE_LIST, 'rail', 0.005, (0.5, 0.5, 0.5))
        for pa in self.mech.prismatic:
            g0 = self.mech.base_joints[pa.chain - 1]
            ux, uy = pa.direction
            rail.points += [Point(x=g0[0] + pa.stroke[0] * ux, y=g0[1] + pa.stroke[0] * uy),
                            Point(x=g0[0] + pa.stroke[1] * ux, y=g0[1] + pa.stroke[1] * uy)]
            car = marker(3, Marker.CUBE, 'carriage', 0.04, (0.2, 0.2, 0.8))
            car.pose.position.x, car.pose.position.y = (float(v) for v in g[pa.chain - 1])
        self.marker_pub.publish(arr)

    def publish_diagnostics(self):
        """Publish the driver's diagnostics."""
        a = self.act
        level = DiagnosticStatus.OK[0]
        msg = 'ok'
        if a.stuck is not None or a.drop or a.delay > 0.0:
            level, msg = DiagnosticStatus.WARN[0], 'fault injected'
        lat = sorted(self.latencies)

        def pct(q):
            return lat[min(int(q * len(lat)), len(lat) - 1)] if lat else math.nan
        self.publish_status(level, msg, {
            'commands_received': a.received, 'command_stamps': self.unique_stamps,
            'last_command_stamp_ns': self.last_stamp or 0,
            'latency_ms_p50': pct(0.5), 'latency_ms_p99': pct(0.99),
            'latency_ms_max': lat[-1] if lat else math.nan, 'latency_samples': len(lat),
            'limit_events': a.limit_events,
            'at_command': a.at_command, 'fk_failures': self.fk_failures,
            'fault_drop_commands': a.drop, 'fault_command_delay': a.delay,
            'fault_stuck_joint': '' if a.stuck is None else JOINT_NAMES[a.stuck],
            'positions': [round(v, 9) for v in a.measured().tolist()]})


def main(args=None):
    """Run the mock_driver node."""
    return run(MockDriver, args)


if __name__ == '__main__':
    raise SystemExit(main())
