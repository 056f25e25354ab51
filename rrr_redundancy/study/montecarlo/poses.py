"""The poses checked on a run: subsampling, and the synthetic probe towards a singularity."""

from __future__ import annotations

import math

import numpy as np

from .exact import _positive_int
from .settings import DET_TARGET, PROBE_TARGETS
from ...mechanism import Mechanism
from ...strategies import get_strategy


# ------------------------------------------------------------------------- poses of a run

def _timeline(run):
    """Return ``(timeline, redundant)`` of a RunResult, or ``(timeline, None)``."""
    tl = getattr(run, 'timeline', None)
    if tl is not None:
        return tl, get_strategy(run.strategy).redundant
    if not hasattr(run, 'pose') or not hasattr(run, 'det_a'):
        raise ValueError(f'run must be a RunResult or its Timeline, got {type(run).__name__}')
    return run, None


def subsample_indices(timeline, n_poses: int, target=DET_TARGET) -> np.ndarray:
    """
    Return the indices (sorted, unique, at most ``n_poses``) of a timeline's poses to check.

    Evenly spaced along the run, always including the largest first-order dxy and dphi, the
    smallest |det A| and the |det A| nearest ``target``. ``timeline`` needs ``pose`` (n, 3),
    ``dxy`` (n,), ``dphi`` (n,) and ``det_a`` (n,).
    """
    n_poses = _positive_int('poses', n_poses, 4)
    n = len(timeline.pose)
    if n <= n_poses:
        return np.arange(n)
    det = np.abs(np.asarray(timeline.det_a, dtype=float))
    det = np.where(np.isfinite(det), det, np.inf)
    required = set()
    for v in (timeline.dxy, timeline.dphi):
        v = np.where(np.isnan(v), -np.inf, np.asarray(v, dtype=float))
        required.add(int(np.argmax(v)))
    required.add(int(np.argmin(det)))
    required.add(int(np.argmin(np.abs(det - target))))
    even = np.unique(np.round(np.linspace(0, n - 1, n_poses - len(required))).astype(int))
    return np.union1d(even, sorted(required))


def probe_line(mech: Mechanism, pose, delta, targets=PROBE_TARGETS, directions=36,
               reach=0.5, step=1e-3):
    """
    Return synthetic poses towards a type-2 singularity, at |det A| = each of ``targets``.

    From ``pose`` (3,) at ``delta`` (m; phi and delta held), ``directions`` straight lines in
    the xy plane are marched in steps of ``step`` up to ``reach`` (m); on the line that first
    reaches |det A| = min(0.01, max(targets)) without leaving the workspace, the first pose
    where |det A| equals each target is found by bisection (det A is continuous, so a sign
    change between two steps still contains the crossing). Targets at or above the start's
    |det A| are skipped. Returns ``(poses (q, 3), abs_det (q,), info)`` with ``info`` the
    line (start, direction in deg, distance to |det A| = 0.01 in m), or None if no line gets
    there.
    """
    pose = np.asarray(pose, dtype=float)
    targets = np.sort(np.asarray(targets, dtype=float))[::-1]
    det0 = float(mech.det_a(pose, delta))
    targets = targets[targets < abs(det0)]
    if not math.isfinite(det0) or not targets.size:
        return None
    sign = math.copysign(1.0, det0)
    ang = 2.0 * math.pi * np.arange(directions) / directions
    u = np.column_stack([np.cos(ang), np.sin(ang)])
    r = np.arange(0.0, reach + 0.5 * step, step)
    grid = np.empty((directions, len(r), 3))
    grid[..., :2] = pose[:2] + r[None, :, None] * u[:, None, :]
    grid[..., 2] = pose[2]
    with np.errstate(invalid='ignore'):
        v = sign * np.asarray(mech.det_a(grid, delta))
    v = np.where(np.isfinite(v), v, -np.inf)        # unreachable: never crossed through
    key = min(DET_TARGET, float(targets[0]))
    below = v <= key
    hit = below.any(axis=1)
    first = np.where(hit, np.argmax(below, axis=1), len(r))
    ok = np.array([bool(hit[j]) and bool(np.isfinite(v[j, first[j]]))
                   for j in range(directions)])
    if not ok.any():
        return None
    j = int(np.argmin(np.where(ok, first, len(r) + 1)))
    vj = v[j]
    out_r, out_t = [], []
    for tgt in targets:
        below = vj <= tgt
        if not below.any():
            continue
        i = int(np.argmax(below))
        if i == 0 or not np.isfinite(vj[i]):
            continue
        lo, hi = r[i - 1], r[i]                 # det A is continuous: a crossing in between
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            p = np.array([pose[0] + mid * u[j, 0], pose[1] + mid * u[j, 1], pose[2]])
            if sign * float(mech.det_a(p, delta)) > tgt:
                lo = mid
            else:
                hi = mid
        p = np.array([pose[0] + lo * u[j, 0], pose[1] + lo * u[j, 1], pose[2]])
        if abs(sign * float(mech.det_a(p, delta)) - tgt) <= 1e-3 * tgt:
            out_r.append(lo)
            out_t.append(tgt)
    if not out_r:
        return None
    rr = np.array(out_r)
    poses = np.column_stack([pose[0] + rr * u[j, 0], pose[1] + rr * u[j, 1],
                             np.full(len(rr), pose[2])])
    abs_det = np.abs(np.asarray(mech.det_a(poses, delta), dtype=float)).reshape(-1)
    dist = float(rr[np.argmin(np.abs(np.array(out_t) - DET_TARGET))]) if out_t else math.nan
    info = {'start': [float(pose[0]), float(pose[1]), math.degrees(pose[2])],
            'direction_deg': math.degrees(float(ang[j])), 'distance_m': dist}
    return poses, abs_det, info
