"""
A monitor node that records a run and drives the suite (start, hold, parameters).

Used by the main job (rrr-mock-run), the benchmark and the node tests. The spinning helpers
(:meth:`Session.spin_until`) always have a bounded wait.
"""

from __future__ import annotations

import math
import time
from typing import Callable, Dict, Optional

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, TimeReference
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger

from ..nodes.common import LATCHED_QOS
from ..runtime.gates import JOINT_NAMES
from ..runtime.messages import joint_values, planar, status_values, to_ns
from ..runtime.summary import Recording

RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)


class Monitor(Node):
    """Record the topics of a run."""

    def __init__(self, name='rrr_monitor', record_measured=True, record_commands=False,
                 **kwargs):
        super().__init__(name, **kwargs)
        self.rec = Recording()
        self.recording = False
        self.record_measured = record_measured
        self.record_commands = record_commands
        self.planner_state = None
        self.manager_state = None
        self.diagnostics: Dict[str, Dict[str, str]] = {}
        self.seen = set()            # topics received at least once
        sub = self.create_subscription
        sub(PoseStamped, '/ee_pose_setpoint', self.on_setpoint, RECORD_QOS)
        sub(TimeReference, '/trajectory_planner/clock', self.on_tick, RECORD_QOS)
        sub(JointState, '/delta_setpoint', self.on_delta, RECORD_QOS)
        if record_measured:
            sub(PoseStamped, '/ee_pose_measured', self.on_measured, RECORD_QOS)
            sub(JointState, '/joint_states', self.on_joints, RECORD_QOS)
        if record_commands:
            sub(JointState, '/actuator_setpoints', self.on_command, RECORD_QOS)
        sub(String, '/trajectory_planner/state', self.on_planner_state, LATCHED_QOS)
        sub(String, '/redundancy_manager/state', self.on_manager_state, LATCHED_QOS)
        sub(DiagnosticArray, '/diagnostics', self.on_diagnostics, 50)
        self.start_client = self.create_client(Trigger, '/trajectory_planner/start')
        self.hold_client = self.create_client(SetBool, '/trajectory_planner/hold')
        self.param_clients = {}

    def on_setpoint(self, msg):
        """Record a pose setpoint."""
        self.seen.add('setpoint')
        if self.recording:
            self.rec.setpoints.append((to_ns(msg.header.stamp), *planar(msg.pose)))

    def on_tick(self, msg):
        """Record a motion clock tick."""
        self.seen.add('ticks')
        if self.recording:
            self.rec.ticks.append((to_ns(msg.header.stamp), to_ns(msg.time_ref) * 1e-9, 0,
                                   msg.source))

    def on_delta(self, msg):
        """Record a delta setpoint."""
        v = joint_values(msg, ('delta',))
        if self.recording and v:
            self.rec.deltas.append((to_ns(msg.header.stamp), *v['delta']))

    def on_measured(self, msg):
        """Record a measured pose."""
        self.seen.add('measured')
        if self.recording:
            self.rec.measured.append((to_ns(msg.header.stamp), *planar(msg.pose)))

    def on_joints(self, msg):
        """Record the measured delta (stamped with the measurement time)."""
        v = joint_values(msg, JOINT_NAMES)
        self.seen.add('joints')
        if self.recording and v:
            self.rec.joints.append((to_ns(msg.header.stamp), *v['delta']))
            if self.record_commands:
                self.rec.positions.append((to_ns(msg.header.stamp),
                                           *[v[n][0] for n in JOINT_NAMES]))

    def on_command(self, msg):
        """Record an actuator setpoint (all four positions, by name)."""
        self.seen.add('commands')
        v = joint_values(msg, JOINT_NAMES)
        if self.recording:
            q = [v[n][0] for n in JOINT_NAMES] if v else [math.nan] * 4
            self.rec.commands.append((to_ns(msg.header.stamp), *q))

    def on_planner_state(self, msg):
        """Track the planner's state."""
        self.planner_state = msg.data
        self.rec.planner_states.append((time.time_ns(), msg.data))

    def on_manager_state(self, msg):
        """Track the manager's state."""
        if msg.data != self.manager_state:         # republished as a heartbeat
            self.rec.manager_states.append((time.time_ns(), msg.data))
        self.manager_state = msg.data

    def on_diagnostics(self, msg):
        """Keep the latest status of every node."""
        for st in msg.status:
            self.diagnostics[st.name] = status_values(st)
            self.diagnostics[st.name]['_message'] = st.message

    def param_client(self, node):
        """Return a SetParameters client of /<node>."""
        if node not in self.param_clients:
            self.param_clients[node] = self.create_client(SetParameters,
                                                          f'/{node}/set_parameters')
        return self.param_clients[node]


