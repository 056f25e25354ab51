"""
The continuous strategies: delta moves while the end-effector moves.

``continuous_optimal`` solves the lattice dynamic programming of :mod:`.lattice` over the whole
path; ``continuous`` is the paper-style tracker of the pointwise optimum (a heuristic: its
plans may run into a singularity, see :func:`verify_plan`). The semi-continuous strategies
are Section III-A.5 of the paper: "while moving the EE, the position delta is changed
continuously (cp. Section III-A.4). At certain poses, e.g. at shifts in direction, an
additional discrete optimization is performed while keeping the position and orientation of
the EE constant (cp. Section III-A.2)". So at every vertex, the start included, delta is
reconfigured with the pose held to the upcoming segment's optimum, found and checked exactly
as the ``discrete`` strategy does it (:func:`segment_optimum`); during the segment it moves
continuously, tracking the pointwise optimum (``semi_continuous``) or along the optimal
motion from that start (``semi_continuous_optimal``), and comes to rest at the next vertex.
"""

from __future__ import annotations

import math

import numpy as np

from .base import _start, Strategy
from .constant import _DiscreteBase
from .lattice import _segments_from_path
from .options import StrategyError
from .plan import Plan


class ContinuousOptimal(Strategy):
    """Globally optimal delta(t) within the actuator limits (lattice dynamic programming)."""

    name = 'continuous_optimal'

    def plan(self, problem, start_segment=0, current_delta=None):
        """Solve the lattice DP from ``start_segment``; the start delta is free."""
        d = _start(problem, start_segment, current_delta)
        lat = problem.lattice(start_segment)
        lo, hi = problem.safe_interval(problem.trajectory.vertex_pose(start_segment), d)
        sol = lat.solve()
        if sol is None:
            raise StrategyError(f'{self.name}: no delta motion within the limits keeps the '
                                f'trajectory feasible; refused')
        g_star, pi, pj = sol
        d0 = lat.delta[pi[0]]
        notes = [f'lattice optimum: max gamma {g_star * 1e3:.4f} mm on a {lat.dt * 1e3:.0f} ms '
                 f'x {lat.h * 1e3:.2f} mm lattice']
        if not lo <= d0 <= hi:
            # the free start is beyond a singularity from the current delta: the best path
            # among the starts reachable without crossing it
            sol = lat.solve(start_range=(lo, hi))
            if sol is None:
                raise StrategyError(f'{self.name}: no feasible start reachable from delta = '
                                    f'{d:.4f} m without crossing a singularity; refused')
            g_star, pi, pj = sol
            notes.append(f'start within [{lo:.4f}, {hi:.4f}] m, at {lat.delta[pi[0]]:.4f} m '
                         f'(the free optimum lies beyond a singularity at the start pose)')
        segs = _segments_from_path(problem, lat, start_segment, lat.delta[pi],
                                   pj * lat.vstep, {}, d)
        return Plan(self.name, segs, notes)


def segment_optimum(problem, k: int, delta: float, notes) -> float:
    """
    Return the discrete (strategy 2) target at vertex ``k``: segment k's optimal delta (m).

    The optimum of the segment's maximal gamma among the deltas reachable from ``delta`` at
    the held vertex pose without crossing a singularity, as ``discrete`` chooses it. A target
    within ``switch_tol`` of ``delta`` is ``delta`` itself (no switch). Raises StrategyError
    if no reachable delta keeps the segment feasible.
    """
    lo, hi = problem.safe_interval(problem.trajectory.vertex_pose(k), delta)
    target = _DiscreteBase._best(problem, k, lo, hi, notes)
    return delta if abs(target - delta) <= problem.options.switch_tol else target


class SemiContinuousOptimal(Strategy):
    """Section III-A.5 with the optimal motion: the segment optimum at every vertex, then DP."""

    name = 'semi_continuous_optimal'

    def plan(self, problem, start_segment=0, current_delta=None):
        """Per segment: reconfigure to its discrete optimum, then the optimal motion to rest."""
        cur = _start(problem, start_segment, current_delta)
        d = cur
        lat = problem.lattice(start_segment)
        delta = np.empty(len(lat.t))
        velocity = np.empty(len(lat.t))
        moves, notes, worst = {}, [], 0.0
        for n, seg in enumerate(problem.trajectory.segments[start_segment:]):
            k0, k1 = int(lat.k_vertex[n]), int(lat.k_vertex[n + 1])
            target = segment_optimum(problem, seg.index, cur, notes)
            sol = lat.solve_segment(problem, n, target)
            if sol is None:
                raise StrategyError(f'{self.name}: segment {seg.index}: no delta motion within '
                                    f'the limits from delta = {target:.4f} m keeps it '
                                    f'feasible; refused')
            g_star, delta[k0:k1 + 1], velocity[k0:k1 + 1] = sol
            worst = max(worst, g_star)
            if n > 0 and target != cur:
                moves[k0] = (cur, target)
            cur = float(delta[k1])
        notes.insert(0, f'lattice optimum per segment from its discrete optimum: max gamma '
                        f'{worst * 1e3:.4f} mm on a {lat.dt * 1e3:.0f} ms x {lat.h * 1e3:.2f} mm '
                        f'lattice')
        segs = _segments_from_path(problem, lat, start_segment, delta, velocity, moves, d)
        return Plan(self.name, segs, notes)


