"""
The kinematics node's gate: every sample of a task trajectory checked before it is published.

:class:`TrajectoryGate` turns a :class:`~.executor.TaskChunk` (poses and delta at absolute
times) into actuator positions, velocities and accelerations, for the whole chunk at once,
and refuses the chunk when any sample is non-finite, outside the delta stroke, unreachable (a
chain cannot close), at ``sign(det A0) det A < det_hard`` (too close to a type-2 singularity,
or the other assembly mode; ``A0`` is the first sample ever accepted), outside the joint
limits, or beyond the velocity or acceleration limits, the new chunk's first samples
included, which are differentiated together with the samples in effect before them, so
that a replacement that does not continue what was sent is refused too.

Velocities and accelerations are finite differences on the sample grid (second order,
:func:`derivatives`): exact for the quadratic pieces of delta's moves, O(dt^2) otherwise.
The angles are unwrapped against the setpoint in effect (continuous, multi-turn), so that
the IK's (-pi, pi] range never makes a 2 pi step. With nothing in effect (a kinematics
node just started, perhaps in the middle of a run), they are unwrapped against the measured
positions, and the first sample must be within :data:`START_TOLERANCE` of them: the
controller holds where the robot stands, and a chunk from elsewhere (or a turn away) would
jump there.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np

from .timeline import Timeline

JOINT_NAMES = ('theta_1', 'theta_2', 'theta_3', 'delta')
#: relative tolerance of the velocity and acceleration checks (finite-difference rounding)
RTOL = 1e-6
#: (rad, rad, rad, m): the first sample's largest distance from the measured positions when
#: nothing is in effect (the manager approaches a start farther away: its
#: ``approach_start_tolerance`` is the same)
START_TOLERANCE = (0.005, 0.005, 0.005, 0.0005)
#: an acceleration change (m/s^2, rad/s^2) that is not the rounding of second differences
#: (about 1e-12 on the 1 ms grid); delta's moves switch by 15 m/s^2
ACCELERATION_CHANGE = 1e-3


def derivatives(t_ns: np.ndarray, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return velocity and acceleration (n, m) of samples ``q`` (n, m) at times ``t_ns`` (n,).

    Second-order finite differences (``numpy.gradient``, one-sided at the ends); zeros for a
    single sample, first order for two.
    """
    q = np.asarray(q, dtype=float)
    n = len(q)
    if n < 2:
        return np.zeros_like(q), np.zeros_like(q)
    t = (np.asarray(t_ns, dtype=np.int64) - int(t_ns[0])) * 1e-9
    order = 2 if n >= 3 else 1
    v = np.gradient(q, t, axis=0, edge_order=order)
    a = np.gradient(v, t, axis=0, edge_order=order) if n >= 3 else np.zeros_like(q)
    return v, a


class GateResult(NamedTuple):
    """Outcome of :meth:`TrajectoryGate.check` for a chunk of n samples."""

    ok: bool
    reason: str                    #: '' when accepted
    t_ns: np.ndarray               #: (n,) absolute times (ns)
    q: Optional[np.ndarray]        #: (n, 4) theta_1..3 (rad), delta (m)
    v: Optional[np.ndarray]        #: (n, 4) velocities
    a: Optional[np.ndarray]        #: (n, 4) accelerations
    det_a: np.ndarray              #: (n,) signed det A (NaN where unreachable)
    gamma: np.ndarray              #: (n,) error gain (m per m of actuator error)
    dxy: np.ndarray                #: (n,) first-order maximal translational error (m)
    dphi: np.ndarray               #: (n,) first-order maximal rotational error (rad)


def _at(t_ns, i) -> str:
    return f'sample {i} (t = {int(t_ns[i]) * 1e-9:.3f} s)'


