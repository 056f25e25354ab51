"""
When kinematics sends its checked trajectory to the joint_trajectory_controller, and from where.

A JTC takes a new trajectory over at its arrival and, until the first point, runs a quintic
from its own state to that point (docs/nodes.md). That bridge reproduces a polynomial piece
of the path exactly, but across a change of acceleration it overshoots, by up to 68 % of an
acceleration reversal whatever its length: delta's rest-to-rest moves switch between
+a_max, 0 and -a_max, so a bridge across a switch would command more than the actuator can.

:class:`Sender` keeps what the controller has (``sent``) apart from what kinematics checked
(the gate's timeline), and sends a trajectory from a transport time ahead (``min_lead``):

* when nothing differs from what was sent, nothing is sent;
* when the bridge window ``[now, now + min_lead]`` has no change of delta's acceleration,
  at once; also when it has one, but the JTC's bridge to that first point, from any arrival
  in the window, stays on the checked path (within :data:`BRIDGE_TOL`) and within the
  acceleration limits (``a_max``, the gate's): a profile whose acceleration varies
  continuously changes it at every sample, and its bridge follows it to a fraction of a
  micrometre, whereas the bridge across a switch of a rest-to-rest move overshoots, and so
  does the bridge across a knot of the continuous strategies' delta (piecewise quadratic
  on the lattice's 10 ms knots, the trackers' too: its acceleration jumps at every knot);
* otherwise from the last sample before the change, when that is at least the transport
  ahead (:data:`TRANSPORT_NS`): the bridge stays on one piece;
* otherwise (the change is imminent) it waits until the change has passed (``retry_ns``:
  the caller asks again then, not only at its next tick, which could keep the same phase
  to changes at a regular spacing, as the 10 ms knots of the optimal strategies' delta),
  or until the last moment that gets the first difference in time (``deadline``), and then
  starts at the
  last sample before the change even so close: should it arrive after that first point,
  the JTC samples it exactly from where it is, whereas a bridge across the change would
  overshoot.

Times are ns on the 1 ms grid; nothing here touches ROS.
"""

from __future__ import annotations

from typing import NamedTuple, Optional

import numpy as np

from .jtc import evaluate_spline, spline_coefficients
from .timeline import Timeline
from .trajectory_gate import ACCELERATION_CHANGE, derivatives, first_point

#: a change of delta's acceleration (m/s^2) beyond the rounding of the differences
ATOL = ACCELERATION_CHANGE

#: the shortest lead of a trajectory that starts at the last sample before a change: the
#: transport to the controller (p99 3.3 ms from kinematics to the mock on this machine)
TRANSPORT_NS = 5_000_000

#: how far (rad, m) a bridge may leave the checked path: 1/40 of the finest actuator
#: resolution of the test bed (delta's 40 um), far below what it measures
BRIDGE_TOL = 1e-6


class Send(NamedTuple):
    """A trajectory to send: times (n,) ns; positions, velocities, accelerations (n, 4)."""

    t_ns: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


