"""
The samples in effect: a timeline rebuilt from trajectories that replace each other.

Every node of the suite publishes time-parameterized trajectories ahead of time, and a new
one replaces, from its first sample on, whatever was sent before (the replacement rule of
ros2_control's joint_trajectory_controller, without its bridge from the state at arrival to
the first point: see :mod:`.jtc`). :class:`Timeline` keeps the result: for every grid time,
the sample of the newest trajectory that covers it. Kinematics reads the actuator setpoint
in effect from it, the monitor the pose, delta and actuator setpoints of a run.
"""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np


class Timeline:
    """
    Samples (times (N,) in ns, values (N, m)) in effect after a sequence of replacements.

    ``keep_ns`` bounds the history kept before the newest trajectory's first sample, the
    last two samples before it always included (None: keep everything, for a recording).
    """

    def __init__(self, width: int, keep_ns: Optional[int] = None):
        self.t_ns = np.zeros(0, dtype=np.int64)
        self.values = np.zeros((0, int(width)))
        self.keep_ns = keep_ns
        self.version = 0                  # counts the replacements (what changed since)

    def __len__(self) -> int:
        return len(self.t_ns)

    def add(self, t_ns, values):
        """Replace everything from ``t_ns[0]`` on by these samples (``t_ns`` increasing)."""
        t_ns = np.asarray(t_ns, dtype=np.int64)
        values = np.asarray(values, dtype=float).reshape(len(t_ns), -1)
        if len(t_ns) == 0:
            return
        cut = int(np.searchsorted(self.t_ns, t_ns[0], side='left'))
        start = 0
        if self.keep_ns is not None:      # (the last two samples before are always kept)
            start = min(int(np.searchsorted(self.t_ns, t_ns[0] - self.keep_ns, side='left')),
                        max(cut - 2, 0))
        self.t_ns = np.concatenate([self.t_ns[start:cut], t_ns])
        self.values = np.concatenate([self.values[start:cut], values])
        self.version += 1

    def shift(self, offset_ns: int):
        """Move every sample by ``offset_ns`` (onto a clock that jumped by that much)."""
        self.t_ns = self.t_ns + np.int64(offset_ns)
        self.version += 1

    def at(self, t_ns: int) -> Optional[Tuple[int, np.ndarray]]:
        """Return (time, values) of the sample in effect at ``t_ns`` (None before any)."""
        i = int(np.searchsorted(self.t_ns, t_ns, side='right')) - 1
        if i < 0:
            return None
        return int(self.t_ns[i]), self.values[i]

    def end_ns(self) -> Optional[int]:
        """Return the time of the last sample (None when empty)."""
        return int(self.t_ns[-1]) if len(self.t_ns) else None

    def window(self, t0_ns: int, t1_ns: int) -> Tuple[np.ndarray, np.ndarray]:
        """Return the samples with ``t0_ns <= t < t1_ns``."""
        a = int(np.searchsorted(self.t_ns, t0_ns, side='left'))
        b = int(np.searchsorted(self.t_ns, t1_ns, side='left'))
        return self.t_ns[a:b], self.values[a:b]
