"""
Writing a rosbag2 bag: ``metadata.yaml`` and one MCAP file of CDR messages.

The bag is written with `rosbags <https://gitlab.com/ternaris/rosbags>`_ (rosbag2 format
version 9, as ROS 2 Jazzy writes it), so ``ros2 bag info``, ``ros2 bag play`` and
Foxglove open it. The messages are stored as received: the serialized CDR bytes of a raw
subscription, stamped with their receipt time (ns), as ``ros2 bag record`` does. Message
definitions come from rosbags' ROS 2 Jazzy type store, so the bag describes every type
without a ROS installation.
"""

from __future__ import annotations

import os
from typing import Dict, Optional

from .topics import BY_NAME


class BagError(ValueError):
    """A bag cannot be written or read (the message says why, on one line)."""


def _qos(latched: bool):
    """Return the QoS the suite's publishers offer on a topic, in rosbags' terms."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)
    infinite = QosTime(9223372036, 854775807)     # RMW_DURATION_INFINITE, as rosbag2 writes it
    return Qos(QosHistory.KEEP_LAST, 10 if latched else 100, QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               infinite, infinite, QosLiveliness.AUTOMATIC, infinite, False)


class BagWriter:
    """
    A rosbag2 bag being written; :meth:`write` takes serialized messages.

    ``path`` is the bag's directory; it must not exist (rosbag2's rule). Topics are added
    on their first message, with the type given then (or the one of
    :data:`~.topics.TOPICS`). Use as a context manager, or call :meth:`close`: the MCAP
    file gets its summary and ``metadata.yaml`` its counts only then.
    """

    def __init__(self, path: str):
        try:
            from rosbags.rosbag2 import StoragePlugin, Writer
            from rosbags.typesys import get_typestore, Stores
        except ImportError as exc:              # an extra of the package (setup.py: bags)
            raise BagError(f'writing bags needs rosbags (pip install rosbags): {exc}') \
                from None
        if os.path.exists(path):
            raise BagError(f'{path} exists: a bag is written into a new directory')
        self.path = path
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: Dict[str, object] = {}
        self.count = 0

    def add_topic(self, topic: str, msgtype: Optional[str] = None, latched: bool = None):
        """Add a topic (``msgtype`` like ``std_msgs/msg/String``); return its connection."""
        if topic in self._connections:
            return self._connections[topic]
        known = BY_NAME.get(topic)
        msgtype = msgtype or (known.msgtype if known else None)
        if msgtype is None:
            raise BagError(f'topic {topic}: no message type given and none known')
        if msgtype not in self.typestore.types:
            raise BagError(f'topic {topic}: message type {msgtype} is not in the ROS 2 '
                           f'Jazzy type store')
        if latched is None:
            latched = bool(known and known.latched)
        conn = self._writer.add_connection(topic, msgtype, typestore=self.typestore,
                                           offered_qos_profiles=[_qos(latched)])
        self._connections[topic] = conn
        return conn

    def write(self, topic: str, t_ns: int, data: bytes, msgtype: Optional[str] = None):
        """Write one serialized (CDR) message received at ``t_ns`` (ns since the epoch)."""
        conn = self._connections.get(topic) or self.add_topic(topic, msgtype)
        self._writer.write(conn, int(t_ns), bytes(data))
        self.count += 1

    def serialize(self, msg, msgtype: str) -> bytes:
        """Serialize a rosbags message object of ``msgtype`` to CDR."""
        return bytes(self.typestore.serialize_cdr(msg, msgtype))

    def set_custom_data(self, key: str, value: str):
        """Store a string in ``metadata.yaml`` (``custom_data``)."""
        self._writer.set_custom_data(key, value)

    def close(self):
        """Finish the MCAP file and write ``metadata.yaml``."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