class TrajectoryGate:
    """Inverse kinematics of task chunks with every check of the kinematics node."""

    def __init__(self, mechanism, det_hard: float = 2e-3,
                 theta_limits: Sequence[Tuple[float, float]] = ((-2 * math.pi, 2 * math.pi),) * 3,
                 v_max: Sequence[float] = (20.0, 20.0, 20.0, 3.0),
                 a_max: Sequence[float] = (2000.0, 2000.0, 2000.0, 20.0),
                 keep_ns: int = 1_000_000_000):
        if mechanism.n_prismatic != 1:
            raise ValueError('the node suite needs exactly one prismatic actuator')
        self.mech = mechanism
        self.det_hard = float(det_hard)
        self.theta_limits = np.asarray(theta_limits, dtype=float)
        self.stroke = mechanism.prismatic[0].stroke
        self.v_max = np.asarray(v_max, dtype=float)
        self.a_max = np.asarray(a_max, dtype=float)
        self.sign: Optional[float] = None
        self.published = Timeline(4, keep_ns=keep_ns)   # actuator positions in effect
        #: (4,) rad, m: how far a first sample may be from the measured ``held`` positions
        self.start_tolerance = np.array(START_TOLERANCE)

    def reset(self):
        """Forget what was published (the next chunk is taken as it is)."""
        self.published = Timeline(4, keep_ns=self.published.keep_ns)

    def check(self, t_ns, pose, delta, held=None) -> GateResult:
        """
        Check and solve a chunk; on success it becomes the trajectory in effect.

        ``held`` (4,): the measured actuator positions (rad, m), where the controller holds
        while nothing is in effect here (a gate just made, or reset): the chunk's first
        sample must then be within ``start_tolerance`` of them, and the angles' turns are
        theirs. Without it, and nothing in effect, the chunk is taken as it is.
        """
        t_ns = np.asarray(t_ns, dtype=np.int64)
        pose = np.asarray(pose, dtype=float).reshape(-1, 3)
        delta = np.asarray(delta, dtype=float).reshape(-1)
        n = len(t_ns)
        nan = np.full(n, math.nan)

        def refuse(reason, det=nan, ev=None):
            if ev is None:
                return GateResult(False, reason, t_ns, None, None, None, det, nan, nan, nan)
            return GateResult(False, reason, t_ns, None, None, None, det,
                              np.asarray(ev.gamma), np.asarray(ev.dxy), np.asarray(ev.dphi))

        if n == 0 or len(pose) != n or len(delta) != n:
            return refuse(f'malformed chunk: {n} times, {len(pose)} poses, {len(delta)} deltas')
        if np.any(np.diff(t_ns) <= 0):
            i = int(np.nonzero(np.diff(t_ns) <= 0)[0][0]) + 1
            return refuse(f'{_at(t_ns, i)} is not after the one before')
        bad = ~(np.all(np.isfinite(pose), axis=1) & np.isfinite(delta))
        if bad.any():
            i = int(np.nonzero(bad)[0][0])
            return refuse(f'non-finite {_at(t_ns, i)}: pose {pose[i].tolist()}, delta '
                          f'{delta[i]}')
        lo, hi = self.stroke
        out = (delta < lo) | (delta > hi)
        if out.any():
            i = int(np.nonzero(out)[0][0])
            return refuse(f'delta = {delta[i]:.6f} m at {_at(t_ns, i)} is outside the stroke '
                          f'[{lo}, {hi}] m')
        ev = self.mech.evaluate(pose, delta)
        reach = np.asarray(ev.chain_reachable).reshape(n, -1)
        if not reach.all():
            i = int(np.nonzero(~reach.all(axis=1))[0][0])
            chains = [j + 1 for j, ok in enumerate(reach[i]) if not ok]
            return refuse(f'pose {np.round(pose[i], 6).tolist()} at {_at(t_ns, i)} is '
                          f'unreachable (chain {chains} cannot close)', ev=ev)
        det = np.asarray(ev.det_a, dtype=float).reshape(n)
        sign = self.sign if self.sign is not None else (1.0 if det[0] >= 0.0 else -1.0)
        low = sign * det < self.det_hard
        if low.any():
            i = int(np.nonzero(low)[0][0])
            return refuse(f'|det A| = {abs(det[i]):.3g} at {_at(t_ns, i)} is below the hard '
                          f'limit {self.det_hard:g} (type-2 singularity or another assembly '
                          f'mode)', det, ev)
        theta = np.asarray(ev.theta, dtype=float).reshape(n, 3)
        # what is in effect before, however long ago: the join and the angles' turns
        before_t, before_q = self.published.window(-2 ** 62, int(t_ns[0]))
        before_t, before_q = before_t[-2:], before_q[-2:]
        dt = int(t_ns[1] - t_ns[0]) if n > 1 else 1_000_000
        if len(before_t) and before_t[-1] < t_ns[0] - dt:
            # the trajectory in effect ended before this one starts: the controller holds
            # its last point until then (a jump after a gap is a jump, not a slow move)
            before_t = np.array([t_ns[0] - 2 * dt, t_ns[0] - dt], dtype=np.int64)
            before_q = np.repeat(before_q[-1:], 2, axis=0)
        fresh = not len(before_q) and held is not None
        if fresh:
            held = np.asarray(held, dtype=float).reshape(4)
        ref = before_q[-1, :3] if len(before_q) else held[:3] if fresh else theta[0]
        first = ref + np.remainder(theta[0] - ref + math.pi, 2.0 * math.pi) - math.pi
        theta = np.unwrap(np.vstack([first, theta[1:]]), axis=0)
        if fresh:
            gap = np.abs(np.concatenate([theta[0], delta[:1]]) - held)
            over = gap > self.start_tolerance
            if over.any():
                j = int(np.flatnonzero(over)[0])
                u = 'm' if j == 3 else 'rad'
                first_q = theta[0, j] if j < 3 else delta[0]
                return refuse(f'{JOINT_NAMES[j]} = {first_q:.6g} {u} at {_at(t_ns, 0)} is '
                              f'{gap[j]:.6g} {u} from the measured {held[j]:.6g} {u} (start '
                              f'tolerance {self.start_tolerance[j]:g} {u}): nothing is in '
                              f'effect, the controller holds where the robot stands, and this '
                              f'would jump from there', det, ev)
        out = (theta < self.theta_limits[:, 0]) | (theta > self.theta_limits[:, 1])
        if out.any():
            i, j = (int(x[0]) for x in np.nonzero(out))
            return refuse(f'theta_{j + 1} = {theta[i, j]:.5f} rad at {_at(t_ns, i)} is outside '
                          f'its limits {self.theta_limits[j].tolist()}', det, ev)
        q = np.column_stack([theta, delta])
        tt = np.concatenate([before_t, t_ns])
        v_all, a_all = derivatives(tt, np.vstack([before_q, q]))
        m = len(before_t)
        for name, val, lim in (('velocity', v_all, self.v_max), ('acceleration', a_all,
                                                                 self.a_max)):
            over = np.abs(val) > lim * (1.0 + RTOL)
            if over.any():
                i, j = (int(x[0]) for x in np.nonzero(over))
                where = _at(t_ns, i - m) if i >= m else f'the join with the trajectory in ' \
                    f'effect (t = {int(tt[i]) * 1e-9:.3f} s)'
                return refuse(f'{JOINT_NAMES[j]} {name} {val[i, j]:.6g} at {where} exceeds '
                              f'its limit {lim[j]:g}', det, ev)
        self.sign = sign
        self.published.add(t_ns, q)
        return GateResult(True, '', t_ns, q, v_all[m:], a_all[m:], det, np.asarray(ev.gamma),
                          np.asarray(ev.dxy), np.asarray(ev.dphi))