class Sender:
    """
    The policy above; :meth:`due` is called on every new checked trajectory and tick.

    ``a_max`` (4,) the acceleration limits (rad/s^2, m/s^2) a bridge must keep, read at
    every call (the caller may change them in place); None: only a window without a change
    of delta's acceleration is bridged.
    """

    def __init__(self, min_lead_ns: int, tick_ns: int = 10_000_000, a_max=None):
        self.min_lead_ns = int(min_lead_ns)
        self.tick_ns = int(tick_ns)        # how often due() is called at least
        self.a_max = a_max
        self.retry_ns: Optional[int] = None   # when to ask again (after a change), or None
        self.sent = Timeline(4, keep_ns=1_000_000_000)   # what the controller has
        self.first_ns = 0                  # the first point of the last trajectory sent
        self.same = None                   # (timeline, version) found all sent already

    def forget(self):
        """Forget what was sent (the controller may have restarted): send everything again."""
        self.sent = Timeline(4, keep_ns=1_000_000_000)
        self.first_ns = 0
        self.same = None

    def shift(self, offset_ns: int):
        """Move what was sent by ``offset_ns``: the controller's clock jumped as ours did."""
        self.sent.shift(offset_ns)
        self.first_ns += int(offset_ns)
        self.same = None

    def first_difference(self, checked: Timeline, now_ns: int) -> Optional[int]:
        """
        Return the first time after now where the checked samples differ from the sent.

        Only from the first point sent on: before it the controller bridges to it.
        """
        start = max(now_ns + 1, self.first_ns)
        tt, qq = checked.window(start, (checked.end_ns() or now_ns) + 1)
        if len(tt) == 0:
            return None
        st, sq = self.sent.window(int(tt[0]), int(tt[-1]) + 1)
        n = min(len(st), len(tt))
        same = np.zeros(len(tt), dtype=bool)
        if n:
            same[:n] = (st[:n] == tt[:n]) & np.all(
                np.abs(sq[:n] - qq[:n]) <= 1e-12 * np.maximum(np.abs(qq[:n]), 1.0), axis=1)
        if same.all():
            return None
        return int(tt[int(np.argmin(same))])

    def due(self, checked: Timeline, now_ns: int, force: bool = False) -> Optional[Send]:
        """
        Return what to send now (and take it as sent), or None to wait or send nothing.

        ``force``: send now whatever the window holds (a stop).
        """
        self.retry_ns = None
        if self.same == (id(checked), checked.version):
            return None                    # nothing was checked since all was sent
        diff = self.first_difference(checked, now_ns)
        if diff is None:
            self.same = (id(checked), checked.version)    # (stays so while time goes on)
            return None
        end = checked.end_ns()
        tt, qq = checked.window(now_ns - 2_000_000, end + 1)
        if len(tt) < 3:
            return None
        vv, aa = derivatives(tt, qq)
        m = int(np.searchsorted(tt, now_ns, side='right'))
        want = now_ns + self.min_lead_ns
        i = int(np.searchsorted(tt, want))
        if i >= len(tt):
            return None
        window = aa[m:i + 1, 3]
        # a change of acceleration, not the rounding of the differences (1e-12 m/s^2)
        exact = len(window) == 0 or bool(np.all(np.abs(window - window[0]) <= ATOL))
        if not exact and not self.bridge_within_limits(tt, qq, vv, aa, now_ns, i):
            # the last sample before the change, if that is not too soon; else wait for the
            # change to pass while the deadline allows, and at the deadline the last sample
            # before the change all the same: a trajectory that arrives after its first
            # point is sampled exactly from where it is, a bridge across a switch is not
            j = m + max(first_point(tt[m:], aa[m:, 3:], now_ns + TRANSPORT_NS,
                                    want), 0)
            deadline = diff - self.min_lead_ns
            if j == i and not force:
                # the change just passed: its first sample, and the next for the rounding
                moved = np.abs(aa[m:i + 1, 3] - aa[m, 3]) > ATOL
                retry = int(tt[m + int(np.argmax(moved))]) + 2_000_000
                if min(retry, now_ns + self.tick_ns) < deadline:
                    self.retry_ns = retry if retry < now_ns + self.tick_ns else None
                    return None                    # wait until the change has passed
            if j == i:
                j = m + max(first_point(tt[m:], aa[m:, 3:], now_ns, want), 0)
            i = j
        out = Send(tt[i:], qq[i:], vv[i:], aa[i:])
        self.sent.add(out.t_ns, out.q)
        self.first_ns = int(out.t_ns[0])
        return out

    def bridge_within_limits(self, tt, qq, vv, aa, now_ns: int, i: int) -> bool:
        """
        Return whether the JTC's bridge to checked sample ``i`` keeps the limits ``a_max``.

        ``tt`` (n,) ns, ``qq``, ``vv``, ``aa`` (n, 4) the checked samples and their
        derivatives. For every arrival on the grid from now to that point, the controller
        bridges from the state it commands then (what was sent, with its differences) to
        the point (the quintic of :mod:`.jtc`); at every 1 ms of the bridge its position
        must be within :data:`BRIDGE_TOL` of the checked sample, and its acceleration within
        ``a_max``. False without limits, or when what was sent does not cover the arrivals.
        """
        if self.a_max is None:
            return False
        t_i = int(tt[i])
        st, sq = self.sent.window(now_ns - 2_000_000, t_i)
        k = int(np.searchsorted(st, now_ns, side='right'))
        if len(st) < 3 or k >= len(st) or st[-1] < t_i - 1_000_000:
            return False
        sv, sa = derivatives(st, sq)
        st, sq, sv, sa = st[k:], sq[k:], sv[k:], sa[k:]       # the arrivals (K,)
        dur = (t_i - st) * 1e-9
        coef = spline_coefficients(sq, sv, sa, np.broadcast_to(qq[i], sq.shape),
                                   np.broadcast_to(vv[i], sq.shape),
                                   np.broadcast_to(aa[i], sq.shape), dur, 5)
        n_tau = int(round(dur.max() * 1e3)) + 1                           # L
        tau = np.minimum(np.arange(n_tau)[None, :] * 1e-3, dur[:, None])   # (K, L) s
        pos, _, acc = evaluate_spline(np.repeat(coef, n_tau, axis=0), tau.reshape(-1))
        pos, acc = pos.reshape(len(st), n_tau, -1), acc.reshape(len(st), n_tau, -1)
        if not np.all(np.abs(acc) <= np.asarray(self.a_max, dtype=float) * (1 + 1e-9)):
            return False
        # the checked sample at the same time (the bridge's end repeats point i)
        at = np.searchsorted(tt, st)[:, None] + np.arange(n_tau)[None, :]
        return bool(np.all(np.abs(pos - qq[np.minimum(at, i)]) <= BRIDGE_TOL))
