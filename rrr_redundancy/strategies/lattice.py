"""
Lattice dynamic programming of the continuous strategies.

:class:`_Lattice` tabulates gamma on an exact time/delta lattice of bounded-acceleration
motions and finds the minimax-optimal path through it (``continuous_optimal`` over the whole
path, ``semi_continuous_optimal`` per segment from a fixed start); its pointwise optimum is the
target of the paper-style trackers.
:func:`_segments_from_path` turns a lattice or tracker path into segment plans.

The ``problem`` arguments are :class:`~rrr_redundancy.strategies.problem.Problem` objects,
not imported here: :mod:`.problem` imports this module to build its lattice, and the
dependency goes that one way only.
"""

from __future__ import annotations

import functools
import math
from typing import Optional

import numpy as np

from .options import StrategyError
from .plan import SegmentPlan
from ..optimize import refined_argmin


class _Lattice:
    """
    Exact lattice of bounded-acceleration delta motions (for the continuous strategies).

    Time step ``dt``; delta grid step ``h = a_max dt^2 / 2``; velocity step ``a_max dt``. With
    the acceleration constant at -a_max, 0 or +a_max over each step, a state (i, j) (delta
    ``lo + i h``, velocity ``j a_max dt``) goes to (i + 2j + a, j + a), a in {-1, 0, 1}: every
    lattice path is a motion within the limits, and gamma is tabulated on the grid (inf where
    infeasible).
    """

    def __init__(self, problem, start_segment=0):
        traj = problem.trajectory
        act = problem.actuator
        dt = problem.options.lattice_dt
        if len(np.unique(traj.phi[start_segment:])) > 1:
            raise StrategyError(f'trajectory {traj.name!r}: the continuous strategies need one '
                                f'orientation for the whole path, got '
                                f'{np.degrees(traj.phi).round(3).tolist()} deg per segment')
        self.start_segment = start_segment
        durations = traj.durations[start_segment:]
        ticks = durations / dt
        if np.any(np.abs(ticks - np.round(ticks)) > 1e-6):
            raise ValueError(f'trajectory {traj.name!r}: segment durations '
                             f'{durations.tolist()} s are not multiples of '
                             f'options.lattice_dt = {dt} s')
        self.dt = dt
        self.h = 0.5 * act.a_max * dt * dt
        lo, hi = act.stroke
        self.delta = lo + self.h * np.arange(int(math.floor((hi - lo) / self.h + 1e-9)) + 1)
        self.jmax = int(math.floor(act.v_max / (act.a_max * dt) + 1e-9))
        self.vstep = act.a_max * dt
        #: lattice step index of every vertex from the start vertex on
        self.k_vertex = np.concatenate([[0], np.cumsum(np.round(ticks).astype(int))])
        self.t0 = float(traj.vertex_times[start_segment])
        n_t = int(self.k_vertex[-1]) + 1
        self.t = self.t0 + dt * np.arange(n_t)
        self.pose = traj.at(self.t).pose
        self._problem = problem

    @functools.cached_property
    def gamma(self) -> np.ndarray:
        """
        Return the table of the criterion on the lattice (m), (n_t, n_delta); inf: infeasible.

        Computed once, and not before it is needed: ``semi_continuous_optimal`` uses the time grid
        only and tabulates gamma per segment on its own shifted grid (:meth:`solve_segment`).
        """
        n_t = len(self.t)
        out = np.empty((n_t, len(self.delta)))
        for k0 in range(0, n_t, 16):
            sl = slice(k0, min(k0 + 16, n_t))
            out[sl] = self._problem.feasible_gamma(self.pose[sl, None, :], self.delta[None, :])
        return out

    def best_within(self, k: int, lo: float, hi: float) -> float:
        """Return the lattice delta in [lo, hi] with the smallest gamma at step ``k``."""
        inside = (self.delta >= lo) & (self.delta <= hi)
        return float(self.delta[np.argmin(np.where(inside, self.gamma[k], np.inf))])

    def pointwise_optimum(self):
        """Return the pointwise optimal delta (n_t,): grid argmin with parabolic refinement."""
        return refined_argmin(self.gamma, self.delta, self.h)

    def solve(self, start_delta: Optional[float] = None, start_range=None):
        """
        Return the minimax-optimal lattice path, or None if there is no feasible one.

        Stage 1 minimizes the maximum of gamma over the samples; stage 2, among the paths that
        reach it, the sum of gamma (so that the path is also good on average and does not
        wander). ``start_delta`` fixes the start at the nearest lattice delta, ``start_range``
        ``(lo, hi)`` (m) allows any start in it, else the start is free (the initial
        reconfiguration is not counted). Delta starts and ends at rest. Returns ``(g_star,
        path_i, path_j)``: the largest gamma (m) and the delta and velocity indices (n_t,).
        """
        start = None
        if start_delta is not None:
            start = int(np.argmin(np.abs(self.delta - start_delta)))
        elif start_range is not None:
            start = (self.delta >= start_range[0]) & (self.delta <= start_range[1])
        return _two_stage_dp(self.gamma, self.jmax, start)

    def solve_segment(self, problem, n: int, start_delta: float):
        """
        Return the optimal motion over segment ``n`` (from the start vertex) from a fixed start.

        Delta starts at rest exactly at ``start_delta`` (m) and ends at rest at the segment's
        end vertex, within the limits. The delta grid is this lattice's step ``h`` shifted to
        contain ``start_delta``, within the stroke; gamma is tabulated on it for the segment's
        steps. Same two stages as :meth:`solve`. Returns ``(g_star, delta, velocity)`` with
        arrays of shape (k1 - k0 + 1,) over the segment's lattice steps, or None if no motion
        keeps the segment feasible.
        """
        k0, k1 = int(self.k_vertex[n]), int(self.k_vertex[n + 1])
        lo, hi = problem.stroke
        below = int(math.floor((start_delta - lo) / self.h + 1e-9))
        above = int(math.floor((hi - start_delta) / self.h + 1e-9))
        grid = start_delta + self.h * np.arange(-below, above + 1)
        gamma = problem.feasible_gamma(self.pose[k0:k1 + 1, None, :], grid[None, :])
        sol = _two_stage_dp(gamma, self.jmax, below)
        if sol is None:
            return None
        g_star, pi, pj = sol
        return g_star, grid[pi], pj * self.vstep


