"""
Simulation of a plan, its safety check and the Table II metrics of a simulated run.

:func:`simulate` samples a plan every ``options.dt`` (reconfigurations included, the pose
held); :func:`verify_plan` refuses a plan that leaves the feasible region or the actuator's
limits; :func:`metrics` gives the maxima of the errors over a run.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional

import numpy as np

from .options import StrategyError
from .plan import Plan
from .problem import Problem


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


def verify_plan(problem: Problem, plan: Plan, current_delta: Optional[float] = None) -> Timeline:
    """
    Simulate a plan and refuse it (StrategyError) unless it stays feasible all along.

    Feasible: every sample reachable and ``sign * det A >= det_hard``, reconfigurations
    included; with ``current_delta`` (m), the plan must also start there (its first
    reconfiguration, or its first segment, within 1e-9 m): a plan that starts elsewhere
    would command a jump. The study reports unsafe plans as they are (a heuristic that runs
    into a singularity shows an infinite error, as the paper's strategy 4 on t_II); anything
    that commands the hardware must call this first. Returns the timeline.
    """
    if current_delta is not None and plan.segments:
        first = plan.segments[0]
        start = first.reconfiguration.delta_from if first.reconfiguration is not None \
            else first.delta_start
        if abs(start - float(current_delta)) > 1e-9:
            raise StrategyError(f'{plan.strategy}: the plan starts at delta = {start:.9f} m, '
                                f'not at the current delta {float(current_delta):.9f} m; '
                                f'refused')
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