class Session:
    """Drive a running suite through a Monitor (bounded waits everywhere)."""

    def __init__(self, monitor: Monitor, executor: Optional[SingleThreadedExecutor] = None,
                 check: Optional[Callable[[], None]] = None):
        self.mon = monitor
        self.executor = executor or SingleThreadedExecutor()
        if executor is None:
            self.executor.add_node(monitor)
        self.check = check

    def spin_until(self, pred, timeout: float, what: str = 'condition'):
        """Spin until ``pred()`` is true; TimeoutError after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        n = 0
        while not pred():
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout:g} s waiting for {what}; planner '
                                   f'{self.mon.planner_state!r}, manager '
                                   f'{self.mon.manager_state!r}')
            self.executor.spin_once(timeout_sec=0.01)
            n += 1
            if self.check is not None and n % 100 == 0:
                self.check()
        return True

    def spin_for(self, seconds: float):
        """Spin for a while."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def call(self, client, request, timeout=10.0, what='service'):
        """Call a service (waits for it first); return the response."""
        self.spin_until(client.service_is_ready, timeout, f'{what} to be available')
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f'{what} to answer')
        return future.result()

    def wait_ready(self, timeout=30.0):
        """Wait until the planner and the manager are up and every stream is received."""
        want = {'setpoint', 'ticks'} | ({'measured', 'joints'} if self.mon.record_measured
                                        else set()) | \
            ({'commands'} if self.mon.record_commands else set())
        self.spin_until(lambda: self.mon.planner_state is not None and
                        self.mon.manager_state is not None and
                        not self.mon.manager_state.startswith('waiting_for') and
                        want <= self.mon.seen and
                        self.mon.start_client.service_is_ready(), timeout,
                        'the planner, the manager and the streams')

    def set_parameters(self, node: str, values: Dict[str, object], timeout=10.0):
        """Set parameters of /<node>; return [(successful, reason)]."""
        req = SetParameters.Request()
        req.parameters = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        assert all(isinstance(p, ParameterMsg) for p in req.parameters)
        res = self.call(self.mon.param_client(node), req, timeout, f'/{node}/set_parameters')
        return [(r.successful, r.reason) for r in res.results]

    def start(self, timeout=10.0):
        """Call /trajectory_planner/start; return (success, message)."""
        res = self.call(self.mon.start_client, Trigger.Request(), timeout, 'start')
        return res.success, res.message

    def hold(self, flag: bool, timeout=10.0):
        """Call /trajectory_planner/hold."""
        res = self.call(self.mon.hold_client, SetBool.Request(data=bool(flag)), timeout, 'hold')
        return res.success, res.message

    def wait_idle(self, timeout=30.0):
        """Wait until the planner is idle or done."""
        self.spin_until(lambda: (self.mon.planner_state or '').split()[:1] in (['idle'],
                                                                               ['done']),
                        timeout, 'the planner to be idle')

    def run(self, timeout=60.0, during=None):
        """Record one run from start to done; ``during(session)`` runs after the start."""
        self.wait_idle(timeout)
        self.mon.rec.clear()
        self.mon.recording = True
        ok, msg = self.start()
        if not ok:
            self.mon.recording = False
            raise RuntimeError(f'start refused: {msg}')
        if during is not None:
            during(self)

        rec = self.mon.rec
        active = ('waiting_at_vertex', 'running', 'holding', 'held')
        first = []

        def done():
            # the recorded stream itself reached the end of this run (ticks queued before the
            # start, e.g. of the previous run's end, do not count)
            if not first:
                for t in rec.ticks:
                    if t[3].split()[0] in active:
                        first.append(t[0])
                        break
            return (first and rec.ticks[-1][3].startswith('done ')) or \
                (self.mon.manager_state or '').startswith('fault')
        self.spin_until(done, timeout, 'the run to finish')
        # drain: every stream caught up with the end of the run (bounded), then a little more
        end = rec.ticks[-1][0]
        streams = [rec.setpoints, rec.deltas] + ([rec.measured, rec.joints]
                                                 if self.mon.record_measured else [])
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and \
                not all(x and max(v[0] for v in x[-50:]) >= end for x in streams):
            self.executor.spin_once(timeout_sec=0.01)
        self.spin_for(0.2)
        self.mon.recording = False
        if first:                            # drop what was queued before the start
            for name in ('setpoints', 'ticks', 'deltas', 'measured', 'joints'):
                setattr(rec, name, [x for x in getattr(rec, name) if x[0] >= first[0]])
        return self.mon.rec

    def diagnostics(self, node: str):
        """Return the latest diagnostics values of a node ({} if none)."""
        return self.mon.diagnostics.get(node, {})
