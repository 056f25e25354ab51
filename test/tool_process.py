"""
What the test tools that run as their own processes share (stray_publisher, plain_recorder).

They are started as ``python test/<tool>.py``, so this module is found beside them.
"""

import importlib
import signal

import rclpy


def message_class(type_name: str):
    """Return the message class of ``pkg/msg/Name``."""
    pkg, _, name = type_name.rpartition('/')
    return getattr(importlib.import_module(pkg.replace('/', '.')), name)


def spin_until_signalled(node):
    """Print ``ready``, spin ``node`` until SIGINT or SIGTERM, then return."""
    stop = []
    signal.signal(signal.SIGINT, lambda *a: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
    print('ready', flush=True)
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.1)
