"""
The criteria a design is scored by; lower is better, ``inf`` where a design cannot do the job.

:class:`TaskCriterion`
    The paper's tasks (t_I, t_II, t_III at -40, 0, 40 deg; or a user's trajectories) planned
    and simulated under a strategy (default ``discrete``): ``max_gamma``, the largest gamma of
    all runs (mm), or ``mean_eta``, the mean Table II eta over the runs (%, dxy and dphi,
    against the 3RRR). A strategy that finds no safe plan for a task makes the design ``inf``.
    The strategies handle one rail: a design with more is refused.
:class:`CoverageCriterion`
    The share of a task region (a polygon of positions, a range of orientations, sampled on a
    grid) where, with the best delta for each pose, every chain closes, ``|det A| >=
    det_min`` and ``gamma <= gamma_max``; the criterion is ``1 - share``. Any number of rails
    (the best delta searched on a grid over each stroke).

Both refuse (``inf``, or ``1`` for the coverage) a design whose rails come closer than
``clearance`` (default 5 cm) to where the platform moves (:func:`swept_region`: the convex
hull of E and every platform joint over the task poses, or the coverage poses): a rail is a
fixed axis on the base, and on a real bed it must not cross the platform's way.
``clearance=0`` drops the condition. The coverage counts a pose only in the assembly mode of
the nominal robot at the region's centre (the sign of det A), as the strategies do.

A criterion is a picklable callable ``criterion(design) -> float`` (the search sends it to
worker processes) with a ``name``; ``criterion.check(design)`` raises ValueError for a design
that cannot be evaluated at all (a rail that cannot reach the platform, too many rails),
where ``criterion(design)`` gives ``inf`` so that a search passes over it.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import List, Optional, Sequence

import numpy as np

from .space import (check_reach, CLEARANCE, Design, inside_polygon, PAPER_DESIGN,
                    rail_clearance)
from ..mechanism import Mechanism
from ..optimize import refined_argmin
from ..strategies import get_strategy, Problem, run_problem, StrategyError, StrategyOptions
from ..trajectories import Trajectory

__all__ = ['CoverageCriterion', 'TaskCriterion', 'default_region', 'single_max_gamma',
           'swept_region']


class TaskCriterion:
    """Score a design on trajectories under a strategy; see the module docstring."""

    METRICS = ('max_gamma', 'mean_eta')

    def __init__(self, base: Mechanism, tasks: Sequence[Trajectory], strategy: str = 'discrete',
                 metric: str = 'max_gamma', options: Optional[StrategyOptions] = None,
                 clearance: float = CLEARANCE):
        if metric not in self.METRICS:
            raise ValueError(f'metric must be one of {list(self.METRICS)}, got {metric!r}')
        if not tasks:
            raise ValueError('tasks must hold at least one trajectory, got none')
        self.base = base
        self.tasks = list(tasks)
        self.strategy = strategy
        self.metric = metric
        self.options = options or StrategyOptions()
        self.clearance = _clearance(clearance)
        self.name = f'tasks_{metric}' + ('_mm' if metric == 'max_gamma' else '_pct')
        self._poses = np.vstack([t.sample(0.01).pose for t in self.tasks])
        #: (m, 2) where the platform moves: the hull of E and every platform joint
        self.swept = swept_region(base, self._poses)
        paper = PAPER_DESIGN.mechanism(base)
        self._baselines = []
        for t in self.tasks:
            b = run_problem(Problem(paper, t, options=self.options), 'none')
            self._baselines.append((b.max_dxy_mm, b.max_dphi_deg))
        get_strategy(strategy)                  # an unknown strategy fails here, not later

    def check(self, design: Design) -> None:
        """Raise ValueError if ``design`` cannot be scored by this criterion at all."""
        if len(design.chains) != 1:
            raise ValueError(f'design ({design}): the strategies plan one rail; score designs '
                             f'with {len(design.chains)} rails by the coverage criterion')
        check_reach(design, self.base, self._poses)

    def __call__(self, design: Design) -> float:
        """Return the criterion (mm or %), inf if a task has no safe plan."""
        return self._score(design, self.fast)

    @property
    def fast(self) -> bool:
        """Whether designs are scored by :func:`single_max_gamma` (see :meth:`confirm`)."""
        return self.strategy == 'single' and self.metric == 'max_gamma'

    def confirm(self, design: Design) -> float:
        """
        Return the criterion by the full runs, as :func:`~rrr_redundancy.strategies.run` does.

        The fast path of ``single`` scores the plan's optimum; the full run also checks the
        move to it and every 1 ms sample. The search re-scores its best and its front so.
        """
        return self._score(design, False)

    def _score(self, design: Design, fast: bool) -> float:
        if len(design.chains) != 1:
            self.check(design)                  # raises: the strategies plan one rail
        if self.check_clear(design) is not None:
            return math.inf
        mech = design.mechanism(self.base)
        opts = dataclasses.replace(self.options, initial_delta=design.initial_delta)
        with np.errstate(invalid='ignore', over='ignore'):
            if fast:
                return single_max_gamma([Problem(mech, t, options=opts) for t in self.tasks])
            return self._runs(mech, opts)

    def check_clear(self, design: Design):
        """Return why ``design`` is out (a message), or None if it can be run."""
        try:
            self.check(design)
        except ValueError as exc:
            return str(exc)
        if self.clearance and rail_clearance(design, self.base, self.swept) < self.clearance:
            return f'a rail comes closer than {self.clearance} m to where the platform moves'
        return None

    def _runs(self, mech, opts) -> float:
        values = []
        for task, base in zip(self.tasks, self._baselines):
            try:
                res = run_problem(Problem(mech, task, options=opts), self.strategy, base)
            except StrategyError:
                return math.inf
            if res.singular:
                return math.inf
            if self.metric == 'max_gamma':
                values.append(res.max_gamma_mm)
            elif res.eta_dxy_pct is not None:
                values.append(0.5 * (res.eta_dxy_pct + res.eta_dphi_pct))
        if not values:
            return math.inf
        return float(max(values)) if self.metric == 'max_gamma' else float(np.mean(values))


def single_max_gamma(problems: Sequence[Problem], refine: Sequence[int] = (11, 11)) -> float:
    """
    Return the largest over problems of ``single``'s optimized max gamma (mm): all at once.

    What :class:`~rrr_redundancy.strategies.SingleOptimization` finds for each problem (one
    delta for the whole path, within the deltas reachable from the initial one at the start
    pose without crossing a singularity, minimizing the largest gamma over the segments'
    sample poses), computed for all problems in one vectorized evaluation per stage: a scan
    of ``options.scan`` deltas over every problem's interval, then for each of ``refine`` a
    scan of that many deltas between the neighbours of the best point so far, and a parabola
    through the best three.
    Within 1e-4 of the strategy's own value (``test_design.py``), in a fraction of its time.
    The problems share one mechanism and options. inf if a problem has no feasible delta.
    """
    spans, poses, signs = [], [], []
    for pb in problems:
        tr = pb.trajectory
        try:
            spans.append(pb.safe_interval(tr.vertex_pose(0), pb.options.initial_delta))
        except StrategyError:
            return math.inf
        ps = np.vstack([pb.segment_poses(sg.index) for sg in tr.segments])
        poses.append(ps)
        signs.append(np.full(len(ps), pb.sign))
    mech, opts = problems[0].mech, problems[0].options
    lo = np.array([a for a, _ in spans])
    hi = np.array([b for _, b in spans])
    counts = np.array([len(ps) for ps in poses])
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    owner = np.repeat(np.arange(len(problems)), counts)
    all_poses, sign = np.vstack(poses), np.concatenate(signs)

    def cost(grid):                         # grid (P, n) -> max gamma per problem (P, n)
        ind = mech.indices(all_poses[:, None, :], grid[owner], homogenization=opts.homogenization)
        with np.errstate(invalid='ignore'):
            ok = np.isfinite(ind.gamma) & (sign[:, None] * ind.det_a >= opts.det_hard)
        return np.maximum.reduceat(np.where(ok, ind.gamma, np.inf), starts, axis=0)

    def span(a, b, n):                      # n deltas from a to b (P,), never beyond b
        return np.minimum(a[:, None] + (b - a)[:, None] * np.linspace(0.0, 1.0, n), b[:, None])
    rows = np.arange(len(problems))
    grid = span(lo, hi, opts.scan)
    for n in tuple(refine) + (None,):
        g = cost(grid)
        i = np.argmin(g, axis=1)
        best = grid[rows, i]
        if n is not None:
            step = grid[:, 1] - grid[:, 0]
            grid = span(np.maximum(best - step, lo), np.minimum(best + step, hi), n)
    value = g[rows, i]
    trial = np.clip(refined_argmin(g, grid, grid[:, 1] - grid[:, 0]), lo, hi)
    value = np.minimum(value, cost(trial[:, None])[:, 0])
    return float(np.max(value)) * 1e3 if np.all(np.isfinite(value)) else math.inf


class CoverageCriterion:
    """Score a design by the share of a task region it serves well; see the module docstring."""

    name = 'coverage_missing_share'

    def __init__(self, base: Mechanism, region, phi_range=(-math.radians(40.0),
                                                           math.radians(40.0)),
                 det_min: float = 0.01, gamma_max: float = 1e-3, step: float = 0.01,
                 n_phi: int = 5, n_delta: Sequence[int] = (41, 11, 7),
                 clearance: float = CLEARANCE):
        region = np.asarray(region, dtype=float)
        if region.ndim != 2 or region.shape[1] != 2 or len(region) < 3 or not np.all(
                np.isfinite(region)):
            raise ValueError(f'region must be a polygon of at least 3 finite [x, y] points (m), '
                             f'got {np.asarray(region).tolist()!r}')
        lo, hi = (float(v) for v in phi_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f'phi_range must be a finite interval (min <= max) in rad, got '
                             f'{phi_range!r}')
        for name, v in (('det_min', det_min), ('gamma_max', gamma_max), ('step', step)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f'{name} must be a positive number, got {v!r}')
        if isinstance(n_phi, bool) or not isinstance(n_phi, int) or n_phi < 1:
            raise ValueError(f'n_phi must be a positive integer, got {n_phi!r}')
        self.base, self.region, self.phi_range = base, region, (lo, hi)
        self.clearance = _clearance(clearance)
        self.det_min, self.gamma_max, self.n_delta = float(det_min), float(gamma_max), n_delta
        x0, y0 = region.min(axis=0)
        x1, y1 = region.max(axis=0)
        xx, yy = np.meshgrid(np.arange(x0, x1 + step / 2, step),
                             np.arange(y0, y1 + step / 2, step))
        xy = np.column_stack([xx.ravel(), yy.ravel()])
        xy = xy[inside_polygon(xy, region)]
        if not len(xy):
            raise ValueError(f'region {region.tolist()!r} holds no point of the {step} m grid')
        phis = np.linspace(lo, hi, n_phi) if n_phi > 1 else np.array([0.5 * (lo + hi)])
        #: (n, 3) the sample poses of the region
        self.poses = np.column_stack([np.repeat(xy, len(phis), axis=0),
                                      np.tile(phis, len(xy))])
        #: (m, 2) where the platform moves over them: the hull of E and every platform joint
        self.swept = swept_region(base, self.poses)
        centre = np.array([*xy.mean(axis=0), 0.5 * (lo + hi)])
        det0 = PAPER_DESIGN.mechanism(base).det_a(centre, 0.0)
        #: the sign of det A of the assembly mode served (the nominal robot's at the centre)
        self.sign = -1.0 if (math.isfinite(det0) and det0 < 0.0) else 1.0

    def check(self, design: Design) -> None:
        """Raise ValueError if ``design`` cannot be scored (a rail that cannot reach)."""
        check_reach(design, self.base, self.poses)

    def covered(self, design: Design) -> np.ndarray:
        """Return, per sample pose (n,), whether some delta on the grid serves it well."""
        mech = design.mechanism(self.base)
        k = len(design.chains)
        grid1 = np.linspace(design.stroke[0], design.stroke[1], self.n_delta[k - 1])
        deltas = np.array(list(itertools.product(grid1, repeat=k)))            # (D, k)
        out = np.zeros(len(self.poses), dtype=bool)
        chunk = max(1, 200000 // len(deltas))
        for a in range(0, len(self.poses), chunk):
            p = self.poses[a:a + chunk, None, :]
            d = deltas[None, :, 0] if k == 1 else deltas[None, :, :]
            ind = mech.indices(p, d)
            with np.errstate(invalid='ignore'):
                ok = (self.sign * ind.det_a >= self.det_min) & (ind.gamma <= self.gamma_max)
            out[a:a + chunk] = ok.any(axis=1)
        return out

    def __call__(self, design: Design) -> float:
        """Return ``1 - share`` of the region's sample poses served well (0 = all of them)."""
        try:
            self.check(design)
        except ValueError:
            return 1.0
        if self.clearance and rail_clearance(design, self.base, self.swept) < self.clearance:
            return 1.0
        return 1.0 - float(np.mean(self.covered(design)))


def _clearance(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            math.isfinite(value) and value >= 0.0):
        raise ValueError(f'clearance must be a number >= 0 (m), got {value!r}')
    return float(value)


def swept_region(base: Mechanism, poses) -> np.ndarray:
    """Return the convex hull (m, 2) of E and every platform joint P_i over poses (n, 3)."""
    from scipy.spatial import ConvexHull

    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    pts = [poses[:, :2]]
    for px, py in base.platform_points:
        pts.append(np.column_stack([poses[:, 0] + c * px - s * py, poses[:, 1] + s * px + c * py]))
    pts = np.vstack(pts)
    return pts[ConvexHull(pts).vertices]


def default_region(tasks: List[Trajectory]) -> np.ndarray:
    """Return the convex hull (m, 2) of the tasks' vertices: the region they work in."""
    from scipy.spatial import ConvexHull

    pts = np.vstack([t.vertices for t in tasks])
    return pts[ConvexHull(pts).vertices]
