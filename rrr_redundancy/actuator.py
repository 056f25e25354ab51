"""
The prismatic (delta) actuator: stroke, velocity and acceleration limits, time-optimal moves.

Section IV-A of the paper: v_max = 3 m/s, a_max = 15 m/s^2 (test bed mass and a 500 N drive),
error 40 um, stroke [-0.5, 0.5] m. A reconfiguration is a time-optimal rest-to-rest move
(bang-bang acceleration, with a cruise phase at v_max when the distance exceeds v_max^2 / a_max);
its length is the time added to the trajectory. SI units: m, m/s, m/s^2, s.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Tuple

import numpy as np

from .config import interval

__all__ = ['DeltaActuator', 'RestToRestMove']


@dataclasses.dataclass(frozen=True)
class RestToRestMove:
    """A time-optimal rest-to-rest move from ``start`` to ``end`` (m)."""

    start: float
    end: float
    v_max: float
    a_max: float

    @property
    def distance(self) -> float:
        """Signed length of the move (m)."""
        return self.end - self.start

    @property
    def peak_velocity(self) -> float:
        """Return the peak speed reached (m/s)."""
        return min(self.v_max, math.sqrt(abs(self.distance) * self.a_max))

    @property
    def duration(self) -> float:
        """Return the move time (s): 2 sqrt(d / a) or d / v + v / a."""
        d = abs(self.distance)
        if d == 0.0:
            return 0.0
        if d <= self.v_max ** 2 / self.a_max:
            return 2.0 * math.sqrt(d / self.a_max)
        return d / self.v_max + self.v_max / self.a_max

    def at(self, t) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return position, velocity and acceleration at times ``t`` (s from the move's start)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        sgn = 1.0 if self.distance >= 0.0 else -1.0
        a = self.a_max
        vp = self.peak_velocity
        t1 = vp / a                       # end of acceleration
        t2 = self.duration - t1           # start of deceleration
        T = self.duration
        pos = np.where(
            t <= t1, 0.5 * a * t ** 2,
            np.where(t <= t2, 0.5 * a * t1 ** 2 + vp * (t - t1),
                     abs(self.distance) - 0.5 * a * (T - t) ** 2))
        vel = np.where(t <= t1, a * t, np.where(t <= t2, vp, a * (T - t)))
        acc = np.where(t < t1, a, np.where(t <= t2, 0.0, -a))
        if T == 0.0:
            pos, vel, acc = np.zeros_like(t), np.zeros_like(t), np.zeros_like(t)
        pos = np.clip(self.start + sgn * pos, min(self.start, self.end), max(self.start, self.end))
        return pos, sgn * vel, sgn * acc


@dataclasses.dataclass(frozen=True)
class DeltaActuator:
    """
    Limits of the prismatic actuator that moves delta.

    Attributes
    ----------
    stroke : (float, float)
        Position limits (m).
    v_max : float
        Velocity limit (m/s).
    a_max : float
        Acceleration limit (m/s^2).
    error : float
        Resolution (m).

    """

    stroke: Tuple[float, float] = (-0.5, 0.5)
    v_max: float = 3.0
    a_max: float = 15.0
    error: float = 40e-6

    def __post_init__(self):
        object.__setattr__(self, 'stroke', interval('actuator.stroke', self.stroke, 'm'))
        for name in ('v_max', 'a_max'):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                    and v > 0.0):
                raise ValueError(f'actuator.{name} must be a positive number, got {v!r}')
            object.__setattr__(self, name, float(v))
        e = self.error
        if not (isinstance(e, (int, float)) and not isinstance(e, bool) and math.isfinite(e)
                and e >= 0.0):
            raise ValueError(f'actuator.error must be a number >= 0 (m), got {e!r}')

    @classmethod
    def for_mechanism(cls, mech, v_max=3.0, a_max=15.0) -> 'DeltaActuator':
        """Return the actuator of the mechanism's (only) prismatic joint with these limits."""
        if mech.n_prismatic != 1:
            raise ValueError(f'expected one prismatic actuator, the mechanism has '
                             f'{mech.n_prismatic}')
        pa = mech.prismatic[0]
        return cls(stroke=pa.stroke, v_max=v_max, a_max=a_max, error=pa.error)

    def check_position(self, delta, name='delta'):
        """Raise ValueError unless ``delta`` (m) is finite and inside the stroke."""
        d = float(delta)
        if not (math.isfinite(d) and self.stroke[0] <= d <= self.stroke[1]):
            raise ValueError(f'{name} = {delta!r} m is outside the stroke '
                             f'[{self.stroke[0]}, {self.stroke[1]}] m')
        return d

    def move(self, start, end) -> RestToRestMove:
        """Return the time-optimal rest-to-rest move between two positions in the stroke."""
        return RestToRestMove(self.check_position(start, 'start'),
                              self.check_position(end, 'end'), self.v_max, self.a_max)

    def move_time(self, start, end) -> float:
        """Return the duration (s) of the time-optimal rest-to-rest move."""
        return self.move(start, end).duration

    def within_limits(self, t, delta, tol=1e-9) -> bool:
        """
        Check a sampled motion: inside the stroke, |v| <= v_max and |a| <= a_max.

        Velocity and acceleration are the finite differences of the samples ``delta`` at
        times ``t`` (s); ``tol`` is relative.
        """
        t = np.asarray(t, dtype=float)
        d = np.asarray(delta, dtype=float)
        if np.any(d < self.stroke[0] - tol) or np.any(d > self.stroke[1] + tol):
            return False
        if len(t) < 2:
            return True
        dt = np.diff(t)
        keep = dt > 1e-12
        v = np.diff(d)[keep] / dt[keep]
        if np.any(np.abs(v) > self.v_max * (1 + tol) + tol):
            return False
        if len(v) < 2:
            return True
        tm = 0.5 * (t[1:] + t[:-1])[keep]
        a = np.diff(v) / np.diff(tm)
        return bool(np.all(np.abs(a) <= self.a_max * (1 + tol) + tol))
