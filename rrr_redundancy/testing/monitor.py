"""
A monitor node that records a run and drives the suite (start, hold, parameters).

Used by the main job (rrr-mock-run), the benchmark and the node tests. The spinning helpers
(:meth:`Session.spin_until`) always have a bounded wait.
"""

from __future__ import annotations

import time
from typing import Callable, Dict, Optional

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from ..nodes.common import LATCHED_QOS
from ..runtime.messages import (joint_values, planar, status_values, to_ns,
                                trajectory_samples)
from ..runtime.summary import Recording
from ..runtime.trajectory_gate import JOINT_NAMES

EE_NAMES = ('x', 'y', 'phi', 'motion_time')
TASK_NAMES = ('x', 'y', 'phi', 'delta')

RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)


class Monitor(Node):
    """
    Record the topics of a run.

    ``record_commands``: also the actuator trajectories in effect, from ``commands_topic``
    (kinematics' output; the JTC's topic to record what a hardware interface forwards).
    """

    def __init__(self, name='rrr_monitor', record_measured=True, record_commands=False,
                 commands_topic='actuator_trajectory', **kwargs):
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
        sub(PoseStamped, 'ee_pose_setpoint', self.on_setpoint, RECORD_QOS)
        sub(JointState, 'actuator_setpoints', self.on_actuator_setpoint, RECORD_QOS)
        sub(JointTrajectory, 'ee_trajectory', self.on_ee, RECORD_QOS, raw=True)
        sub(JointTrajectory, 'task_trajectory', self.on_task, RECORD_QOS, raw=True)
        if record_measured:
            sub(PoseStamped, 'ee_pose_measured', self.on_measured, RECORD_QOS)
            sub(JointState, 'joint_states', self.on_joints, RECORD_QOS)
        if record_commands:            # (the JTC's topic when a hardware interface forwards)
            sub(JointTrajectory, commands_topic, self.on_actuators, RECORD_QOS, raw=True)
        sub(String, 'trajectory_planner/state', self.on_planner_state, LATCHED_QOS)
        sub(String, 'redundancy_manager/state', self.on_manager_state, LATCHED_QOS)
        sub(DiagnosticArray, 'diagnostics', self.on_diagnostics, 50)
        self.start_client = self.create_client(Trigger, 'trajectory_planner/start')
        self.hold_client = self.create_client(SetBool, 'trajectory_planner/hold')
        self.param_clients = {}

    def on_setpoint(self, msg):
        """Note the pose monitor stream."""
        self.seen.add('setpoint')

    def on_actuator_setpoint(self, msg):
        """Note the actuator monitor stream."""
        self.seen.add('actuator_setpoint')

    def _trajectory(self, msg, names, timeline, topic):
        if not self.recording:
            return
        now = time.time_ns()
        try:
            t, v = trajectory_samples(msg, names, now)
        except ValueError:
            return
        timeline.add(t, v)
        self.rec.arrivals.setdefault(topic, []).append((now, int(t[0])))
        if topic == 'task' and self.record_commands:
            self.rec.task_chunks.append((t, v))

    def on_ee(self, msg):
        """Record the planner's poses."""
        self.seen.add('ee_trajectory')
        self._trajectory(msg, EE_NAMES, self.rec.poses, 'ee')

    def on_task(self, msg):
        """Record the manager's poses with delta."""
        self.seen.add('task_trajectory')
        self._trajectory(msg, TASK_NAMES, self.rec.task, 'task')

    def on_actuators(self, msg):
        """Record kinematics' actuator positions."""
        self.seen.add('actuator_trajectory')
        self._trajectory(msg, JOINT_NAMES, self.rec.commands, 'actuator')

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
                                                          f'{node}/set_parameters')
        return self.param_clients[node]

    def lifecycle_client(self, node):
        """Return a lifecycle ChangeState client of /<node>."""
        key = ('change_state', node)
        if key not in self.param_clients:
            self.param_clients[key] = self.create_client(ChangeState, f'{node}/change_state')
        return self.param_clients[key]

    def lifecycle_state_client(self, node):
        """Return a lifecycle GetState client of /<node>."""
        key = ('get_state', node)
        if key not in self.param_clients:
            self.param_clients[key] = self.create_client(GetState, f'{node}/get_state')
        return self.param_clients[key]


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

    def wait_left_graph(self, node: str, timeout: float = 10.0):
        """
        Spin until no node named ``node`` is in the ROS graph (a killed node's participant).

        Restart a node killed without leaving the graph (SIGKILL) only after this, as a
        supervisor would with a respawn delay of the lease (3 s, config/fastdds_profile.xml):
        a node restarted while the others still hold the dead participant may receive nothing
        from them, for as long as it runs (docs/nodes.md, "A node killed and restarted").
        """
        self.spin_until(lambda: node not in self.mon.get_node_names(), timeout,
                        f'the killed {node} to leave the graph')

    def spin_for(self, seconds: float):
        """Spin for a while."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def call(self, client, request, timeout=10.0, what='service', retries=0):
        """
        Call a service (waits for it first); return the response.

        ``retries``: for an idempotent request, ask again after ``timeout / (retries + 1)``
        without an answer (with Fast DDS, a request sent just as the server discovers the
        client can lose its answer).
        """
        self.spin_until(client.service_is_ready, timeout, f'{what} to be available')
        per_try = timeout / (retries + 1)
        for attempt in range(retries + 1):
            future = client.call_async(request)
            try:
                self.spin_until(future.done, per_try, f'{what} to answer')
                return future.result()
            except TimeoutError:
                client.remove_pending_request(future)
                if attempt == retries:
                    raise

    #: the primary state each transition ends in when it succeeds
    TRANSITION_GOALS = {'configure': 'inactive', 'activate': 'active',
                        'deactivate': 'inactive', 'cleanup': 'unconfigured',
                        'shutdown': 'finalized'}

    def lifecycle(self, node: str, transition: str, timeout=10.0) -> bool:
        """
        Ask the managed node /<node> for a transition; return whether it succeeded.

        ``transition``: configure, activate, deactivate, cleanup or shutdown (from any
        primary state). An answer that does not come within a third of what is left of
        ``timeout`` is asked for again after reading the node's state (``get_state``): with
        Fast DDS, a request sent just as the server discovers the client can lose its
        answer. A node that has moved from where it was to the transition's goal state took
        it (True); else the request is sent again (a refused transition is refused again,
        from the same state).
        """
        if transition not in self.TRANSITION_GOALS:
            raise ValueError(f'unknown transition {transition!r}')
        goal = self.TRANSITION_GOALS[transition]
        req = ChangeState.Request()
        req.transition.label = transition        # (looked up in the current state)
        client = self.mon.lifecycle_client(node)
        deadline = time.monotonic() + timeout
        self.spin_until(client.service_is_ready, timeout, f'{node}/change_state to be '
                        'available')
        start = self.lifecycle_state(node, max(deadline - time.monotonic(), 1.0))
        for attempt in range(3):
            if attempt:
                state = self.lifecycle_state(node, max(deadline - time.monotonic(), 1.0))
                if state == goal != start:       # it took the transition: the answer was lost
                    return True
            future = client.call_async(req)
            try:
                self.spin_until(future.done, max(deadline - time.monotonic(), 0.0) /
                                (3 - attempt), f'{node}/change_state to answer')
                return bool(future.result().success)
            except TimeoutError:
                client.remove_pending_request(future)
                if attempt == 2:
                    raise
        raise AssertionError('not reached')

    def lifecycle_state(self, node: str, timeout=5.0) -> str:
        """Return the label of the primary state of the managed node /<node>."""
        res = self.call(self.mon.lifecycle_state_client(node), GetState.Request(), timeout,
                        f'{node}/get_state', retries=2)
        return res.current_state.label

    def wait_ready(self, timeout=30.0):
        """Wait until the planner and the manager are up and every stream is received."""
        want = {'setpoint', 'actuator_setpoint', 'ee_trajectory', 'task_trajectory'} | (
            {'measured', 'joints'} if self.mon.record_measured else set())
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
        res = self.call(self.mon.param_client(node), req, timeout, f'{node}/set_parameters',
                        retries=2)
        return [(r.successful, r.reason) for r in res.results]

    def start(self, timeout=10.0):
        """Call /trajectory_planner/start; return (success, message)."""
        res = self.call(self.mon.start_client, Trigger.Request(), timeout, 'start')
        return res.success, res.message

    def trigger(self, service: str, timeout=10.0):
        """Call the std_srvs/Trigger service ``service`` once; return (success, message)."""
        client = self.mon.create_client(Trigger, service)
        try:
            res = self.call(client, Trigger.Request(), timeout, service)
        finally:
            self.mon.destroy_client(client)
        return res.success, res.message

    def trigger_until_done(self, service: str, timeout=10.0, again='cannot reset'):
        """
        Call a Trigger service, again every 0.2 s while it refuses with ``again...``.

        Bounded by ``timeout``; returns (success, message) of the last answer.
        """
        deadline = time.monotonic() + timeout
        ok, msg = self.trigger(service)
        while not ok and msg.startswith(again) and time.monotonic() < deadline:
            self.spin_for(0.2)
            ok, msg = self.trigger(service)
        return ok, msg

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
        n0 = len(rec.planner_states)

        def done():
            return any(st.startswith('done') for _, st in rec.planner_states[n0:]) or \
                (self.mon.manager_state or '').startswith('fault')
        self.spin_until(done, timeout, 'the run to finish')
        self.spin_for(0.5)                   # the measurements of the final rest
        self.mon.recording = False
        return self.mon.rec

    def diagnostics(self, node: str):
        """Return the latest diagnostics values of a node ({} if none)."""
        return self.mon.diagnostics.get(node, {})
