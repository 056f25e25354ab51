"""
Plausibility of the measured joint positions against the commands in effect (kinematics').

A measurement that is implausible is a fault of the feedback, whatever the commands do:

* a joint missing from ``/joint_states``, or a position that is not finite (read by
  :class:`~rrr_redundancy.runtime.joint_map.JointReader`, which names the joint);
* a **tracking error**: ``|measured - commanded| > tracking`` for a joint, with the command
  the one in effect at the measurement's stamp (what the controller was given to follow);
* a **frozen encoder** (or a stuck actuator: the readings cannot tell them apart): a joint
  whose measurement does not change at all over ``frozen_time`` while its command moves by
  more than ``frozen_motion`` over the same stamps. A quantized encoder of a moving joint
  changes its reading; a frozen one keeps the last value, and the tracking error alone
  would catch it only once the command is ``tracking`` away. A tracking error of a joint
  whose reading has not changed while its command moved says so too.

:class:`FeedbackCheck` judges one reading at a time (times in ns, positions in rad and m,
in the suite's joint order ``theta_1..3, delta``). Plain Python, no ROS.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional, Sequence, Tuple

import numpy as np

from .trajectory_gate import JOINT_NAMES

__all__ = ['FeedbackCheck', 'FeedbackLimits']

_UNITS = ('rad', 'rad', 'rad', 'm')


@dataclass(frozen=True)
class FeedbackLimits:
    """
    The limits of :class:`FeedbackCheck`.

    ``tracking`` (4,): the largest |measured - commanded| per joint (rad, rad, rad, m);
    ``frozen_time`` (s): how long an unchanged reading of a moving joint is plausible;
    ``frozen_motion`` (4,): how far (rad, m) its command may move meanwhile.
    """

    tracking: Tuple[float, ...] = (0.05, 0.05, 0.05, 0.005)
    frozen_time: float = 0.25
    frozen_motion: Tuple[float, ...] = (0.01, 0.01, 0.01, 0.001)

    def __post_init__(self):
        for name in ('tracking', 'frozen_motion'):
            v = tuple(float(x) for x in getattr(self, name))
            if len(v) != 4 or not all(math.isfinite(x) and x > 0.0 for x in v):
                raise ValueError(f'{name} must be 4 finite values > 0 (theta_1..3 rad, '
                                 f'delta m), got {list(getattr(self, name))}')
            object.__setattr__(self, name, v)
        if not (math.isfinite(self.frozen_time) and self.frozen_time > 0.0):
            raise ValueError(f'frozen_time must be a finite time > 0 (s), got '
                             f'{self.frozen_time}')


class FeedbackCheck:
    """
    Judge each measurement against the command in effect; return why it is implausible.

    ``limits``: :class:`FeedbackLimits`; ``names``: the four joints' names for the reasons.
    It runs at every /joint_states message, so it works on plain floats: numpy's cost per
    call on arrays of four is several times the arithmetic.
    """

    def __init__(self, limits: FeedbackLimits = FeedbackLimits(),
                 names: Sequence[str] = JOINT_NAMES):
        self.limits = limits
        self.names = tuple(names)
        self.tracking = limits.tracking
        self.motion = limits.frozen_motion
        self.frozen_ns = int(limits.frozen_time * 1e9)
        self.clear()

    def clear(self):
        """Forget the readings (after a fault is cleared, or when nothing is commanded)."""
        self.last_ns: Optional[int] = None
        self.value = [math.nan] * 4     # each joint's reading since ...
        self.since = [0] * 4            # ... this stamp (ns)
        self.count = [0] * 4            # ... over this many readings
        self.cmd_lo = [math.inf] * 4    # its command's range meanwhile
        self.cmd_hi = [-math.inf] * 4
        self._worst = [0.0] * 4         # the largest |error| / tracking since the last clear

    @property
    def worst(self) -> np.ndarray:
        """(4,): the largest |measured - commanded| / tracking of each joint since clear."""
        return np.array(self._worst)

    def check(self, stamp_ns: int, measured, commanded) -> Optional[str]:
        """
        Return why ``measured`` (4,) at ``stamp_ns`` is implausible, else None.

        ``commanded``: the command in effect at ``stamp_ns`` (4,), or None when nothing was
        commanded yet (only the measurement itself is judged then: nothing to track). O(1)
        per reading: each joint keeps how long its reading has been unchanged and how far
        its command moved meanwhile.
        """
        q = [float(v) for v in measured]
        if len(q) != 4:
            raise ValueError(f'measured has {len(q)} positions, not 4')
        for j in range(4):
            if not math.isfinite(q[j]):
                return f'joint {self.names[j]!r} position is {q[j]}'
        if commanded is None:
            self.clear()
            return None
        c = [float(v) for v in commanded]
        if len(c) != 4:
            raise ValueError(f'commanded has {len(c)} positions, not 4')
        if self.last_ns is None or stamp_ns > self.last_ns:   # (an older one: no history)
            self.last_ns = int(stamp_ns)
            for j in range(4):
                if q[j] != self.value[j]:       # a new reading: its history starts here
                    self.value[j], self.since[j], self.count[j] = q[j], self.last_ns, 1
                    self.cmd_lo[j] = self.cmd_hi[j] = c[j]
                else:
                    self.count[j] += 1
                    self.cmd_lo[j] = min(self.cmd_lo[j], c[j])
                    self.cmd_hi[j] = max(self.cmd_hi[j], c[j])
        worst_j, worst, frozen_j = -1, 1.0, -1
        for j in range(4):
            ratio = abs(q[j] - c[j]) / self.tracking[j]
            if ratio > self._worst[j]:
                self._worst[j] = ratio
            if ratio > worst:
                worst_j, worst = j, ratio
            if frozen_j < 0 and self._still(j) and \
                    self.last_ns - self.since[j] >= self.frozen_ns:
                frozen_j = j
        if worst_j >= 0:
            j, u = worst_j, _UNITS[worst_j]
            why = (f'tracking error of {self.names[j]} {abs(q[j] - c[j]):.6g} {u} > '
                   f'{self.tracking[j]:g} {u} (measured {q[j]:.6g}, commanded {c[j]:.6g})')
            return self._why_still(j, q[j]) + '; ' + why if self._still(j) else why
        if frozen_j >= 0:
            return self._why_still(frozen_j, q[frozen_j])
        return None

    def _still(self, j: int) -> bool:
        """Whether joint ``j``'s reading stayed while its command moved beyond the limit."""
        return self.cmd_hi[j] - self.cmd_lo[j] > self.motion[j] and self.count[j] > 1

    def _why_still(self, j: int, reading: float) -> str:
        u = _UNITS[j]
        return (f'{self.names[j]} reads {reading:.6g} {u} unchanged for '
                f'{(self.last_ns - self.since[j]) * 1e-9:.3f} s while its command moved '
                f'{self.cmd_hi[j] - self.cmd_lo[j]:.6g} {u} (a frozen encoder or a stuck '
                f'actuator)')
