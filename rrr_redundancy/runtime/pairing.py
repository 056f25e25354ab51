"""
Pairing of pose setpoints with delta setpoints in the kinematics node (pure logic).

The planner streams one pose setpoint per tick; the redundancy manager answers ticks with a
delta setpoint carrying the same stamp, either at every tick (while delta moves: continuous
strategies in motion, reconfigurations) or only now and then as a keep-alive. The kinematics
node publishes **exactly one actuator setpoint per pose setpoint, with its stamp**, in stamp
order:

* while the manager streams (it answered two ticks in a row on time; it stays streaming while
  it answers up to ``max_wait_ns`` late) a moving delta (the latest
  delta setpoint has a non-zero velocity), a pose setpoint waits for the delta setpoint of
  its stamp and goes out with it (delta at rest: the pairing does not matter, it goes at
  once); if that delta has not come when a
  pose setpoint ``max_wait_ns`` newer arrives, the stream counts as ended and every waiting
  pose setpoint goes out, in order, with the latest delta;
* otherwise it goes out at once with the latest delta;
* a delta setpoint that arrives before the pose setpoint of its stamp is kept for it.

After the manager lagged (its delta setpoints came late, or the waiting poses were released
without them) the published delta is behind the manager's, and the late setpoints arrive in
a burst. With ``max_rate`` (m/s, the delta velocity limit of the step gate) the delta of a
pair then catches up **along the manager's own delta setpoints, in order**, from the delta
of the last pair the gate *accepted* (a refused pair moves nothing; the caller tells through
the ``judge`` of :meth:`SetpointPairing.on_pose` and :meth:`SetpointPairing.on_delta`): it
passes the manager's setpoints stamped up to the pose's stamp while they stay within
``max_rate dt`` of that delta (``dt`` the stamp difference, capped at ``max_dt``), and when
the next one is farther it moves towards it by ``max_rate dt``, on the straight line between
two consecutive setpoints of the manager, if the manager's own step between them is within
``max_rate`` times their stamp difference (so a gap in the manager's stream, ticks the
planner skipped, is crossed at the velocity limit instead of in one step). A step of the
manager's stream that itself exceeds the limit (over its stamps, capped at ``max_dt``) is
passed on as it is, for the judge: refused, it is proposed again while it is the manager's
latest (a lasting jump: refused until the step gate allows the step itself) and passed over
once a later one has come (a glitch), and the catch-up moves on along the stream only from
a setpoint accepted after it (neither is smoothed into a ramp). The pair carries the
velocity of the manager's setpoint it goes towards. Consecutive equal delta setpoints (at
rest) are kept as one, with the stamp of the first. So a burst of
late delta setpoints never makes delta jump; while the manager's delta moves faster than
half the limit the lag stays until it slows down, at the latest at the end of its move.

So a pose and the delta computed for it are never split over two setpoints while delta
moves, no stamp is published twice, and a delta setpoint alone (no pose setpoint, e.g. the
planner is gone) publishes nothing. Waiting starts only with a manager on time, so entering
it never makes the published delta jump ahead by the manager's lag; a manager that is late
from the start of a move delays delta instead (each pose still goes with a delta of the
stream, in order).
"""

from __future__ import annotations

import collections
import math
from typing import Callable, Deque, List, NamedTuple, Optional, Tuple

#: delta setpoints kept ahead of their pose setpoint (1 s of a 1 kHz stream: a pose stream
#: lagging more than that is refused as too old by the kinematics' max_stamp_age anyway)
MAX_EARLY = 1000
#: delta setpoints kept for a catch-up (2 s of a 1 kHz stream; older ones are forgotten, e.g.
#: while the gate refuses everything)
MAX_TRAIL = 2000
#: relative and absolute tolerance (m) of the velocity comparisons (rounding)
REL_TOL, ABS_TOL = 1e-9, 1e-12


class Pair(NamedTuple):
    """One actuator setpoint to solve: pose (x m, y m, phi rad), delta (m), its velocity."""

    pose: Tuple[float, float, float]
    delta: float
    delta_velocity: float
    stamp_ns: int


#: the caller's verdict on a pair (True: published, the catch-up goes on from its delta)
Judge = Callable[[Pair], bool]


