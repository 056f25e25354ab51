"""Shared pieces of the nodes: QoS profiles, parameter declaration, main loop."""

from __future__ import annotations

import math
import os
import signal
import sys
import time
from typing import Callable, Dict, List, Optional, Tuple

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.lifecycle import LifecycleNodeMixin
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_policy_name_from_kind, QoSProfile,
                       ReliabilityPolicy)
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from .dds_profile import use_suite_profile
from .params_file import check_params_files
from ..runtime.input_guard import InputGuard, WINDOW_S
from ..runtime.messages import status
from ..runtime.publishers import Endpoint, fully_qualified, UNKNOWN_NODE

PACKAGE = 'rrr_redundancy'

#: low-rate streams (monitor setpoints, /joint_states): reliable, volatile
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
#: trajectories: the middleware's defaults (reliable, volatile, depth 10), as the
#: joint_trajectory_controller subscribes (rclcpp::SystemDefaultsQoS)
TRAJECTORY_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                            reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.VOLATILE)
#: latched: the last message(s) reach late subscribers
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: kinematics' ~/commanded_end: the last one reaches a manager started later
COMMANDED_END_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                               reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: kinematics' ~/fault: only the last one (a late manager must not act on a cleared fault)
FAULT_QOS = COMMANDED_END_QOS
PATH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def finite_list(n: int, positive: bool = False):
    """Return a parameter validator: a list of ``n`` finite numbers (> 0), else the reason."""
    def check(v):
        if len(v) == n and all(math.isfinite(x) and (x > 0.0 or not positive) for x in v):
            return None
        return f'needs {n} finite numbers' + (' > 0' if positive else '')
    return check


class CallbackMeter:
    """
    The CPU time of a node's callbacks, by callback: how a process's CPU divides.

    Each subscription (by topic) and timer (by its callback's name) is wrapped to add the
    executor thread's CPU time (``time.thread_time_ns``, about a microsecond per call)
    spent in it. What the process uses beyond their sum is the executor's and the
    middleware's own threads. Published in the diagnostics as ``callback_cpu``.
    """

    def __init__(self):
        self.calls: Dict[str, List[int]] = {}      # name -> [calls, CPU ns]

    def wrap(self, name: str, callback):
        """
        Return ``callback`` metered under ``name``, called with what it is given.

        A timer's gets nothing, a subscription's the message: rclpy takes a callback that
        binds one argument for a message-only subscription.
        """
        entry, clock = self.calls.setdefault(name, [0, 0]), time.thread_time_ns

        def metered(*args):
            t0 = clock()
            try:
                return callback(*args)
            finally:
                entry[0] += 1
                entry[1] += clock() - t0
        return metered

    def summary(self) -> str:
        """Return ``name=calls/CPU ms`` for every callback, space-separated."""
        return ' '.join(f'{k}={n}/{ns * 1e-6:.1f}' for k, (n, ns) in sorted(self.calls.items()))


def parse_callback_cpu(text: str) -> Dict[str, Tuple[int, float]]:
    """Return {name: (calls, CPU ms)} from a ``callback_cpu`` diagnostics value."""
    out = {}
    for item in text.split():
        name, _, rest = item.rpartition('=')
        calls, _, ms = rest.partition('/')
        out[name] = (int(calls), float(ms))
    return out


#: the most samples in a chunk of the planner (``preview_horizon / sample_period``): the
#: chunks the nodes pass on are as long, and the actuators' (128 bytes a sample, with the
#: velocities and accelerations) then fit in :data:`MAX_MESSAGE_BYTES`
MAX_CHUNK_SAMPLES = 8000
#: the input guards' default of the largest message read (bytes)
MAX_MESSAGE_BYTES = 1 << 20

#: the directions in which a tighten-only parameter may move at run time
TIGHTER = {'up': 'only rise', 'down': 'only fall'}


def loosens(name: str, old, new, tighten: str) -> Optional[str]:
    """
    Return why changing safety limit ``name`` from ``old`` to ``new`` is refused, or None.

    ``tighten`` is ``'up'`` for a lower bound (a larger value is safer: det_hard, a lower
    joint limit, a starvation margin) and ``'down'`` for an upper bound (a smaller value is
    safer: velocity and acceleration limits, an upper joint limit, a watchdog timeout).
    Numbers or sequences of numbers, compared element by element; anything else (a wrong
    type, another length) is left to the type and value checks.
    """
    try:
        o = np.atleast_1d(np.asarray(old, dtype=float))
        n = np.atleast_1d(np.asarray(new, dtype=float))
    except (TypeError, ValueError):
        return None
    if o.shape != n.shape or o.ndim != 1:
        return None
    worse = n < o if tighten == 'up' else n > o
    if not worse.any():
        return None

    def shown(v):
        return f'{v[0]:g}' if np.ndim(new) == 0 else '[' + ', '.join(f'{x:g}' for x in v) + ']'
    return (f'{name} {shown(o)} -> {shown(n)} loosens a safety limit: at run time it may '
            f'{TIGHTER[tighten]}; a looser value needs a restart of the node with it in its '
            f'params file')


