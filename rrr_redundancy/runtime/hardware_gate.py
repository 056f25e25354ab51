"""
The hardware interface's gate: the last check before a trajectory reaches ros2_control.

:class:`HardwareGate` takes the actuator trajectories of kinematics (as
:class:`~.jtc.TrajectoryArrays` in the suite's joint order) and decides, independently of
kinematics' own gate, whether one may go to the controller:

* nothing goes while disabled; enabling needs a fresh joint state;
* a trajectory whose first point is more than ``max_age`` in the past at its arrival is
  refused (a backlog released after a stalled sender, or a command made long ago; the JTC
  itself rejects only a trajectory whose last point is past);
* a trajectory must pass the JTC's own validation (:func:`.jtc.validate`), be finite, keep
  every point inside the position limits and within the velocity limits (the points'
  velocities and the differences between points);
* the first one after enabling must start within ``max_start_error`` of the measured
  positions; each later one must continue the trajectory in effect (its first point within
  ``v_max * join_slack`` of where the one in effect is at that time);
* the state watchdog trips (fault, disabled, latched until enabled again) when no joint
  state came for ``state_timeout``; :meth:`HardwareGate.fail` latches a fault the node
  found (a second publisher of its input) the same way;
* a trajectory in effect that ends within ``starvation_margin`` while still moving, with no
  successor, is replaced by a smooth stop along its own path (:func:`.smooth_stop`).

The trajectories in effect are kept as a :class:`~.timeline.Timeline`, from which a
forward_command_controller is fed by :meth:`HardwareGate.command_at`. Times are ns of ROS
time, but the state watchdog's (:meth:`HardwareGate.on_state`, :meth:`HardwareGate.enable`,
:meth:`HardwareGate.check_watchdogs`) are the steady clock's in the node, so that a jump of
ROS time does not blind it; :meth:`HardwareGate.shift` moves what is in effect after one.
"""

from __future__ import annotations

from typing import Optional, Sequence, Tuple

import numpy as np

from .jtc import TrajectoryArrays, validate
from .timeline import Timeline
from .trajectory_gate import derivatives, JOINT_NAMES, smooth_stop
from .watchdog import Watchdog


