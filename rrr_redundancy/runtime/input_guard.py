"""
A node's first check of each message on an input topic: its size and its rate.

A message that is larger than any the suite sends (10 MB on a trajectory topic, say) would
cost the node seconds to decode and check, and a topic that arrives far faster than its
publisher's rate (a stray node, or one gone haywire, publishing in a loop) would cost it
more than its share of the CPU: either starves its watchdogs. :class:`InputGuard` judges
the raw bytes before anything is decoded, at a few microseconds per message:

* **size**: more than ``max_bytes`` is refused;
* **rate**: the messages that arrive (refused ones included) are counted over a sliding
  window of :data:`WINDOW_S`; when ``round(max_rate_hz * WINDOW_S)`` came within one
  window, the next is over the rate: a **flood**. While a flood lasts, and for one window
  after the last message over the rate (the flood's own messages leave the window one
  window after it ended: a second after it at most), **every** message is refused, so
  that nothing of a flood is read. The bursts of a legitimate publisher (a chunk after
  every command besides the periodic ones) pass, and so does a backlog released at once
  after a stall (a queue's depth at most).

What a refusal means is the node's to decide: kinematics holds on it (a latched fault
until its reset, refused while :meth:`InputGuard.flooding`), the manager faults, the
hardware interface deactivates. Plain Python, no ROS; times in ns.
"""

from __future__ import annotations

import collections
from typing import Optional

__all__ = ['InputGuard', 'WINDOW_S']

#: the window (s) over which a rate is judged: long enough that its count (50 a second:
#: 25) holds twice the backlog a reliable queue of depth 10 (the trajectories' QoS) releases
#: at once after its subscriber stalled, which is no flood
WINDOW_S = 0.5


class InputGuard:
    """
    Refuse a message on ``topic`` that is too large, beyond the topic's rate, or in a flood.

    ``max_bytes``: the largest serialized message taken (bytes); ``max_rate_hz``: the
    highest sustained rate (messages per second, over :data:`WINDOW_S`: at least two a
    window).
    """

    def __init__(self, topic: str, max_bytes: int, max_rate_hz: float):
        if not max_bytes > 0:
            raise ValueError(f'max_bytes must be > 0, got {max_bytes}')
        if not round(max_rate_hz * WINDOW_S) >= 2:
            raise ValueError(f'max_rate_hz must be at least {2.0 / WINDOW_S:g} (two messages '
                             f'per {WINDOW_S:g} s window), got {max_rate_hz}')
        self.topic = topic
        self.max_bytes = int(max_bytes)
        self.max_rate_hz = float(max_rate_hz)
        self.window_ns = int(WINDOW_S * 1e9)
        self.count = int(round(max_rate_hz * WINDOW_S))          # taken per window
        self.arrivals: collections.deque = collections.deque(maxlen=self.count)
        self.refused_size = self.refused_rate = 0
        self.last_kind: Optional[str] = None          # 'size' or 'rate': the last refusal's
        self.last_flood_ns: Optional[int] = None      # when a message was last over the rate
        self.last_flood = ''                          # why (the first of the latest flood)

    def admit(self, size: int, now_ns: int) -> Optional[str]:
        """Return why a message of ``size`` bytes arriving at ``now_ns`` is refused, or None."""
        times = self.arrivals
        over = len(times) == times.maxlen and now_ns - times[0] < self.window_ns
        span = (now_ns - times[0]) * 1e-9 if times else 0.0
        times.append(now_ns)
        if over or self.flooding(now_ns):
            self.refused_rate += 1
            self.last_kind = 'rate'
            if over:
                if not self.flooding(now_ns):             # a new flood: say how it began
                    self.last_flood = (f'{self.topic}: {self.count + 1} messages within '
                                       f'{span:.3f} s, over the {self.count} per '
                                       f'{WINDOW_S:g} s taken ({self.max_rate_hz:g} a second)')
                self.last_flood_ns = now_ns
            return self.last_flood
        if size > self.max_bytes:
            self.refused_size += 1
            self.last_kind = 'size'
            return (f'{self.topic}: a message of {size} bytes, over the {self.max_bytes} '
                    f'bytes taken')
        return None

    def flooding(self, now_ns: int) -> str:
        """Return why messages are refused as a flood now (until a window after it), or ''."""
        if self.last_flood_ns is not None and now_ns - self.last_flood_ns < self.window_ns:
            return f'still flooded: {self.last_flood}'
        return ''

    def summary(self) -> str:
        """Return ``topic=refused by size/by rate`` (the nodes' ``refused_unread``)."""
        return f'{self.topic}={self.refused_size}/{self.refused_rate}'
