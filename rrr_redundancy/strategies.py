"""
Redundancy strategies: when and where the prismatic actuator (delta) moves.

Section III-A of Kotlarski et al. (ICRA 2010). Every strategy is an object with a ``name`` and a
``plan(problem, start_segment=0, current_delta=None)`` method that returns a :class:`Plan`: for
each segment of the trajectory, the reconfiguration (if any) performed at its start vertex with
the pose held, and the delta profile during the segment. :func:`run` simulates a plan and
computes the Table II metrics; the node suite executes the same plans online.

Strategies (``STRATEGIES``):

``none``
    The 3RRR baseline: delta = 0, its error not counted.
``single``
    One delta for the whole trajectory, set before the start.
``discrete``
    One delta per segment (the optimized switching pattern), reconfiguring at the vertices.
``discrete_on_demand``
    The paper's "discrete optimization in case of necessity": keep delta unless the upcoming
    segment violates ``|det A| >= det_min`` or ``gamma <= gamma_max`` somewhere.
``continuous``
    Paper-style: delta tracks the pointwise optimum while the end-effector moves, within the
    actuator's velocity and acceleration limits.
``semi_continuous``
    ``continuous`` plus a reconfiguration at every vertex to the pointwise optimum there.
``continuous_optimal``
    The globally optimal delta(t) under the same limits: dynamic programming on an exact
    lattice of bounded-acceleration motions, minimizing the maximum of gamma along the path.
``semi_continuous_optimal``
    ``continuous_optimal`` with free (rest-to-rest, pose held) reconfigurations at the vertices.
``discrete_orientation``
    Section III-A.6 / Fig. 5: delta and the end-effector orientation optimized together per
    segment (discrete approach), both reconfigured at the vertices.

Criterion (eq. 8): delta minimizing gamma; over a segment the maximum of gamma along it, so the
worst pose of the segment decides. A delta is *feasible* at a pose when every chain closes and
``sign * det A >= det_hard`` where ``sign`` is the sign of det A at the start of the run: the
robot stays in its assembly mode and at least ``det_hard`` away from a type-2 singularity.
A reconfiguration at a held pose must stay feasible along the whole delta move; a target that
would cross a singularity is replaced by the best one reachable without crossing, and if none
is feasible the plan is refused (:class:`StrategyError`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Dict, List, NamedTuple, Optional, Tuple

import numpy as np

from .actuator import DeltaActuator, RestToRestMove
from .config import interval
from .optimize import minimize_bracketed
from .trajectories import Trajectory

__all__ = [
    'Plan', 'Problem', 'Reconfiguration', 'RunResult', 'STRATEGIES', 'SegmentPlan', 'Strategy',
    'StrategyError', 'StrategyOptions', 'Timeline', 'get_strategy', 'run', 'run_problem',
    'simulate', 'verify_plan',
]


class StrategyError(ValueError):
    """A strategy cannot produce a safe plan (reported, never commanded)."""


@dataclasses.dataclass(frozen=True)
class StrategyOptions:
    """
    Settings shared by the strategies (SI units).

    Attributes
    ----------
    det_min, gamma_max : float
        Thresholds of ``discrete_on_demand`` (lambda_1,min on |det A|, lambda_2,max on gamma,
        0.01 and 0.75 mm in the paper).
    det_hard : float
        Hard limit on ``sign * det A`` for anything a strategy plans (segments and moves).
    samples_per_segment : int
        Poses per segment, equally spaced along it, over which the maximum of gamma is taken.
    scan : int
        Coarse-scan points before the Brent search.
    xatol : float
        Tolerance (m) of the Brent search on delta (10 um: a quarter of the actuator error).
    switch_tol : float
        A new delta closer than this (m) to the current one is no switch.
    initial_delta : float
        Delta before the plan starts (m); the symmetric configuration by default.
    dt : float
        Time step (s) of the simulated timeline.
    lattice_dt : float
        Time step (s) of the continuous strategies; segment durations must be multiples of it.
    phi_bounds : (float, float)
        Orientation range (rad) of ``discrete_orientation``.
    phi_v_max, phi_a_max : float
        Rotation limits of the end-effector (rad/s, rad/s^2) for the orientation changes of
        ``discrete_orientation`` at held positions (assumed: the paper gives none).
    homogenization : str
        ``"paper"`` or ``"rigid"``, see :meth:`Mechanism.gain`.

    """

    det_min: float = 0.01
    gamma_max: float = 0.75e-3
    det_hard: float = 0.005
    samples_per_segment: int = 101
    scan: int = 41
    xatol: float = 1e-5
    switch_tol: float = 1e-4
    initial_delta: float = 0.0
    dt: float = 1e-3
    lattice_dt: float = 0.01
    phi_bounds: Tuple[float, float] = (-math.radians(60.0), math.radians(60.0))
    phi_v_max: float = 3.0
    phi_a_max: float = 15.0
    homogenization: str = 'paper'

    def __post_init__(self):
        def number(v):
            return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        for name in ('det_min', 'gamma_max', 'det_hard', 'switch_tol', 'dt', 'lattice_dt',
                     'phi_v_max', 'phi_a_max', 'xatol'):
            v = getattr(self, name)
            if not (number(v) and v >= 0.0):
                raise ValueError(f'options.{name} must be a finite number >= 0, got {v!r}')
        if not number(self.initial_delta):
            raise ValueError(f'options.initial_delta must be a finite number (m), got '
                             f'{self.initial_delta!r}')
        interval('options.phi_bounds', self.phi_bounds, 'rad')
        for name in ('dt', 'lattice_dt', 'phi_v_max', 'phi_a_max', 'xatol'):
            if not getattr(self, name) > 0.0:
                raise ValueError(f'options.{name} must be positive, got {getattr(self, name)!r}')
        for name, low in (('samples_per_segment', 2), ('scan', 3)):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < low:
                raise ValueError(f'options.{name} must be an integer >= {low}, got {v!r}')
        if self.homogenization not in ('paper', 'rigid'):
            raise ValueError(f'options.homogenization must be "paper" or "rigid", got '
                             f'{self.homogenization!r}')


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
        return (self.delta_from + sv * dd, ds * dd,
                self.phi_from + sv * (self.phi_to - self.phi_from))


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


# ------------------------------------------------------------------------------------ problem

class Problem:
    """A mechanism, a trajectory, the delta actuator and the options, with cached evaluations."""

    def __init__(self, mechanism, trajectory: Trajectory, actuator: Optional[DeltaActuator] = None,
                 options: Optional[StrategyOptions] = None):
        if mechanism.n_prismatic != 1:
            raise ValueError('the strategies need a mechanism with exactly one prismatic '
                             f'actuator, got {mechanism.n_prismatic}')
        self.mech = mechanism
        self.trajectory = trajectory
        self.actuator = actuator or DeltaActuator.for_mechanism(mechanism)
        self.options = options or StrategyOptions()
        self.actuator.check_position(self.options.initial_delta, 'options.initial_delta')
        start = trajectory.vertex_pose(0)
        det0 = mechanism.det_a(start, self.options.initial_delta)
        self.sign = -1.0 if (math.isfinite(det0) and det0 < 0.0) else 1.0
        self._segment_poses: Dict[Tuple[int, float], np.ndarray] = {}
        self._lattice = None

    @property
    def stroke(self) -> Tuple[float, float]:
        """Position limits of delta (m)."""
        return self.actuator.stroke

    def segment_poses(self, k: int, phi: Optional[float] = None) -> np.ndarray:
        """Return the sample poses (n, 3) of segment k, equally spaced along it."""
        seg = self.trajectory.segments[k]
        phi = seg.phi if phi is None else float(phi)
        key = (k, phi)
        if key not in self._segment_poses:
            s = np.linspace(0.0, 1.0, self.options.samples_per_segment)
            xy = seg.start + s[:, None] * (seg.end - seg.start)
            self._segment_poses[key] = np.column_stack([xy, np.full(len(s), phi)])
        return self._segment_poses[key]

    def feasible_gamma(self, poses, deltas):
        """Return gamma (m) of poses and deltas (broadcast), inf where infeasible."""
        o = self.options
        ind = self.mech.indices(poses, deltas, homogenization=o.homogenization)
        with np.errstate(invalid='ignore'):
            ok = np.isfinite(ind.gamma) & (self.sign * ind.det_a >= o.det_hard)
        return np.where(ok, ind.gamma, np.inf)

    def cost(self, poses, delta: float) -> float:
        """Return the max of gamma over poses (n, 3) at one delta; inf if any is infeasible."""
        return float(np.max(self.feasible_gamma(poses, delta)))

    def cost_many(self, poses, deltas) -> np.ndarray:
        """Return the cost (n_delta,) of poses (n, 3) for several deltas."""
        return np.max(self.feasible_gamma(poses[None], np.asarray(deltas)[:, None]), axis=1)

    def safe_interval(self, pose, delta, phi_free=False) -> Tuple[float, float]:
        """
        Return the delta interval reachable from ``delta`` at a held pose without a singularity.

        The connected set of feasible deltas containing ``delta``, on a 1 mm grid plus the
        current point. Raises StrategyError if the current delta itself is infeasible.
        """
        lo, hi = self.stroke
        grid = np.union1d(np.linspace(lo, hi, int(round((hi - lo) / 1e-3)) + 1), [delta])
        ok = np.isfinite(self.feasible_gamma(np.asarray(pose)[None], grid))
        i = int(np.searchsorted(grid, delta))
        if not ok[i]:
            raise StrategyError(f'delta = {delta:.6f} m is not feasible at the pose '
                                f'{np.round(pose, 6).tolist()}: |det A| below the hard limit '
                                f'{self.options.det_hard} or a chain cannot close')
        a = i
        while a > 0 and ok[a - 1]:
            a -= 1
        b = i
        while b < len(grid) - 1 and ok[b + 1]:
            b += 1
        return float(grid[a]), float(grid[b])

    def move_is_safe(self, xy, phi0, phi1, d0, d1) -> bool:
        """Check a held-position reconfiguration along its whole path (0.5 mm / 0.1 deg)."""
        n = int(max(abs(d1 - d0) / 5e-4, abs(phi1 - phi0) / math.radians(0.1), 1)) + 1
        s = np.linspace(0.0, 1.0, n + 1)
        poses = np.column_stack([np.full(n + 1, xy[0]), np.full(n + 1, xy[1]),
                                 phi0 + s * (phi1 - phi0)])
        return bool(np.all(np.isfinite(self.feasible_gamma(poses, d0 + s * (d1 - d0)))))

    def reconfiguration(self, k, d0, d1, phi0, phi1, initial) -> Reconfiguration:
        """Return the time-optimal reconfiguration at vertex k, after checking its safety."""
        xy = tuple(float(v) for v in self.trajectory.vertices[k])
        if not self.move_is_safe(xy, phi0, phi1, d0, d1):
            raise StrategyError(f'reconfiguration at vertex {k} from delta = {d0:.4f} m to '
                                f'{d1:.4f} m would cross a type-2 singularity or leave the '
                                f'workspace at the held pose; refused')
        a = self.actuator
        o = self.options
        dur = _common_profile(d0, d1, phi0, phi1, a.v_max, a.a_max, o.phi_v_max,
                              o.phi_a_max).duration
        return Reconfiguration(k, xy, float(d0), float(d1), float(phi0), float(phi1), dur,
                               bool(initial), a.v_max, a.a_max, o.phi_v_max, o.phi_a_max)

    def optimize_segment(self, k, lo, hi, phi=None):
        """Return the optimum (DeltaOptimum) of segment k for delta in [lo, hi]."""
        poses = self.segment_poses(k, phi)
        return minimize_bracketed(lambda g: self.cost_many(poses, g),
                                  lambda d: self.cost(poses, d), lo, hi, self.options.scan,
                                  self.options.xatol)

    def lattice(self, start_segment=0):
        """Return the time/delta lattice of the continuous strategies, with gamma on it."""
        if self._lattice is None or self._lattice.start_segment != start_segment:
            self._lattice = _Lattice(self, start_segment)
        return self._lattice


def _constant_segment(k, phi, delta, duration, reconfiguration=None) -> SegmentPlan:
    return SegmentPlan(k, float(phi), reconfiguration, np.array([0.0, duration]),
                       np.array([delta, delta], dtype=float), np.zeros(2))


# ------------------------------------------------------------------------------ strategies

class Strategy:
    """Interface of every strategy: a name and :meth:`plan`."""

    name = ''
    #: whether delta's own error counts (False only for the 3RRR baseline)
    redundant = True

    def plan(self, problem: Problem, start_segment: int = 0,
             current_delta: Optional[float] = None) -> Plan:
        """
        Plan the trajectory from ``start_segment`` on, starting at ``current_delta``.

        ``current_delta`` defaults to ``options.initial_delta``. The reconfiguration at the
        start vertex of ``start_segment`` is marked initial when ``start_segment == 0``.
        """
        raise NotImplementedError

    def __repr__(self):
        return f'<strategy {self.name}>'


def _start(problem, start_segment, current_delta):
    n = len(problem.trajectory.segments)
    if not 0 <= start_segment < n:
        raise ValueError(f'start_segment must be in 0..{n - 1}, got {start_segment!r}')
    d = problem.options.initial_delta if current_delta is None else float(current_delta)
    problem.actuator.check_position(d, 'current_delta')
    return d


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
        opt = problem.optimize_segment(k, lo, hi)
        if not math.isfinite(opt.gamma):
            raise StrategyError(f'segment {k}: no delta in [{lo:.4f}, {hi:.4f}] m (reachable '
                                f'without crossing a singularity) keeps it feasible; refused')
        s_lo, s_hi = problem.stroke
        if (lo > s_lo or hi < s_hi):
            free = problem.optimize_segment(k, s_lo, s_hi)
            if not lo <= free.delta <= hi and free.gamma < opt.gamma * (1 - 1e-6):
                notes.append(f'segment {k}: the unconstrained optimum delta = {free.delta:.4f} m '
                             f'lies beyond a singularity at the held pose; chose '
                             f'{opt.delta:.4f} m')
        return opt.delta


class SingleOptimization(_DiscreteBase):
    """One delta for the whole trajectory, set before the start."""

    name = 'single'

    def plan(self, problem, start_segment=0, current_delta=None):
        """Optimize one delta over all remaining segments; reconfigure once at the start."""
        d = _start(problem, start_segment, current_delta)
        traj = problem.trajectory
        poses = np.vstack([problem.segment_poses(s.index) for s in traj.segments[start_segment:]])
        lo, hi = problem.safe_interval(traj.vertex_pose(start_segment), d)
        opt = minimize_bracketed(lambda g: problem.cost_many(poses, g),
                                 lambda x: problem.cost(poses, x), lo, hi, problem.options.scan,
                                 problem.options.xatol)
        if not math.isfinite(opt.gamma):
            raise StrategyError('single: no delta keeps the whole trajectory feasible; refused')
        return _walk(problem, self.name, start_segment, d, lambda k, cur: opt.delta, [])


class DiscreteOptimization(_DiscreteBase):
    """One optimal delta per segment (the optimized switching pattern)."""

    name = 'discrete'

    def _choose(self, problem, k, current, lo, hi, notes):
        return self._best(problem, k, lo, hi, notes)


class DiscreteOnDemand(_DiscreteBase):
    """Reconfigure only if the upcoming segment violates the det A or gamma threshold."""

    name = 'discrete_on_demand'

    def _choose(self, problem, k, current, lo, hi, notes):
        o = problem.options
        poses = problem.segment_poses(k)
        ind = problem.mech.indices(poses, current, homogenization=o.homogenization)
        with np.errstate(invalid='ignore'):
            fine = (np.all(np.isfinite(ind.gamma)) and np.all(ind.gamma <= o.gamma_max)
                    and np.all(problem.sign * ind.det_a >= o.det_min))
        if fine:
            return current
        return self._best(problem, k, lo, hi, notes)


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


class _Lattice:
    """
    Exact lattice of bounded-acceleration delta motions (for the continuous strategies).

    Time step ``dt``; delta grid step ``h = a_max dt^2 / 2``; velocity step ``a_max dt``. With
    the acceleration constant at -a_max, 0 or +a_max over each step, a state (i, j) (delta
    ``lo + i h``, velocity ``j a_max dt``) goes to (i + 2j + a, j + a), a in {-1, 0, 1}: every
    lattice path is a motion within the limits, and gamma is tabulated on the grid (inf where
    infeasible).
    """

    def __init__(self, problem: Problem, start_segment=0):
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
        self.gamma = np.empty((n_t, len(self.delta)))
        for k0 in range(0, n_t, 16):
            sl = slice(k0, min(k0 + 16, n_t))
            self.gamma[sl] = problem.feasible_gamma(self.pose[sl, None, :], self.delta[None, :])

    def best_within(self, k: int, lo: float, hi: float) -> float:
        """Return the lattice delta in [lo, hi] with the smallest gamma at step ``k``."""
        inside = (self.delta >= lo) & (self.delta <= hi)
        return float(self.delta[np.argmin(np.where(inside, self.gamma[k], np.inf))])

    def pointwise_optimum(self):
        """Return the pointwise optimal delta (n_t,): grid argmin with parabolic refinement."""
        g = self.gamma
        i = np.argmin(g, axis=1)
        out = self.delta[i].copy()
        rows = np.nonzero((i > 0) & (i < len(self.delta) - 1))[0]
        if rows.size:
            ii = i[rows]
            y0, y1, y2 = g[rows, ii - 1], g[rows, ii], g[rows, ii + 1]
            with np.errstate(invalid='ignore', divide='ignore'):
                den = y0 - 2 * y1 + y2
                off = np.where(np.isfinite(den) & (den > 0), 0.5 * (y0 - y2) / den, 0.0)
            out[rows] += np.clip(off, -0.5, 0.5) * self.h
        return out

    def solve(self, free_reconfigurations: bool, start_delta: Optional[float] = None):
        """
        Return the minimax-optimal lattice path, or None if there is no feasible one.

        Stage 1 minimizes the maximum of gamma over the samples; stage 2, among the paths that
        reach it, the sum of gamma (so that the path is also good on average and does not
        wander). ``start_delta`` fixes the start (else it is free: the initial reconfiguration
        is not counted). Delta starts and ends at rest. Returns ``(g_star, path_i, path_j,
        moves)`` with ``moves[k] = (i_from, i_to)`` for a reconfiguration at lattice step k.
        """
        g_star, _ = self._dp(free_reconfigurations, start_delta, None)
        if not math.isfinite(g_star):
            return None
        _, path = self._dp(free_reconfigurations, start_delta, g_star * (1 + 1e-9))
        return (g_star,) + path

    def _dp(self, free, start_delta, bound):
        nd, jm = len(self.delta), self.jmax
        nj = 2 * jm + 1
        n_t = len(self.t)
        minimax = bound is None
        g = self.gamma if minimax else np.where(self.gamma <= bound, self.gamma, np.inf)
        value = np.full((nd, nj), np.inf)
        if start_delta is None:
            value[:, jm] = g[0]
        else:
            i0 = int(np.argmin(np.abs(self.delta - start_delta)))
            value[i0, jm] = g[0, i0]
        ii, jj = np.meshgrid(np.arange(nd), np.arange(nj) - jm, indexing='ij')
        preds = []
        for a in (-1, 0, 1):      # flat index of the predecessor of (i, j) under acceleration a
            pi = ii - 2 * jj + a
            pj = jj - a
            ok = (pi >= 0) & (pi < nd) & (np.abs(pj) <= jm)
            preds.append(np.where(ok, pi * nj + pj + jm, nd * nj))   # nd * nj: an inf sentinel
        back = np.zeros((n_t, nd, nj), dtype=np.int8)
        moves_src = {}
        interior = {int(k) for k in self.k_vertex[1:-1]}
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
            if free and k in interior:
                rest, src = _rest_moves(value[:, jm], g[k], minimax)
                value[:, jm] = rest
                moves_src[k] = src
        final = value[:, jm]                     # delta at rest at the end
        i = int(np.argmin(final))
        best_val = float(final[i])
        j = jm
        path_i = np.empty(n_t, dtype=int)
        path_j = np.empty(n_t, dtype=int)
        moves = {}
        for k in range(n_t - 1, -1, -1):
            path_i[k], path_j[k] = i, j - jm
            if k == 0:
                break
            if k in moves_src and j == jm and moves_src[k][i] != i:
                moves[k] = (int(moves_src[k][i]), int(i))
                i = int(moves_src[k][i])
            a = int(back[k, i, j]) - 1
            i, j = i - 2 * (j - jm) + a, j - a
        return best_val, (path_i, path_j, moves)


def _rest_moves(v_rest, g, minimax):
    """
    Return the value at rest after an optional move at a held pose, and its source index.

    Minimax: ending at i' costs min over i of max(V(i), max of g between i and i') (a move
    through an infeasible delta costs inf, so no move crosses a singularity). Sum: a move
    within a feasible run of deltas costs one more sample of gamma.
    """
    nd = len(v_rest)
    best = v_rest.copy()
    src = np.arange(nd)
    if minimax:
        for order in (range(nd), range(nd - 1, -1, -1)):
            run_v, run_s = np.inf, -1
            for i in order:
                if v_rest[i] < run_v:
                    run_v, run_s = v_rest[i], i
                run_v = max(run_v, g[i])
                if run_v < best[i]:
                    best[i], src[i] = run_v, run_s
        return best, src
    fin = np.isfinite(g)
    comp = np.cumsum(~fin)
    for c in np.unique(comp[fin]):
        members = np.nonzero((comp == c) & fin)[0]
        m = members[np.argmin(v_rest[members])]
        cand = v_rest[m] + g[members]
        better = cand < best[members]
        best[members[better]] = cand[better]
        src[members[better]] = m
    return best, src


def _segments_from_path(problem, lattice, start_segment, delta, velocity, moves,
                        current_delta):
    """Turn a lattice (or tracker) path into SegmentPlans with reconfigurations."""
    traj = problem.trajectory
    segs = []
    for n, seg in enumerate(traj.segments[start_segment:]):
        k0, k1 = int(lattice.k_vertex[n]), int(lattice.k_vertex[n + 1])
        rec = None
        if n == 0:
            if abs(delta[0] - current_delta) > problem.options.switch_tol:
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


class ContinuousOptimal(Strategy):
    """Globally optimal delta(t) within the actuator limits (lattice dynamic programming)."""

    name = 'continuous_optimal'
    free_reconfigurations = False

    def plan(self, problem, start_segment=0, current_delta=None):
        """Solve the lattice DP from ``start_segment``; the start delta is free."""
        d = _start(problem, start_segment, current_delta)
        lat = problem.lattice(start_segment)
        lo, hi = problem.safe_interval(problem.trajectory.vertex_pose(start_segment), d)
        sol = lat.solve(self.free_reconfigurations)
        if sol is None:
            raise StrategyError(f'{self.name}: no delta motion within the limits keeps the '
                                f'trajectory feasible; refused')
        g_star, pi, pj, moves = sol
        d0 = lat.delta[pi[0]]
        notes = [f'lattice optimum: max gamma {g_star * 1e3:.4f} mm on a {lat.dt * 1e3:.0f} ms '
                 f'x {lat.h * 1e3:.2f} mm lattice']
        if not lo <= d0 <= hi:
            # the free start is beyond a singularity from the current delta: fix the start
            start = lat.best_within(0, lo, hi)
            sol = lat.solve(self.free_reconfigurations, start_delta=start)
            if sol is None:
                raise StrategyError(f'{self.name}: no feasible start reachable from delta = '
                                    f'{d:.4f} m without crossing a singularity; refused')
            g_star, pi, pj, moves = sol
            notes.append(f'start fixed at delta = {start:.4f} m (the free optimum lies '
                         f'beyond a singularity at the start pose)')
        segs = _segments_from_path(problem, lat, start_segment, lat.delta[pi],
                                   pj * lat.vstep, moves, d)
        return Plan(self.name, segs, notes)


class SemiContinuousOptimal(ContinuousOptimal):
    """Optimal delta(t) plus free rest-to-rest reconfigurations at the vertices."""

    name = 'semi_continuous_optimal'
    free_reconfigurations = True


class ContinuousTracking(Strategy):
    """Paper-style: track the pointwise optimum of gamma within the v/a limits."""

    name = 'continuous'
    reconfigure_at_vertices = False

    def plan(self, problem, start_segment=0, current_delta=None):
        """Run a rate- and acceleration-limited tracker on the pointwise optimum."""
        d = _start(problem, start_segment, current_delta)
        lat = problem.lattice(start_segment)
        act = problem.actuator
        target = lat.pointwise_optimum()
        lo, hi = problem.safe_interval(problem.trajectory.vertex_pose(start_segment), d)
        first = float(target[0]) if lo <= target[0] <= hi else lat.best_within(0, lo, hi)
        dt = problem.options.dt
        sub = max(int(round(lat.dt / dt)), 1)
        step = lat.dt / sub
        n_t = len(lat.t)
        t_fine = lat.t0 + step * np.arange((n_t - 1) * sub + 1)
        r = np.interp(t_fine, lat.t, target)
        rv = np.gradient(r, step)
        pos = np.empty_like(t_fine)
        vel = np.empty_like(t_fine)
        x, v = first, 0.0
        moves = {}
        vertex_fine = {int(k) * sub: int(k) for k in lat.k_vertex[1:-1]}
        a_max, v_max = act.a_max, act.v_max
        s_lo, s_hi = act.stroke
        # delta comes to rest where it may be reconfigured (every interior vertex for
        # semi_continuous) and at the end: a reconfiguration is a rest-to-rest move
        stops = sorted(set(vertex_fine) if self.reconfigure_at_vertices else set())
        stops.append(len(t_fine) - 1)
        for n in range(len(t_fine)):
            if self.reconfigure_at_vertices and n in vertex_fine:
                k = vertex_fine[n]
                seg = problem.trajectory.segments[start_segment + list(lat.k_vertex).index(k)]
                pose = problem.trajectory.vertex_pose(seg.index)
                vlo, vhi = problem.safe_interval(pose, x)
                want = target[k] if vlo <= target[k] <= vhi else lat.best_within(k, vlo, vhi)
                if abs(want - x) > problem.options.switch_tol:
                    moves[k] = (x, want)
                    x, v = want, 0.0
            pos[n], vel[n] = x, v
            if n == len(t_fine) - 1:
                break
            acc = _tracker_acceleration(x, v, r[n], rv[n], step, v_max, a_max, s_lo, s_hi)
            remaining = next(m for m in stops if m > n) - n - 1      # steps after this one
            cap = a_max * step * remaining                           # |v| that can still stop
            v1 = min(max(v + acc * step, -cap), cap)
            acc = (v1 - v) / step
            x = x + v * step + 0.5 * acc * step * step
            v = v1
        fine = _FineLattice(t_fine, lat.k_vertex * sub)
        segs = _segments_from_path(problem, fine, start_segment, pos, vel,
                                   {k * sub: m for k, m in moves.items()}, d)
        return Plan(self.name, segs, [])


def _tracker_acceleration(x, v, r, rv, step, v_max, a_max, lo, hi):
    """
    Acceleration of the rate- and acceleration-limited tracker of a moving target r(t).

    Feed-forward of the target velocity plus the braking curve ``sqrt(2 a |e|)`` (at 80 % of
    a_max, so that it settles without chattering), limited to +-v_max and +-a_max. The stroke
    is kept by the stopping-distance rule ``x + v|v| / (2 a_max)`` inside [lo, hi]: braking at
    a_max keeps it invariant, so once true it stays true and delta never leaves the stroke.
    """
    e = r - x
    v_des = rv + math.copysign(math.sqrt(1.6 * a_max * abs(e)), e)
    v_des = max(-v_max, min(v_max, v_des))
    acc = max(-a_max, min(a_max, (v_des - v) / step))
    v1 = v + acc * step
    x1 = x + v * step + 0.5 * acc * step * step
    if v1 > 0.0 and x1 + v1 * v1 / (2 * a_max) > hi:
        acc = -a_max if v > 0.0 else min(acc, 0.0)
    elif v1 < 0.0 and x1 - v1 * v1 / (2 * a_max) < lo:
        acc = a_max if v < 0.0 else max(acc, 0.0)
    return acc


class _FineLattice(NamedTuple):
    t: np.ndarray
    k_vertex: np.ndarray


class SemiContinuousTracking(ContinuousTracking):
    """Paper-style tracking plus a reconfiguration to the pointwise optimum at every vertex."""

    name = 'semi_continuous'
    reconfigure_at_vertices = True


STRATEGIES: Dict[str, Strategy] = {s.name: s for s in (
    NoRedundancy(), SingleOptimization(), DiscreteOptimization(), DiscreteOnDemand(),
    ContinuousTracking(), SemiContinuousTracking(), ContinuousOptimal(),
    SemiContinuousOptimal(), OrientationAndDelta())}


def get_strategy(name: str) -> Strategy:
    """Return the strategy called ``name``; ValueError with the known names otherwise."""
    try:
        return STRATEGIES[name]
    except (KeyError, TypeError):
        raise ValueError(f'unknown strategy {name!r}; known: {sorted(STRATEGIES)}') from None


# ------------------------------------------------------------------------------ simulation

class Timeline(NamedTuple):
    """A simulated run, sampled every ``options.dt`` (reconfigurations included)."""

    t: np.ndarray         #: (n,) time (s), reconfigurations included
    t_motion: np.ndarray  #: (n,) motion time (s): the trajectory's clock, held while reconfiguring
    pose: np.ndarray      #: (n, 3) commanded pose (m, m, rad)
    delta: np.ndarray     #: (n,) m
    delta_velocity: np.ndarray  #: (n,) m/s
    gamma: np.ndarray     #: (n,) m
    det_a: np.ndarray     #: (n,) signed det A
    dxy: np.ndarray       #: (n,) maximal translational error (m)
    dphi: np.ndarray      #: (n,) maximal rotational error (rad)
    phase: np.ndarray     #: (n,) str: 'moving' or 'reconfiguring'
    segment: np.ndarray   #: (n,) int


class RunResult(NamedTuple):
    """Metrics of a simulated run (Table II) and its timeline."""

    trajectory: str
    strategy: str
    phi_deg: Optional[float]
    max_dxy_mm: float
    max_dphi_deg: float
    eta_dxy_pct: Optional[float]   #: None where the 3RRR passes a singularity
    eta_dphi_pct: Optional[float]
    switches: int
    reconfiguration_time_s: float
    min_abs_det_a: float
    singular: bool
    deltas: Optional[List[float]]  #: delta per segment (constant-delta strategies)
    phis_deg: Optional[List[float]]
    initial_delta: float
    baseline_dxy_mm: float
    baseline_dphi_deg: float
    notes: List[str]
    timeline: Timeline
    plan: Plan

    def record(self) -> dict:
        """Return the JSON record of the study (the contract keys first)."""
        def num(v):
            return None if v is None else (v if math.isfinite(v) else math.inf)
        return {
            'trajectory': self.trajectory, 'phi_deg': self.phi_deg, 'strategy': self.strategy,
            'max_dxy_mm': num(self.max_dxy_mm), 'max_dphi_deg': num(self.max_dphi_deg),
            'eta_dxy_pct': num(self.eta_dxy_pct), 'eta_dphi_pct': num(self.eta_dphi_pct),
            'switches': self.switches, 'reconfiguration_time_s': self.reconfiguration_time_s,
            'min_abs_det_a': self.min_abs_det_a, 'singular': self.singular,
            'deltas': self.deltas, 'phis_deg': self.phis_deg,
            'initial_delta': self.initial_delta, 'notes': list(self.notes),
            'max_gamma_mm': self.max_gamma_mm,
        }

    @property
    def max_gamma_mm(self) -> float:
        """Return the largest gamma of the run (mm), the criterion itself; inf if singular."""
        if self.singular:
            return math.inf
        return float(np.max(self.timeline.gamma)) * 1e3


def simulate(problem: Problem, plan: Plan, redundant=True) -> Timeline:
    """Sample a plan every ``options.dt``: reconfigurations (pose held) and segments."""
    o = problem.options
    traj = problem.trajectory
    parts = []
    clock = 0.0
    for sp in plan.segments:
        seg = traj.segments[sp.index]
        rec = sp.reconfiguration
        if rec is not None and not rec.initial and rec.duration > 0.0:
            n = max(int(math.ceil(rec.duration / o.dt)), 1)
            tr = np.linspace(0.0, rec.duration, n + 1)[:-1]
            d, v, p = rec.at(tr)
            pose = np.column_stack([np.full(n, rec.position[0]), np.full(n, rec.position[1]), p])
            parts.append((clock + tr, np.full(n, seg.t0), pose, d, v,
                          np.full(n, 'reconfiguring'), np.full(n, sp.index)))
            clock += rec.duration
        n = max(int(math.ceil(seg.duration / o.dt)), 1)
        last = sp is plan.segments[-1]
        ts = np.linspace(0.0, seg.duration, n + 1)
        if not last:
            ts = ts[:-1]
        samples = traj.at(seg.t0 + ts)
        pose = samples.pose.copy()
        pose[:, 2] = sp.phi
        d, v = sp.delta_at(ts)
        parts.append((clock + ts, seg.t0 + ts, pose, d, v, np.full(len(ts), 'moving'),
                      np.full(len(ts), sp.index)))
        clock += seg.duration
    t, tm, pose, d, v, phase, segment = (np.concatenate(x) for x in zip(*parts))
    ind = problem.mech.indices(pose, d, redundant=redundant, homogenization=o.homogenization)
    return Timeline(t, tm, pose, d, v, ind.gamma, ind.det_a, ind.dxy, ind.dphi, phase, segment)


def verify_plan(problem: Problem, plan: Plan) -> Timeline:
    """
    Simulate a plan and refuse it (StrategyError) unless it stays feasible all along.

    Feasible: every sample reachable and ``sign * det A >= det_hard``, reconfigurations
    included. The study reports unsafe plans as they are (a heuristic that runs into a
    singularity shows an infinite error, as the paper's strategy 4 on t_II); anything that
    commands the hardware must call this first. Returns the timeline.
    """
    _check_dynamics(problem, plan)
    tl = simulate(problem, plan)
    with np.errstate(invalid='ignore'):
        bad = ~(problem.sign * tl.det_a >= problem.options.det_hard)
    if bad.any():
        i = int(np.argmax(bad))
        raise StrategyError(
            f'{plan.strategy}: the plan leaves the feasible region at t = {tl.t[i]:.3f} s '
            f'(segment {tl.segment[i]}, {tl.phase[i]}, delta = {tl.delta[i]:.4f} m, det A = '
            f'{tl.det_a[i]:.4g}, hard limit {problem.options.det_hard}); refused')
    return tl


def _check_dynamics(problem: Problem, plan: Plan, tol=1e-6):
    """Refuse a plan whose delta is not continuous, leaves the stroke or the v/a limits."""
    act = problem.actuator
    prev = None                                      # (delta, velocity) where the last one ended
    for sp in plan.segments:
        rec = sp.reconfiguration
        start = (float(sp.knot_delta[0]), float(sp.knot_velocity[0]))
        if rec is not None:
            if prev is not None and (abs(rec.delta_from - prev[0]) > tol or abs(prev[1]) > tol):
                raise StrategyError(f'{plan.strategy}: the reconfiguration at vertex '
                                    f'{rec.vertex} does not start where delta is at rest '
                                    f'(delta {prev[0]:.6f} m, velocity {prev[1]:.4f} m/s)')
            if abs(rec.delta_to - start[0]) > tol or abs(start[1]) > tol:
                raise StrategyError(f'{plan.strategy}: segment {sp.index} does not start at '
                                    f'rest where its reconfiguration ends')
        elif prev is not None and (abs(prev[0] - start[0]) > tol or abs(prev[1] - start[1])
                                   > tol * act.v_max):
            raise StrategyError(f'{plan.strategy}: delta jumps at the start of segment '
                                f'{sp.index}: {prev} -> {start}')
        if not act.within_limits(sp.knot_t, sp.knot_delta, tol=tol) or np.any(
                np.abs(sp.knot_velocity) > act.v_max * (1 + tol)):
            raise StrategyError(f'{plan.strategy}: delta leaves the stroke or the limits '
                                f'(v_max {act.v_max} m/s, a_max {act.a_max} m/s^2) during '
                                f'segment {sp.index}; refused')
        prev = (float(sp.knot_delta[-1]), float(sp.knot_velocity[-1]))


def crosses_singularity(timeline: Timeline, type2_tol: float) -> bool:
    """Whether the run meets a type-2 singularity or leaves the workspace between samples."""
    det = timeline.det_a
    if not np.all(np.isfinite(det)) or np.any(np.abs(det) <= type2_tol):
        return True
    return bool(np.any(np.sign(det[1:]) != np.sign(det[:-1])))


def metrics(timeline: Timeline, type2_tol: float):
    """Return (max dxy in mm, max dphi in deg, min |det A|, singular) of a timeline."""
    singular = crosses_singularity(timeline, type2_tol)
    with np.errstate(invalid='ignore'):
        min_det = float(np.nanmin(np.abs(timeline.det_a))) if np.any(
            np.isfinite(timeline.det_a)) else math.nan
    if singular:
        return math.inf, math.inf, min_det, True
    return (float(np.max(timeline.dxy)) * 1e3, math.degrees(float(np.max(timeline.dphi))),
            min_det, False)


def _eta(value, base):
    if not math.isfinite(base):
        return None
    return 100.0 * (value - base) / base


def run(mechanism, trajectory: Trajectory, strategy_name: str,
        actuator: Optional[DeltaActuator] = None, options: Optional[StrategyOptions] = None,
        baseline: Optional[Tuple[float, float]] = None, **option_overrides) -> RunResult:
    """
    Plan and simulate one strategy on one trajectory; Table II metrics and the timeline.

    Parameters
    ----------
    mechanism : Mechanism
        With one prismatic actuator.
    trajectory : Trajectory
        See :func:`rrr_redundancy.trajectories.polygon`.
    strategy_name : str
        A key of :data:`STRATEGIES`.
    actuator : DeltaActuator, optional
        The delta actuator (default: the mechanism's stroke and error, 3 m/s, 15 m/s^2).
    options : StrategyOptions, optional
        Strategy settings; ``option_overrides`` replace single fields (e.g. ``det_min=0.02``).
    baseline : (float, float), optional
        The 3RRR's (max dxy mm, max dphi deg) for eta, if already known; else computed (for
        ``discrete_orientation`` at phi = 0, as in Fig. 5).

    The maxima are taken over the whole run, reconfigurations at the vertices included and
    the initial reconfiguration excluded, as in the paper; inf where the run passes a type-2
    singularity. eta is the change in percent against the 3RRR, None where the 3RRR is
    singular. A strategy that finds no safe plan raises :class:`StrategyError`; the paper-style
    ``continuous`` and ``semi_continuous`` heuristics can return a plan that runs into a
    singularity (reported with ``singular=True`` and infinite errors, as the paper's strategy 4
    on t_II): call :func:`verify_plan` before commanding hardware.

    """
    options = options or StrategyOptions()
    if option_overrides:
        fields = {f.name for f in dataclasses.fields(StrategyOptions)}
        unknown = sorted(set(option_overrides) - fields)
        if unknown:
            raise ValueError(f'unknown strategy option(s) {unknown}; allowed: {sorted(fields)}')
        options = dataclasses.replace(options, **option_overrides)
    return run_problem(Problem(mechanism, trajectory, actuator, options), strategy_name,
                       baseline)


def run_problem(problem: Problem, strategy_name: str,
                baseline: Optional[Tuple[float, float]] = None) -> RunResult:
    """Run a strategy on a prepared :class:`Problem` (which caches work shared by strategies)."""
    strategy = get_strategy(strategy_name)
    mechanism, trajectory = problem.mech, problem.trajectory
    plan = strategy.plan(problem)
    tl = simulate(problem, plan, redundant=strategy.redundant)
    max_dxy, max_dphi, min_det, singular = metrics(tl, mechanism.type2_tol)
    phis = np.unique(trajectory.phi)
    phi_deg = round(math.degrees(float(phis[0])), 6) if len(phis) == 1 else None
    if strategy.name == 'discrete_orientation':
        phi_deg = None
    if strategy.name == 'none':
        base = (max_dxy, max_dphi)
    elif baseline is not None:
        base = baseline
    else:
        ref = trajectory if strategy.name != 'discrete_orientation' else \
            trajectory.with_phi(0.0)
        b = run_problem(Problem(mechanism, ref, problem.actuator, problem.options), 'none')
        base = (b.max_dxy_mm, b.max_dphi_deg)
    constant = all(sp.constant for sp in plan.segments)
    deltas = [sp.delta_start for sp in plan.segments] if constant else None
    phis_deg = [math.degrees(sp.phi) for sp in plan.segments] \
        if strategy.name == 'discrete_orientation' else None
    return RunResult(trajectory.name, strategy.name, phi_deg, max_dxy, max_dphi,
                     _eta(max_dxy, base[0]), _eta(max_dphi, base[1]), plan.switches,
                     plan.reconfiguration_time, min_det, singular, deltas, phis_deg,
                     plan.segments[0].delta_start, base[0], base[1], plan.notes, tl, plan)
