"""
A node's first check of each message on an input topic: its size and its rate.

A message that is larger than any the suite sends (10 MB on a trajectory topic, say) would
cost the node seconds to decode and check, and a topic that arrives far faster than its
publisher's rate (a stray node, or one gone haywire, publishing in a loop) would cost it
more than its share of the CPU: either starves its watchdogs. :class:`InputGuard` judges
the raw bytes before anything is decoded, at a few microseconds per message:

* **size**: more than ``max_bytes`` is refused;
* **rate**: more than ``max_rate_hz`` sustained over :data:`WINDOW_S` is refused. At most
  ``max_rate_hz * WINDOW_S`` messages are admitted in any window of that length, so the
  bursts of a legitimate publisher (a chunk after every command besides the periodic ones)
  pass, and so does a backlog released at once after a stall (a queue's depth at most),
  while a flood is refused within one window of its start.

What a refusal means is the node's to decide: kinematics holds on it (a latched fault
until its reset), the manager faults. The rate refused is reported as measured over the
window. Plain Python, no ROS; times in ns.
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
    Refuse a message on ``topic`` that is too large or beyond the topic's rate.

    ``max_bytes``: the largest serialized message taken (bytes); ``max_rate_hz``: the
    highest sustained rate (messages per second, over :data:`WINDOW_S`).
    """

    def __init__(self, topic: str, max_bytes: int, max_rate_hz: float):
        if not max_bytes > 0:
            raise ValueError(f'max_bytes must be > 0, got {max_bytes}')
        if not max_rate_hz * WINDOW_S >= 1.0:
            raise ValueError(f'max_rate_hz must be at least {1.0 / WINDOW_S:g} (one message '
                             f'per {WINDOW_S:g} s window), got {max_rate_hz}')
        self.topic = topic
        self.max_bytes = int(max_bytes)
        self.max_rate_hz = float(max_rate_hz)
        self.window_ns = int(WINDOW_S * 1e9)
        self.admitted: collections.deque = collections.deque(
            maxlen=int(max_rate_hz * WINDOW_S))       # arrival times of the latest admitted
        self.refused_size = self.refused_rate = 0
        self.last_kind: Optional[str] = None          # 'size' or 'rate': the last refusal's
        self.last_flood_ns: Optional[int] = None      # when a message was last over the rate
        self.last_flood = ''

    def admit(self, size: int, now_ns: int) -> Optional[str]:
        """
        Return why a message of ``size`` bytes arriving at ``now_ns`` is refused, or None.

        An admitted message counts towards the rate; a refused one does not, so a flood is
        refused for as long as it lasts and the topic's own rate passes again after it.
        """
        if size > self.max_bytes:
            self.refused_size += 1
            self.last_kind = 'size'
            return (f'{self.topic}: a message of {size} bytes, over the {self.max_bytes} '
                    f'bytes taken')
        times = self.admitted
        if len(times) == times.maxlen and now_ns - times[0] < self.window_ns:
            self.refused_rate += 1
            span = (now_ns - times[0]) * 1e-9
            self.last_kind, self.last_flood_ns = 'rate', now_ns
            self.last_flood = (f'{self.topic}: {len(times) + 1} messages within {span:.3f} s, '
                               f'over the {self.max_rate_hz:g} per second taken')
            return self.last_flood
        times.append(now_ns)
        return None

    def flooding(self, now_ns: int) -> str:
        """Return the last excess of rate if it came within the last window, else ''."""
        if self.last_flood_ns is not None and now_ns - self.last_flood_ns < self.window_ns:
            return f'still flooded: {self.last_flood}'
        return ''
