"""
Optimization of the prismatic actuator position delta (eq. 8 of the paper).

``delta_opt = argmin_delta gamma``; over several poses (a trajectory segment, say) the cost is the
largest gamma among them, so that the worst pose of the segment is made as good as possible.
The paper's optimizer is bounded golden-section search with parabolic interpolation (Brent's
method, ``scipy.optimize.minimize_scalar(method="bounded")``), which is local: a coarse scan over
the interval picks the bracket first, so that a secondary minimum is not taken for the global one.
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple, Optional, Tuple

import numpy as np
from scipy.optimize import minimize_scalar

__all__ = ['DeltaOptimum', 'minimize_bracketed', 'optimal_delta', 'refined_argmin',
           'segment_cost']


class DeltaOptimum(NamedTuple):
    """Result of :func:`optimal_delta` and :func:`minimize_bracketed`."""

    delta: float             #: optimal delta (m); NaN if no delta in the bounds is feasible
    gamma: float             #: cost at the optimum (m): max of gamma over the poses
    scan_delta: np.ndarray   #: (n,) coarse scan grid (m)
    scan_gamma: np.ndarray   #: (n,) cost on the grid (m), inf where infeasible


def minimize_bracketed(cost_many: Callable[[np.ndarray], np.ndarray],
                       cost_one: Callable[[float], float], lo: float, hi: float, scan=41,
                       xatol=1e-6) -> DeltaOptimum:
    """
    Minimize a 1-D cost on [lo, hi]: coarse scan, then bounded Brent around the best point.

    Parameters
    ----------
    cost_many : callable
        Vectorized cost: array (n,) of candidates -> array (n,) of costs (inf = infeasible).
    cost_one : callable
        The same cost for one candidate (float -> float).
    lo, hi : float
        The interval; ``lo == hi`` is allowed (a single feasible point).
    scan : int
        Points of the coarse scan (>= 3).
    xatol : float
        Absolute tolerance of the Brent search.

    """
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f'bounds must be a finite interval (min <= max), got {(lo, hi)!r}')
    if int(scan) < 3:
        raise ValueError(f'scan must be >= 3, got {scan!r}')
    grid = np.linspace(lo, hi, int(scan)) if hi > lo else np.array([lo])
    cost = np.asarray(cost_many(grid), dtype=float)
    cost = np.where(np.isnan(cost), np.inf, cost)
    best = int(np.argmin(cost))
    if not math.isfinite(cost[best]):
        return DeltaOptimum(math.nan, math.inf, grid, cost)
    if grid.size == 1:
        return DeltaOptimum(float(grid[0]), float(cost[0]), grid, cost)
    a = grid[max(best - 1, 0)]
    b = grid[min(best + 1, grid.size - 1)]
    res = minimize_scalar(cost_one, bounds=(a, b), method='bounded', options={'xatol': xatol})
    if math.isfinite(res.fun) and res.fun < cost[best]:
        return DeltaOptimum(float(res.x), float(res.fun), grid, cost)
    return DeltaOptimum(float(grid[best]), float(cost[best]), grid, cost)


def segment_cost(mech, poses, delta, redundant=True, homogenization='paper'):
    """Return the max of gamma over ``poses`` (..., 3) at one delta; inf if any is infeasible."""
    g = mech.gain(poses, delta, redundant=redundant, homogenization=homogenization)
    g = np.asarray(g, dtype=float)
    if g.size == 0:
        raise ValueError('poses must hold at least one pose')
    if not np.all(np.isfinite(g)):
        return math.inf
    return float(g.max())


def optimal_delta(mech, poses, bounds: Optional[Tuple[float, float]] = None, redundant=True,
                  homogenization='paper', scan=41, xatol=1e-6) -> DeltaOptimum:
    """
    Find the delta minimizing the largest gamma over ``poses`` (one prismatic actuator).

    Parameters
    ----------
    mech : Mechanism
        With exactly one prismatic actuator.
    poses : array_like, shape (3,) or (n, 3)
        The poses that must all be good at the chosen delta (m, m, rad).
    bounds : (float, float), optional
        Search interval (m); the actuator's stroke by default.
    redundant, homogenization
        As in :meth:`Mechanism.gain`.
    scan : int
        Number of points of the coarse scan (>= 3) that brackets the Brent search.
    xatol : float
        Absolute tolerance on delta (m) of the Brent search.

    """
    if mech.n_prismatic != 1:
        raise ValueError(f'optimal_delta needs exactly one prismatic actuator, the mechanism '
                         f'has {mech.n_prismatic}')
    poses = np.asarray(poses, dtype=float)
    if poses.shape[-1:] != (3,):
        raise ValueError(f'poses must have shape (3,) or (n, 3), got shape {poses.shape}')
    poses = poses.reshape(-1, 3)
    stroke = mech.prismatic[0].stroke
    lo, hi = stroke if bounds is None else bounds
    if lo < stroke[0] or hi > stroke[1]:
        raise ValueError(f'bounds {(lo, hi)!r} leave the stroke {stroke!r}')

    def many(grid):
        g = mech.gain(poses[None, :, :], grid[:, None], redundant=redundant,
                      homogenization=homogenization)
        return np.where(np.isfinite(g), g, np.inf).max(axis=1)

    def one(d):
        return segment_cost(mech, poses, d, redundant, homogenization)

    return minimize_bracketed(many, one, lo, hi, scan, xatol)


def refined_argmin(values, grid, step):
    """
    Return the minimizer of each row of ``values`` on an equally spaced grid, refined.

    ``values`` (n, m) are costs on ``grid`` ((m,), or (n, m): one grid per row) with spacing
    ``step`` (a number, or (n,)); inf or NaN where infeasible. Returns (n,): the grid point of
    the smallest value, moved to the vertex of the parabola through it and its two neighbours
    where that parabola opens upwards, by at most half a step (no move at the grid's ends).
    """
    values = np.asarray(values, dtype=float)
    grid = np.broadcast_to(np.asarray(grid, dtype=float), values.shape)
    rows = np.arange(len(values))
    i = np.argmin(values, axis=1)
    out = grid[rows, i].copy()
    inner = np.nonzero((i > 0) & (i < values.shape[1] - 1))[0]
    if inner.size:
        ii = i[inner]
        y0, y1, y2 = values[inner, ii - 1], values[inner, ii], values[inner, ii + 1]
        with np.errstate(invalid='ignore', divide='ignore'):
            den = y0 - 2.0 * y1 + y2
            off = np.where(np.isfinite(den) & (den > 0.0), 0.5 * (y0 - y2) / den, 0.0)
        out[inner] += np.clip(off, -0.5, 0.5) * np.broadcast_to(step, (len(values),))[inner]
    return out
