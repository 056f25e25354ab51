"""
The constant-delta strategies: delta locked during every segment, moved only at the vertices.

``none`` (the 3RRR baseline), ``single``, ``discrete``, ``discrete_on_demand`` and
``discrete_orientation`` (delta and the orientation together, Fig. 5).
"""

from __future__ import annotations

import math

import numpy as np

from .base import _start, Strategy
from .options import StrategyError
from .plan import _constant_segment, Plan
from ..optimize import minimize_bracketed


def _walk(problem, name, start_segment, delta, choose, notes) -> Plan:
    """
    Plan constant-delta segments: ``choose(k, delta)`` gives the delta of segment k.

    A reconfiguration is planned at the start vertex of a segment whose delta differs from
    the current one by more than ``switch_tol``, or whose orientation differs from the one
    before it (the position is held while phi turns); each is checked for safety.
    """
    traj = problem.trajectory
    phi = traj.segments[max(start_segment - 1, 0)].phi
    segs = []
    for seg in traj.segments[start_segment:]:
        k = seg.index
        target = choose(k, delta)
        rec = None
        if abs(target - delta) > problem.options.switch_tol or seg.phi != phi:
            rec = problem.reconfiguration(k, delta, target, phi, seg.phi,
                                          k == start_segment and start_segment == 0)
            delta = target
        phi = seg.phi
        segs.append(_constant_segment(k, seg.phi, delta, seg.duration, rec))
    return Plan(name, segs, notes)


def _rest_optimum(problem, k, lo, hi):
    """Return the optimum (DeltaOptimum) of one delta in [lo, hi] m over segments k..end."""
    traj = problem.trajectory
    poses = np.vstack([problem.segment_poses(s.index) for s in traj.segments[k:]])
    return minimize_bracketed(lambda g: problem.cost_many(poses, g),
                              lambda x: problem.cost(poses, x), lo, hi, problem.options.scan,
                              problem.options.xatol)


class NoRedundancy(Strategy):
    """The 3RRR: delta locked at 0 and its error not counted."""

    name = 'none'
    redundant = False

    def plan(self, problem, start_segment=0, current_delta=None):
        """Keep delta at 0 (one reconfiguration to 0 first if it is elsewhere)."""
        d = _start(problem, start_segment, current_delta)
        return _walk(problem, self.name, start_segment, d, lambda k, cur: 0.0, [])


class _DiscreteBase(Strategy):
    """Shared logic: pick a delta per segment, reconfigure safely at the vertices."""

    def _choose(self, problem, k, current, lo, hi, notes):
        raise NotImplementedError

    def plan(self, problem, start_segment=0, current_delta=None):
        """Walk the vertices, choosing the delta of each upcoming segment."""
        d = _start(problem, start_segment, current_delta)
        notes = []

        def choose(k, current):
            lo, hi = problem.safe_interval(problem.trajectory.vertex_pose(k), current)
            return self._choose(problem, k, current, lo, hi, notes)
        return _walk(problem, self.name, start_segment, d, choose, notes)

    @staticmethod
    def _best(problem, k, lo, hi, notes):
        """Return segment k's optimal delta (m) in [lo, hi], the reachable interval."""
        return _reachable_optimum(problem, lambda a, b: problem.optimize_segment(k, a, b), lo,
                                  hi, notes, f'segment {k}', 'it')


def _reachable_optimum(problem, optimize, lo, hi, notes, what, covers) -> float:
    """
    Return ``optimize(lo, hi).delta``: the optimum reachable at the held pose (m).

    Refused (StrategyError) if nothing in [lo, hi] is feasible; a note when the optimum over
    the whole stroke lies beyond a singularity. ``what`` and ``covers`` name the poses in the
    texts ("segment 3", "it").
    """
    opt = optimize(lo, hi)
    if not math.isfinite(opt.gamma):
        raise StrategyError(f'{what}: no delta in [{lo:.4f}, {hi:.4f}] m (reachable without '
                            f'crossing a singularity) keeps {covers} feasible; refused')
    s_lo, s_hi = problem.stroke
    if lo > s_lo or hi < s_hi:
        free = optimize(s_lo, s_hi)
        if not lo <= free.delta <= hi and free.gamma < opt.gamma * (1 - 1e-6):
            notes.append(f'{what}: the unconstrained optimum delta = {free.delta:.4f} m lies '
                         f'beyond a singularity at the held pose; chose {opt.delta:.4f} m')
    return opt.delta


class SingleOptimization(_DiscreteBase):
    """One delta for the whole trajectory, set before the start."""

    name = 'single'

    def plan(self, problem, start_segment=0, current_delta=None):
        """Optimize one delta over all remaining segments; reconfigure once at the start."""
        d = _start(problem, start_segment, current_delta)
        traj = problem.trajectory
        lo, hi = problem.safe_interval(traj.vertex_pose(start_segment), d)
        opt = _rest_optimum(problem, start_segment, lo, hi)
        if not math.isfinite(opt.gamma):
            raise StrategyError('single: no delta keeps the whole trajectory feasible; refused')
        return _walk(problem, self.name, start_segment, d, lambda k, cur: opt.delta, [])


