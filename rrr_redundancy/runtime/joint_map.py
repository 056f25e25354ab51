"""
One joint map for every node: the test bed's names of theta_1..3 and delta in /joint_states.

A real ``joint_state_broadcaster`` publishes every joint of the hardware, passive and
unrelated ones included, in its own order, and writes NaN for an interface the hardware does
not export (often the velocity; ros2_control-jazzy-notes.md). :class:`JointReader` reads one
message into the suite's order (theta_1, theta_2, theta_3, delta, :data:`JOINT_NAMES`):

* a joint is found by its name (``joint_names``, the bed's name of each of the four, in the
  suite's order); the other joints of the message are ignored;
* a missing joint, or a position that is not finite, makes the message unusable: ValueError
  naming the joint and the value (the caller refuses it, and a watchdog sees the silence);
* a velocity is used only where it is finite; elsewhere (NaN, or no velocity array) it is
  derived from the positions, by the stamps (the receipt times when the stamps are zero),
  over at least ``min_span`` (20 ms: at a 1 kHz broadcaster one 40 um step of delta over
  one period would read 40 mm/s, eight times the manager's settle tolerance; over 20 ms it
  is 2 mm/s), and NaN until readings span that long.

Nothing here touches ROS: it reads :class:`~.cdr.JointStateArrays` and JointState messages.
"""

from __future__ import annotations

import collections
import math
from typing import NamedTuple, Optional, Sequence

import numpy as np

from .trajectory_gate import JOINT_NAMES

__all__ = ['check_joint_names', 'JointReader', 'JointReading', 'JOINT_NAMES']


def check_joint_names(names) -> Optional[str]:
    """Return why ``names`` is not a joint map (4 distinct non-empty names), else None."""
    names = list(names)
    named = all(isinstance(n, str) and n.strip() for n in names)
    if len(names) != 4 or len(set(names)) != 4 or not named:
        return f'needs the 4 distinct names of theta_1, theta_2, theta_3, delta, got {names}'
    return None


class JointReading(NamedTuple):
    """One /joint_states message in the suite's order."""

    stamp_ns: int              #: the message's stamp (its receipt time when zero)
    position: np.ndarray       #: (4,) theta_1..3 (rad), delta (m)
    velocity: np.ndarray       #: (4,) rad/s, m/s: measured where finite, else derived; NaN
    derived: np.ndarray        #: (4,) bool: the velocity was derived from the positions


class JointReader:
    """
    Read /joint_states by the bed's joint names; derive what the hardware does not give.

    ``joint_names``: the four names to read, in the order of the arrays returned (the
    suite's order, or a controller's in the hardware interface).
    """

    def __init__(self, joint_names: Sequence[str] = JOINT_NAMES, min_span: float = 0.02):
        why = check_joint_names(joint_names)
        if why:
            raise ValueError(f'joint_names {why}')
        self.names = tuple(joint_names)
        self.min_span_ns = int(min_span * 1e9)
        self.last: Optional[JointReading] = None
        self.history: collections.deque = collections.deque(maxlen=4096)   # (stamp, pos)

    def read(self, msg, now_ns: int) -> JointReading:
        """
        Return the reading of ``msg`` (a JointState or its JointStateArrays).

        ``now_ns``: the receipt time, used as the stamp when the message's is zero. Raises
        ValueError naming the joint for a missing joint or a non-finite position.
        """
        names = list(msg.name)
        pos = np.empty(4)
        vel = np.full(4, math.nan)
        for k, name in enumerate(self.names):
            try:
                i = names.index(name)
            except ValueError:
                raise ValueError(f'joint {name!r} is not in /joint_states (names {names})') \
                    from None
            p = float(msg.position[i]) if i < len(msg.position) else math.nan
            if not math.isfinite(p):
                raise ValueError(f'joint {name!r} position is {p}')
            pos[k] = p
            if i < len(msg.velocity):
                vel[k] = float(msg.velocity[i])
        stamp = _stamp_ns(msg) or int(now_ns)
        derived = ~np.isfinite(vel)
        hist = self.history
        if hist and stamp < hist[-1][0]:
            hist.clear()                   # ROS time went back (a jump): derive from here on
        while len(hist) > 1 and stamp - hist[1][0] >= self.min_span_ns:
            hist.popleft()                 # keep the newest reading at least min_span back
        if derived.any():
            est = np.full(4, math.nan)
            if hist and stamp - hist[0][0] >= self.min_span_ns:
                est = (pos - hist[0][1]) / ((stamp - hist[0][0]) * 1e-9)
            vel = np.where(derived, est, vel)
        if not hist or stamp > hist[-1][0]:
            hist.append((stamp, pos))
        self.last = JointReading(stamp, pos, vel, derived)
        return self.last


def _stamp_ns(msg) -> int:
    """Return the stamp (ns) of a JointState or a JointStateArrays."""
    stamp = getattr(msg, 'stamp_ns', None)
    if stamp is not None:
        return int(stamp)
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)