class ParamNode(Node):
    """A Node with a compact way to declare validated parameters, and metered callbacks."""

    #: report publishers that cannot match a subscription of this node (QoS, type)
    REPORT_INCOMPATIBLE = True

    def __init__(self, name: str, **kwargs):
        self.meter = CallbackMeter()
        # (before Node.__init__: with use_sim_time, it subscribes /clock through our
        # create_subscription)
        self.steady_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self.graph_events: Dict[str, str] = {}    # topic -> the last incompatible publisher
        self._watched: Dict[str, str] = {}        # subscribed topic -> its message type
        self._types_reported = set()
        super().__init__(name, **kwargs)
        self._validators: Dict[str, Callable[[object], Optional[str]]] = {}
        self._tighten: Dict[str, str] = {}       # tighten-only safety limits: 'up', 'down'
        self.ready = False   # set at the end of the subclass's __init__
        self.add_on_set_parameters_callback(self._validate)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, 'diagnostics', 10)
        if self.REPORT_INCOMPATIBLE:
            self.create_steady_timer(1.0, self.check_publisher_types)

    def param(self, name: str, default, description: str, lo=None, hi=None, step=0.0,
              read_only: bool = False, validator=None, tighten: Optional[str] = None):
        """
        Declare a parameter with a descriptor (range for numbers) and return its value.

        ``tighten`` ('up' or 'down', see :func:`loosens`): a safety limit that a
        set_parameters may only tighten; a change that loosens it is refused with the reason.
        """
        if tighten is not None:
            if tighten not in TIGHTER:
                raise ValueError(f'tighten must be one of {list(TIGHTER)}, got {tighten!r}')
            self._tighten[name] = tighten
            description += f' (a safety limit: at run time it may {TIGHTER[tighten]})'
        desc = ParameterDescriptor(description=description, read_only=read_only)
        if isinstance(default, bool):
            pass
        elif isinstance(default, float) and lo is not None:
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(lo), to_value=float(hi), step=float(step))]
        elif isinstance(default, int) and lo is not None:
            desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi),
                                               step=int(step))]
        if validator is not None:
            self._validators[name] = validator
        value = self.declare_parameter(name, default, desc).value
        if validator is not None:
            why = validator(value)
            if why:
                raise ValueError(f'parameter {name} = {value!r}: {why}')
        return value

    def _validate(self, params: List[Parameter]) -> SetParametersResult:
        for p in params:
            rule = self._tighten.get(p.name)
            if rule is not None and self.ready:
                why = loosens(p.name, self.get_parameter(p.name).value, p.value, rule)
                if why:
                    return SetParametersResult(successful=False, reason=why)
            check = self._validators.get(p.name)
            if check is not None:
                why = check(p.value)
                if why:
                    return SetParametersResult(successful=False,
                                               reason=f'{p.name} = {p.value!r}: {why}')
        if self.ready:
            why = self.apply_parameters(params)
            if why:
                return SetParametersResult(successful=False, reason=why)
        return SetParametersResult(successful=True)

    def apply_parameters(self, params: List[Parameter]) -> Optional[str]:
        """Apply validated parameter changes at run time; return a reason to refuse (override)."""
        return None

    def create_subscription(self, msg_type, topic, callback, *args, **kwargs):
        """
        Create a subscription whose callback is metered (:class:`CallbackMeter`).

        With :attr:`REPORT_INCOMPATIBLE`, a publisher on the topic whose QoS or message type
        cannot match it (so that nothing it sends arrives) is reported (:meth:`report_graph`).
        """
        if self.REPORT_INCOMPATIBLE and 'event_callbacks' not in kwargs:
            name = self.resolve_topic_name(topic)
            kwargs['event_callbacks'] = self._incompatible_callbacks(name)
            pkg = msg_type.__module__.split('.')[0]
            self._watched[name] = f'{pkg}/msg/{msg_type.__name__}'
        return super().create_subscription(msg_type, topic,
                                           self.meter.wrap(topic, callback),
                                           *args, **kwargs)

    def check_publisher_types(self):
        """
        Report a publisher of another message type on a subscribed topic, from the graph.

        DDS never matches it, and Fast DDS raises no event for it here: read every second.
        """
        for topic, want in self._watched.items():
            for e in self.publishers_of(topic):
                key = (topic, e.node, e.topic_type)
                if e.topic_type != want and not e.node.endswith(UNKNOWN_NODE) and \
                        key not in self._types_reported:
                    self._types_reported.add(key)
                    self.report_graph(topic, f'{e.node} publishes {topic} as {e.topic_type}, '
                                      f'not {want}: nothing it sends is received')

    def _incompatible_callbacks(self, name: str) -> SubscriptionEventCallbacks:
        def qos(info):
            self.report_graph(name, f'a publisher of {name} offers a QoS this subscription '
                              f'cannot take ({qos_policy_name_from_kind(info.last_policy_kind)}'
                              f'; {info.total_count} so far): nothing it sends is received')
        # (another message type: check_publisher_types, from the graph)
        return SubscriptionEventCallbacks(incompatible_qos=qos)

    def report_graph(self, topic: str, why: str):
        """
        Report a publisher the middleware cannot match: a log line, a WARN on /diagnostics.

        The WARN is the status ``<node>/graph``; the node's own status keeps every topic's
        last report in ``incompatible_publishers`` from then on.
        """
        self.graph_events[topic] = why
        self.get_logger().warning(why)
        self.publish_status(DiagnosticStatus.WARN[0], why, {'topic': topic}, part='graph')

    def create_timer(self, timer_period_sec, callback, *args, **kwargs):
        """Create a timer whose callback is metered (:class:`CallbackMeter`)."""
        return super().create_timer(timer_period_sec,
                                    self.meter.wrap(callback.__name__, callback),
                                    *args, **kwargs)

    def publish_status(self, level: int, message: str, values: Dict[str, object],
                       part: str = ''):
        """
        Publish one DiagnosticStatus named after the node on /diagnostics (+ callback_cpu).

        ``part``: of the node (the status is then ``<node>/<part>``), for an event that is
        not the node's periodic report.
        """
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        values = dict(values, callback_cpu=self.meter.summary(),
                      incompatible_publishers='; '.join(self.graph_events.values()))
        name = self.get_name() + (f'/{part}' if part else '')
        arr.status = [status(name, level, message, values)]
        self.diagnostics_pub.publish(arr)

    def now_ns(self) -> int:
        """Return the node clock's time in ns."""
        return self.get_clock().now().nanoseconds

    def input_guards(self, trajectory_topic: str, flood: str) -> Tuple[InputGuard, InputGuard]:
        """
        Declare the input guard's parameters (read-only); return the guards of two inputs.

        The guards (:class:`~rrr_redundancy.runtime.input_guard.InputGuard`) of
        ``trajectory_topic`` (``max_trajectory_rate_hz``; ``flood``: what a flood of it
        is, for the description) and of /joint_states (``max_state_rate_hz``), both
        ``max_message_bytes``.
        """
        max_bytes = self.param('max_message_bytes', MAX_MESSAGE_BYTES, f'the largest '
                               f'{trajectory_topic} or /joint_states message read (bytes): a '
                               f'larger one is refused unread', 1024, 1 << 30, read_only=True)
        traj = self.param('max_trajectory_rate_hz', 50.0, f'{trajectory_topic} faster than '
                          f'this (Hz, over {WINDOW_S:g} s) is a flood: {flood}',
                          2.0 / WINDOW_S, 10000.0, read_only=True)
        state = self.param('max_state_rate_hz', 2000.0, f'/joint_states faster than this (Hz, '
                           f'over {WINDOW_S:g} s; twice the fastest broadcaster taken, 1 kHz) '
                           f'is refused unread', 2.0 / WINDOW_S, 100000.0, read_only=True)
        return (InputGuard(trajectory_topic, max_bytes, traj),
                InputGuard('/joint_states', max_bytes, state))

    @staticmethod
    def steady_ns() -> int:
        """Return the steady clock's time in ns (CLOCK_MONOTONIC, as rcl's steady time)."""
        return time.monotonic_ns()

    def create_steady_timer(self, timer_period_sec, callback):
        """
        Create a metered timer on the steady clock: it fires whatever ROS time does.

        For the watchdogs and safety checks: a timer on the node's clock stops with a
        ``/clock`` that stops (``use_sim_time``), and a jump of ROS time delays or hurries it.
        """
        return self.create_timer(timer_period_sec, callback, clock=self.steady_clock)

    def publishers_of(self, topic: str) -> List[Endpoint]:
        """Return the publishers of resolved ``topic`` on the ROS graph, one per endpoint."""
        return [Endpoint(fully_qualified(i.node_namespace, i.node_name), i.topic_type,
                         bytes(i.endpoint_gid))
                for i in self.get_publishers_info_by_topic(topic)]


