"""
bag_recorder: record the topics of a run into a rosbag2 bag (MCAP), as ``ros2 bag record``.

Subscribes raw to every topic of :data:`rrr_redundancy.recording.TOPICS` (parameter
``topics``), latched ones transient local so that what was published before it started
is recorded too, and writes each message as received, stamped with its receipt time,
into the bag ``output`` (a new directory) with :class:`rrr_redundancy.recording.BagWriter`.
The parameters in effect: once each node of ``parameter_nodes`` is up, all its parameters
are written as one rcl_interfaces/ParameterEvent (``new_parameters``) on
/parameter_events, whose live changes are recorded as well. The bag is closed (MCAP
summary, metadata.yaml) when the node stops (SIGINT, SIGTERM). /diagnostics: messages
written, topics with messages, snapshots done.
"""

from __future__ import annotations

import importlib

from diagnostic_msgs.msg import DiagnosticStatus
from rcl_interfaces.msg import Parameter, ParameterEvent
from rcl_interfaces.srv import GetParameters, ListParameters
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

from .common import ParamNode, run
from .params_file import NODE_NAMES
from ..recording import BagWriter, BY_NAME, in_namespace, TOPICS


def recording_qos(latched: bool) -> QoSProfile:
    """Return what the recorder asks: reliable, 1000 deep (a second's stall), latched alike."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


#: the nodes whose parameters are snapshotted by default: the suite on the mock and this
#: recorder (on the test bed, add hardware_interface and visualizer to ``parameter_nodes``)
SUITE = tuple(n for n in NODE_NAMES if n not in ('hardware_interface', 'visualizer'))


def message_class(msgtype: str):
    """Return the Python class of ``pkg/msg/Name``; ValueError naming it if unknown."""
    pkg, _, name = msgtype.rpartition('/')
    try:
        return getattr(importlib.import_module(pkg.replace('/', '.')), name)
    except (ImportError, AttributeError, ValueError):
        raise ValueError(f'message type {msgtype!r} cannot be imported') from None


class BagRecorder(ParamNode):
    """Write the run's topics, serialized, into a bag."""

    #: a recorder takes what it can match, and is no input of the robot: a topic it could
    #: not match is missing from the bag, and the analysis names what it then cannot compute
    REPORT_INCOMPATIBLE = False

    def __init__(self, **kwargs):
        super().__init__('bag_recorder', **kwargs)
        output = self.param('output', '', 'the bag directory to create (must not exist)',
                            read_only=True)
        topics = self.param('topics', [t.name for t in TOPICS], 'the topics to record '
                            '(names of rrr_redundancy.recording.TOPICS, or name:pkg/msg/Type)',
                            read_only=True)
        nodes = self.param('parameter_nodes', list(SUITE), 'nodes whose parameters are '
                           'written at the start', read_only=True)
        if not output:
            raise ValueError('parameter output: the bag directory to create is needed')
        specs = []
        for entry in topics:
            name, _, msgtype = entry.partition(':')
            known = BY_NAME.get(name)
            if not msgtype and known is None:
                raise ValueError(f'parameter topics: {name!r} is not a topic of the run; '
                                 f'give its type as {name}:pkg/msg/Type')
            specs.append((name, msgtype or known.msgtype, bool(known and known.latched)))
        classes = [message_class(t) for _, t, _ in specs]     # (before the bag exists)
        self.writer = BagWriter(output)
        self.writer.set_custom_data('namespace', self.get_namespace())
        self.counts = {}
        for (name, msgtype, latched), cls in zip(specs, classes):
            # the suite's topics in this node's namespace, under the name recorded on
            recorded = in_namespace(name, self.get_namespace())
            self.writer.add_topic(recorded, msgtype, latched)
            self.counts[name] = 0
            self.create_subscription(cls, recorded, self._writer_of(name, recorded),
                                     recording_qos(latched), raw=True)
        # node -> the client of its request in flight (None: to ask); empty when all answered
        self.pending = {n: None for n in nodes} if '/parameter_events' in self.counts else {}
        self.snapshots = 0
        self.snapshot_timer = self.create_timer(0.2, self.snapshot_parameters)
        self.create_timer(1.0, self.publish_diagnostics)
        self.ready = True

    def _writer_of(self, topic: str, recorded: str):
        def write(data: bytes):
            self.writer.write(recorded, self.now_ns(), data)
            self.counts[topic] += 1
        write.__name__ = f'record {recorded}'
        return write

    def snapshot_parameters(self):
        """Ask every node not snapshotted yet for its parameters (one request at a time)."""
        if not self.pending:
            self.snapshot_timer.cancel()      # every node answered
            return
        for node, step in self.pending.items():
            if step is not None:
                continue
            lister = self.create_client(ListParameters, f'{node}/list_parameters')
            if not lister.service_is_ready():
                self.destroy_client(lister)
                continue
            future = lister.call_async(ListParameters.Request())
            self.pending[node] = lister
            future.add_done_callback(lambda f, n=node: self._listed(n, f))

    def _listed(self, node, future):
        self.destroy_client(self.pending[node])
        names = list(future.result().result.names)
        getter = self.create_client(GetParameters, f'{node}/get_parameters')
        self.pending[node] = getter
        req = GetParameters.Request(names=names)
        getter.call_async(req).add_done_callback(
            lambda f, n=node, names=names: self._got(n, names, f))

    def _got(self, node, names, future):
        self.destroy_client(self.pending.pop(node))
        event = ParameterEvent(node=in_namespace(f'/{node}', self.get_namespace()))
        event.stamp = self.get_clock().now().to_msg()
        event.new_parameters = [Parameter(name=n, value=v)
                                for n, v in zip(names, future.result().values)]
        self.writer.write('/parameter_events', self.now_ns(), serialize_message(event))
        self.snapshots += 1

    def publish_diagnostics(self):
        """Publish what was written so far."""
        receiving = sorted(t for t, n in self.counts.items() if n)
        self.publish_status(DiagnosticStatus.OK[0], f'recording {self.writer.path}', {
            'output': self.writer.path, 'messages': self.writer.count,
            'topics_with_messages': ' '.join(receiving),
            'parameter_snapshots': self.snapshots,
            'parameter_snapshots_pending': ' '.join(sorted(self.pending))})

    def destroy_node(self):
        """Close the bag, then the node."""
        self.writer.close()
        return super().destroy_node()


def main(args=None):
    """Run the bag_recorder node."""
    return run(BagRecorder, args)


if __name__ == '__main__':
    raise SystemExit(main())