class SetpointPairing:
    """
    Turn the pose and delta setpoint streams into one :class:`Pair` per pose setpoint.

    ``max_wait_ns``: how long (in pose stamps) a pose setpoint waits for its delta while the
    manager streams; after that it goes with the latest delta (a late manager then delays
    delta smoothly instead of making it jump when its setpoints catch up).
    ``max_rate`` (m/s) and ``max_dt`` (s): the catch-up after a lag (see the module); the
    default (inf) takes the latest delta at once.

    :meth:`on_pose` and :meth:`on_delta` return the pairs ready to solve, in stamp order; each
    is handed to ``judge`` (if given) before the next one is formed, and only a pair judged
    True (every pair without a judge) becomes the reference of the catch-up.
    """

    def __init__(self, max_wait_ns: int = 50_000_000, max_rate: float = math.inf,
                 max_dt: float = math.inf):
        self.max_wait_ns = int(max_wait_ns)
        self.max_rate = float(max_rate)
        self.max_dt = float(max_dt)
        self.delta: Optional[Tuple[float, float]] = None   # latest (delta, velocity)
        # the delta setpoints taken and not yet reached by an accepted pair, in stamp order:
        # (stamp, delta, velocity); ``reached`` the last one reached (stamp, delta)
        self.trail: Deque[Tuple[int, float, float]] = collections.deque()
        self.reached: Optional[Tuple[int, float]] = None
        self.newest: Optional[int] = None                 # stamp of the latest taken
        # the last pair the judge accepted: stamp, delta, velocity; ``connected``: its delta
        # is on the manager's stream (a setpoint of it, or on the way between two), so the
        # catch-up may move on along the stream (not after a refused jump, a lost history)
        self.out: Optional[Tuple[int, float, float]] = None
        self.connected = False
        self.refused_jump = False   # the trail's only setpoint is a jump the judge refused
        # delta setpoints dropped: out of order, 1 s ahead of the poses, or forgotten from
        # the trail (2 s without an accepted pair, e.g. a watchdog hold)
        self.dropped = 0
        self.without_delta = 0   # pose setpoints dropped: no delta setpoint had come yet
        self.behind = 0.0        # how far (m) the last pair's delta was behind the latest
        self.behind_pairs = 0    # pairs whose delta was on the way to the latest
        self.pending: Deque[Tuple[Tuple[float, float, float], int]] = collections.deque()
        # delta setpoints ahead of their pose setpoint, in stamp order: (stamp, (delta, vel))
        self.early: Deque[Tuple[int, Tuple[float, float]]] = collections.deque()
        self.pose_stamps: List[int] = []                   # the last two pose stamps
        self.recent: Deque[int] = collections.deque()      # pose stamps within max_wait
        self.answered = 0        # consecutive pose stamps the manager answered

    @property
    def streaming(self) -> bool:
        """Return True when the manager answered two ticks in a row on time (then also late)."""
        return self.answered >= 2

    @property
    def moving(self) -> bool:
        """Return True when the latest delta setpoint has a non-zero velocity."""
        return self.delta is not None and self.delta[1] != 0.0

    def is_stale(self, stamp_ns: int) -> bool:
        """Return True if a pose setpoint with this stamp is not newer than the last one."""
        last = self.pose_stamps[-1] if self.pose_stamps else None
        return last is not None and stamp_ns <= last

    def _take(self, stamp: int, delta: Tuple[float, float]):
        """Make ``delta`` (delta m, velocity m/s), stamped ``stamp``, the latest setpoint."""
        self.delta, self.newest = delta, stamp
        if self.refused_jump and self.trail[0][1:] != delta:
            self.reached = self.trail.popleft()[:2]   # the jump did not last: passed over
            self.refused_jump = False
        if self.trail and self.trail[-1][1:] == delta:
            return        # the same again (at rest): one sample, stamped as the first
        if len(self.trail) >= MAX_TRAIL:
            self.reached = self.trail.popleft()[:2]
            self.connected = False             # the way from the last pair is forgotten
            self.dropped += 1
        self.trail.append((stamp, delta[0], delta[1]))

    def _older(self, stamp: int) -> bool:
        """Return True (and count it) if a delta setpoint is older than one already taken."""
        if self.newest is not None and stamp < self.newest:
            self.dropped += 1
            return True
        return False

    def _reach(self, dt_ns: int) -> float:
        """Return how far (m) delta may move in a stamp difference (capped at max_dt)."""
        return self.max_rate * min(max(dt_ns, 0) * 1e-9, self.max_dt)

    @staticmethod
    def _within(step: float, reach: float) -> bool:
        return abs(step) <= reach * (1.0 + REL_TOL) + ABS_TOL

    def _propose(self, stamp: int) -> Tuple[float, float, int, bool]:
        """
        Return (delta, velocity, n, jump) for a pair at ``stamp``.

        ``n``: the trail's setpoints it reaches; ``jump``: it is a step of the stream beyond
        the limit, passed on as it is.
        """
        if self.out is None or not math.isfinite(self.max_rate):
            n = sum(1 for s, _, _ in self.trail if s <= stamp)
            if n == 0:
                return (*((self.out[1], self.out[2]) if self.out else self.delta), 0, False)
            return self.trail[n - 1][1], self.trail[n - 1][2], n, False
        base, reach = self.out[1], self._reach(stamp - self.out[0])
        chosen, n, prev = (base, self.out[2]), 0, self.reached
        for s, d, v in self.trail:
            if s > stamp:
                break                            # for a later pose
            if self._within(d - base, reach):
                chosen, n, prev = (d, v), n + 1, (s, d)
                continue
            if self.connected and prev is not None and \
                    self._within(d - prev[1], self._reach(s - prev[0])):
                chosen = (base + math.copysign(reach, d - base), v)  # towards it
            elif n == 0:
                return d, v, 1, True             # the stream itself jumps: the judge's
            break
        return chosen[0], chosen[1], n, False

    def _pair(self, pose, stamp, judge: Optional[Judge]) -> List[Pair]:
        if self.delta is None:
            self.without_delta += 1            # no delta yet: nothing can be solved
            return []
        d, v, n, jump = self._propose(stamp)
        pair = Pair(pose, d, v, stamp)
        self.behind = abs(self.delta[0] - d)
        self.behind_pairs += self.behind > 0.0
        if judge is None or judge(pair):
            for _ in range(n):
                self.reached = self.trail.popleft()[:2]
            self.out = (stamp, d, v)
            self.connected = self.connected or n > 0
            self.refused_jump = False
        elif jump:                             # refused: never followed from here
            self.connected = False
            if len(self.trail) > 1:            # the stream went on: passed over
                self.reached = self.trail.popleft()[:2]
            else:                              # proposed again while it is the latest
                self.refused_jump = True
        return [pair]

    def _release(self, judge: Optional[Judge], until_stamp: Optional[int] = None) -> List[Pair]:
        """Send the waiting poses older than ``until_stamp`` (all if None) with the latest."""
        out: List[Pair] = []
        while self.pending and (until_stamp is None or self.pending[0][1] < until_stamp):
            out += self._pair(*self.pending.popleft(), judge)
            self.answered = 0
        return out

    def on_pose(self, pose: Tuple[float, float, float], stamp_ns: int,
                judge: Optional[Judge] = None) -> List[Pair]:
        """Take a pose setpoint; return the pairs to solve now, in stamp order."""
        out: List[Pair] = []
        if self.is_stale(stamp_ns):
            return out                         # refused by the caller (is_stale)
        self.pose_stamps = (self.pose_stamps + [stamp_ns])[-2:]
        self.recent.append(stamp_ns)
        while self.recent and stamp_ns - self.recent[0] > self.max_wait_ns:
            self.recent.popleft()
        while self.early and self.early[0][0] < stamp_ns:   # deltas for poses that never
            self._take(*self.early.popleft())                # came: in order, the newest last
        if self.early and self.early[0][0] == stamp_ns:
            out += self._release(judge)
            self._take(*self.early.popleft())
            self.answered += 1
            out += self._pair(pose, stamp_ns, judge)
        elif (self.streaming and self.moving) or self.pending:   # wait for its delta
            self.pending.append((pose, stamp_ns))
            if stamp_ns - self.pending[0][1] >= self.max_wait_ns:
                out += self._release(judge)    # the stream ended (or lags too much): all
        else:
            out += self._pair(pose, stamp_ns, judge)
        return out

    def on_delta(self, delta: float, velocity: float, stamp_ns: int,
                 judge: Optional[Judge] = None) -> List[Pair]:
        """Take a delta setpoint; return the pairs to solve now, in stamp order."""
        if self._older(stamp_ns):
            return []                          # out of order (the manager's stream is not)
        if any(stamp == stamp_ns for _, stamp in self.pending):
            out = self._release(judge, stamp_ns)   # their deltas were lost: the latest
            self._take(stamp_ns, (delta, velocity))
            self.answered += 1
            return out + self._pair(*self.pending.popleft(), judge)
        if not self.pose_stamps or stamp_ns > self.pose_stamps[-1]:   # ahead of its pose
            if (self.early and stamp_ns <= self.early[-1][0]) or len(self.early) >= MAX_EARLY:
                self.dropped += 1              # out of order (the manager's is not), or 1 s
                return []                      # ahead of the poses (too old when they come)
            self.early.append((stamp_ns, (delta, velocity)))
            return []
        self._take(stamp_ns, (delta, velocity))   # for a pose already sent: the next one's
        if stamp_ns == self.pose_stamps[-1]:
            self.answered += 1                 # on time: the manager streams
        elif not (self.streaming and stamp_ns in self.recent):
            self.answered = 0                  # late, and not streaming yet: do not start
        return []
