"""
A plain rclpy recorder writing MCAP with the mcap library, as ``ros2 bag record -s mcap``.

Independent of the package's bag_recorder (rosbags).

    python plain_recorder.py OUT.mcap

Subscribes raw to the documented topics (latched ones transient local), writes every
message as received (CDR, stamped with the receipt time) into one MCAP file with the
``ros2`` profile and ``ros2msg`` schemas, and prints ``receiving <topic>`` once per topic.
SIGINT or SIGTERM finishes the file. No parameter snapshot: like ``ros2 bag record``.
"""

import sys

from mcap.writer import Writer
import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.typesys import get_typestore, Stores
from rrr_redundancy.recording import TOPICS
from tool_process import message_class, spin_until_signalled


def main(path):
    rclpy.init()
    node = Node('plain_recorder')
    store = get_typestore(Stores.ROS2_JAZZY)
    out = open(path, 'wb')
    writer = Writer(out)
    writer.start(profile='ros2', library='plain_recorder')
    seen = set()

    def record(channel, topic):
        def cb(data):
            now = node.get_clock().now().nanoseconds
            writer.add_message(channel, log_time=now, data=data, publish_time=now)
            if topic not in seen:
                seen.add(topic)
                print(f'receiving {topic}', flush=True)
        return cb

    for t in TOPICS:
        cls = message_class(t.msgtype)
        text, _ = store.generate_msgdef(t.msgtype, ros_version=2)
        schema = writer.register_schema(t.msgtype, 'ros2msg', text.encode())
        channel = writer.register_channel(t.name, 'cdr', schema)
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if t.latched
                         else DurabilityPolicy.VOLATILE)
        node.create_subscription(cls, t.name, record(channel, t.name), qos, raw=True)
    try:
        spin_until_signalled(node)
    finally:
        writer.finish()
        out.close()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main(sys.argv[1])
