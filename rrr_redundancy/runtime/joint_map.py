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
        self._names_seen: Optional[tuple] = None     # the last message's names, and ...
        self._where_seen: tuple = ()                 # ... the four joints' places in them

    def read(self, msg, now_ns: int) -> JointReading:
        """
        Return the reading of ``msg`` (a JointState or its JointStateArrays).

        ``now_ns``: the receipt time, used as the stamp when the message's is zero. Raises
        ValueError naming the joint for a missing joint or a non-finite position. Plain
        floats until the result: it runs at every /joint_states message of three nodes.
        """
        where = self._where(msg.name)
        n_pos, n_vel = len(msg.position), len(msg.velocity)
        pos, vel = [0.0] * 4, [math.nan] * 4
        for k, i in enumerate(where):
            p = float(msg.position[i]) if i < n_pos else math.nan
            if not math.isfinite(p):
                raise ValueError(f'joint {self.names[k]!r} position is {p}')
            pos[k] = p
            if i < n_vel:
                vel[k] = float(msg.velocity[i])
        stamp = _stamp_ns(msg) or int(now_ns)
        derived = [not math.isfinite(v) for v in vel]
        hist = self.history
        if hist and stamp < hist[-1][0]:
            hist.clear()                   # ROS time went back (a jump): derive from here on
        while len(hist) > 1 and stamp - hist[1][0] >= self.min_span_ns:
            hist.popleft()                 # keep the newest reading at least min_span back
        if any(derived):
            old_ns, old = hist[0] if hist else (stamp, pos)
            span = (stamp - old_ns) * 1e-9
            for k in range(4):
                if derived[k]:
                    vel[k] = (pos[k] - old[k]) / span if stamp - old_ns >= self.min_span_ns \
                        else math.nan
        if not hist or stamp > hist[-1][0]:
            hist.append((stamp, pos))
        self.last = JointReading(stamp, np.array(pos), np.array(vel), np.array(derived))
        return self.last

    def _where(self, names) -> tuple:
        """Return the index in ``names`` of each of the four joints (cached by ``names``)."""
        names = tuple(names)
        if names != self._names_seen:
            where = []
            for name in self.names:
                try:
                    where.append(names.index(name))
                except ValueError:
                    raise ValueError(f'joint {name!r} is not in /joint_states (names '
                                     f'{list(names)})') from None
            self._names_seen, self._where_seen = names, tuple(where)
        return self._where_seen


def _stamp_ns(msg) -> int:
    """Return the stamp (ns) of a JointState or a JointStateArrays."""
    stamp = getattr(msg, 'stamp_ns', None)
    if stamp is not None:
        return int(stamp)
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)
