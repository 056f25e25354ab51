"""
ROS time against the steady clock: a jump or a standstill of ROS time is a fault.

Every stamp of the data plane is ROS time (the system clock, or ``/clock`` with
``use_sim_time``), and so is every "in effect at" of the trajectories. A step of that clock
(NTP, a person setting the date, a simulator's ``/clock`` restarting) moves all of them at
once, and a ``/clock`` that stops freezes them; a watchdog measured in ROS time is blind for
the length of the step. The watchdogs of the nodes therefore age on the steady clock, their
timers run on it, and :class:`ClockGuard` compares the two clocks at every safety tick:

* over one tick, ROS time must advance as much as the steady clock, within ``tolerance``
  (s): more is a jump forward, less a jump back;
* ROS time must not stand still for longer than ``tolerance`` while the steady clock runs
  (a ``/clock`` that stopped; a simulated clock must tick faster than 1 / tolerance).

ROS time zero (``use_sim_time`` before the first ``/clock``) is not judged: it has not
started. Both clocks are read together at each tick, so a tick that comes late (a loaded
machine) sees both clocks advance alike and is no fault. A clock whose rate differs slowly
from the steady one (NTP's slewing, 0.05 % at most) is none either. Times are ns, plain
Python.
"""

from __future__ import annotations

from typing import Optional


class ClockGuard:
    """
    The two rules above; :meth:`check` at every tick.

    After a jump, :attr:`jump_ns` says by how much: a node moves what it has in effect by
    that (rounded to the 1 ms grid, :meth:`jump_on_grid`), since the controller's clock is
    the same one (the machine's, or the same ``/clock``) and jumped alike.
    """

    def __init__(self, tolerance: float = 0.1):
        if not tolerance > 0.0:
            raise ValueError(f'tolerance must be > 0 s, got {tolerance!r}')
        self.tolerance_ns = int(round(tolerance * 1e9))
        self.last: Optional[tuple] = None      # (steady_ns, ros_ns) of the last tick
        self.moved_ns: Optional[int] = None    # steady time when ROS time last advanced
        self.offset_ns = 0                     # ROS time less where it should be, last tick
        self.jump_ns = 0                       # the last tick's offset if it was a jump
        self.why = ''                          # the last tick's verdict

    def jump_on_grid(self, grid_ns: int = 1_000_000) -> int:
        """Return the last tick's jump rounded to ``grid_ns`` (0 when it was none)."""
        return int(round(self.jump_ns / grid_ns)) * grid_ns

    def expected(self, steady_ns: int) -> Optional[int]:
        """Return where ROS time would be at ``steady_ns`` had it run on from the last tick."""
        return None if self.last is None else self.last[1] + steady_ns - self.last[0]

    def check(self, steady_ns: int, ros_ns: int) -> str:
        """Judge a tick (both clocks read now); return why ROS time is faulty, or ''."""
        if ros_ns == 0:          # use_sim_time before the first /clock: not started yet
            self.last, self.jump_ns, self.why = None, 0, ''
            return ''
        expected = self.expected(steady_ns)
        if self.last is None or ros_ns != self.last[1]:
            self.moved_ns = steady_ns
        self.last = (steady_ns, ros_ns)
        self.offset_ns = 0 if expected is None else ros_ns - expected
        self.jump_ns = self.offset_ns if abs(self.offset_ns) > self.tolerance_ns else 0
        if self.jump_ns:
            way = 'forward' if self.offset_ns > 0 else 'back'
            self.why = (f'ROS time jumped {way} by {abs(self.offset_ns) * 1e-9:.3f} s against '
                        f'the steady clock')
        elif steady_ns - self.moved_ns > self.tolerance_ns:
            self.why = (f'ROS time stood still for {(steady_ns - self.moved_ns) * 1e-9:.3f} s '
                        f'while the steady clock ran (a /clock that stopped?)')
        else:
            self.why = ''
        return self.why
