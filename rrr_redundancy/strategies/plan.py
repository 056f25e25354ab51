"""
Plan types: what a strategy decides for each segment, and the delta motions they describe.

A :class:`Plan` holds one :class:`SegmentPlan` per segment: an optional
:class:`Reconfiguration` at the segment's start vertex (position held), then delta(t) during
the segment as cubic Hermite knots (exact for piecewise quadratic motion).
"""

from __future__ import annotations

import math
from typing import List, NamedTuple, Optional, Tuple

import numpy as np

from ..actuator import RestToRestMove


def _common_profile(d0, d1, p0, p1, v_max, a_max, phi_v_max, phi_a_max) -> RestToRestMove:
    """
    Return the normalized rest-to-rest move s: 0 -> 1 shared by delta and phi.

    Both follow ``x0 + s(t) (x1 - x0)``, so the held-pose move is the straight segment in
    (delta, phi) that the safety check samples; the limits of s are the tightest of the two
    axes (``v_max / |d1 - d0|`` and so on), so neither axis exceeds its own limits.
    """
    dd, dp = abs(d1 - d0), abs(p1 - p0)
    v = min(v_max / dd if dd > 0 else math.inf, phi_v_max / dp if dp > 0 else math.inf)
    a = min(a_max / dd if dd > 0 else math.inf, phi_a_max / dp if dp > 0 else math.inf)
    if not math.isfinite(v):
        v = a = 1.0                       # nothing moves: duration 0
        return RestToRestMove(0.0, 0.0, v, a)
    return RestToRestMove(0.0, 1.0, v, a)


class Reconfiguration(NamedTuple):
    """
    A rest-to-rest move of delta (and possibly phi) at a vertex, the position held.

    delta and phi move together along the straight segment between their end values, on one
    time-optimal profile within both axes' limits (:func:`_common_profile`).
    """

    vertex: int
    position: Tuple[float, float]   #: held x, y (m)
    delta_from: float
    delta_to: float
    phi_from: float
    phi_to: float
    duration: float                 #: s
    initial: bool                   #: before the start (not counted in the metrics)
    v_max: float
    a_max: float
    phi_v_max: float
    phi_a_max: float

    def at(self, t):
        """Return (delta, delta velocity, phi) at times ``t`` (s) from its start."""
        prof = _common_profile(self.delta_from, self.delta_to, self.phi_from, self.phi_to,
                               self.v_max, self.a_max, self.phi_v_max, self.phi_a_max)
        sv, ds, _ = prof.at(t)
        if prof.end == 0.0:
            sv = np.ones_like(np.asarray(t, dtype=float))
        dd = self.delta_to - self.delta_from
        return (between(self.delta_from, self.delta_to, sv), ds * dd,
                between(self.phi_from, self.phi_to, sv))


class SegmentPlan(NamedTuple):
    """What happens at one segment: a reconfiguration at its start, then delta(t) during it."""

    index: int
    phi: float                                  #: orientation during the segment (rad)
    reconfiguration: Optional[Reconfiguration]  #: at the start vertex, or None
    knot_t: np.ndarray      #: (m,) times (s) from the segment start of the delta profile
    knot_delta: np.ndarray  #: (m,) delta (m) at the knots
    knot_velocity: np.ndarray  #: (m,) delta velocity (m/s) at the knots

    @property
    def delta_start(self) -> float:
        """Return delta at the start of the segment (after its reconfiguration)."""
        return float(self.knot_delta[0])

    @property
    def constant(self) -> bool:
        """Whether delta stays locked during the segment."""
        return bool(np.all(self.knot_delta == self.knot_delta[0]))

    def delta_at(self, t):
        """Return delta (m) and its velocity (m/s) at times ``t`` (s) from the segment start."""
        t = np.asarray(t, dtype=float)
        if self.constant:
            return np.full(t.shape, self.knot_delta[0]), np.zeros(t.shape)
        return _hermite(self.knot_t, self.knot_delta, self.knot_velocity, t)


class Plan(NamedTuple):
    """A strategy's decisions for a trajectory (from ``start_segment`` on)."""

    strategy: str
    segments: List[SegmentPlan]
    notes: List[str]

    @property
    def switches(self) -> int:
        """Return the number of reconfigurations, the initial one excluded."""
        return sum(1 for s in self.segments
                   if s.reconfiguration is not None and not s.reconfiguration.initial)

    @property
    def reconfiguration_time(self) -> float:
        """Return the added time (s) of the reconfigurations, the initial one excluded."""
        return float(sum(s.reconfiguration.duration for s in self.segments
                         if s.reconfiguration is not None and not s.reconfiguration.initial))


def between(a, b, s):
    """
    Return ``a + s (b - a)`` for ``s`` in [0, 1], never beyond ``a`` or ``b``.

    In floating point ``a + 1 (b - a)`` can miss ``b`` by an ulp; a move that ends at a stroke
    end would then leave the stroke, and the core refuses such a delta.
    """
    return np.clip(a + np.asarray(s, dtype=float) * (b - a), min(a, b), max(a, b))


def _hermite(tk, yk, vk, t):
    """Cubic Hermite interpolation of (y, y') knots: exact for piecewise quadratic motion."""
    t = np.clip(t, tk[0], tk[-1])
    i = np.clip(np.searchsorted(tk, t, side='right') - 1, 0, len(tk) - 2)
    h = tk[i + 1] - tk[i]
    s = (t - tk[i]) / h
    y0, y1, v0, v1 = yk[i], yk[i + 1], vk[i] * h, vk[i + 1] * h
    s2, s3 = s * s, s * s * s
    y = (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * v0 + (-2 * s3 + 3 * s2) * y1 \
        + (s3 - s2) * v1
    dy = ((6 * s2 - 6 * s) * y0 + (3 * s2 - 4 * s + 1) * v0 + (-6 * s2 + 6 * s) * y1
          + (3 * s2 - 2 * s) * v1) / h
    return y, dy


def _constant_segment(k, phi, delta, duration, reconfiguration=None) -> SegmentPlan:
    """Return the plan of segment k with delta (m) locked for ``duration`` (s)."""
    return SegmentPlan(k, float(phi), reconfiguration, np.array([0.0, duration]),
                       np.array([delta, delta], dtype=float), np.zeros(2))