class ManagedParamNode(LifecycleNodeMixin, ParamNode):
    """
    A managed (lifecycle) node with :class:`ParamNode`'s parameters and metered callbacks.

    The lifecycle services (``~/change_state``, ``~/get_state``, ...) and
    ``~/transition_event`` come from rclpy's ``LifecycleNodeMixin``; the subclass overrides
    ``on_configure``, ``on_activate``, ``on_deactivate``, ``on_cleanup`` and ``on_shutdown``.
    """

    def __init__(self, name: str, **kwargs):
        ParamNode.__init__(self, name, **kwargs)
        LifecycleNodeMixin.__init__(self, enable_communication_interface=True)
        # rclpy 7.1 lets a transition id invalid in the current state raise out of the
        # change_state service (and so out of the executor, ending the process): refused
        service = self._service_change_state
        inner = service.callback

        def change_state(request, response):
            try:
                return inner(request, response)
            except _rclpy.RCLError as exc:
                self.get_logger().error(f'change_state refused: transition '
                                        f'{request.transition.id} '
                                        f'{request.transition.label!r}: '
                                        + ' '.join(str(exc).split()))
                response.success = False
                return response
        service.callback = change_state


#: the executor of the node processes: ``events`` (default) or ``single``
EXECUTOR_ENV = 'RRR_EXECUTOR'