def _two_stage_dp(gamma, jmax, start):
    """
    Minimax, then least-sum, lattice DP over a gamma table (n_t, nd); None if infeasible.

    ``start``: the fixed start index (at rest), a boolean mask (nd,) of the allowed starts,
    or None for a free start. Returns ``(g_star,
    path_i, path_j)``: the largest gamma and the index paths (n_t,) of delta and velocity.
    """
    g_star, _ = _dp(gamma, jmax, start, None)
    if not math.isfinite(g_star):
        return None
    _, path = _dp(gamma, jmax, start, g_star * (1 + 1e-9))
    return (g_star,) + path


def _dp(gamma, jmax, start, bound):
    """
    One stage of the lattice DP: minimax of gamma (``bound`` None), else the least sum of gamma.

    States (i, j): delta index i of the gamma table (n_t, nd), velocity ``j`` steps of
    ``a_max dt``, ``|j| <= jmax``; from rest at step 0 (at ``start`` or anywhere) to rest at the
    last step. In the sum stage only samples with gamma <= ``bound`` are allowed.
    """
    n_t, nd = gamma.shape
    jm = jmax
    nj = 2 * jm + 1
    minimax = bound is None
    g = gamma if minimax else np.where(gamma <= bound, gamma, np.inf)
    value = np.full((nd, nj), np.inf)
    if start is None:
        value[:, jm] = g[0]
    elif isinstance(start, np.ndarray):              # a mask of the allowed starts
        value[:, jm] = np.where(start, g[0], np.inf)
    else:
        value[start, jm] = g[0, start]
    ii, jj = np.meshgrid(np.arange(nd), np.arange(nj) - jm, indexing='ij')
    preds = []
    for a in (-1, 0, 1):      # flat index of the predecessor of (i, j) under acceleration a
        pi = ii - 2 * jj + a
        pj = jj - a
        ok = (pi >= 0) & (pi < nd) & (np.abs(pj) <= jm)
        preds.append(np.where(ok, pi * nj + pj + jm, nd * nj))   # nd * nj: an inf sentinel
    back = np.zeros((n_t, nd, nj), dtype=np.int8)
    ext = np.full(nd * nj + 1, np.inf)
    c0, c1, c2 = (np.empty((nd, nj)) for _ in range(3))
    for k in range(1, n_t):
        ext[:-1] = value.ravel()
        np.take(ext, preds[0], out=c0)
        np.take(ext, preds[1], out=c1)
        np.take(ext, preds[2], out=c2)
        choice = (c1 < c0).astype(np.int8)
        best = np.minimum(c0, c1)
        pick2 = c2 < best
        choice[pick2] = 2
        np.minimum(best, c2, out=best)
        value = np.maximum(best, g[k][:, None]) if minimax else best + g[k][:, None]
        back[k] = choice
    final = value[:, jm]                     # delta at rest at the end
    i = int(np.argmin(final))
    best_val = float(final[i])
    j = jm
    path_i = np.empty(n_t, dtype=int)
    path_j = np.empty(n_t, dtype=int)
    for k in range(n_t - 1, -1, -1):
        path_i[k], path_j[k] = i, j - jm
        if k == 0:
            break
        a = int(back[k, i, j]) - 1
        i, j = i - 2 * (j - jm) + a, j - a
    return best_val, (path_i, path_j)


def _segments_from_path(problem, lattice, start_segment, delta, velocity, moves,
                        current_delta):
    """Turn a lattice (or tracker) path into SegmentPlans with reconfigurations."""
    traj = problem.trajectory
    segs = []
    for n, seg in enumerate(traj.segments[start_segment:]):
        k0, k1 = int(lattice.k_vertex[n]), int(lattice.k_vertex[n + 1])
        rec = None
        if n == 0:
            # any difference, however small, is a checked move: the plan starts where delta is
            if float(delta[0]) != float(current_delta):
                rec = problem.reconfiguration(seg.index, current_delta, float(delta[0]),
                                              seg.phi, seg.phi, start_segment == 0)
        elif k0 in moves:
            rec = problem.reconfiguration(seg.index, moves[k0][0], moves[k0][1], seg.phi,
                                          seg.phi, False)
        kd = delta[k0:k1 + 1].astype(float).copy()
        kv = velocity[k0:k1 + 1].astype(float).copy()
        if k1 in moves:             # the segment ends before the next vertex's move
            kd[-1], kv[-1] = moves[k1][0], 0.0
        kt = lattice.t[k0:k1 + 1] - lattice.t[k0]
        segs.append(SegmentPlan(seg.index, seg.phi, rec, kt, kd, kv))
    return segs
