"""A watchdog on event times (ns): trips when nothing was fed for its timeout."""

from __future__ import annotations

import math
from typing import Optional


class Watchdog:
    """Trip when no event was fed for ``timeout`` seconds (times in ns)."""

    def __init__(self, timeout: float):
        self.timeout = float(timeout)
        self.last: Optional[int] = None

    def feed(self, now_ns: int):
        """Record an event."""
        self.last = now_ns

    def age(self, now_ns: int) -> float:
        """Return the seconds since the last event (inf if none)."""
        return math.inf if self.last is None else (now_ns - self.last) * 1e-9

    def expired(self, now_ns: int) -> bool:
        """Whether the timeout elapsed."""
        return self.age(now_ns) > self.timeout