def smooth_stop(timeline: Timeline, t0_ns: int, ramp_time: float, dt_ns: int = 1_000_000,
                a_max: Optional[Sequence[float]] = None):
    """
    Return (t_ns, q) of a stop along the trajectory in effect, from ``t0_ns`` on.

    The trajectory is re-timed with a time scaling that ramps from 1 to 0 with a smoothstep
    over ``ramp_time`` (s), so the motion stops on the same path (no new pose: the samples
    were checked), with velocities scaled continuously to zero. With ``a_max`` (per joint)
    the ramp is at least long enough for the deceleration, 1.5 v / ramp at its peak; it is
    shortened when the trajectory in effect ends sooner (it covers half the ramp of it),
    where stopping late would mean the controller holding the end in motion. Sampled
    every ``dt_ns`` from ``t0_ns`` to the stop and one sample at rest after it; positions
    are linear between the timeline's samples. None when nothing is in effect after t0.
    """
    end = timeline.end_ns()
    if end is None or end <= t0_ns:
        return None
    ramp = float(ramp_time)
    if a_max is not None:             # the deceleration 1.5 v / ramp within the limits
        tw, qw = timeline.window(t0_ns - dt_ns, t0_ns + dt_ns + 1)
        if len(tw) >= 2:
            v = np.abs(np.diff(qw, axis=0)).max(axis=0) / (np.diff(tw).min() * 1e-9)
            ramp = max(ramp, 1.05 * 1.5 * float(np.max(v / np.asarray(a_max, dtype=float))))
    ramp = min(ramp, 2.0 * (end - t0_ns) * 1e-9)
    n = max(int(math.ceil(ramp * 1e9 / dt_ns)), 1)
    t = t0_ns + dt_ns * np.arange(n + 2, dtype=np.int64)
    u = np.clip((t - t0_ns) * 1e-9 / ramp, 0.0, 1.0) if ramp > 0 else np.ones(len(t))
    # motion time elapsed: integral of 1 - smoothstep(u) = u - u^3 + u^4 / 2, times ramp
    s = t0_ns + (u - u ** 3 + 0.5 * u ** 4) * ramp * 1e9
    tt, qq = timeline.window(t0_ns - dt_ns, end + 1)
    q = np.column_stack([np.interp(s, tt, qq[:, j]) for j in range(qq.shape[1])])
    return t, q


def first_point(t_ns: np.ndarray, a: np.ndarray, earliest_ns: int, wanted_ns: int,
                atol: float = None) -> int:
    """
    Return the index of the sample a trajectory sent to a JTC should start at.

    ``t_ns`` (n,) and the accelerations ``a`` (n, m) of the checked samples; the trajectory
    starts at the first sample at or after ``wanted_ns`` (now plus its transport), unless
    an acceleration changes between the first sample and that one. From its arrival to its
    first point the JTC runs a quintic from its state to that point, which reproduces a
    polynomial piece of the path exactly but overshoots across a change of acceleration (by
    up to 68 % of a reversal at the limit, whatever its length). The first point is then the
    last sample before the change, when that is not before ``earliest_ns``: the bridge stays
    on one piece. -1 when no sample is at or after ``wanted_ns``.
    """
    t_ns = np.asarray(t_ns, dtype=np.int64)
    a = np.asarray(a, dtype=float).reshape(len(t_ns), -1)
    i = int(np.searchsorted(t_ns, wanted_ns))
    if i >= len(t_ns):
        return -1
    atol = ACCELERATION_CHANGE if atol is None else atol
    same = np.all(np.abs(a[:i + 1] - a[0]) <= atol, axis=1)
    if same.all():
        return i
    j = int(np.argmin(same)) - 1          # the last sample before the first change
    return j if j >= 0 and t_ns[j] >= earliest_ns else i
