"""
Safety gates and watchdogs of the node suite (pure logic).

* :class:`StepGate`: a new actuator vector may differ from the reference one by at most
  ``v_max (dt + slack)`` per actuator, where ``dt`` is the difference of the setpoints' stamps
  and the reference is the last accepted vector with an older stamp (two vectors with the
  same stamp, e.g. a pose setpoint and the delta computed for it, are both checked against the
  same reference), and by at most ``v_max slack`` from the last accepted one when it has the
  same stamp: consecutive published vectors never step more than the limits allow.
  ``slack`` covers the scheduling jitter of the streams; ``max_dt`` caps ``dt``, so that after
  a gap in the stream (the actuators did not move meanwhile) a far setpoint is refused
  instead of allowed by the long gap.
* :class:`IkGate`: the kinematics node's checks of one pose setpoint (finite, reachable,
  inside the delta stroke and the joint limits, ``|det A| >= det_hard``, and the step gate).
  The angles are unwrapped against the previous setpoint (continuous, multi-turn), so that
  the IK's (-pi, pi] range never makes a 2 pi step.
* :class:`Watchdog`: a timeout on a stream.
* :class:`SafetyGate`: the hardware interface's enable / limits / watchdog state machine.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np

JOINT_NAMES = ('theta_1', 'theta_2', 'theta_3', 'delta')


class StepGate:
    """Limit the step between consecutive actuator vectors by the velocity limits."""

    def __init__(self, v_max: Sequence[float], slack: float = 5e-3, max_dt: float = math.inf):
        self.v_max = np.asarray(v_max, dtype=float)
        self.slack = float(slack)
        self.max_dt = float(max_dt)     # a gap in the stream allows no more than this
        self.last: Optional[Tuple[int, np.ndarray]] = None
        self.ref: Optional[Tuple[int, np.ndarray]] = None

    def reset(self):
        """Forget the history (the next vector is accepted as it is)."""
        self.last = self.ref = None

    def _reference(self, stamp_ns: int):
        if self.last is None:
            return None
        if stamp_ns > self.last[0]:
            return self.last
        return self.ref

    def check(self, stamp_ns: int, q) -> Optional[str]:
        """Return why ``q`` at ``stamp_ns`` is refused, or None."""
        if self.last is not None and stamp_ns < self.last[0]:
            return (f'stamp {stamp_ns * 1e-9:.6f} s is older than the last setpoint '
                    f'({self.last[0] * 1e-9:.6f} s)')
        q = np.asarray(q, dtype=float)
        refs = [self._reference(stamp_ns)]
        if self.last is not None and stamp_ns == self.last[0]:
            refs.append(self.last)
        for ref in refs:
            if ref is None:
                continue
            dt = min((stamp_ns - ref[0]) * 1e-9, self.max_dt)
            step = np.abs(q - ref[1])
            allowed = self.v_max * (dt + self.slack)
            bad = np.nonzero(step > allowed)[0]
            if bad.size:
                i = int(bad[0])
                return (f'step of actuator {i + 1} is {step[i]:.6g} in {dt * 1e3:.2f} ms; the '
                        f'velocity limit {self.v_max[i]:g}/s allows {allowed[i]:.6g}')
        return None

    def accept(self, stamp_ns: int, q):
        """Record ``q`` as published."""
        q = np.array(q, dtype=float)
        if self.last is None or stamp_ns > self.last[0]:
            self.ref = self.last
        self.last = (stamp_ns, q)


class IkResult(NamedTuple):
    """Outcome of :meth:`IkGate.solve`."""

    ok: bool
    reason: str
    theta: Optional[np.ndarray]
    det_a: float
    gamma: float
    dxy: float
    dphi: float


class IkGate:
    """Inverse kinematics of one pose setpoint with every check of the kinematics node."""

    def __init__(self, mechanism, det_hard: float = 2e-3,
                 theta_limits: Sequence[Tuple[float, float]] = ((-2 * math.pi, 2 * math.pi),) * 3,
                 v_max: Sequence[float] = (20.0, 20.0, 20.0, 3.0), slack: float = 5e-3,
                 max_dt: float = math.inf):
        if mechanism.n_prismatic != 1:
            raise ValueError('the node suite needs exactly one prismatic actuator')
        self.mech = mechanism
        self.det_hard = float(det_hard)
        self.theta_limits = np.asarray(theta_limits, dtype=float)
        self.stroke = mechanism.prismatic[0].stroke
        self.steps = StepGate(v_max, slack, max_dt)
        self.sign: Optional[float] = None

    def solve(self, pose, delta: float, stamp_ns: int) -> IkResult:
        """Check and solve; on success the step gate records the result as published."""
        nan = math.nan
        pose = [float(v) for v in pose]
        delta = float(delta)
        if not all(math.isfinite(v) for v in pose) or not math.isfinite(delta):
            return IkResult(False, f'non-finite setpoint: pose {pose}, delta {delta}', None,
                            nan, nan, nan, nan)
        lo, hi = self.stroke
        if not lo <= delta <= hi:
            return IkResult(False, f'delta = {delta:.6f} m is outside the stroke [{lo}, {hi}] m',
                            None, nan, nan, nan, nan)
        ev = self.mech.evaluate(np.array(pose), delta)
        if not ev.reachable:
            bad = [i + 1 for i, ok in enumerate(ev.chain_reachable) if not ok]
            return IkResult(False, f'pose {np.round(pose, 6).tolist()} is unreachable (chain '
                            f'{bad} cannot close)', None, nan, nan, nan, nan)
        det = float(ev.det_a)
        if self.sign is None:
            self.sign = 1.0 if det >= 0.0 else -1.0
        if self.sign * det < self.det_hard:
            return IkResult(False, f'|det A| = {abs(det):.3g} is below the hard limit '
                            f'{self.det_hard:g} (type-2 singularity or another assembly mode)',
                            None, det, float(ev.gamma), float(ev.dxy), float(ev.dphi))
        theta = np.asarray(ev.theta, dtype=float)
        if self.steps.last is not None:     # continuous (multi-turn) angles, no 2 pi jumps
            prev = self.steps.last[1][:3]
            theta = prev + np.remainder(theta - prev + math.pi, 2.0 * math.pi) - math.pi
        out = np.nonzero((theta < self.theta_limits[:, 0]) | (theta > self.theta_limits[:, 1]))[0]
        if out.size:
            i = int(out[0])
            return IkResult(False, f'theta_{i + 1} = {theta[i]:.5f} rad is outside its limits '
                            f'{self.theta_limits[i].tolist()}', None, det, float(ev.gamma),
                            float(ev.dxy), float(ev.dphi))
        q = np.append(theta, delta)
        why = self.steps.check(stamp_ns, q)
        if why:
            return IkResult(False, why, None, det, float(ev.gamma), float(ev.dxy),
                            float(ev.dphi))
        self.steps.accept(stamp_ns, q)
        return IkResult(True, '', theta, det, float(ev.gamma), float(ev.dxy), float(ev.dphi))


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


class SafetyGate:
    """
    The hardware interface's gate between /actuator_setpoints and the controller.

    Rules: nothing is forwarded unless enabled; enabling needs a fresh joint state; every
    command must be finite, complete, inside the position limits and within the step gate
    (the first one after enabling is checked against the measured positions with
    ``max_start_error``); the command watchdog trips (fault, disabled) when no command came
    for ``command_timeout`` while enabled, the state watchdog when no joint state came for
    ``state_timeout``. A fault latches until the gate is enabled again.
    """

    def __init__(self, lower: Sequence[float], upper: Sequence[float],
                 v_max: Sequence[float], command_timeout: float = 0.1,
                 state_timeout: float = 0.1, max_start_error: Sequence[float] = None,
                 slack: float = 5e-3):
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.v_max = np.asarray(v_max, dtype=float)
        self.max_start_error = np.asarray(
            max_start_error if max_start_error is not None else self.v_max * 0.01, dtype=float)
        self.steps = StepGate(v_max, slack)
        self.command_wd = Watchdog(command_timeout)
        self.state_wd = Watchdog(state_timeout)
        self.enabled = False
        self.fault: Optional[str] = None
        self.measured: Optional[np.ndarray] = None
        self.forwarded = 0
        self.refused = 0
        self.last_refusal = ''

    def on_state(self, positions, now_ns: int):
        """Take measured positions (ordered as the joints)."""
        self.measured = np.asarray(positions, dtype=float)
        self.state_wd.feed(now_ns)

    def enable(self, flag: bool, now_ns: int) -> Tuple[bool, str]:
        """Enable (clearing a fault) or disable."""
        if not flag:
            self.enabled = False
            return True, 'disabled'
        if self.measured is None or self.state_wd.expired(now_ns):
            return False, 'refused: no fresh joint state (is the controller running?)'
        self.enabled, self.fault = True, None
        self.steps.reset()
        self.command_wd.feed(now_ns)
        return True, 'enabled'

    def on_command(self, q, stamp_ns: int, now_ns: int) -> Tuple[bool, str]:
        """Return (forward?, reason) for a command (ordered as the joints)."""
        q = np.asarray(q, dtype=float)
        if not self.enabled:
            return self._refuse(self.fault or 'disabled')
        if q.shape != self.lower.shape or not np.all(np.isfinite(q)):
            return self._refuse(f'malformed command {q.tolist()}')
        out = np.nonzero((q < self.lower) | (q > self.upper))[0]
        if out.size:
            i = int(out[0])
            return self._refuse(f'joint {i + 1} command {q[i]:.6g} outside '
                                f'[{self.lower[i]:g}, {self.upper[i]:g}]')
        if self.steps.last is None:
            if self.measured is None:
                return self._refuse('no joint state')
            err = np.abs(q - self.measured)
            bad = np.nonzero(err > self.max_start_error)[0]
            if bad.size:
                i = int(bad[0])
                return self._refuse(f'first command of joint {i + 1} is {err[i]:.6g} from the '
                                    f'measured position (max {self.max_start_error[i]:g})')
        else:
            why = self.steps.check(stamp_ns, q)
            if why:
                return self._refuse(why)
        self.steps.accept(stamp_ns, q)
        self.command_wd.feed(now_ns)
        self.forwarded += 1
        return True, ''

    def _refuse(self, reason: str) -> Tuple[bool, str]:
        self.refused += 1
        self.last_refusal = reason
        return False, reason

    def check_watchdogs(self, now_ns: int) -> Optional[str]:
        """Trip the watchdogs; return the new fault, if any."""
        if not self.enabled:
            return None
        if self.command_wd.expired(now_ns):
            self.fault = (f'command watchdog: no setpoint for '
                          f'{self.command_wd.age(now_ns):.3f} s')
        elif self.state_wd.expired(now_ns):
            self.fault = f'state watchdog: no joint state for {self.state_wd.age(now_ns):.3f} s'
        else:
            return None
        self.enabled = False
        return self.fault
