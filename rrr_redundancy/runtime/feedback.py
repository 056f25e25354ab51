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
    """

    def __init__(self, limits: FeedbackLimits = FeedbackLimits(),
                 names: Sequence[str] = JOINT_NAMES):
        self.limits = limits
        self.names = tuple(names)
        self.tracking = np.asarray(limits.tracking)
        self.motion = np.asarray(limits.frozen_motion)
        self.frozen_ns = int(limits.frozen_time * 1e9)
        self.worst = np.zeros(4)      # the largest |error| / tracking since the last clear
        self.clear()

    def clear(self):
        """Forget the readings (after a fault is cleared, or when nothing is commanded)."""
        self.last_ns: Optional[int] = None
        self.value = np.full(4, math.nan)         # each joint's reading since ...
        self.since = np.zeros(4, dtype=np.int64)  # ... this stamp (ns)
        self.count = np.zeros(4, dtype=np.int64)  # ... over this many readings
        self.cmd_lo = np.full(4, math.inf)        # its command's range meanwhile
        self.cmd_hi = np.full(4, -math.inf)
        self.worst = np.zeros(4)

    def check(self, stamp_ns: int, measured, commanded) -> Optional[str]:
        """
        Return why ``measured`` (4,) at ``stamp_ns`` is implausible, else None.

        ``commanded``: the command in effect at ``stamp_ns`` (4,), or None when nothing was
        commanded yet (only the measurement itself is judged then: nothing to track). O(1)
        per reading: each joint keeps how long its reading has been unchanged and how far
        its command moved meanwhile.
        """
        q = np.asarray(measured, dtype=float).reshape(4)
        bad = ~np.isfinite(q)
        if bad.any():
            j = int(np.flatnonzero(bad)[0])
            return f'joint {self.names[j]!r} position is {q[j]}'
        if commanded is None:
            self.clear()
            return None
        c = np.asarray(commanded, dtype=float).reshape(4)
        if self.last_ns is None or stamp_ns > self.last_ns:   # (an older one: no history)
            self.last_ns = int(stamp_ns)
            new = q != self.value
            self.value = np.where(new, q, self.value)
            self.since = np.where(new, int(stamp_ns), self.since)
            self.count = np.where(new, 1, self.count + 1)
            self.cmd_lo = np.where(new, c, np.minimum(self.cmd_lo, c))
            self.cmd_hi = np.where(new, c, np.maximum(self.cmd_hi, c))
        moved = self.cmd_hi - self.cmd_lo
        span_ns = self.last_ns - self.since
        # a reading unchanged while its command moved: a frozen encoder, or a stuck actuator
        still = (moved > self.motion) & (self.count > 1)
        err = np.abs(q - c)
        ratio = err / self.tracking
        self.worst = np.maximum(self.worst, ratio)
        if (ratio > 1.0).any():
            j = int(np.argmax(ratio))
            u = _UNITS[j]
            why = (f'tracking error of {self.names[j]} {err[j]:.6g} {u} > '
                   f'{self.tracking[j]:g} {u} (measured {q[j]:.6g}, commanded {c[j]:.6g})')
            return self._still(j, q, moved, span_ns) + '; ' + why if still[j] else why
        frozen = still & (span_ns >= self.frozen_ns)
        if frozen.any():
            return self._still(int(np.flatnonzero(frozen)[0]), q, moved, span_ns)
        return None

    def _still(self, j: int, q, moved, span_ns) -> str:
        u = _UNITS[j]
        return (f'{self.names[j]} reads {q[j]:.6g} {u} unchanged for {span_ns[j] * 1e-9:.3f} s '
                f'while its command moved {moved[j]:.6g} {u} (a frozen encoder or a stuck '
                f'actuator)')