class ContinuousTracking(Strategy):
    """Paper-style: track the pointwise optimum of gamma within the v/a limits."""

    name = 'continuous'
    reconfigure_at_vertices = False

    def plan(self, problem, start_segment=0, current_delta=None):
        """Track the pointwise optimum within the v/a limits, one acceleration per lattice step."""
        d = _start(problem, start_segment, current_delta)
        lat = problem.lattice(start_segment)
        act = problem.actuator
        target = lat.pointwise_optimum()
        notes = []
        if self.reconfigure_at_vertices:
            first = segment_optimum(problem, start_segment, d, notes)
        else:
            lo, hi = problem.safe_interval(problem.trajectory.vertex_pose(start_segment), d)
            first = float(target[0]) if lo <= target[0] <= hi else lat.best_within(0, lo, hi)
        # one acceleration per lattice step (10 ms), as the lattice's optimal motions: delta
        # is piecewise quadratic on the same knots, which a JTC bridges exactly within a step
        # (runtime.sending); re-deciding every 1 ms made it change at almost every sample
        step = lat.dt
        n_t = len(lat.t)
        rv = np.gradient(target, step)
        pos = np.empty(n_t)
        vel = np.empty(n_t)
        x, v = first, 0.0
        moves = {}
        vertices = {int(k): i for i, k in enumerate(lat.k_vertex[1:-1], 1)}   # step -> vertex
        a_max, v_max = act.a_max, act.v_max
        s_lo, s_hi = act.stroke
        # delta comes to rest where it may be reconfigured (every interior vertex for
        # semi_continuous) and at the end: a reconfiguration is a rest-to-rest move
        stops = sorted(vertices) if self.reconfigure_at_vertices else []
        stops.append(n_t - 1)
        for n in range(n_t):
            if self.reconfigure_at_vertices and n in vertices:
                seg = problem.trajectory.segments[start_segment + vertices[n]]
                want = segment_optimum(problem, seg.index, x, notes)
                if want != x:
                    moves[n] = (x, want)
                    x, v = want, 0.0
            pos[n], vel[n] = x, v
            if n == n_t - 1:
                break
            acc = _tracker_acceleration(x, v, target[n], rv[n], step, v_max, a_max, s_lo, s_hi)
            remaining = next(m for m in stops if m > n) - n - 1      # steps after this one
            cap = a_max * step * remaining                           # |v| that can still stop
            v1 = min(max(v + acc * step, -cap), cap)
            acc = (v1 - v) / step
            x = x + v * step + 0.5 * acc * step * step
            v = v1
        segs = _segments_from_path(problem, lat, start_segment, pos, vel, moves, d)
        return Plan(self.name, segs, notes)


class SemiContinuousTracking(ContinuousTracking):
    """Section III-A.5: the segment optimum at every vertex, then tracking during the segment."""

    name = 'semi_continuous'
    reconfigure_at_vertices = True


def _tracker_acceleration(x, v, r, rv, step, v_max, a_max, lo, hi):
    """
    Acceleration of the rate- and acceleration-limited tracker of a moving target r(t).

    Feed-forward of the target velocity plus the braking curve ``sqrt(2 a |e|)`` (at 80 % of
    a_max, so that it settles without chattering), limited to +-v_max and +-a_max. The stroke
    is kept by the stopping-distance rule ``x + v|v| / (2 a_max) + v step / 2`` inside
    [lo, hi]: braking at a_max keeps it invariant (it decreases by ``a_max step^2 / 2`` a
    step), so once true it stays true; the ``v step / 2`` term covers the last step of a stop
    forced at a vertex, which may brake more gently than a_max over a whole step. So delta
    never leaves the stroke.
    """
    e = r - x
    v_des = rv + math.copysign(math.sqrt(1.6 * a_max * abs(e)), e)
    v_des = max(-v_max, min(v_max, v_des))
    acc = max(-a_max, min(a_max, (v_des - v) / step))
    v1 = v + acc * step
    x1 = x + v * step + 0.5 * acc * step * step
    reach = v1 * v1 / (2 * a_max) + abs(v1) * step / 2
    if v1 > 0.0 and x1 + reach > hi:
        acc = -a_max if v > 0.0 else min(acc, 0.0)
    elif v1 < 0.0 and x1 - reach < lo:
        acc = a_max if v < 0.0 else max(acc, 0.0)
    return acc
