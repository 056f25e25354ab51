"""
The lean monitor of the node benchmarks (bench_nodes.py, bench_hold.py).

One node in rclpy's EventsExecutor in the benchmark process (about 12 % of a core for two
1 kHz streams): it keeps the planner's state and the latest diagnostics of every node, spins
until a condition holds (bounded; the node processes' logs in the error), and tears itself
down so that its Fast DDS segments can be removed. Import it after
``processes.local_ros_environment`` (it imports rclpy).
"""

import time

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.srv import SetParameters
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rrr_redundancy.nodes.common import LATCHED_QOS
from rrr_redundancy.runtime.messages import status_values
from std_msgs.msg import String


class LeanMonitor:
    """A benchmark's own node: planner state, diagnostics, bounded spinning."""

    def __init__(self, name, group):
        self.group = group
        self.planner = None            # the latest /trajectory_planner/state
        self.diag = {}                 # node name -> its latest diagnostic values
        self.diag_at = {}              # node name -> when they came (time.monotonic())
        self.param_clients = {}        # node name -> its SetParameters client
        self.node = rclpy.create_node(name)
        self.executor = EventsExecutor()
        self.executor.add_node(self.node)
        self.node.create_subscription(String, '/trajectory_planner/state', self._on_state,
                                      LATCHED_QOS)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)

    def _on_state(self, msg):
        self.planner = msg.data

    def _on_diag(self, msg):
        for s in msg.status:
            self.diag[s.name] = status_values(s)
            self.diag_at[s.name] = time.monotonic()

    def suite_ready(self) -> bool:
        """
        Return whether a start would be taken at once by every node.

        The planner's state and every node's diagnostics have come, and the manager's show
        the measured delta and a plan (it has the trajectory). Before that, a start makes
        the manager forward a chunk it received before it could (kinematics refuses it: it
        ends too soon to be sent) and count the samples it dropped meanwhile. The manager's
        and kinematics' trajectory publishers have their subscriber: discovery matches each
        pair of processes on its own, and one pair can take seconds when an announcement is
        lost, while what is published before it is lost.
        """
        m = self.diag.get('redundancy_manager', {})
        k = self.diag.get('kinematics', {})
        return (self.planner is not None
                and 'mock_driver' in self.diag
                and m.get('planned_switches', '') != ''
                and m.get('delta_measured_m', 'nan') != 'nan'
                and m.get('task_subscribers', '0') != '0'
                and k.get('actuator_subscribers', '0') != '0')

    def spin_once(self):
        """Handle what has arrived (waits up to 10 ms)."""
        self.executor.spin_once(timeout_sec=0.01)

    def spin_until(self, pred, timeout, what):
        """Spin until ``pred()``; TimeoutError (with the node logs) after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > deadline:
                raise TimeoutError(f'{what}\n{self.group.tail()}')
            self.spin_once()
        self.group.check_alive()

    def call(self, client, request, timeout=10.0):
        """Call a service (waiting up to 30 s for it) and return its answer."""
        self.spin_until(client.service_is_ready, 30.0, f'service {client.srv_name}')
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f'answer of {client.srv_name}')
        return future.result()

    def set_parameter(self, node, name, value):
        """Set one parameter of /<node>; return (successful, reason)."""
        if node not in self.param_clients:
            self.param_clients[node] = self.node.create_client(
                SetParameters, f'/{node}/set_parameters')
        req = SetParameters.Request()
        req.parameters = [Parameter(name, value=value).to_parameter_msg()]
        res = self.call(self.param_clients[node], req).results[0]
        return res.successful, res.reason

    def close(self):
        """Shut the executor down (it keeps the participant alive) and destroy the node."""
        self.executor.shutdown()
        self.node.destroy_node()