class DiscreteOptimization(_DiscreteBase):
    """One optimal delta per segment (the optimized switching pattern)."""

    name = 'discrete'

    def _choose(self, problem, k, current, lo, hi, notes):
        return self._best(problem, k, lo, hi, notes)


class DiscreteOnDemand(_DiscreteBase):
    """
    Reconfigure only if the upcoming segment violates the det A or gamma threshold.

    The paper's "discrete optimization in case of necessity" (Section III-A.3): before each
    segment, check ``sign * det A >= det_min`` and ``gamma <= gamma_max`` at the current delta,
    over the segment's sample poses (``options.on_demand_trigger = "segment"``) or at its
    start vertex only (``"vertex"``); if any fails, reconfigure to the upcoming segment's
    optimum (``options.on_demand_target = "segment"``, as ``discrete``) or to the one delta
    optimal over the rest of the trajectory (``"rest"``, as ``single`` from this vertex on).
    A delta that leaves the upcoming segment infeasible is never held, whatever the trigger.
    """

    name = 'discrete_on_demand'

    def _choose(self, problem, k, current, lo, hi, notes):
        o = problem.options
        if self._fine(problem, k, current):
            return current
        if o.on_demand_target == 'rest':
            return self._best_rest(problem, k, lo, hi, notes)
        return self._best(problem, k, lo, hi, notes)

    @staticmethod
    def _fine(problem, k, current) -> bool:
        """Return True if delta = ``current`` (m) may be held over segment k (no trigger)."""
        o = problem.options
        segment = problem.segment_poses(k)
        poses = problem.trajectory.vertex_pose(k)[None] if o.on_demand_trigger == 'vertex' \
            else segment
        ind = problem.mech.indices(poses, current, homogenization=o.homogenization)
        with np.errstate(invalid='ignore'):
            fine = (np.all(np.isfinite(ind.gamma)) and np.all(ind.gamma <= o.gamma_max)
                    and np.all(problem.sign * ind.det_a >= o.det_min))
        # safety, whatever the trigger and thresholds: never hold an infeasible segment (a
        # no-op for the segment trigger with det_min >= det_hard)
        return bool(fine) and math.isfinite(problem.cost(segment, current))

    @staticmethod
    def _best_rest(problem, k, lo, hi, notes) -> float:
        """Return the one delta (m) in [lo, hi] minimizing the max gamma of segments k..end."""
        return _reachable_optimum(problem, lambda a, b: _rest_optimum(problem, k, a, b), lo, hi,
                                  notes, f'discrete_on_demand: vertex {k}',
                                  'the rest of the trajectory')


class OrientationAndDelta(_DiscreteBase):
    """Delta and the end-effector orientation optimized together per segment (Fig. 5)."""

    name = 'discrete_orientation'

    def plan(self, problem, start_segment=0, current_delta=None):
        """Per segment: (delta, phi) minimizing the segment's max gamma; reconfigure both."""
        d = _start(problem, start_segment, current_delta)
        traj = problem.trajectory
        o = problem.options
        phi = traj.segments[start_segment].phi
        segs = []
        for seg in traj.segments[start_segment:]:
            k = seg.index
            dd, pp = self._optimize(problem, k, d, phi)
            rec = None
            if abs(dd - d) > o.switch_tol or abs(pp - phi) > 1e-6:
                rec = problem.reconfiguration(k, d, dd, phi, pp,
                                              k == start_segment and start_segment == 0)
            d, phi = dd, pp
            segs.append(_constant_segment(k, phi, d, seg.duration, rec))
        return Plan(self.name, segs, [])

    @staticmethod
    def _optimize(problem, k, d, phi):
        """Grid over (delta, phi), Nelder-Mead from the best cells, first safe move wins."""
        from scipy.optimize import minimize

        lo, hi = problem.stroke
        plo, phi_hi = problem.options.phi_bounds
        dg = np.linspace(lo, hi, 21)
        pg = np.linspace(plo, phi_hi, 25)
        xy = problem.trajectory.vertices[k]
        grid = np.array([problem.cost_many(problem.segment_poses(k, p), dg) for p in pg])

        def cost(x):
            dd, pp = float(x[0]), float(x[1])
            if not (lo <= dd <= hi and plo <= pp <= phi_hi):
                return math.inf
            return problem.cost(problem.segment_poses(k, pp), dd)

        order = np.argsort(grid, axis=None)
        for flat in order[:8]:
            ip, idd = np.unravel_index(flat, grid.shape)
            if not math.isfinite(grid[ip, idd]):
                break
            start = np.array([dg[idd], pg[ip]])
            res = minimize(cost, start, method='Nelder-Mead',
                           options={'xatol': 1e-6, 'fatol': 1e-10, 'maxiter': 300,
                                    'initial_simplex': start + np.array(
                                        [[0, 0], [0.02, 0], [0, math.radians(3.0)]])})
            for cand, val in ((res.x, res.fun), (start, grid[ip, idd])):
                if math.isfinite(val) and problem.move_is_safe(xy, phi, cand[1], d, cand[0]):
                    return float(cand[0]), float(cand[1])
        raise StrategyError(f'discrete_orientation: segment {k}: no feasible (delta, phi) '
                            f'reachable without crossing a singularity; refused')
