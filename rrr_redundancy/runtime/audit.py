"""
Audit of recorded actuator samples: was anything unsafe commanded (pure logic).

Used by the reliability tests on the actuator trajectory in effect (the /actuator_trajectory
messages rebuilt with the JTC's replacement rule): every sample must be finite, inside the
joint limits and the delta stroke, step from the previous one by at most
``v_max (min(dt, max_dt) + slack)`` (times strictly increasing), and be the inverse
kinematics of a reachable pose with ``sign(det A0) det A >= det_hard`` (the pose is the task
pose of the same time when given, else the forward kinematics near the previous one).
"""

from __future__ import annotations

import math
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np


def _closest(mechanism, poses, q):
    """Return the pose of ``poses`` whose inverse kinematics is nearest ``q`` (4,)."""
    best, err = poses[-1], math.inf
    for p in poses:
        ev = mechanism.evaluate(np.asarray(p, dtype=float), float(q[3]))
        if ev.reachable:
            e = float(np.max(np.abs(np.remainder(np.asarray(ev.theta, dtype=float) - q[:3] +
                                                 math.pi, 2 * math.pi) - math.pi)))
            if e < err:
                best, err = p, e
    return best


def audit_commands(commands: Sequence[Tuple[int, float, float, float, float]], mechanism,
                   det_hard: float, theta_limits, v_max: Sequence[float], slack: float,
                   max_dt: float = math.inf,
                   poses: Optional[Dict[int, Tuple[float, float, float]]] = None,
                   ik_tol: float = 1e-6, limit: int = 20) -> List[str]:
    """
    Return the violations found (empty: nothing unsafe), at most ``limit`` of them.

    ``commands``: (stamp ns, theta_1, theta_2, theta_3 [rad], delta [m]) in arrival order;
    ``theta_limits``: (3, 2) rad; ``v_max``: (4,) rad/s and m/s; ``poses``: pose setpoints
    (x m, y m, phi rad) by stamp, or a list of them: every pose sent for that stamp (a
    change that reached kinematics less than its lead before it leaves the samples before
    the lead on the trajectory it replaced, as the controller has them); the command must
    be the inverse kinematics of one of them.
    """
    out: List[str] = []
    lim = np.asarray(theta_limits, dtype=float)
    vmax = np.asarray(v_max, dtype=float)
    lo, hi = mechanism.prismatic[0].stroke
    prev = None
    pose_prev = None
    sign = None
    for c in commands:
        if len(out) >= limit:
            break
        stamp, q = int(c[0]), np.asarray(c[1:5], dtype=float)
        where = f'command at {stamp * 1e-9:.6f} s'
        if not np.all(np.isfinite(q)):
            out.append(f'{where}: non-finite {q.tolist()}')
            continue
        if np.any(q[:3] < lim[:, 0]) or np.any(q[:3] > lim[:, 1]) or not lo <= q[3] <= hi:
            out.append(f'{where}: outside the limits {q.tolist()}')
        if prev is not None:
            dt = (stamp - prev[0]) * 1e-9
            if dt <= 0.0:
                out.append(f'{where}: stamp not after the previous one ({dt * 1e3:.3f} ms)')
            allowed = vmax * (min(max(dt, 0.0), max_dt) + slack)
            step = np.abs(q - prev[1])
            if np.any(step > allowed * (1 + 1e-9)):
                i = int(np.argmax(step - allowed))
                out.append(f'{where}: actuator {i + 1} steps {step[i]:.6g} in {dt * 1e3:.3f} '
                           f'ms (allowed {allowed[i]:.6g})')
        pose = None if poses is None else poses.get(stamp)
        if isinstance(pose, list):
            pose = _closest(mechanism, pose, q) if pose else None
        if pose is None and pose_prev is not None:
            fk = mechanism.forward_kinematics(q[:3], float(q[3]), guess=pose_prev)
            pose = tuple(float(v) for v in fk) if np.all(np.isfinite(fk)) else None
        if pose is None and pose_prev is None:
            prev = (stamp, q)
            continue                       # the first command without its pose: no reference
        if pose is None:
            out.append(f'{where}: no pose reaches these actuator positions')
        else:
            ev = mechanism.evaluate(np.asarray(pose, dtype=float), float(q[3]))
            if not ev.reachable:
                out.append(f'{where}: pose {np.round(pose, 6).tolist()} is unreachable')
            else:
                theta = np.asarray(ev.theta, dtype=float)
                err = np.abs(np.remainder(theta - q[:3] + math.pi, 2 * math.pi) - math.pi)
                if np.max(err) > ik_tol:
                    out.append(f'{where}: not the IK of pose {np.round(pose, 6).tolist()} '
                               f'(error {np.max(err):.3g} rad)')
                det = float(ev.det_a)
                if sign is None:
                    sign = 1.0 if det >= 0.0 else -1.0
                if sign * det < det_hard:
                    out.append(f'{where}: |det A| = {abs(det):.3g} below {det_hard:g} (or the '
                               f'other assembly mode)')
            pose_prev = pose
        prev = (stamp, q)
    return out
