"""
A stray publisher for the node tests, as its own process: a topic, a type, a QoS and a rate.

    python stray_publisher.py TOPIC TYPE [--best-effort] [--rate HZ] [--name NODE]

``TYPE`` is ``pkg/msg/Name``; it publishes the default message of that type every
``1 / HZ`` s (10 Hz by default), reliable and volatile with depth 10 unless
``--best-effort``. Prints ``ready`` once the publisher exists; SIGINT or SIGTERM ends it.
"""

import argparse
import sys

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from tool_process import message_class, spin_until_signalled


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('topic')
    parser.add_argument('type', help='pkg/msg/Name')
    parser.add_argument('--best-effort', action='store_true')
    parser.add_argument('--rate', type=float, default=10.0)
    parser.add_argument('--name', default='stray_publisher')
    args = parser.parse_args(argv)
    cls = message_class(args.type)
    rclpy.init()
    node = rclpy.create_node(args.name)
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.BEST_EFFORT if args.best_effort
                     else ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    pub = node.create_publisher(cls, args.topic, qos)
    node.create_timer(1.0 / args.rate, lambda: pub.publish(cls()))
    try:
        spin_until_signalled(node)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