class HardwareGate:
    """The rules above; the node only converts messages and publishes."""

    def __init__(self, lower: Sequence[float], upper: Sequence[float],
                 v_max: Sequence[float], state_timeout: float = 0.1,
                 max_start_error: Optional[Sequence[float]] = None, join_slack: float = 2e-3,
                 starvation_margin: float = 0.02, stop_ramp_time: float = 0.1,
                 lead_ns: int = 5_000_000, names: Sequence[str] = JOINT_NAMES,
                 max_age: float = 0.05):
        self.names = tuple(names)              # the joints, in the order of every array
        self.max_age_ns = int(round(max_age * 1e9))
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.v_max = np.asarray(v_max, dtype=float)
        self.max_start_error = np.asarray(
            max_start_error if max_start_error is not None else self.v_max * 0.01, dtype=float)
        self.join_slack = float(join_slack)
        self.margin_ns = int(starvation_margin * 1e9)
        self.stop_ramp = float(stop_ramp_time)
        self.lead_ns = int(lead_ns)
        self.state_wd = Watchdog(state_timeout)
        self.enabled = False
        self.fault: Optional[str] = None
        self.measured: Optional[np.ndarray] = None
        self.effect = Timeline(4, keep_ns=1_000_000_000)     # the trajectories forwarded
        self.forwarded = self.refused = self.stops = 0
        self.last_refusal = ''
        self.stopped = False
        self.stopping_until = -1               # a stop after a disable or fault runs until

    def on_state(self, positions, now_ns: int):
        """Take measured positions (in the order of ``names``)."""
        self.measured = np.asarray(positions, dtype=float)
        self.state_wd.feed(now_ns)

    def enable(self, flag: bool, now_ns: int) -> Tuple[bool, str]:
        """Enable (clearing a fault) or disable."""
        if not flag:
            self.enabled = False
            return True, 'disabled'
        if self.measured is None or self.state_wd.expired(now_ns):
            return False, 'refused: no fresh joint state (is the controller running?)'
        if self.enabled:
            return True, 'already enabled'
        self.enabled, self.fault, self.stopped = True, None, False
        self.effect = Timeline(4, keep_ns=1_000_000_000)
        return True, 'enabled'

    def check(self, traj: TrajectoryArrays, now_ns: int) -> Tuple[bool, str]:
        """
        Return (forward?, reason) for a trajectory with the joints ``names``, in their order.

        An accepted one becomes the trajectory in effect from its first point on.
        """
        if not self.enabled:
            return self._refuse(self.fault or 'disabled')
        why = validate(traj, self.names, now_ns, True)
        if why:
            return self._refuse(why)
        q = traj.positions
        t = (traj.stamp_ns or now_ns) + traj.time_from_start_ns
        if now_ns - int(t[0]) > self.max_age_ns:
            return self._refuse(f'the trajectory is {(now_ns - int(t[0])) * 1e-9:.3f} s old: '
                                f'its first point is that far in the past at its arrival '
                                f'(max_command_age {self.max_age_ns * 1e-9:g} s)')
        if not np.all(np.isfinite(q)) or (traj.velocities is not None and
                                          not np.all(np.isfinite(traj.velocities))):
            return self._refuse('non-finite positions or velocities')
        out = (q < self.lower) | (q > self.upper)
        if out.any():
            i, j = (int(x[0]) for x in np.nonzero(out))
            return self._refuse(f'{self.names[j]} = {q[i, j]:.6g} at point {i} is outside '
                                f'[{self.lower[j]:g}, {self.upper[j]:g}]')
        vel = [np.abs(np.diff(q, axis=0)) / (np.diff(t)[:, None] * 1e-9)]
        if traj.velocities is not None:
            vel.append(np.abs(traj.velocities))
        for v in vel:
            over = v > self.v_max * (1.0 + 1e-6)
            if over.any():
                i, j = (int(x[0]) for x in np.nonzero(over))
                return self._refuse(f'{self.names[j]} velocity {v[i, j]:.6g} at point {i} '
                                    f'exceeds {self.v_max[j]:g}')
        cur = self.effect.at(int(t[0]))
        if cur is None:
            if self.measured is None:
                return self._refuse('no joint state')
            err = np.abs(q[0] - self.measured)
            bad = np.nonzero(err > self.max_start_error)[0]
            if bad.size:
                j = int(bad[0])
                return self._refuse(f'the first trajectory starts {err[j]:.6g} from the '
                                    f'measured {self.names[j]} (max '
                                    f'{self.max_start_error[j]:g})')
        else:
            jump = np.abs(q[0] - cur[1])
            bad = np.nonzero(jump > self.v_max * self.join_slack)[0]
            if bad.size:
                j = int(bad[0])
                return self._refuse(f'the trajectory does not continue the one in effect: '
                                    f'{self.names[j]} jumps {jump[j]:.6g}')
        self.effect.add(t, q)
        self.forwarded += 1
        self.stopped = False
        return True, ''

    def _refuse(self, reason: str) -> Tuple[bool, str]:
        self.refused += 1
        self.last_refusal = reason
        return False, reason

    def check_watchdogs(self, now_ns: int) -> Optional[str]:
        """Trip the state watchdog; return the new fault, if any."""
        if not self.enabled or not self.state_wd.expired(now_ns):
            return None
        self.fault = f'state watchdog: no joint state for {self.state_wd.age(now_ns):.3f} s'
        self.enabled = False
        return self.fault

    def fail(self, reason: str):
        """Latch a fault found outside the gate (a second publisher): disabled, like a trip."""
        self.fault, self.enabled = reason, False

    def shift(self, offset_ns: int):
        """Move the trajectories in effect by ``offset_ns`` (the clock jumped by that much)."""
        self.effect.shift(offset_ns)
        self.stopping_until += int(offset_ns)

    def starving(self, now_ns: int):
        """
        Return a smooth stop (t_ns, q, v, a) to send, or None.

        When the trajectory in effect is about to end in motion with no successor (at most
        once until the next trajectory).
        """
        end = self.effect.end_ns()
        if not self.enabled or self.stopped or end is None or end - now_ns >= self.margin_ns:
            return None
        return self.stop_now(now_ns)

    def stop_now(self, now_ns: int):
        """
        Return a smooth stop (t_ns, q, v, a) of the trajectory in effect, or None at rest.

        For a disable or a fault, which end the forwarding: what was sent must not run out
        in motion (the controller would hold its end at once).
        """
        end = self.effect.end_ns()
        if end is None or end <= now_ns + self.lead_ns:
            return None
        tt, qq = self.effect.window(now_ns, end + 1)
        if len(qq) < 2 or not np.any(qq != qq[0]):
            return None                          # at rest from now on: nothing to stop
        t0 = max(int(self.effect.t_ns[0]), now_ns + self.lead_ns)
        out = smooth_stop(self.effect, t0 - t0 % 1_000_000, self.stop_ramp)
        self.stopped = True
        if out is None:
            return None
        t, q = out
        self.effect.add(t, q)
        tw, qw = self.effect.window(int(t[0]) - 2_000_000, int(t[-1]) + 1)
        v, a = derivatives(tw, qw)
        m = len(tw) - len(t)
        v, a = v[m:], a[m:]
        v[-1] = a[-1] = 0.0                    # at rest at the end (the JTC holds it)
        self.stops += 1
        self.stopping_until = int(t[-1])
        return t, q, v, a

    def command_at(self, now_ns: int) -> Optional[np.ndarray]:
        """Return the positions (4,) in effect at ``now_ns`` (a forward_command_controller)."""
        cur = self.effect.at(now_ns)
        if cur is None or not (self.enabled or now_ns <= self.stopping_until):
            return None
        return cur[1]
