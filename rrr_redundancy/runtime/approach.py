"""
The approach move: from where the actuators stand to the pose a run (or a reset) goes on from.

The robot never stands exactly at a trajectory's first pose, and after kinematics' own stop
short of a vertex it stands elsewhere on the path, while the planner waits at the vertex.
:func:`plan_approach` plans the move there in task space:

* the start is the pose of the actuators' positions (forward kinematics): the assembly mode
  whose inverse kinematics in the mechanism's working mode gives back their thetas, on the
  side of the type-2 singularities that the plans keep to (``sign``), nearest the target;
* the path is the straight line in (x, y, phi, delta) to the target;
* the timing is the quintic rest-to-rest law ``s = 10 u^3 - 15 u^4 + 6 u^5``, at most
  ``speed`` (m/s, for x, y and delta) and ``angular_speed`` (rad/s, for phi) at its middle,
  and at least ``min_time`` long.

Every sample on the 1 ms grid is then checked as a reconfiguration is (the strategies'
``Problem.feasible_gamma``): every chain closes, delta is within its stroke and
``sign det A >= det_hard``. A move that fails is refused with the reason
(:class:`ApproachError`). There is no search around a singularity: the straight line is
the only approach.

Nothing here touches ROS; times are ns on the 1 ms grid.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Tuple

import numpy as np

from .trajectory_gate import START_TOLERANCE

__all__ = ['Approach', 'ApproachError', 'ApproachLimits', 'plan_approach', 'pose_of']

#: peak of ds/du of the quintic law (at u = 1/2)
QUINTIC_PEAK_SPEED = 1.875
#: how far (rad) the thetas of a forward-kinematics pose may be from the actuators' own
FK_TOL = 1e-6


class ApproachError(ValueError):
    """No safe approach: the reason names the check that failed and where."""


@dataclasses.dataclass(frozen=True)
class ApproachLimits:
    """How fast an approach goes, and when one is needed."""

    speed: float = 0.05              #: m/s: x, y and delta, at the middle of the move
    angular_speed: float = 0.5       #: rad/s: phi, at the middle of the move
    min_time: float = 0.5            #: s: the shortest approach
    #: rad (theta_1..3), m (delta): how far the measured positions may be from the ones the
    #: controller holds; with nothing commanded yet, the distance to the target under which
    #: no approach is made (the first command bridges it, as the JTC does from its state)
    start_tolerance: Tuple[float, ...] = START_TOLERANCE

    def __post_init__(self):
        for name in ('speed', 'angular_speed', 'min_time'):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f'approach {name} must be a positive number, got {v!r}')
        tol = tuple(self.start_tolerance)
        if len(tol) != 4 or not all(math.isfinite(v) and v > 0.0 for v in tol):
            raise ValueError(f'approach start_tolerance must be 4 positive numbers (rad, rad, '
                             f'rad, m), got {list(tol)!r}')


@dataclasses.dataclass(frozen=True)
class Approach:
    """A planned approach: (x, y, phi, delta) from ``start`` to ``end`` from ``t0_ns``."""

    t0_ns: int                 #: start (absolute, ns)
    duration: float            #: s, a whole number of ms
    start: np.ndarray          #: (4,) x, y (m), phi (rad), delta (m)
    end: np.ndarray            #: (4,)
    min_abs_det: float         #: the smallest |det A| on the way

    @property
    def end_ns(self) -> int:
        """Return the end of the move (ns)."""
        return self.t0_ns + int(round(self.duration * 1e9))

    def at(self, t_ns) -> Tuple[np.ndarray, np.ndarray]:
        """Return pose (n, 3) and delta (n,) at absolute times ``t_ns`` (n,), held outside."""
        u = np.clip((np.asarray(t_ns, dtype=np.int64) - self.t0_ns) * 1e-9 / self.duration,
                    0.0, 1.0)
        s = u ** 3 * (10.0 - 15.0 * u + 6.0 * u * u)
        p = self.start + s[:, None] * (self.end - self.start)
        return p[:, :3], p[:, 3]


def pose_of(mech, q, sign: float, near) -> np.ndarray:
    """
    Return the pose (3,) of actuator positions ``q`` (4,): theta_1..3 (rad), delta (m).

    Of the assembly modes (all the forward kinematics' solutions), the ones whose inverse
    kinematics in the working mode gives back these thetas and whose ``det A`` has the sign
    ``sign``; the one nearest ``near`` (x, y, phi). Raises ApproachError when none is.
    """
    q = np.asarray(q, dtype=float)
    poses = np.asarray(mech.forward_kinematics(q[:3], q[3]), dtype=float).reshape(-1, 3)
    if len(poses):
        theta, reach = mech.inverse_kinematics(poses, q[3])
        with np.errstate(invalid='ignore'):
            off = np.abs(np.remainder(theta - q[:3] + math.pi, 2.0 * math.pi) - math.pi)
            ok = np.all(reach, axis=1) & np.all(off <= FK_TOL, axis=1) & \
                (sign * np.asarray(mech.det_a(poses, q[3])) > 0.0)
        poses = poses[ok]
    if not len(poses):
        raise ApproachError(f'the actuator positions {np.round(q, 6).tolist()} have no '
                            f'assembly mode in the working mode on the side of the type-2 '
                            f'singularities the plans keep to')
    return poses[int(np.argmin(np.linalg.norm(poses - np.asarray(near), axis=1)))]


def plan_approach(mech, q_start, target_pose, target_delta: float, t0_ns: int,
                  limits: ApproachLimits, feasible, sign: float, stroke,
                  dt_ns: int = 1_000_000) -> Approach:
    """
    Plan the approach from actuator positions ``q_start`` (4,) to a pose and delta.

    ``feasible(poses (n, 3), deltas (n,))``: finite where a sample is safe (the strategies'
    ``Problem.feasible_gamma``); ``sign``: the sign of det A the plans keep to;
    ``stroke``: delta's (min, max) (m). Returns the move from ``t0_ns``; raises
    ApproachError with the reason when the actuators' pose is not in the working mode or a
    sample of the straight line is not safe.
    """
    q_start = np.asarray(q_start, dtype=float).reshape(-1)
    if q_start.shape != (4,) or not np.all(np.isfinite(q_start)):
        raise ApproachError(f'actuator positions {q_start.tolist()} are not 4 finite numbers')
    end = np.array([*np.asarray(target_pose, dtype=float).reshape(3), float(target_delta)])
    start = np.concatenate([pose_of(mech, q_start, sign, end[:3]), q_start[3:]])
    d = end - start
    lin, ang = max(math.hypot(d[0], d[1]), abs(d[3])), abs(d[2])
    duration = max(limits.min_time, QUINTIC_PEAK_SPEED * lin / limits.speed,
                   QUINTIC_PEAK_SPEED * ang / limits.angular_speed)
    n = int(math.ceil(duration * 1e9 / dt_ns - 1e-9))
    move = Approach(int(t0_ns), n * dt_ns * 1e-9, start, end, math.nan)
    t = move.t0_ns + dt_ns * np.arange(n + 1, dtype=np.int64)
    pose, delta = move.at(t)
    lo, hi = stroke
    out = (delta < lo) | (delta > hi)
    if out.any():
        i = int(np.argmax(out))
        raise ApproachError(f'the approach leaves the delta stroke [{lo}, {hi}] m: delta '
                            f'{delta[i]:.5f} m at {(t[i] - t0_ns) * 1e-9:.3f} s')
    bad = ~np.isfinite(feasible(pose, delta))
    if bad.any():
        i = int(np.argmax(bad))
        det = float(np.asarray(mech.det_a(pose[i], delta[i])))
        raise ApproachError(
            f'the straight approach from {np.round(start, 5).tolist()} to '
            f'{np.round(end, 5).tolist()} (x, y, phi, delta) is unsafe at '
            f'{(t[i] - t0_ns) * 1e-9:.3f} s of {move.duration:.3f} s: pose '
            f'{np.round(pose[i], 5).tolist()}, delta {delta[i]:.5f} m, det A = {det:.3g} '
            f'(a type-2 singularity, another assembly mode or out of reach)')
    dets = np.abs(np.asarray(mech.det_a(pose, delta), dtype=float))
    return dataclasses.replace(move, min_abs_det=float(dets.min()))