def executor_kind() -> str:
    """
    Return the executor the node processes use, from the environment (``RRR_EXECUTOR``).

    ``events``: rclpy's EventsExecutor (C++; a third of the CPU per message of the
    SingleThreadedExecutor in rclpy 7.1, measured in benchmarks/bench_nodes.py); ``single``:
    the SingleThreadedExecutor. Both run every callback on the main thread, one at a time.
    """
    kind = os.environ.get(EXECUTOR_ENV, 'events')
    if kind not in ('events', 'single'):
        raise ValueError(f'{EXECUTOR_ENV}={kind!r}: must be "events" or "single"')
    return kind


def spin_nodes(nodes, args=None):
    """
    Spin nodes until SIGINT/SIGTERM in the executor of :func:`executor_kind`.

    The EventsExecutor does not wake on rclpy's signal handling: with it, our own handlers
    set a flag that the spin loop checks every 0.1 s. Between two checks the executor runs
    every event that comes, without returning to Python (``spin_once`` returns after each
    one: about 20 us of a core more per event here).
    """
    events = executor_kind() == 'events'
    stop = []
    if events:
        def on_signal(signum, frame):
            stop.append(signum)
        signal.signal(signal.SIGINT, on_signal)
        signal.signal(signal.SIGTERM, on_signal)
    executor = EventsExecutor() if events else SingleThreadedExecutor()
    for n in nodes:
        executor.add_node(n)
    try:
        if events:      # (in C++ for 0.1 s at a time, not back in Python at every event)
            never = Future()
            while not stop and rclpy.ok():
                executor.spin_until_future_complete(never, timeout_sec=0.1)
        else:
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        for n in nodes:
            if isinstance(n, LifecycleNodeMixin) and \
                    n._state_machine.current_state[1] in ('inactive', 'active'):
                try:
                    n.trigger_shutdown()    # (its on_shutdown stops what it sent)
                except Exception as exc:  # noqa: B902 - the context may be gone already
                    print(f'{n.get_name()}: shutdown transition failed: {exc}',
                          file=sys.stderr)
            n.destroy_node()
        rclpy.try_shutdown()


def run(node_factory, args=None):
    """Run the nodes made by ``node_factory()`` (returns one node or a list) as a process."""
    try:
        events = executor_kind() == 'events'
        check_params_files(sys.argv if args is None else args)
        use_suite_profile()                     # before the first participant exists
        # the EventsExecutor does not wake on rclpy's signal handling: spin_nodes has its own
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO if events
                   else SignalHandlerOptions.ALL)
    except (ValueError, _rclpy.RCLError) as exc:    # one line, not rcl's multi-line report
        print(f'{os.path.basename(sys.argv[0])}: ' + ' '.join(str(exc).split()),
              file=sys.stderr)
        return 2
    nodes = []
    try:
        made = node_factory()
        nodes = made if isinstance(made, (list, tuple)) else [made]
    except (ValueError, OSError, ParameterException) as exc:
        print(f'{os.path.basename(sys.argv[0])}: {exc}', file=sys.stderr)
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown()
        return 2
    spin_nodes(nodes, args)
    return 0
